//! Training samples: the shards `squadgen dataset` writes (docs/dataset.md, format
//! `squadgen-dataset-1`) read into memory, and seeded batches of them as device tensors: the
//! farthest-point latent and context sets (n and 4n, prefixes of the stored order), random query
//! subsets, truncated UDF targets.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rand::rngs::StdRng;
use rand::Rng;
use safetensors::{Dtype, SafeTensors};

use super::loss::{FieldTargets, SurfaceSets, UdfTargets, UDF_TRUNCATION};
use crate::config::feature_dim;
use crate::error::{NetsError, Result};
use crate::host::Ctx;
use crate::kl_ae::PointSet;

/// The per-point surface arrays a sample may hold, besides `xyz`.
const SURFACE_KEYS: [&str; 13] = [
    "normal", "cdf", "dcdf", "gcdf", "gdcdf", "offset", "offset1", "offset2", "offset3", "offsetb",
    "offsetc", "offsetd", "xyz",
];

/// One training shape.
#[derive(Debug, Clone)]
pub struct Sample {
    /// Where it came from (file, or `family:seed`).
    pub source: String,
    /// name → row-major values, one row per surface point (`xyz`, `normal`, fields).
    pub surface: BTreeMap<String, Vec<f32>>,
    /// Surface points.
    pub points: usize,
    /// Farthest-point order of the surface points (a prefix of k is the FPS subset of size k).
    pub fps: Vec<u32>,
    /// Near-surface points [Qn·3] and their unsigned distances [Qn].
    pub near: (Vec<f32>, Vec<f32>),
    /// Bounding-box points and their unsigned distances.
    pub bbox: (Vec<f32>, Vec<f32>),
    /// Chart count of the layout.
    pub charts: u32,
}

/// All samples of a dataset folder.
#[derive(Debug, Clone, Default)]
pub struct Dataset {
    /// The samples, shard by shard in file-name order.
    pub samples: Vec<Sample>,
}

impl Dataset {
    /// Reads every `shard-*.safetensors` in `dir`.
    pub fn open(dir: &Path) -> Result<Self> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|source| NetsError::Io { path: dir.display().to_string(), source })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                name.starts_with("shard-") && name.ends_with(".safetensors")
            })
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(NetsError::Dataset(format!(
                "{}: no shard-*.safetensors files",
                dir.display()
            )));
        }
        let mut samples = Vec::new();
        for f in &files {
            let bytes = std::fs::read(f)
                .map_err(|source| NetsError::Io { path: f.display().to_string(), source })?;
            samples.extend(
                read_shard(&bytes)
                    .map_err(|e| NetsError::Dataset(format!("{}: {e}", f.display())))?,
            );
        }
        Ok(Self { samples })
    }

    /// The samples of every folder in `dirs`, folder by folder (e.g. synthetic shapes and real
    /// quad meshes built apart).
    pub fn open_all(dirs: &[PathBuf]) -> Result<Self> {
        let mut samples = Vec::new();
        for dir in dirs {
            samples.extend(Self::open(dir)?.samples);
        }
        Ok(Self { samples })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The fewest stored farthest-point indices over all samples (bounds the context set 4n).
    pub fn min_fps(&self) -> usize {
        self.samples.iter().map(|s| s.fps.len()).min().unwrap_or(0)
    }
}

/// The samples of one shard.
fn read_shard(bytes: &[u8]) -> std::result::Result<Vec<Sample>, String> {
    let st = SafeTensors::deserialize(bytes).map_err(|e| e.to_string())?;
    let (_, meta) = SafeTensors::read_metadata(bytes).map_err(|e| e.to_string())?;
    let sources: Vec<String> = meta
        .metadata()
        .as_ref()
        .and_then(|m| m.get("sources"))
        .and_then(|s| serde_json::from_str(s).ok())
        .unwrap_or_default();
    let xyz = st.tensor("xyz").map_err(|e| format!("xyz: {e}"))?;
    let [m, p] = match xyz.shape() {
        [m, p, 3] => [*m, *p],
        s => return Err(format!("xyz has shape {s:?}, expected [M, P, 3]")),
    };
    let mut surface: BTreeMap<&str, Vec<f32>> = BTreeMap::new();
    for key in SURFACE_KEYS {
        if let Ok(t) = st.tensor(key) {
            let width = feature_dim(key).unwrap_or(3);
            if t.shape() != [m, p, width] {
                return Err(format!(
                    "{key} has shape {:?}, expected [{m}, {p}, {width}]",
                    t.shape()
                ));
            }
            surface.insert(key, f32s(key, &t)?);
        }
    }
    let fps = st.tensor("fps").map_err(|e| format!("fps: {e}"))?;
    let f = match fps.shape() {
        [fm, f] if *fm == m => *f,
        s => return Err(format!("fps has shape {s:?}, expected [{m}, F]")),
    };
    let fps = i32s("fps", &fps)?;
    if fps.iter().any(|&i| i < 0 || i as usize >= p) {
        return Err(format!("fps holds an index outside 0..{p}"));
    }
    let pair = |x: &str, d: &str| -> std::result::Result<(usize, Vec<f32>, Vec<f32>), String> {
        let tx = st.tensor(x).map_err(|e| format!("{x}: {e}"))?;
        let td = st.tensor(d).map_err(|e| format!("{d}: {e}"))?;
        let q = match tx.shape() {
            [tm, q, 3] if *tm == m => *q,
            s => return Err(format!("{x} has shape {s:?}, expected [{m}, Q, 3]")),
        };
        if td.shape() != [m, q, 1] {
            return Err(format!("{d} has shape {:?}, expected [{m}, {q}, 1]", td.shape()));
        }
        Ok((q, f32s(x, &tx)?, f32s(d, &td)?))
    };
    let (qn, near_x, near_d) = pair("xyz_near", "udf_near")?;
    let (qb, box_x, box_d) = pair("xyz_box", "udf_box")?;
    let charts = match st.tensor("charts") {
        Ok(t) => i32s("charts", &t)?,
        Err(_) => vec![0; m],
    };
    let rows = |v: &[f32], i: usize, per: usize| v[i * per..(i + 1) * per].to_vec();
    Ok((0..m)
        .map(|i| Sample {
            source: sources.get(i).cloned().unwrap_or_else(|| format!("sample {i}")),
            surface: surface
                .iter()
                .map(|(k, v)| {
                    let w = v.len() / (m * p);
                    (k.to_string(), rows(v, i, p * w))
                })
                .collect(),
            points: p,
            fps: fps[i * f..(i + 1) * f].iter().map(|&j| j as u32).collect(),
            near: (rows(&near_x, i, qn * 3), rows(&near_d, i, qn)),
            bbox: (rows(&box_x, i, qb * 3), rows(&box_d, i, qb)),
            charts: charts.get(i).copied().unwrap_or(0).max(0) as u32,
        })
        .collect())
}

fn f32s(key: &str, t: &safetensors::tensor::TensorView) -> std::result::Result<Vec<f32>, String> {
    if t.dtype() != Dtype::F32 {
        return Err(format!("{key} is {:?}, expected F32", t.dtype()));
    }
    Ok(t.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
}

fn i32s(key: &str, t: &safetensors::tensor::TensorView) -> std::result::Result<Vec<i32>, String> {
    if t.dtype() != Dtype::I32 {
        return Err(format!("{key} is {:?}, expected I32", t.dtype()));
    }
    Ok(t.data().chunks_exact(4).map(|b| i32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
}

/// The rows `idx` of a per-point array of `width` columns.
fn gather(values: &[f32], width: usize, idx: impl Iterator<Item = usize>) -> Vec<f32> {
    let mut out = Vec::new();
    for i in idx {
        out.extend_from_slice(&values[i * width..(i + 1) * width]);
    }
    out
}

fn surface<'a>(s: &'a Sample, key: &str) -> Result<&'a [f32]> {
    s.surface
        .get(key)
        .map(Vec::as_slice)
        .ok_or_else(|| NetsError::MissingTensor(format!("{key} in sample {}", s.source)))
}

/// A point set of the first `k` farthest points of each sample, with the features `keys`.
fn fps_set(batch: &[&Sample], k: usize, keys: &[String], ctx: &Ctx) -> Result<PointSet> {
    let b = batch.len();
    let mut xyz = Vec::with_capacity(b * k * 3);
    let mut feats: BTreeMap<String, Vec<f32>> = BTreeMap::new();
    for s in batch {
        if s.fps.len() < k {
            return Err(NetsError::Shape {
                name: format!("farthest points of {}", s.source),
                got: vec![s.fps.len()],
                expected: format!("at least {k}"),
            });
        }
        let idx = || s.fps[..k].iter().map(|&i| i as usize);
        xyz.extend(gather(surface(s, "xyz")?, 3, idx()));
        for key in keys {
            let w = feature_dim(key).unwrap_or(3);
            feats.entry(key.clone()).or_default().extend(gather(surface(s, key)?, w, idx()));
        }
    }
    let features = feats
        .into_iter()
        .map(|(key, v)| {
            let w = v.len() / (b * k);
            let t = ctx.tensor::<3>(v, vec![b, k, w]);
            (key, t)
        })
        .collect();
    Ok(PointSet { xyz: ctx.tensor(xyz, vec![b, k, 3]), features })
}

/// The latent set (n farthest points) and the context set (4n) with the features `keys`.
pub fn surface_sets(
    batch: &[&Sample],
    n: usize,
    keys: &[String],
    ctx: &Ctx,
) -> Result<SurfaceSets> {
    Ok(SurfaceSets {
        latent: fps_set(batch, n, keys, ctx)?,
        context: fps_set(batch, 4 * n, keys, ctx)?,
    })
}

fn draw(rng: &mut StdRng, len: usize, k: usize) -> Vec<usize> {
    (0..k).map(|_| rng.gen_range(0..len)).collect()
}

/// Geom-AE targets: `counts` = (surface, near, box) random queries per sample (with
/// replacement), UDF truncated at [`UDF_TRUNCATION`] and scaled to [0, 1].
pub fn udf_targets(
    batch: &[&Sample],
    counts: [usize; 3],
    rng: &mut StdRng,
    ctx: &Ctx,
) -> Result<UdfTargets> {
    let q: usize = counts.iter().sum();
    let mut pts = Vec::with_capacity(batch.len() * q * 3);
    let mut tudf = Vec::with_capacity(batch.len() * q);
    let truncate = |d: f32| d.clamp(0.0, UDF_TRUNCATION) / UDF_TRUNCATION;
    for s in batch {
        let idx = draw(rng, s.points, counts[0]);
        pts.extend(gather(surface(s, "xyz")?, 3, idx.iter().copied()));
        tudf.extend(std::iter::repeat_n(0.0, counts[0]));
        for (i, (x, d)) in [(1, &s.near), (2, &s.bbox)] {
            if counts[i] > 0 && d.is_empty() {
                return Err(NetsError::MissingTensor(format!("query set {i} of {}", s.source)));
            }
            let idx = draw(rng, d.len().max(1), counts[i]);
            pts.extend(gather(x, 3, idx.iter().copied()));
            tudf.extend(idx.iter().map(|&j| truncate(d[j])));
        }
    }
    let b = batch.len();
    Ok(UdfTargets {
        points: ctx.tensor(pts, vec![b, q, 3]),
        tudf: ctx.tensor(tudf, vec![b, q, 1]),
        counts,
    })
}

/// SQ-VAE targets: `q` random surface points per sample with the fields `heads` there.
pub fn field_targets(
    batch: &[&Sample],
    heads: &[String],
    q: usize,
    rng: &mut StdRng,
    ctx: &Ctx,
) -> Result<FieldTargets> {
    let b = batch.len();
    let mut pts = Vec::with_capacity(b * q * 3);
    let mut values: BTreeMap<String, Vec<f32>> = BTreeMap::new();
    for s in batch {
        let idx = draw(rng, s.points, q);
        pts.extend(gather(surface(s, "xyz")?, 3, idx.iter().copied()));
        for h in heads {
            let w = feature_dim(h).unwrap_or(3);
            values.entry(h.clone()).or_default().extend(gather(
                surface(s, h)?,
                w,
                idx.iter().copied(),
            ));
        }
    }
    let values = values
        .into_iter()
        .map(|(h, v)| {
            let w = v.len() / (b * q);
            (h, ctx.tensor::<3>(v, vec![b, q, w]))
        })
        .collect();
    Ok(FieldTargets { points: ctx.tensor(pts, vec![b, q, 3]), values })
}
