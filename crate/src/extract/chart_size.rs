//! How large the round trip's triangles should be, read from the input layout: the extent of each
//! chart. Paper section 6.4 discretises uniformly at 0.2 % of the diagonal; a layout whose charts
//! are only a few such triangles wide (a horse's hooves, a car's small boxes) loses charts there,
//! because a seed needs a CDF peak several rings wide. A graded target ([`ChartGrading`]) keeps
//! every chart some triangles across and leaves the rest of the surface at the published size.

use crate::mesh::PolyMesh;
use crate::metrics::{analyze, ComplexMode};

/// Grading of the round trip's discretisation by chart size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChartGrading {
    /// Each chart gets at least this many target edges across its shorter extent.
    pub edges_across: f64,
    /// The target never drops below this fraction of the uniform target.
    pub finest: f64,
}

impl Default for ChartGrading {
    /// Eight edges across, the ring size of the seed test: a chart narrower than its rings
    /// shares its CDF peak's neighbourhood with its neighbours' walls. The floor bounds the cost
    /// on slivers.
    fn default() -> Self {
        Self { edges_across: 8.0, finest: 0.125 }
    }
}

/// Per layout-mode chart of `quad` with a grid (four sides), its shorter extent (mean length of
/// its two shorter opposite sides) and the input faces it covers.
fn chart_extents(quad: &PolyMesh) -> Vec<(f64, Vec<u32>)> {
    let Ok(analysis) = analyze(quad, ComplexMode::Layout) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for c in &analysis.components {
        let he = &c.halfedges;
        let pos = &c.mesh.positions;
        for chart in c.complex.charts() {
            let Some(grid) = chart.grid else { continue };
            let len = |i: usize| -> f64 {
                grid.side(i)
                    .iter()
                    .map(|&h| (pos[he.head(h).idx()] - pos[he.tail(h).idx()]).length())
                    .sum()
            };
            let extent = (0.5 * (len(0) + len(2))).min(0.5 * (len(1) + len(3)));
            if extent > 0.0 && extent.is_finite() {
                out.push((extent, chart.faces.iter().map(|f| c.source_faces[f.idx()]).collect()));
            }
        }
    }
    out
}

/// Median over the layout-mode charts of `quad` (its 4-sided grid charts) of the chart's
/// shorter extent (mean length of its two shorter opposite sides).
pub fn median_chart_side(quad: &PolyMesh) -> Option<f64> {
    let mut extents: Vec<f64> = chart_extents(quad).into_iter().map(|(e, _)| e).collect();
    if extents.is_empty() {
        return None;
    }
    extents.sort_by(f64::total_cmp);
    Some(extents[extents.len() / 2])
}

/// Target edge length per vertex of `quad` (and of its triangulation, which keeps the
/// vertices): `uniform`, lowered around each chart narrower than `edges_across` targets to its
/// extent / `edges_across`, never below `finest × uniform`. Charts without four sides keep
/// `uniform`.
pub fn chart_sizing(quad: &PolyMesh, uniform: f64, grading: &ChartGrading) -> Vec<f64> {
    let mut size = vec![uniform; quad.num_vertices()];
    let floor = grading.finest * uniform;
    let faces: Vec<&[u32]> = quad.faces().collect();
    for (extent, chart_faces) in chart_extents(quad) {
        let target = (extent / grading.edges_across).clamp(floor, uniform);
        if target >= uniform {
            continue;
        }
        for f in chart_faces {
            for &v in faces[f as usize] {
                let s = &mut size[v as usize];
                *s = s.min(target);
            }
        }
    }
    size
}
