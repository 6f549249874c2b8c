//! How large the round trip's triangles should be, read from the input layout: the extent of each
//! chart. Paper section 6.4 discretises uniformly at 0.2 % of the diagonal; a layout whose charts
//! are only a few such triangles wide (a horse's hooves, a car's small boxes) loses charts there,
//! because a seed needs a CDF peak several rings wide. A graded target ([`ChartGrading`]) keeps
//! every chart some triangles across and leaves the rest of the surface at the published size.
//! The target is one per face ([`chart_face_sizing`]), from the chart's width at that face, which
//! the remesher holds constant over the face's triangles (`discretize::discretize_piecewise`).
//! Both matter on coarse layouts such as the 58-quad Dolphin: interpolated from the corners, a
//! narrow chart's target spread over whole neighbouring faces, and a strip that tapers to a pole
//! was refined along its whole length for the width of its narrow end.

use crate::mesh::PolyMesh;
use crate::metrics::{analyze, ComplexMode};

/// Grading of the round trip's discretisation by chart size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChartGrading {
    /// Each chart gets at least this many target edges across, at every face (its local width).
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
/// its two shorter opposite sides).
fn chart_extents(quad: &PolyMesh) -> Vec<f64> {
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
                out.push(extent);
            }
        }
    }
    out
}

/// Per input face of `quad` in a layout-mode grid chart, the chart's local width there: the
/// smaller of the length of the face's row (the mean of the row's two long sides, along chart
/// sides 0 and 2) and of its column (along sides 1 and 3). A chart that tapers (a strip
/// converging on a pole) is narrow only near its narrow end. Faces outside grid charts: `None`.
fn local_chart_widths(quad: &PolyMesh) -> Vec<Option<f64>> {
    let mut out = vec![None; quad.num_faces()];
    let Ok(analysis) = analyze(quad, ComplexMode::Layout) else {
        return out;
    };
    for c in &analysis.components {
        let he = &c.halfedges;
        let pos = &c.mesh.positions;
        let len = |h| (pos[he.head(h).idx()] - pos[he.tail(h).idx()]).length();
        for chart in c.complex.charts() {
            let Some(grid) = chart.grid else { continue };
            let [m, n] = grid.size;
            let (mut rows, mut columns) = (vec![0.0; n], vec![0.0; m]);
            for j in 0..n {
                for i in 0..m {
                    // A cell's sides in order: bottom (along side 0), right, top, left.
                    let bottom = grid.cell_bottoms[j * m + i];
                    let right = he.next(bottom);
                    let top = he.next(right);
                    let left = he.next(top);
                    rows[j] += 0.5 * (len(bottom) + len(top));
                    columns[i] += 0.5 * (len(right) + len(left));
                }
            }
            for j in 0..n {
                for i in 0..m {
                    let width = rows[j].min(columns[i]);
                    let f = c.source_faces[grid.cell(i, j).idx()] as usize;
                    if width > 0.0 && width.is_finite() {
                        out[f] = Some(out[f].map_or(width, |w: f64| w.min(width)));
                    }
                }
            }
        }
    }
    out
}

/// Median over the layout-mode charts of `quad` (its 4-sided grid charts) of the chart's
/// shorter extent (mean length of its two shorter opposite sides).
pub fn median_chart_side(quad: &PolyMesh) -> Option<f64> {
    let mut extents = chart_extents(quad);
    if extents.is_empty() {
        return None;
    }
    extents.sort_by(f64::total_cmp);
    Some(extents[extents.len() / 2])
}

/// Target edge length per face of `quad`: `uniform`, or for a face where its layout chart is
/// narrower than `edges_across` targets ([`local_chart_widths`]), that width / `edges_across`,
/// never below `finest × uniform`. Faces outside grid charts keep `uniform`.
pub fn chart_face_sizing(quad: &PolyMesh, uniform: f64, grading: &ChartGrading) -> Vec<f64> {
    let floor = grading.finest * uniform;
    local_chart_widths(quad)
        .into_iter()
        .map(|w| w.map_or(uniform, |w| (w / grading.edges_across).clamp(floor, uniform)))
        .collect()
}

/// [`chart_face_sizing`] per triangle of `quad`'s triangulation, whose triangle `t` comes from
/// face `triangle_faces[t]` (`PolyMesh::triangulated`'s second value): the sizing
/// `discretize::discretize_piecewise` takes.
pub fn chart_triangle_sizing(
    quad: &PolyMesh,
    triangle_faces: &[u32],
    uniform: f64,
    grading: &ChartGrading,
) -> Vec<f64> {
    let faces = chart_face_sizing(quad, uniform, grading);
    triangle_faces.iter().map(|&f| faces[f as usize]).collect()
}
