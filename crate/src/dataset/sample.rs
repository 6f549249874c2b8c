//! One training sample of a pure-quad mesh (paper §8 "SQ-VAE and SQ-Diffuse Training"): the
//! twelve surface features of the layout at `P` area-weighted samples, in the network frame the
//! published inference normalises with ([`Frame`]: centre, scale, PCA), a farthest-point order
//! of them, and near-surface and box queries with their unsigned distance (the Geom-AE's
//! `udf_near` target).

use super::{derive_seed, DatasetError, MAX_FPS};
use crate::cdf::{farthest_point_sampling, ChartSplit, FieldSamples, DEFAULT_SHARP_ANGLE_DEG};
use crate::mesh::bvh::Bvh;
use crate::mesh::PolyMesh;
use crate::remesh::{sample_surface, Frame};
use glam::DVec3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use squadgen_sampling::standard_normal_pair;

/// Points of the published PCA fit (`Frame::fit(points, 16384, 0)`, as inference).
pub const PCA_POINTS: usize = 16_384;
/// Gaussian offsets (network units) of the two halves of the near-surface queries.
pub const NEAR_SIGMAS: [f64; 2] = [0.01, 0.05];

/// One sample, every array in the network frame (see `docs/dataset.md`).
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// File path or `family:seed`.
    pub source: String,
    /// The seed its random streams derive from.
    pub seed: u64,
    /// Surface positions `[P]`.
    pub xyz: Vec<[f32; 3]>,
    /// Unit normals.
    pub normal: Vec<[f32; 3]>,
    /// CDF.
    pub cdf: Vec<f32>,
    /// DCDF.
    pub dcdf: Vec<f32>,
    /// Gradient of the CDF, rotated like normals.
    pub gcdf: Vec<[f32; 3]>,
    /// Gradient of the DCDF.
    pub gdcdf: Vec<[f32; 3]>,
    /// The seven offsets in [`crate::cdf::OFFSET_NAMES`] order, as `pcaᵀ · v / scale`.
    pub offsets: [Vec<[f32; 3]>; 7],
    /// Farthest-point order of `xyz` from index 0, `min(P, MAX_FPS)` long.
    pub fps: Vec<i32>,
    /// Near-surface queries `[P / 2]`.
    pub xyz_near: Vec<[f32; 3]>,
    /// Their unsigned distance to the surface.
    pub udf_near: Vec<f32>,
    /// Uniform queries in [-1, 1]³, `[P / 4]`.
    pub xyz_box: Vec<[f32; 3]>,
    /// Their unsigned distance to the surface.
    pub udf_box: Vec<f32>,
    /// The published `invT` (3 × 4): network frame back to the mesh's.
    pub inv_t: [[f32; 4]; 3],
    /// Charts of the layout (layout-mode complex, the one the fields encode).
    pub charts: i32,
    /// Faces of the quad mesh.
    pub faces: i32,
}

fn f3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn d3(v: [f32; 3]) -> DVec3 {
    DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}

/// The surface of `mesh` as triangles in the network frame, for distance queries.
pub fn net_surface(mesh: &PolyMesh, frame: &Frame) -> Bvh<[DVec3; 3]> {
    let (tri, _) = mesh.triangulated();
    Bvh::new(
        (0..tri.num_triangles())
            .map(|t| tri.triangle_positions(t).map(|p| frame.point_to_net(p)))
            .collect(),
    )
}

/// Unsigned distance from `p` to the surface held by `bvh`.
pub fn udf(bvh: &Bvh<[DVec3; 3]>, p: DVec3) -> f64 {
    bvh.closest(p).map_or(f64::INFINITY, |h| h.dist2.sqrt())
}

/// The sample of a pure-quad manifold `mesh` with `points` surface samples (at least 4),
/// deterministic for `seed`. Random streams: surface samples `derive_seed(seed, 0)`,
/// near-surface points and their offsets `derive_seed(seed, 1)`, box points `derive_seed(seed, 2)`.
pub fn build_sample(
    mesh: &PolyMesh,
    source: String,
    points: usize,
    seed: u64,
) -> Result<Sample, DatasetError> {
    if points < 4 {
        return Err(DatasetError::Option(format!("{points} points: need at least 4")));
    }
    let split = ChartSplit::from_quad_mesh(mesh, DEFAULT_SHARP_ANGLE_DEG)?;
    let s: FieldSamples = split.sample(points, derive_seed(seed, 0), 0)?;
    let positions: Vec<DVec3> = s.position.iter().map(|&p| d3(p)).collect();
    let frame = Frame::fit(&positions, PCA_POINTS, 0)?;
    let xyz: Vec<[f32; 3]> = positions.iter().map(|&p| f3(frame.point_to_net(p))).collect();
    let rot = |v: &[[f32; 3]]| -> Vec<[f32; 3]> {
        v.iter().map(|&n| f3(frame.direction_to_net(d3(n)))).collect()
    };
    let offsets = std::array::from_fn(|k| {
        s.offsets[k].iter().map(|&o| f3(frame.offset_to_net(d3(o)))).collect()
    });
    let fps = farthest_point_sampling(&xyz, points.min(MAX_FPS))
        .map_err(|e| DatasetError::Option(e.to_string()))?
        .into_iter()
        .map(|i| i as i32)
        .collect();

    let surface = net_surface(mesh, &frame);
    let q = points / 2;
    let (tri, _) = mesh.triangulated();
    let near_seed = derive_seed(seed, 1);
    let (near_base, _) = sample_surface(&tri, q, near_seed)?;
    let mut rng = StdRng::seed_from_u64(derive_seed(near_seed, 1));
    let xyz_near: Vec<DVec3> = near_base
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let sigma = NEAR_SIGMAS[usize::from(i >= q / 2)];
            let (a, b) = standard_normal_pair(&mut rng);
            let (c, _) = standard_normal_pair(&mut rng);
            frame.point_to_net(p) + DVec3::new(a, b, c) * sigma
        })
        .collect();
    let mut rng = StdRng::seed_from_u64(derive_seed(seed, 2));
    let xyz_box: Vec<DVec3> = (0..q / 2)
        .map(|_| {
            DVec3::new(
                rng.gen_range(-1.0..=1.0),
                rng.gen_range(-1.0..=1.0),
                rng.gen_range(-1.0..=1.0),
            )
        })
        .collect();
    let distances =
        |v: &[DVec3]| -> Vec<f32> { v.iter().map(|&p| udf(&surface, p) as f32).collect() };
    let inv = frame.inv_t();
    Ok(Sample {
        source,
        seed,
        normal: rot(&s.normal),
        gcdf: rot(&s.gcdf),
        gdcdf: rot(&s.gdcdf),
        cdf: s.cdf,
        dcdf: s.dcdf,
        xyz,
        offsets,
        fps,
        udf_near: distances(&xyz_near),
        xyz_near: xyz_near.into_iter().map(f3).collect(),
        udf_box: distances(&xyz_box),
        xyz_box: xyz_box.into_iter().map(f3).collect(),
        inv_t: inv.map(|row| row.map(|x| x as f32)),
        charts: split.charts.len() as i32,
        faces: mesh.num_faces() as i32,
    })
}
