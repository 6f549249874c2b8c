//! Remeshing with the networks (paper §6, the published `infer_sqdiffuse.py`; reference:
//! official-architecture.md §5): a triangle mesh becomes the networks' inputs, the networks
//! generate chart distance fields at the faces of an isotropic remesh of it, and those fields,
//! mapped back to the mesh's frame, are what extraction (crate::extract, QuadExtraction) reads.
//!
//! This module is the geometry on both sides of the networks, with no burn in it, so the browser's
//! geometry module (crate/src/wasm, built without the networks) prepares inputs and extracts as
//! the CLI does, and the separate nets module (crate/nets-wasm) only generates:
//! 1. [`sample_surface`]: 50,000 area-weighted surface points with their face normals, seed 0
//!    (trimesh `sample_surface(mesh, 50000, seed=0)`; same algorithm, our own generator, so the
//!    points are not numpy's);
//! 2. [`Frame::fit`]: centre = mean, scale = 0.999 · max radius (identity when the sample is
//!    already centred in the unit ball), then PCA of 16,384 random sample points (sklearn's
//!    `components_[::-1].T`: columns least → most variance, each component's largest entry
//!    positive), every point and normal right-multiplied by it;
//! 3. [`prepare`]: query points = triangle centres of the isotropic remesh (0.2 % of the bounding
//!    box diagonal, feature angle 10°) mapped into the network frame; FPS of n and 4n of the
//!    samples is left to the networks' pipeline (`squadgen_nets::pipeline`), since farthest points
//!    do not change under the similarity the frame applies;
//! 4. [`field_arrays`]: the generated `cdf`, `dcdf`, `offset` (the dual-centre offset) and
//!    `offsetc` (centre offset), offsets mapped back by `invT[:, :3]` (rotation · scale), as the
//!    published `extract_mesh.npz` holds them, plus `invT`; [`field_safetensors`] writes them for
//!    `squadgen extract` and the browser's `Mesh.extract`.
//!
//! With the `nets` feature, [`generate`] runs the networks natively on top of this, after
//! [`checkpoint`] has checked the checkpoint files' headers; [`candidates`] keeps the best of
//! several seeds' layouts (the paper's best of four).

pub mod candidates;
#[cfg(all(feature = "nets", not(target_arch = "wasm32")))]
pub mod checkpoint;
#[cfg(feature = "nets")]
pub mod generate;
#[cfg(test)]
mod tests;

use std::collections::BTreeMap;

use glam::{DMat3, DVec3};
use rand::{rngs::StdRng, Rng, SeedableRng};
use serde::Serialize;

use crate::discretize::{discretize, DiscretizeError, DiscretizeOptions};
use crate::extract::{ExtractError, FileFields};
use crate::io::npz::Array;
use crate::mesh::{symmetric_eigen, TriMesh};

/// Why a mesh could not be turned into network inputs or fields back into a field file.
#[derive(Debug, thiserror::Error)]
pub enum RemeshError {
    /// The mesh has no triangle with positive area to sample.
    #[error("the mesh has no triangle with positive area to sample")]
    NoArea,
    /// An option is out of range.
    #[error("invalid option: {0}")]
    BadOption(String),
    /// The discretisation failed.
    #[error("remeshing: {0}")]
    Discretize(#[from] DiscretizeError),
    /// A generated field is missing or has the wrong size.
    #[error("generated fields: {0}")]
    Fields(String),
    /// The field file could not be read back.
    #[error(transparent)]
    Extract(#[from] ExtractError),
}

/// Settings of the preprocessing (published defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct PrepareOptions {
    /// Surface samples (published 50,000).
    pub samples: usize,
    /// Seed of the surface sampling (published 0).
    pub sample_seed: u64,
    /// Random sample points the PCA is fitted on (published 16,384, torch seed 0).
    pub pca_points: usize,
    /// Seed of that subset.
    pub pca_seed: u64,
    /// The discretisation whose triangle centres are the query points (published: 0.2 % of the
    /// bounding-box diagonal, feature angle 10°).
    pub discretize: DiscretizeOptions,
}

impl Default for PrepareOptions {
    fn default() -> Self {
        Self {
            samples: 50_000,
            sample_seed: 0,
            pca_points: 16_384,
            pca_seed: 0,
            discretize: DiscretizeOptions::default(),
        }
    }
}

/// The similarity between the mesh's frame and the network's: `net = ((p − centre) / scale) · R`
/// for row vectors (R = `pca`, columns least → most variance); `invT = [R · scale | centre]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Frame {
    /// Centre subtracted first.
    pub centre: DVec3,
    /// Scale divided by (0.999 · largest distance from the centre).
    pub scale: f64,
    /// The PCA matrix (orthonormal; its determinant may be −1, as sklearn's signs give it).
    pub pca: DMat3,
}

impl Frame {
    /// Fits the published normalisation and PCA to surface samples; the PCA subset is
    /// `pca_points` indices drawn uniformly with replacement (torch `randint`) with `pca_seed`.
    pub fn fit(points: &[DVec3], pca_points: usize, pca_seed: u64) -> Result<Self, RemeshError> {
        if points.is_empty() {
            return Err(RemeshError::NoArea);
        }
        let mean = points.iter().copied().sum::<DVec3>() / points.len() as f64;
        let radius = points.iter().map(|p| p.distance(mean)).fold(0.0, f64::max);
        let max_norm = points.iter().map(|p| p.length()).fold(0.0, f64::max);
        // Published shortcut: a sample already centred in the unit ball is left alone.
        let (centre, scale) = if max_norm > 0.99 && max_norm < 1.01 && mean.length() < 0.01 {
            (DVec3::ZERO, 1.0)
        } else {
            (mean, radius * 0.999)
        };
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(RemeshError::NoArea);
        }
        let mut rng = StdRng::seed_from_u64(pca_seed);
        // Indices drawn as u64, not usize: a usize range draws 32-bit numbers on wasm32 and
        // 64-bit ones natively, and the browser must pick the same subset as the CLI.
        let n = points.len() as u64;
        let subset: Vec<DVec3> = (0..pca_points.max(1))
            .map(|_| (points[rng.gen_range(0..n) as usize] - centre) / scale)
            .collect();
        Ok(Self { centre, scale, pca: pca_matrix(&subset) })
    }

    /// A point of the mesh's frame in the network's.
    pub fn point_to_net(&self, p: DVec3) -> DVec3 {
        self.pca.transpose() * ((p - self.centre) / self.scale)
    }

    /// A direction (normal) in the network's frame: rotated only, as the published code
    /// right-multiplies normals by the PCA matrix without normalising.
    pub fn direction_to_net(&self, n: DVec3) -> DVec3 {
        self.pca.transpose() * n
    }

    /// A generated offset back in the mesh's frame: `invT[:, :3] · v` (rotation and scale).
    pub fn offset_from_net(&self, v: DVec3) -> DVec3 {
        self.pca * v * self.scale
    }

    /// An offset of the mesh's frame in the network's: `pcaᵀ · v / scale`, the inverse of
    /// [`Frame::offset_from_net`] (the PCA matrix is orthonormal).
    pub fn offset_to_net(&self, v: DVec3) -> DVec3 {
        self.pca.transpose() * v / self.scale
    }

    /// The published `invT` (3 × 4, row-major): `[R · scale | centre]`.
    pub fn inv_t(&self) -> [[f64; 4]; 3] {
        let m = self.pca * self.scale;
        std::array::from_fn(|r| {
            let row = m.row(r);
            [row.x, row.y, row.z, self.centre[r]]
        })
    }
}

/// sklearn's `PCA(3).fit(x).components_[::-1].T` for points `x` (centred internally): the
/// columns are the principal directions from least to most variance, each with its
/// largest-magnitude entry positive (sklearn ≥ 1.5's sign rule for `components_`).
pub fn pca_matrix(points: &[DVec3]) -> DMat3 {
    let n = points.len().max(1) as f64;
    let mean = points.iter().copied().sum::<DVec3>() / n;
    let mut c = DMat3::ZERO;
    for p in points {
        let d = *p - mean;
        c += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    }
    let (values, vectors) = symmetric_eigen(c);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let cols: Vec<DVec3> = order
        .iter()
        .map(|&k| {
            let v = vectors.col(k).normalize_or_zero();
            let big = (0..3).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs())).unwrap_or(0);
            if v[big] < 0.0 {
                -v
            } else {
                v
            }
        })
        .collect();
    DMat3::from_cols(cols[0], cols[1], cols[2])
}

/// `n` surface points drawn with probability proportional to triangle area, uniform inside each
/// triangle (trimesh's rule: two uniforms, reflected when they sum past 1), with the unit normal
/// of the triangle each lies on.
pub fn sample_surface(
    mesh: &TriMesh,
    n: usize,
    seed: u64,
) -> Result<(Vec<DVec3>, Vec<DVec3>), RemeshError> {
    let mut cumulative = Vec::with_capacity(mesh.triangles.len());
    let mut total = 0.0;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        total += 0.5 * (b - a).cross(c - a).length();
        cumulative.push(total);
    }
    if !(total > 0.0 && total.is_finite()) {
        return Err(RemeshError::NoArea);
    }
    let mut rng = StdRng::seed_from_u64(seed);
    let mut points = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    for _ in 0..n {
        let r = rng.gen::<f64>() * total;
        let f = cumulative.partition_point(|&c| c <= r).min(cumulative.len() - 1);
        let [a, b, c] = mesh.triangles[f].map(|i| mesh.positions[i as usize]);
        let (mut u, mut v) = (rng.gen::<f64>(), rng.gen::<f64>());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        points.push(a + (b - a) * u + (c - a) * v);
        normals.push((b - a).cross(c - a).normalize_or_zero());
    }
    Ok((points, normals))
}

/// Everything the networks need, and what maps their output back.
#[derive(Clone, Debug)]
pub struct NetInputs {
    /// Surface samples in the network frame.
    pub points: Vec<[f32; 3]>,
    /// Their normals in the network frame.
    pub normals: Vec<[f32; 3]>,
    /// Triangle centres of `surface`, in the network frame.
    pub queries: Vec<[f32; 3]>,
    /// The isotropic remesh the fields belong to (mesh frame).
    pub surface: TriMesh,
    /// Mesh frame ↔ network frame.
    pub frame: Frame,
}

/// Runs steps 1–3 of the published preprocessing on `mesh`.
pub fn prepare(mesh: &TriMesh, options: &PrepareOptions) -> Result<NetInputs, RemeshError> {
    if options.samples == 0 {
        return Err(RemeshError::BadOption("at least one surface sample is needed".into()));
    }
    let (pts, nrm) = sample_surface(mesh, options.samples, options.sample_seed)?;
    let frame = Frame::fit(&pts, options.pca_points, options.pca_seed)?;
    let surface = discretize(mesh, &options.discretize)?.mesh;
    let f32x3 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
    let queries = crate::extract::triangle_centres(&surface)
        .into_iter()
        .map(|c| f32x3(frame.point_to_net(c)))
        .collect();
    Ok(NetInputs {
        points: pts.iter().map(|&p| f32x3(frame.point_to_net(p))).collect(),
        normals: nrm.iter().map(|&n| f32x3(frame.direction_to_net(n))).collect(),
        queries,
        surface,
        frame,
    })
}

/// Generated fields at the query points, in the network frame: name → (row width, rows · width
/// values). The networks give `cdf`, `dcdf` (width 1), `offset`, `offsetc` (width 3) and more.
pub type NetFields = BTreeMap<String, (usize, Vec<f32>)>;

/// The published `extract_mesh` arrays for `rows` query points: `cdf`, `dcdf` as [rows], `offset`,
/// `offsetc` mapped back to the mesh frame as [rows, 3], and `invT` [3, 4].
pub fn field_arrays(
    frame: &Frame,
    fields: &NetFields,
    rows: usize,
) -> Result<BTreeMap<&'static str, Array>, RemeshError> {
    let get = |name: &'static str, width: usize| -> Result<&Vec<f32>, RemeshError> {
        let (w, data) = fields
            .get(name)
            .ok_or_else(|| RemeshError::Fields(format!("no `{name}` among the outputs")))?;
        if *w != width || data.len() != rows * width {
            return Err(RemeshError::Fields(format!(
                "`{name}` has {} values of width {w}, expected {rows} rows of width {width}",
                data.len()
            )));
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(RemeshError::Fields(format!("`{name}` has a non-finite value at {i}")));
        }
        Ok(data)
    };
    let mut out = BTreeMap::new();
    for name in ["cdf", "dcdf"] {
        let d = get(name, 1)?;
        out.insert(name, Array { shape: vec![rows], data: d.iter().map(|&v| v as f64).collect() });
    }
    for name in ["offset", "offsetc"] {
        let d = get(name, 3)?;
        let data = d
            .chunks_exact(3)
            .flat_map(|r| {
                frame.offset_from_net(DVec3::new(r[0] as f64, r[1] as f64, r[2] as f64)).to_array()
            })
            .collect();
        out.insert(name, Array { shape: vec![rows, 3], data });
    }
    out.insert(
        "invT",
        Array { shape: vec![3, 4], data: frame.inv_t().iter().flatten().copied().collect() },
    );
    Ok(out)
}

/// The fields as the extraction stage reads them, for the faces of `surface`.
pub fn field_source(
    frame: &Frame,
    fields: &NetFields,
    surface: &TriMesh,
) -> Result<FileFields, RemeshError> {
    let arrays = field_arrays(frame, fields, surface.num_triangles())?;
    Ok(FileFields::from_arrays(|k| arrays.get(k), surface.num_triangles(), surface.num_vertices())?)
}

/// The fields as a safetensors file (float32; keys cdf, dcdf, offset, offsetc, invT), readable by
/// `squadgen extract --fields` and the browser's `Mesh.extract`.
pub fn field_safetensors(
    frame: &Frame,
    fields: &NetFields,
    rows: usize,
) -> Result<Vec<u8>, RemeshError> {
    let arrays = field_arrays(frame, fields, rows)?;
    let bytes: Vec<(&str, Vec<usize>, Vec<u8>)> = arrays
        .iter()
        .map(|(k, a)| {
            (*k, a.shape.clone(), a.data.iter().flat_map(|&v| (v as f32).to_le_bytes()).collect())
        })
        .collect();
    let views: Vec<(&str, safetensors::tensor::TensorView<'_>)> = bytes
        .iter()
        .map(|(k, shape, b)| {
            safetensors::tensor::TensorView::new(safetensors::Dtype::F32, shape.clone(), b)
                .map(|v| (*k, v))
                .map_err(|e| RemeshError::Fields(format!("`{k}`: {e:?}")))
        })
        .collect::<Result<_, _>>()?;
    safetensors::serialize(views, &None)
        .map_err(|e| RemeshError::Fields(format!("safetensors: {e:?}")))
}

/// A short, reproducible summary of generated fields (per field: count, mean, mean |v|, min, max,
/// and a sum of values weighted by position), so two runs on the same inputs can be compared
/// without shipping the arrays (the browser test compares these with the CLI's).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FieldSummary {
    /// Values (rows · width).
    pub count: usize,
    /// Mean value.
    pub mean: f64,
    /// Mean absolute value.
    pub mean_abs: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Σ v_i · ((i mod 97) + 1) / count: sensitive to where values sit, not only to their sum.
    pub weighted: f64,
}

/// [`FieldSummary`] of each field.
pub fn summarize_fields(fields: &NetFields) -> BTreeMap<String, FieldSummary> {
    fields
        .iter()
        .map(|(k, (_, d))| {
            let n = d.len().max(1) as f64;
            let s = FieldSummary {
                count: d.len(),
                mean: d.iter().map(|&v| v as f64).sum::<f64>() / n,
                mean_abs: d.iter().map(|&v| (v as f64).abs()).sum::<f64>() / n,
                min: d.iter().map(|&v| v as f64).fold(f64::INFINITY, f64::min),
                max: d.iter().map(|&v| v as f64).fold(f64::NEG_INFINITY, f64::max),
                weighted: d
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| v as f64 * ((i % 97) + 1) as f64)
                    .sum::<f64>()
                    / n,
            };
            (k.clone(), s)
        })
        .collect()
}
