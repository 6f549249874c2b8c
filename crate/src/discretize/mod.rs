//! Isotropic remeshing with sharp-feature preservation: the "Discretization" step of paper
//! section 6.4, which the published pipeline runs through pymeshlab (target edge length 0.2 % of
//! the bounding-box diagonal, feature angle 10°) before querying fields at triangle centres.
//!
//! Botsch–Kobbelt iterations: split edges longer than 4/3 L, collapse edges shorter than 4/5 L
//! (when the result keeps the link condition, no triangle flips and no new edge exceeds 4/3 L),
//! flip edges towards valence 6 (4 on the boundary), tangential relaxation, and projection back
//! onto the input surface through an AABB tree ([`bvh`]). Feature edges (dihedral angle above the
//! feature angle, and boundary edges) are never flipped; they are split into feature edges and
//! collapsed only along their own line; vertices on feature lines relax along the line and are
//! projected onto the input's feature segments; feature corners (feature degree ≠ 2, or a turn
//! sharper than [`DiscretizeOptions::corner_angle_deg`]) never move.
//!
//! Relaxation runs on rayon from a snapshot of the positions, and the other passes are
//! sequential, so the mesh does not depend on the thread count; the passes visit edges in the
//! order they were made, which the result depends on.
//!
//! [`discretize()`] uses one target edge length; [`discretize_piecewise`] one per input triangle,
//! held constant over it, against which each edge's split and collapse thresholds are taken. The
//! round trip grades it by the input layout's chart widths, so that narrow charts get enough
//! triangles; the uniform remesh is the constant case of the same mechanism.

mod edit_mesh;
#[cfg(test)]
mod tests;

use crate::clock::timed;
use crate::mesh::TriMesh;
use glam::DVec3;

/// Remeshing parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscretizeOptions {
    /// Target edge length in mesh units; `None`: `target_fraction` of the bounding-box diagonal.
    pub target_edge: Option<f64>,
    /// Target edge length as a fraction of the bounding-box diagonal (published: 0.002).
    pub target_fraction: f64,
    /// Edges whose face normals differ by more than this many degrees are features (published: 10).
    pub feature_angle_deg: f64,
    /// A feature-line vertex whose two feature edges turn by more than this is a fixed corner.
    pub corner_angle_deg: f64,
    /// Split–collapse–flip–relax–project rounds.
    pub iterations: usize,
    /// Refuse targets that would give more triangles than this (estimated from the area).
    pub max_triangles: usize,
}

impl Default for DiscretizeOptions {
    fn default() -> Self {
        Self {
            target_edge: None,
            target_fraction: 0.002,
            feature_angle_deg: 10.0,
            corner_angle_deg: 45.0,
            iterations: 8,
            max_triangles: 8_000_000,
        }
    }
}

/// Why a mesh could not be remeshed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DiscretizeError {
    /// The input has no triangle.
    #[error("the mesh has no triangles")]
    Empty,
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {vertex}, but there are only {count} vertices")]
    BadIndex { triangle: usize, vertex: u32, count: usize },
    /// A position is NaN or infinite.
    #[error("vertex {0} has a non-finite position")]
    NonFinite(usize),
    /// Degenerate triangle (repeated vertex).
    #[error("triangle {0} repeats a vertex")]
    DegenerateTriangle(usize),
    /// An edge is used more than twice or twice in the same direction.
    #[error("edge ({0}, {1}) is non-manifold or inconsistently oriented")]
    NonManifoldEdge(u32, u32),
    /// A parameter is out of range.
    #[error("invalid remeshing option: {0}")]
    BadOption(&'static str),
    /// The target edge length would produce too many triangles.
    #[error("target edge length {target} would give about {estimate} triangles (limit {limit})")]
    TooFine { target: f64, estimate: f64, limit: usize },
}

/// A remeshed surface with its feature edges.
#[derive(Clone, Debug)]
pub struct Discretized {
    /// The new triangle mesh.
    pub mesh: TriMesh,
    /// Feature (sharp or boundary) edges as vertex pairs, smaller index first, sorted.
    pub feature_edges: Vec<[u32; 2]>,
    /// The target edge length used (per-triangle targets: the largest).
    pub target_edge: f64,
    /// What each round did and how long its phases took (the benchmark's profile).
    pub rounds: Vec<RoundStats>,
}

/// The edits and the wall-clock seconds of one remeshing round.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RoundStats {
    /// Edges split.
    pub splits: usize,
    /// Edges collapsed.
    pub collapses: usize,
    /// Edges flipped.
    pub flips: usize,
    /// Seconds of split, collapse, flip, and relaxation with projection.
    pub seconds: [f64; 4],
}

impl DiscretizeOptions {
    /// The target edge length on `mesh`: `target_edge`, else `target_fraction` of its
    /// bounding-box diagonal (`None` for a mesh without vertices).
    pub fn target_edge_on(&self, mesh: &TriMesh) -> Option<f64> {
        self.target_edge.or_else(|| {
            mesh.bounding_box().map(|(lo, hi)| self.target_fraction * (hi - lo).length())
        })
    }
}

/// Remeshes `mesh` isotropically, keeping its sharp features.
pub fn discretize(
    mesh: &TriMesh,
    options: &DiscretizeOptions,
) -> Result<Discretized, DiscretizeError> {
    check_input(mesh, options)?;
    let target = options.target_edge_on(mesh).ok_or(DiscretizeError::Empty)?;
    if !(target > 0.0) || !target.is_finite() {
        return Err(DiscretizeError::BadOption("target edge length must be positive and finite"));
    }
    run(mesh, options, &vec![target; mesh.num_triangles()])
}

/// Remeshes `mesh` with a target edge length per input triangle (`triangle_sizing`), constant
/// over each triangle: a point takes the target of the triangle it lies on, so a small target
/// stays on its own triangles however large their neighbours are (a corner-interpolated field
/// spreads it across them). The options' own target is not used.
pub fn discretize_piecewise(
    mesh: &TriMesh,
    options: &DiscretizeOptions,
    triangle_sizing: &[f64],
) -> Result<Discretized, DiscretizeError> {
    check_input(mesh, options)?;
    if triangle_sizing.len() != mesh.num_triangles() {
        return Err(DiscretizeError::BadOption("the sizing needs one target per triangle"));
    }
    if !triangle_sizing.iter().all(|s| *s > 0.0 && s.is_finite()) {
        return Err(DiscretizeError::BadOption("target edge length must be positive and finite"));
    }
    run(mesh, options, triangle_sizing)
}

/// Input checks shared by both entry points.
fn check_input(mesh: &TriMesh, options: &DiscretizeOptions) -> Result<(), DiscretizeError> {
    if mesh.triangles.is_empty() {
        return Err(DiscretizeError::Empty);
    }
    if !(options.feature_angle_deg >= 0.0 && options.feature_angle_deg < 180.0) {
        return Err(DiscretizeError::BadOption("feature angle must be in [0, 180)"));
    }
    if !(options.corner_angle_deg >= 0.0 && options.corner_angle_deg <= 180.0) {
        return Err(DiscretizeError::BadOption("corner angle must be in [0, 180]"));
    }
    for (i, p) in mesh.positions.iter().enumerate() {
        if !p.is_finite() {
            return Err(DiscretizeError::NonFinite(i));
        }
    }
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for &v in tri {
            if v as usize >= mesh.positions.len() {
                return Err(DiscretizeError::BadIndex {
                    triangle: t,
                    vertex: v,
                    count: mesh.positions.len(),
                });
            }
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(DiscretizeError::DegenerateTriangle(t));
        }
    }
    Ok(())
}

/// The remeshing rounds at a checked per-triangle target; from the first projection on, each
/// vertex has the target of the triangle it lies on.
fn run(
    mesh: &TriMesh,
    options: &DiscretizeOptions,
    triangle_sizing: &[f64],
) -> Result<Discretized, DiscretizeError> {
    let finest = triangle_sizing.iter().copied().fold(f64::INFINITY, f64::min);
    let coarsest = triangle_sizing.iter().copied().fold(0.0, f64::max);
    let estimate = estimated_triangles(mesh, triangle_sizing);
    if estimate > options.max_triangles as f64 {
        return Err(DiscretizeError::TooFine {
            target: finest,
            estimate,
            limit: options.max_triangles,
        });
    }
    let mut w = edit_mesh::EditMesh::new(
        mesh,
        triangle_sizing,
        options.feature_angle_deg,
        options.corner_angle_deg,
    )?;
    // Botsch–Kobbelt bounds, relative to the local target.
    let (lo, hi) = (0.8, 4.0 / 3.0);
    let mut rounds = Vec::with_capacity(options.iterations);
    for _ in 0..options.iterations {
        let mut r = RoundStats::default();
        r.splits = timed(&mut r.seconds[0], || w.split_long(hi));
        r.collapses = timed(&mut r.seconds[1], || w.collapse_short(lo, hi));
        r.flips = timed(&mut r.seconds[2], || w.flip_to_valence());
        timed(&mut r.seconds[3], || w.relax_and_project());
        rounds.push(r);
    }
    let (mesh, feature_edges) = w.finish();
    Ok(Discretized { mesh, feature_edges, target_edge: coarsest, rounds })
}

/// Estimated triangle count of an isotropic remeshing of `mesh` at one target per triangle
/// (equilateral triangles of the target's edge).
fn estimated_triangles(mesh: &TriMesh, triangle_sizing: &[f64]) -> f64 {
    (0..mesh.num_triangles())
        .map(|t| {
            let [a, b, c] = mesh.triangle_positions(t);
            let s = triangle_sizing[t];
            0.5 * (b - a).cross(c - a).length() / (0.25 * 3f64.sqrt() * s * s)
        })
        .sum()
}

/// Unit normal of triangle (a, b, c), zero when degenerate.
pub(crate) fn tri_normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a).normalize_or_zero()
}
