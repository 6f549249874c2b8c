//! Checkpoint loading. A module tree first declares its parameters as a [`SpecList`] (official
//! key names and PyTorch shapes, no allocation), a safetensors stream is matched against it (errors
//! name every missing, unexpected or mis-shaped key) and then read tensor by tensor onto the device,
//! so the file is never held twice: from a `Read` (file, network stream) nothing but one tensor is
//! buffered at a time; from bytes (`&[u8]`, e.g. a wasm fetch) only that one tensor is copied.
//! Reference: official-architecture.md §1, §3 (key tables) and §5.11 (strict `load_state_dict`).

use std::collections::{BTreeMap, HashMap};
use std::io::Read;

use burn::tensor::{DType, Tensor};
use rand::{rngs::StdRng, SeedableRng};
use serde::Deserialize;
use squadgen_sampling::standard_normals;

use crate::error::{KeyMismatch, NetsError, Result};
use crate::host::{Ctx, HostTensor};

/// One parameter: official key and PyTorch shape.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamSpec {
    /// state_dict key.
    pub key: String,
    /// Shape as in PyTorch (Linear weights [out, in]).
    pub shape: Vec<usize>,
}

impl ParamSpec {
    /// Number of scalars.
    pub fn numel(&self) -> usize {
        self.shape.iter().product()
    }
}

/// Ordered list of the parameters of a module tree.
#[derive(Debug, Clone, Default)]
pub struct SpecList {
    /// The parameters in declaration order.
    pub specs: Vec<ParamSpec>,
}

impl SpecList {
    /// Appends one parameter.
    pub fn push(&mut self, key: String, shape: Vec<usize>) {
        self.specs.push(ParamSpec { key, shape });
    }

    /// Device bytes of these parameters stored under `precision`.
    pub fn stored_bytes(&self, precision: Precision) -> usize {
        self.specs
            .iter()
            .map(|s| {
                s.numel() * if precision.stored_dtype(s.shape.len()) == DType::F16 { 2 } else { 4 }
            })
            .sum()
    }

    /// Total scalar count.
    pub fn numel(&self) -> usize {
        self.specs.iter().map(ParamSpec::numel).sum()
    }

    /// Scalar count of the keys starting with `prefix`.
    pub fn numel_under(&self, prefix: &str) -> usize {
        self.specs.iter().filter(|s| s.key.starts_with(prefix)).map(ParamSpec::numel).sum()
    }
}

/// `prefix.name`, or `name` alone for an empty prefix (bare state_dict keys).
pub fn key(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

/// The float types a model run stores its parameters in and computes in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// Everything in f32 (parity runs, the CPU).
    #[default]
    F32,
    /// Weight matrices (every parameter of rank 2 or more: the linear layers, nearly all of a
    /// model's bytes) stored in f16 and widened to f32 at each use; vectors and activations in
    /// f32. Halves the weights' device memory at the f16 rounding of the weights alone, so the
    /// published dopri5 sampler still runs.
    F16Weights,
    /// Parameters and activations in f16: timings only. Its rounding noise defeats dopri5's
    /// error control and moves the fields by about 1 % (crate/nets/BENCHMARKS.md).
    F16,
}

impl Precision {
    /// The dtype activations are computed in.
    pub fn dtype(self) -> DType {
        match self {
            Precision::F32 | Precision::F16Weights => DType::F32,
            Precision::F16 => DType::F16,
        }
    }

    /// The dtype a parameter of `rank` dimensions is stored in on the device.
    pub fn stored_dtype(self, rank: usize) -> DType {
        match self {
            Precision::F32 => DType::F32,
            Precision::F16Weights if rank < 2 => DType::F32,
            Precision::F16Weights | Precision::F16 => DType::F16,
        }
    }
}

impl std::str::FromStr for Precision {
    type Err = NetsError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "f32" => Ok(Self::F32),
            "f16-weights" => Ok(Self::F16Weights),
            "f16" => Ok(Self::F16),
            other => Err(NetsError::Backend(format!(
                "unknown precision `{other}` (f32, f16-weights, f16)"
            ))),
        }
    }
}

impl std::fmt::Display for Precision {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::F32 => "f32",
            Self::F16Weights => "f16-weights",
            Self::F16 => "f16",
        })
    }
}

/// Loaded parameters, flattened on the device; modules take them out by key and reshape.
#[derive(Debug)]
pub struct Weights {
    map: HashMap<String, (Tensor<1>, Vec<usize>)>,
}

#[derive(Deserialize)]
struct HeaderEntry {
    dtype: String,
    shape: Vec<usize>,
    data_offsets: [usize; 2],
}

/// A tensor's dtype, shape and [begin, end) byte offsets relative to the data section.
pub type TensorEntry = (String, Vec<usize>, [usize; 2]);

/// A parsed safetensors header: tensor entries by name, and the free-form metadata.
#[derive(Debug, Clone)]
pub struct Header {
    /// name → (dtype, shape, [begin, end) offsets relative to the data section).
    pub tensors: BTreeMap<String, TensorEntry>,
    /// `__metadata__` strings.
    pub metadata: BTreeMap<String, String>,
    /// Byte length of the header JSON (data starts at 8 + this).
    pub header_len: usize,
}

/// Upper bound on a header, to reject garbage lengths before allocating.
const MAX_HEADER: u64 = 100 << 20;

/// Reads and parses the 8-byte length and the JSON header from `r`.
pub fn read_header<R: Read>(r: &mut R) -> Result<Header> {
    let mut len8 = [0u8; 8];
    r.read_exact(&mut len8)
        .map_err(|e| NetsError::Format(format!("reading header length: {e}")))?;
    let n = u64::from_le_bytes(len8);
    if n > MAX_HEADER {
        return Err(NetsError::Format(format!("header length {n} is implausible")));
    }
    let mut buf = vec![0u8; n as usize];
    r.read_exact(&mut buf).map_err(|e| NetsError::Format(format!("reading header: {e}")))?;
    let raw: BTreeMap<String, serde_json::Value> =
        serde_json::from_slice(&buf).map_err(|e| NetsError::Format(format!("header JSON: {e}")))?;
    let mut tensors = BTreeMap::new();
    let mut metadata = BTreeMap::new();
    for (k, v) in raw {
        if k == "__metadata__" {
            if let serde_json::Value::Object(m) = v {
                for (mk, mv) in m {
                    let s = match mv {
                        serde_json::Value::String(s) => s,
                        other => other.to_string(),
                    };
                    metadata.insert(mk, s);
                }
            }
            continue;
        }
        let e: HeaderEntry = serde_json::from_value(v)
            .map_err(|e| NetsError::Format(format!("header entry `{k}`: {e}")))?;
        if e.data_offsets[1] < e.data_offsets[0] {
            return Err(NetsError::Format(format!("tensor `{k}` has reversed offsets")));
        }
        tensors.insert(k, (e.dtype, e.shape, e.data_offsets));
    }
    Ok(Header { tensors, metadata, header_len: n as usize })
}

fn dtype_size(dtype: &str) -> Option<usize> {
    match dtype {
        "F32" | "I32" => Some(4),
        "F16" | "BF16" => Some(2),
        "F64" | "I64" => Some(8),
        _ => None,
    }
}

/// Decodes little-endian bytes of a supported dtype to f32.
fn decode_f32(key: &str, dtype: &str, bytes: &[u8]) -> Result<Vec<f32>> {
    Ok(match dtype {
        "F32" => {
            bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
        }
        "F16" => {
            bytes.chunks_exact(2).map(|c| half::f16::from_le_bytes([c[0], c[1]]).to_f32()).collect()
        }
        "BF16" => bytes
            .chunks_exact(2)
            .map(|c| half::bf16::from_le_bytes([c[0], c[1]]).to_f32())
            .collect(),
        "F64" => bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])) as f32)
            .collect(),
        "I64" => bytes
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap_or([0; 8])) as f32)
            .collect(),
        "I32" => bytes
            .chunks_exact(4)
            .map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f32)
            .collect(),
        other => return Err(NetsError::Dtype { key: key.into(), dtype: other.into() }),
    })
}

/// Compares a header with the specs; empty when they agree key for key.
pub fn match_specs(header: &Header, specs: &SpecList) -> KeyMismatch {
    let mut m = KeyMismatch::default();
    let want: HashMap<&str, &Vec<usize>> =
        specs.specs.iter().map(|s| (s.key.as_str(), &s.shape)).collect();
    for s in &specs.specs {
        match header.tensors.get(&s.key) {
            None => m.missing.push(s.key.clone()),
            Some((_, shape, _)) if shape != &s.shape => {
                m.misshaped.push((s.key.clone(), shape.clone(), s.shape.clone()))
            }
            Some(_) => {}
        }
    }
    for k in header.tensors.keys() {
        if !want.contains_key(k.as_str()) {
            m.unexpected.push(k.clone());
        }
    }
    m
}

/// Visits every tensor of a safetensors stream in file order, one buffer at a time.
fn stream_tensors<R: Read>(
    r: &mut R,
    header: &Header,
    mut visit: impl FnMut(&str, &str, &[usize], &[u8]) -> Result<()>,
) -> Result<()> {
    let mut order: Vec<(&String, &TensorEntry)> = header.tensors.iter().collect();
    order.sort_by_key(|(_, (_, _, off))| off[0]);
    let mut pos = 0usize;
    let mut buf = Vec::new();
    for (key, (dtype, shape, off)) in order {
        if off[0] < pos {
            return Err(NetsError::Format(format!("tensor `{key}` overlaps the previous one")));
        }
        if off[0] > pos {
            let gap = (off[0] - pos) as u64;
            let skipped = std::io::copy(&mut r.by_ref().take(gap), &mut std::io::sink())
                .map_err(|e| NetsError::Format(format!("skipping to `{key}`: {e}")))?;
            if skipped != gap {
                return Err(NetsError::Format(format!("stream ends before `{key}`")));
            }
        }
        let n = off[1] - off[0];
        let numel: usize = shape.iter().product();
        if let Some(sz) = dtype_size(dtype) {
            if numel * sz != n {
                return Err(NetsError::Format(format!(
                    "tensor `{key}`: {n} bytes for shape {shape:?} of {dtype}"
                )));
            }
        }
        buf.resize(n, 0);
        r.read_exact(&mut buf).map_err(|e| NetsError::Format(format!("reading `{key}`: {e}")))?;
        visit(key, dtype, shape, &buf)?;
        pos = off[1];
    }
    Ok(())
}

impl Weights {
    /// Loads a checkpoint stream whose keys must equal `specs` exactly (strict, as PyTorch's
    /// `load_state_dict`). Nothing is allocated on the device before the header has been checked.
    pub fn load<R: Read>(
        mut r: R,
        specs: &SpecList,
        precision: Precision,
        ctx: &Ctx,
    ) -> Result<Self> {
        let header = read_header(&mut r)?;
        let mismatch = match_specs(&header, specs);
        if !mismatch.is_empty() {
            return Err(NetsError::KeyMismatch(mismatch));
        }
        let mut map = HashMap::with_capacity(specs.specs.len());
        let ctx = Ctx::with_precision(ctx.device.clone(), precision);
        stream_tensors(&mut r, &header, |key, dtype, shape, bytes| {
            let data = decode_f32(key, dtype, bytes)?;
            map.insert(key.to_string(), (ctx.parameter(data, shape), shape.to_vec()));
            Ok(())
        })?;
        Ok(Self { map })
    }

    /// Loads from an in-memory checkpoint (no file system needed, e.g. in the browser).
    pub fn from_bytes(
        bytes: &[u8],
        specs: &SpecList,
        precision: Precision,
        ctx: &Ctx,
    ) -> Result<Self> {
        Self::load(bytes, specs, precision, ctx)
    }

    /// Seeded random parameters for `specs` (matrices ~ N(0,1)/sqrt(fan_in), norm scales
    /// 1 + 0.1·N(0,1), other vectors 0.05·N(0,1)): benchmarks and tests without a checkpoint.
    pub fn random(specs: &SpecList, seed: u64, ctx: &Ctx) -> Self {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut map = HashMap::with_capacity(specs.specs.len());
        for s in &specs.specs {
            let n = s.numel();
            let z = standard_normals(&mut rng, n);
            let data: Vec<f32> = if s.shape.len() >= 2 {
                let std = 1.0 / (s.shape[1] as f32).sqrt();
                z.iter().map(|v| std * v).collect()
            } else if s.key.contains("norm") && s.key.ends_with(".weight") {
                z.iter().map(|v| 1.0 + 0.1 * v).collect()
            } else {
                z.iter().map(|v| 0.05 * v).collect()
            };
            map.insert(s.key.clone(), (ctx.parameter(data, &s.shape), s.shape.clone()));
        }
        Self { map }
    }

    /// Wraps flat tensors with their shapes (training builds models from its parameters).
    pub fn from_flat(map: HashMap<String, (Tensor<1>, Vec<usize>)>) -> Self {
        Self { map }
    }

    /// Removes a parameter and returns it with rank `D`.
    pub fn take<const D: usize>(&mut self, key: &str) -> Result<Tensor<D>> {
        let (t, shape) = self.map.remove(key).ok_or_else(|| {
            NetsError::KeyMismatch(KeyMismatch {
                missing: vec![key.to_string()],
                ..Default::default()
            })
        })?;
        if shape.len() != D {
            return Err(NetsError::KeyMismatch(KeyMismatch {
                misshaped: vec![(key.to_string(), shape.clone(), vec![0; D])],
                ..Default::default()
            }));
        }
        let mut dims = [0usize; D];
        dims.copy_from_slice(&shape);
        Ok(t.reshape(dims))
    }

    /// Keys not taken yet (a module tree that leaves some behind disagrees with its own specs).
    pub fn remaining(&self) -> Vec<String> {
        let mut v: Vec<String> = self.map.keys().cloned().collect();
        v.sort();
        v
    }

    /// Errors if any parameter was left untaken.
    pub fn finish(self) -> Result<()> {
        let rest = self.remaining();
        if rest.is_empty() {
            Ok(())
        } else {
            Err(NetsError::KeyMismatch(KeyMismatch { unexpected: rest, ..Default::default() }))
        }
    }
}

/// Tensor-by-tensor checkpoint loading for callers that hold only one tensor's bytes at a time
/// (the browser: JavaScript reads the header, then hands over each tensor's slice of a `File` or
/// a fetched response). The header is checked against the specs before any tensor is accepted,
/// each tensor's bytes are decoded and uploaded at once and then dropped, and [`Self::finish`]
/// errors unless every declared tensor arrived.
#[derive(Debug)]
pub struct WeightsBuilder {
    header: Header,
    ctx: Ctx,
    map: HashMap<String, (Tensor<1>, Vec<usize>)>,
}

impl WeightsBuilder {
    /// Parses a header (the file's first `8 + header_len` bytes, or more) and checks it against
    /// `specs` strictly, as [`Weights::load`] does.
    pub fn new(
        header_bytes: &[u8],
        specs: &SpecList,
        precision: Precision,
        ctx: &Ctx,
    ) -> Result<Self> {
        let mut r = header_bytes;
        let header = read_header(&mut r)?;
        let mismatch = match_specs(&header, specs);
        if !mismatch.is_empty() {
            return Err(NetsError::KeyMismatch(mismatch));
        }
        Ok(Self {
            header,
            ctx: Ctx::with_precision(ctx.device.clone(), precision),
            map: HashMap::with_capacity(specs.specs.len()),
        })
    }

    /// The tensors still to be supplied, with their absolute byte ranges in the file, in file
    /// order (so a reader can walk the file once).
    pub fn pending(&self) -> Vec<(String, [usize; 2])> {
        let base = 8 + self.header.header_len;
        let mut v: Vec<(String, [usize; 2])> = self
            .header
            .tensors
            .iter()
            .filter(|(k, _)| !self.map.contains_key(*k))
            .map(|(k, (_, _, off))| (k.clone(), [base + off[0], base + off[1]]))
            .collect();
        v.sort_by_key(|(_, off)| off[0]);
        v
    }

    /// Accepts one tensor's bytes (exactly its range of the file) and uploads it.
    pub fn put(&mut self, key: &str, bytes: &[u8]) -> Result<()> {
        let (dtype, shape, off) = self.header.tensors.get(key).ok_or_else(|| {
            NetsError::KeyMismatch(KeyMismatch {
                unexpected: vec![key.to_string()],
                ..Default::default()
            })
        })?;
        if self.map.contains_key(key) {
            return Err(NetsError::Format(format!("tensor `{key}` was supplied twice")));
        }
        if bytes.len() != off[1] - off[0] {
            return Err(NetsError::Format(format!(
                "tensor `{key}`: {} bytes given, the header says {}",
                bytes.len(),
                off[1] - off[0]
            )));
        }
        let numel: usize = shape.iter().product();
        if let Some(sz) = dtype_size(dtype) {
            if numel * sz != bytes.len() {
                return Err(NetsError::Format(format!(
                    "tensor `{key}`: {} bytes for shape {shape:?} of {dtype}",
                    bytes.len()
                )));
            }
        }
        let data = decode_f32(key, dtype, bytes)?;
        self.map.insert(key.to_string(), (self.ctx.parameter(data, shape), shape.clone()));
        Ok(())
    }

    /// The loaded weights; errors naming the tensors never supplied.
    pub fn finish(self) -> Result<Weights> {
        let missing: Vec<String> =
            self.header.tensors.keys().filter(|k| !self.map.contains_key(*k)).cloned().collect();
        if !missing.is_empty() {
            return Err(NetsError::KeyMismatch(KeyMismatch { missing, ..Default::default() }));
        }
        Ok(Weights { map: self.map })
    }
}

/// Reads every tensor of a safetensors byte buffer to host f32 arrays (fixtures, small files).
pub fn read_host_tensors(
    bytes: &[u8],
) -> Result<(BTreeMap<String, HostTensor>, BTreeMap<String, String>)> {
    let mut r = bytes;
    let header = read_header(&mut r)?;
    let mut out = BTreeMap::new();
    stream_tensors(&mut r, &header, |key, dtype, shape, b| {
        let data = decode_f32(key, dtype, b)?;
        out.insert(key.to_string(), HostTensor { shape: shape.to_vec(), data });
        Ok(())
    })?;
    Ok((out, header.metadata))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn st_bytes(entries: &[(&str, Vec<usize>, Vec<f32>)]) -> Vec<u8> {
        let mut hdr = serde_json::Map::new();
        let mut data = Vec::new();
        for (k, shape, vals) in entries {
            let b = data.len();
            for v in vals {
                data.extend_from_slice(&v.to_le_bytes());
            }
            hdr.insert(
                k.to_string(),
                serde_json::json!({"dtype": "F32", "shape": shape, "data_offsets": [b, data.len()]}),
            );
        }
        let h = serde_json::to_vec(&serde_json::Value::Object(hdr)).unwrap();
        let mut out = (h.len() as u64).to_le_bytes().to_vec();
        out.extend_from_slice(&h);
        out.extend_from_slice(&data);
        out
    }

    #[test]
    fn mismatch_names_every_bad_key() {
        let bytes = st_bytes(&[
            ("a.weight", vec![2, 3], vec![0.0; 6]),
            ("b.bias", vec![4], vec![0.0; 4]),
            ("extra", vec![1], vec![0.0]),
        ]);
        let mut specs = SpecList::default();
        specs.push("a.weight".into(), vec![2, 3]);
        specs.push("b.bias".into(), vec![5]);
        specs.push("c.weight".into(), vec![1, 1]);
        let h = read_header(&mut bytes.as_slice()).unwrap();
        let m = match_specs(&h, &specs);
        assert_eq!(m.missing, vec!["c.weight".to_string()]);
        assert_eq!(m.unexpected, vec!["extra".to_string()]);
        assert_eq!(m.misshaped, vec![("b.bias".to_string(), vec![4], vec![5])]);
        let msg = NetsError::KeyMismatch(m).to_string();
        assert!(
            msg.contains("c.weight") && msg.contains("extra") && msg.contains("b.bias"),
            "{msg}"
        );
    }

    #[test]
    fn truncated_stream_is_an_error() {
        let mut bytes = st_bytes(&[("a", vec![4], vec![1.0, 2.0, 3.0, 4.0])]);
        bytes.truncate(bytes.len() - 3);
        assert!(read_host_tensors(&bytes).is_err());
        assert!(read_host_tensors(&[1, 2, 3]).is_err());
    }

    #[test]
    fn half_precision_files_decode() {
        let vals = [1.5f32, -2.25, 0.0];
        let mut data = Vec::new();
        for v in vals {
            data.extend_from_slice(&half::f16::from_f32(v).to_le_bytes());
        }
        let h = br#"{"a":{"dtype":"F16","shape":[3],"data_offsets":[0,6]}}"#;
        let mut bytes = (h.len() as u64).to_le_bytes().to_vec();
        bytes.extend_from_slice(h);
        bytes.extend_from_slice(&data);
        let (t, _) = read_host_tensors(&bytes).unwrap();
        assert_eq!(t["a"].data, vals.to_vec());
    }

    #[test]
    fn weights_load_checks_then_streams() {
        let ctx = crate::test_util::cpu_ctx();
        let bytes = st_bytes(&[
            ("l.weight", vec![2, 3], (0..6).map(|i| i as f32).collect()),
            ("l.bias", vec![2], vec![0.5, -0.5]),
        ]);
        let mut specs = SpecList::default();
        crate::layers::Linear::spec(&mut specs, "l", 3, 2, true);
        let mut w = Weights::from_bytes(&bytes, &specs, Precision::F32, &ctx).unwrap();
        let lin = crate::layers::Linear::take(&mut w, "l", true).unwrap();
        w.finish().unwrap();
        let x = ctx.tensor::<3>(vec![1.0, 0.0, 2.0], vec![1, 1, 3]);
        let y = HostTensor::from_tensor(lin.forward(x)).unwrap();
        // PyTorch layout: W = [[0,1,2],[3,4,5]] → y = W·x + b
        assert_eq!(y.data, vec![4.5, 12.5]);
        specs.push("missing".into(), vec![1]);
        match Weights::from_bytes(&bytes, &specs, Precision::F32, &ctx) {
            Err(NetsError::KeyMismatch(m)) => assert_eq!(m.missing, vec!["missing".to_string()]),
            other => panic!("expected a key mismatch, got {other:?}"),
        }
    }

    #[test]
    fn builder_takes_tensors_one_by_one() {
        let ctx = crate::test_util::cpu_ctx();
        let bytes = st_bytes(&[
            ("l.weight", vec![2, 3], (0..6).map(|i| i as f32).collect()),
            ("l.bias", vec![2], vec![0.5, -0.5]),
        ]);
        let mut specs = SpecList::default();
        crate::layers::Linear::spec(&mut specs, "l", 3, 2, true);
        let mut b = WeightsBuilder::new(&bytes, &specs, Precision::F32, &ctx).unwrap();
        let pending = b.pending();
        assert_eq!(pending.len(), 2);
        assert_eq!(pending[0].0, "l.weight");
        assert_eq!(pending[1].1[1], bytes.len());
        // Wrong length, unknown key: typed errors, nothing accepted.
        assert!(b.put("l.bias", &bytes[..3]).is_err());
        assert!(b.put("nope", &[]).is_err());
        let (k, [lo, hi]) = pending[0].clone();
        b.put(&k, &bytes[lo..hi]).unwrap();
        assert!(b.put(&k, &bytes[lo..hi]).is_err());
        match WeightsBuilder::new(&bytes, &specs, Precision::F32, &ctx).unwrap().finish() {
            Err(NetsError::KeyMismatch(m)) => assert_eq!(m.missing.len(), 2),
            other => panic!("expected missing tensors, got {other:?}"),
        }
        let (k, [lo, hi]) = pending[1].clone();
        b.put(&k, &bytes[lo..hi]).unwrap();
        let mut w = b.finish().unwrap();
        let lin = crate::layers::Linear::take(&mut w, "l", true).unwrap();
        let x = ctx.tensor::<3>(vec![1.0, 0.0, 2.0], vec![1, 1, 3]);
        assert_eq!(HostTensor::from_tensor(lin.forward(x)).unwrap().data, vec![4.5, 12.5]);
        specs.push("missing".into(), vec![1]);
        assert!(WeightsBuilder::new(&bytes, &specs, Precision::F32, &ctx).is_err());
    }

    #[test]
    fn host_roundtrip() {
        let bytes = st_bytes(&[("x", vec![2, 2], vec![1.0, -2.0, 3.5, 4.0])]);
        let (t, _) = read_host_tensors(&bytes).unwrap();
        assert_eq!(t["x"].data, vec![1.0, -2.0, 3.5, 4.0]);
        assert_eq!(t["x"].shape, vec![2, 2]);
    }
}
