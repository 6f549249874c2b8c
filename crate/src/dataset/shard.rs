//! The shard file: `M` samples stacked on the first axis of each tensor, one safetensors file
//! (`docs/dataset.md` is the contract with the training code). The header is written here
//! rather than by `safetensors::serialize`, whose metadata map is a `HashMap` serialised in a
//! per-process random order: with keys and tensors in sorted order, the same samples give the
//! same bytes in every run. Readers are the ordinary safetensors ones.

use super::sample::Sample;
use super::DatasetError;
use crate::cdf::OFFSET_NAMES;
use serde_json::{json, Map, Value};

/// The `format` entry of the metadata.
pub const FORMAT: &str = "squadgen-dataset-1";

/// Every tensor of a shard, sorted by name (their order in the file).
pub const TENSOR_NAMES: [&str; 21] = [
    "cdf", "charts", "dcdf", "faces", "fps", "gcdf", "gdcdf", "inv_t", "normal", "offset",
    "offset1", "offset2", "offset3", "offsetb", "offsetc", "offsetd", "udf_box", "udf_near", "xyz",
    "xyz_box", "xyz_near",
];

enum Data {
    F32(Vec<f32>),
    I32(Vec<i32>),
}

fn flat3(v: &[[f32; 3]]) -> impl Iterator<Item = f32> + '_ {
    v.iter().flat_map(|a| a.iter().copied())
}

/// The tensors of `samples`, name → (shape, data), sorted by name. Every sample must have the
/// same `P` (and so the same `F` and `Q`).
fn tensors(samples: &[Sample]) -> Result<Vec<(String, Vec<usize>, Data)>, DatasetError> {
    let m = samples.len();
    let first = samples.first().ok_or_else(|| DatasetError::Option("empty shard".into()))?;
    let (p, f, q, b) =
        (first.xyz.len(), first.fps.len(), first.xyz_near.len(), first.xyz_box.len());
    if let Some(bad) = samples
        .iter()
        .find(|s| (s.xyz.len(), s.fps.len(), s.xyz_near.len(), s.xyz_box.len()) != (p, f, q, b))
    {
        return Err(DatasetError::Option(format!(
            "{}: sample sizes differ within a shard",
            bad.source
        )));
    }
    let mut out: Vec<(String, Vec<usize>, Data)> = Vec::new();
    let vec3 = |name: &str, n: usize, get: &dyn Fn(&Sample) -> &[[f32; 3]]| {
        (
            name.to_owned(),
            vec![m, n, 3],
            Data::F32(samples.iter().flat_map(|s| flat3(get(s))).collect()),
        )
    };
    let vec1 = |name: &str, n: usize, get: &dyn Fn(&Sample) -> &[f32]| {
        (
            name.to_owned(),
            vec![m, n, 1],
            Data::F32(samples.iter().flat_map(|s| get(s).iter().copied()).collect()),
        )
    };
    out.push(vec3("xyz", p, &|s| &s.xyz));
    out.push(vec3("normal", p, &|s| &s.normal));
    out.push(vec1("cdf", p, &|s| &s.cdf));
    out.push(vec1("dcdf", p, &|s| &s.dcdf));
    out.push(vec3("gcdf", p, &|s| &s.gcdf));
    out.push(vec3("gdcdf", p, &|s| &s.gdcdf));
    for (k, name) in OFFSET_NAMES.iter().enumerate() {
        out.push(vec3(name, p, &|s| &s.offsets[k]));
    }
    out.push((
        "fps".into(),
        vec![m, f],
        Data::I32(samples.iter().flat_map(|s| s.fps.iter().copied()).collect()),
    ));
    out.push(vec3("xyz_near", q, &|s| &s.xyz_near));
    out.push(vec1("udf_near", q, &|s| &s.udf_near));
    out.push(vec3("xyz_box", b, &|s| &s.xyz_box));
    out.push(vec1("udf_box", b, &|s| &s.udf_box));
    out.push((
        "inv_t".into(),
        vec![m, 3, 4],
        Data::F32(
            samples.iter().flat_map(|s| s.inv_t.iter().flat_map(|r| r.iter().copied())).collect(),
        ),
    ));
    out.push(("charts".into(), vec![m], Data::I32(samples.iter().map(|s| s.charts).collect())));
    out.push(("faces".into(), vec![m], Data::I32(samples.iter().map(|s| s.faces).collect())));
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// The safetensors bytes of a shard of `samples` (`points` = P, `seed` the run's seed).
pub fn shard_bytes(samples: &[Sample], points: usize, seed: u64) -> Result<Vec<u8>, DatasetError> {
    let tensors = tensors(samples)?;
    let sources: Vec<&str> = samples.iter().map(|s| s.source.as_str()).collect();
    let seeds: Vec<String> = samples.iter().map(|s| s.seed.to_string()).collect();
    let mut meta = Map::new();
    meta.insert("format".into(), Value::String(FORMAT.into()));
    meta.insert("points".into(), Value::String(points.to_string()));
    meta.insert(
        "sample_seeds".into(),
        Value::String(serde_json::to_string(&seeds).unwrap_or_default()),
    );
    meta.insert("samples".into(), Value::String(samples.len().to_string()));
    meta.insert("seed".into(), Value::String(seed.to_string()));
    meta.insert(
        "sources".into(),
        Value::String(serde_json::to_string(&sources).unwrap_or_default()),
    );
    let mut header = Map::new();
    header.insert("__metadata__".into(), Value::Object(meta));
    let mut offset = 0usize;
    for (name, shape, data) in &tensors {
        let (dtype, len) = match data {
            Data::F32(v) => ("F32", v.len() * 4),
            Data::I32(v) => ("I32", v.len() * 4),
        };
        debug_assert_eq!(shape.iter().product::<usize>() * 4, len, "{name}");
        header.insert(
            name.clone(),
            json!({ "dtype": dtype, "shape": shape, "data_offsets": [offset, offset + len] }),
        );
        offset += len;
    }
    let mut text = serde_json::to_string(&Value::Object(header))
        .map_err(|e| DatasetError::Option(format!("shard header: {e}")))?;
    // The data starts 8-byte aligned, as the safetensors writer pads it (with spaces).
    while (8 + text.len()) % 8 != 0 {
        text.push(' ');
    }
    let mut out = Vec::with_capacity(8 + text.len() + offset);
    out.extend((text.len() as u64).to_le_bytes());
    out.extend(text.as_bytes());
    for (_, _, data) in &tensors {
        match data {
            Data::F32(v) => v.iter().for_each(|x| out.extend(x.to_le_bytes())),
            Data::I32(v) => v.iter().for_each(|x| out.extend(x.to_le_bytes())),
        }
    }
    Ok(out)
}
