//! What an extraction reports: the section 8 layout figures of the round trip's input and of
//! an extracted mesh (charts, irregular vertices, S_l, Hausdorff distance; QuadQuality's
//! evaluation mode), the input's S_l at the output's resolution, and the per-extraction report
//! of `squadgen extract --json` and the browser, after the pipeline ([`super::pipeline`]) ran.

use super::pipeline::{Extraction, StageSeconds};
use crate::mesh::{PolyMesh, TriMesh};
use crate::metrics::{analyze, ComplexMode};
use crate::refine::target::{mean_edge_length, DEVIATION_SAMPLES};
use crate::refine::RefineTarget;
use serde::Serialize;

/// Layout figures of the round trip's input (section 8 metrics, QuadQuality's evaluation mode).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InputSummary {
    /// Charts of the base complex (N_c).
    pub charts: usize,
    /// Irregular vertices (N_I).
    pub irregular_vertices: usize,
    /// Loop simplicity S_l.
    pub s_l: f64,
}

/// The input's layout measured at the output's resolution: S_l depends on faces per chart (a
/// face loop that crosses itself counts its crossing once at one face per chart and nearly
/// twice at many), so the same layout scores differently at the input's and the output's face
/// counts. A report figure beside the acceptance rule, which compares at the input's own.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InputAtOutputFaces {
    /// Midpoint subdivision levels applied to the input (each splits a quad into four).
    pub levels: u32,
    /// Faces of the subdivided input.
    pub faces: usize,
    /// Loop simplicity S_l of the subdivided input.
    pub s_l: f64,
}

/// The most subdivision levels [`input_at_output_faces`] applies (4⁶ faces per input face).
const MAX_MATCH_LEVELS: u32 = 6;

/// S_l of the pure-quad `quad` subdivided by edge midpoints and face centroids (straight edges,
/// no smoothing) to the level whose face count is nearest `faces` in ratio.
pub fn input_at_output_faces(
    quad: &PolyMesh,
    faces: usize,
) -> Result<InputAtOutputFaces, crate::metrics::LayoutError> {
    let ratio = faces.max(1) as f64 / quad.num_faces().max(1) as f64;
    let levels = (ratio.ln() / 4f64.ln()).round().clamp(0.0, MAX_MATCH_LEVELS as f64) as u32;
    let mut mesh = quad.clone();
    for _ in 0..levels {
        let he = crate::mesh::HalfEdgeMesh::new(&mesh)?;
        mesh = crate::metrics::quadify::split_into_quads(&mesh, &he);
    }
    let s_l = analyze(&mesh, ComplexMode::Evaluation)?.metrics(None, 0)?.totals.s_l;
    Ok(InputAtOutputFaces { levels, faces: mesh.num_faces(), s_l })
}

/// Layout figures of the extracted mesh.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OutputSummary {
    /// Charts of the base complex (N_c), counted as for the input.
    pub charts: usize,
    /// Irregular vertices (N_I).
    pub irregular_vertices: usize,
    /// Loop simplicity S_l.
    pub s_l: f64,
    /// Faces.
    pub faces: usize,
    /// Quad faces.
    pub quads: usize,
    /// Faces that are not quads.
    pub non_quads: usize,
    /// Symmetric Hausdorff distance to the input surface, in input bounding-box diagonals.
    pub hausdorff: f64,
}

impl OutputSummary {
    /// Measures an extracted `mesh` against the `reference` surface it was extracted from
    /// (Hausdorff over `hausdorff_samples` samples).
    pub fn measure(
        mesh: &PolyMesh,
        reference: &TriMesh,
        hausdorff_samples: usize,
    ) -> Result<Self, crate::metrics::LayoutError> {
        let m =
            analyze(mesh, ComplexMode::Evaluation)?.metrics(Some(reference), hausdorff_samples)?;
        let t = m.totals;
        Ok(Self {
            charts: t.charts,
            irregular_vertices: t.irregular_vertices,
            s_l: t.s_l,
            faces: t.faces,
            quads: t.quads,
            non_quads: t.non_quads,
            hausdorff: m.hausdorff.unwrap_or(f64::INFINITY),
        })
    }
}

/// What the refinement reached, as the reports give it beside the target it was asked for.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReachedSummary {
    /// Faces of the result.
    pub faces: usize,
    /// Mean edge length of the result (each edge once), in mesh units.
    pub edge_length: f64,
    /// The report's own Hausdorff distance ([`OutputSummary::hausdorff`]: to the surface the
    /// report measures against, in its diagonals).
    pub hausdorff: f64,
    /// Whether the refinement met its target, as it measured it (the Hausdorff distance to the
    /// discretised surface it projects onto, which [`Self::hausdorff`] can exceed by the
    /// discretisation's own distance to the input).
    pub met: bool,
    /// Whether the face cap stopped the refinement before the target was met.
    pub capped: bool,
    /// Whether the layout alone has more faces than the face target allows (refinement never
    /// merges charts, so the layout is returned).
    pub below_layout: bool,
}

impl ReachedSummary {
    /// The target of `extraction`'s refinement (`Levels(0)` when it was not refined) and what
    /// it reached, with the Hausdorff distance of `output`.
    pub fn of(extraction: &Extraction, output: &OutputSummary) -> (RefineTarget, Self) {
        let reached = extraction.reached.as_ref();
        let target = reached.map_or(RefineTarget::Levels(0), |r| r.target);
        let summary = Self {
            faces: extraction.mesh.num_faces(),
            edge_length: mean_edge_length(&extraction.mesh),
            hausdorff: output.hausdorff,
            // An unrefined extraction asked for the layout itself (`Levels(0)`) and got it.
            met: reached.is_none_or(|r| r.met),
            capped: reached.is_some_and(|r| r.capped),
            below_layout: reached.is_some_and(|r| r.below_layout),
        };
        (target, summary)
    }
}

/// What one extraction from a field file reports (`squadgen extract --json`, the browser's
/// `Mesh.extract`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExtractReport {
    /// Triangles of the discretisation the fields belong to.
    pub triangles: usize,
    /// Face clusters.
    pub clusters: usize,
    /// Polygons of the traced layout.
    pub layout_faces: usize,
    /// Refinement levels performed.
    pub levels: u32,
    /// Charts whose interior refinement re-placed because projection had folded them.
    pub unfolded_charts: usize,
    /// Figures of the extracted mesh.
    pub output: OutputSummary,
    /// The refinement target asked for (`{kind, value}`).
    pub target: RefineTarget,
    /// What the refinement reached.
    pub reached: ReachedSummary,
    /// Time per stage.
    pub seconds: StageSeconds,
}

impl ExtractReport {
    /// Measures `extraction`, made from fields on `tri`.
    pub fn new(
        tri: &TriMesh,
        extraction: &Extraction,
    ) -> Result<Self, crate::metrics::LayoutError> {
        let output = OutputSummary::measure(&extraction.mesh, tri, DEVIATION_SAMPLES)?;
        let (target, reached) = ReachedSummary::of(extraction, &output);
        Ok(Self {
            triangles: tri.num_triangles(),
            clusters: extraction.clustering.count,
            layout_faces: extraction.layout.mesh.num_faces(),
            levels: extraction.levels,
            unfolded_charts: extraction.unfolded_charts,
            output,
            target,
            reached,
            seconds: extraction.seconds,
        })
    }
}
