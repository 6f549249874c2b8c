//! Layout refinement: the optional last step of quad layout extraction (paper section "Quad
//! Layout Extraction", paragraph "Layout Refinement"). The extracted polygon layout (mostly
//! quads, one face per CDF cluster) is turned into a dense all-quad mesh on the input surface by
//! repeating, up to `levels` times: midpoint subdivision that inherits the sharp-feature tags
//! ([`subdivide`]), then smoothing ([`smooth`]: the published one-ring rule of `quad_smoothing`
//! or a discrete Winslow scheme as the paper names) alternating with nearest-point projection
//! onto the surface, feature vertices onto feature lines ([`project`], as `quad_projection`).
//! The level loop stops before the face count would pass `max_faces` (20k, the paper's cap),
//! but always performs the first level when the layout is not all-quad. When the cap (not
//! `levels`) stopped it, the faces left under the cap go to single sheets ([`sheets`]), those
//! whose edge midpoints lie farthest from the surface first: a full level quadruples tiny
//! charts too, and large charts can stay coarser than the surface they cover. What those rounds
//! leave (their next sheets too big for the budget) goes to the smaller sheets that still fit.
//! That is the [`RefineTarget::Levels`] target; the others (a face count, a mean edge length, a
//! Hausdorff bound, [`target`]) take full levels while the target needs a whole one and it
//! fits, then rounds of sheet splits until the target is met or the cap stops them
//! ([`steps`]); a sheet split, like a level, adds no irregular vertex and keeps the charts.
//! Last, a chart whose refined faces cover too little of its surface (projection folded it
//! onto a strip, as round a thin fin) has its interior re-placed through a map onto a polygon
//! ([`unfold`]).
//!
//! Vertex roles: a layout corner stays where it is when it is `fixed` or touches a line edge
//! (feature, layout boundary, or a side with a surface path), because that is where lines meet;
//! vertices created on a line edge slide along it (on a traced side path they sit at even arc
//! length, see `subdivide::RefiningMesh::param`); all other vertices move on the surface.
//!
//! Edges are identified by their vertex pair, so a layout in which two faces share a vertex pair
//! through two different edges (the two-patch cylinder of the paper's implementation note) is
//! refined as if those edges were one; extraction densifies such layouts first, as the paper does.

mod input;
mod project;
mod sheets;
mod smooth;
mod steps;
mod subdivide;
mod surface_edges;
pub mod target;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_target;
mod unfold;

pub use target::{Length, Reached, RefineTarget, DEFAULT_TARGET, MAX_FACES, MAX_LEVELS};

use crate::mesh::{PolyMesh, TriMesh};
use glam::DVec3;
use std::sync::Arc;

/// Refinement settings (defaults: [`DEFAULT_TARGET`], the published `-r 15`, at most 20k faces).
#[derive(Clone, Debug, PartialEq)]
pub struct RefineOptions {
    /// What the refinement aims for ([`DEFAULT_TARGET`]; the published `-s 3` is
    /// `RefineTarget::Levels(3)`).
    pub target: RefineTarget,
    /// Smoothing + projection rounds per level.
    pub smoothing_iterations: u32,
    /// The hard cap: no level or sheet split is done whose result would have more faces than
    /// this (except the first level of a non-quad layout), whatever the target.
    pub max_faces: usize,
    /// Smoothing rule.
    pub smoothing: Smoothing,
}

impl Default for RefineOptions {
    fn default() -> Self {
        Self {
            target: DEFAULT_TARGET,
            smoothing_iterations: 15,
            max_faces: 20_000,
            smoothing: Smoothing::OneRing,
        }
    }
}

/// Smoothing rule used between projections.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Smoothing {
    /// The published `quad_smoothing` rule: odd valence → mean of neighbours; even valence →
    /// midpoints of opposite neighbour pairs weighted by 1/(|p_j − p_opp|² + 1e-12).
    #[default]
    OneRing,
    /// Discrete Winslow (Knupp 1999) at regular interior vertices, the one-ring rule elsewhere.
    Winslow,
}

/// The surface the layout lies on.
#[derive(Clone, Copy, Debug)]
pub struct Target<'a> {
    /// The input triangle surface.
    pub surface: &'a TriMesh,
    /// Sharp feature edges of the surface (surface vertex pairs); feature vertices of the result project onto these lines.
    pub surface_features: &'a [[u32; 2]],
    /// Optional: per surface triangle, the layout face (cluster) it belongs to; when given, a
    /// refined vertex projects onto the triangles of its own layout face (avoids jumping across
    /// thin parts), as the published quad_projection does.
    pub triangle_face: Option<&'a [u32]>,
}

/// The layout to refine.
#[derive(Clone, Copy, Debug)]
pub struct LayoutInput<'a> {
    /// The polygon layout (faces of any size ≥ 3).
    pub mesh: &'a PolyMesh,
    /// Layout edges (vertex pairs) that follow sharp features: their subdivided vertices stay on feature lines.
    pub feature_edges: &'a [[u32; 2]],
    /// Per layout vertex: fixed position (feature corner).
    pub fixed: &'a [bool],
    /// Optional per layout face, per side i→i+1, the surface polyline (positions) the side
    /// follows; when given, vertices created on that side project onto it.
    pub side_paths: Option<&'a [Vec<Vec<DVec3>>]>,
}

/// The refined all-quad mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Refined {
    /// The refined mesh (all quads once at least one level ran).
    pub mesh: PolyMesh,
    /// Refined edges that lie on layout feature edges (smaller index first, sorted).
    pub feature_edges: Vec<[u32; 2]>,
    /// Subdivision levels performed.
    pub levels: u32,
    /// Rounds of sheet splits after the last level (when the face cap stopped the next one).
    pub sheet_rounds: u32,
    /// Charts whose interior was re-placed because projection had folded them (see [`unfold`]).
    pub unfolded_charts: usize,
    /// The target and what the result reached.
    pub reached: Reached,
}

/// Why the input cannot be refined.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RefineError {
    /// The layout has no face.
    #[error("layout has no face")]
    EmptyLayout,
    /// The surface has no triangle.
    #[error("surface has no triangle")]
    EmptySurface,
    /// A layout face has fewer than three vertices.
    #[error("layout face {face} has {sides} vertices (at least 3 needed)")]
    DegenerateFace { face: usize, sides: usize },
    /// A layout face repeats a vertex.
    #[error("layout face {face} repeats vertex {vertex}")]
    RepeatedVertex { face: usize, vertex: u32 },
    /// A vertex index is out of range.
    #[error("{what}: vertex index {index} out of range (there are {count})")]
    IndexOutOfRange { what: &'static str, index: u32, count: usize },
    /// A per-element array has the wrong length.
    #[error("{what}: {got} entries, expected {expected}")]
    LengthMismatch { what: &'static str, got: usize, expected: usize },
    /// A feature edge is not an edge of the layout.
    #[error("feature edge {a}-{b} is not a layout edge")]
    NotALayoutEdge { a: u32, b: u32 },
    /// A side path has no point.
    #[error("side path of face {face}, side {side} is empty")]
    EmptySidePath { face: usize, side: usize },
    /// A position is NaN or infinite.
    #[error("{what}: non-finite position at {index}")]
    NonFinite { what: &'static str, index: usize },
}

/// Refines `layout` into an all-quad mesh on `target.surface` towards `options.target` (see
/// the module docs).
pub fn refine(
    layout: &LayoutInput,
    target: &Target,
    options: &RefineOptions,
) -> Result<Refined, RefineError> {
    let checked = input::check(layout, target)?;
    let tree = Arc::new(project::surface_tree(target.surface));
    let projector = project::Projector::new(target, &checked, tree.clone());
    let work = subdivide::RefiningMesh::from_layout(layout, &checked);
    let meter = target::Meter::new(&options.target, target.surface, &tree);
    let mut steps = steps::Steps::new(&checked, &projector, options, target, layout.mesh, work);
    let capped = match options.target {
        RefineTarget::Levels(n) => steps.run_levels(n),
        goal => steps.run_towards(goal, &meter, surface_diagonal(target.surface)),
    };
    steps.unfold();
    let figures = steps.figures(&meter);
    let (levels, rounds, unfolded_charts, work) =
        (steps.levels, steps.rounds, steps.unfolded.len(), steps.work);
    let feature_edges = work.feature_edges(&checked);
    let reached = Reached {
        target: options.target,
        faces: figures.faces,
        edge_length: figures.edge_length,
        hausdorff: figures.hausdorff,
        met: match options.target {
            RefineTarget::Levels(n) => levels == n,
            goal => goal.met(&figures),
        },
        capped,
        below_layout: options.target.below_layout(layout.mesh.num_faces()),
    };
    Ok(Refined {
        mesh: work.mesh,
        feature_edges,
        levels,
        sheet_rounds: rounds,
        unfolded_charts,
        reached,
    })
}

/// The bounding-box diagonal of `surface` (0 without vertices).
fn surface_diagonal(surface: &TriMesh) -> f64 {
    surface.bounding_box().map_or(0.0, |(lo, hi)| (hi - lo).length())
}
