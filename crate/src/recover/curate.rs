//! Dataset curation (paper section 7.3 "Data Curation", with LoopQuad's defaults): every
//! recovered component is one candidate quad mesh, normalised into [-1, 1]³ after PCA alignment,
//! and kept only if it is all-quad, large enough, has few boundaries, simple loops, planar quads,
//! at most 1024 charts none of them tiny or narrow, and (when open) an interior singularity;
//! near-duplicates are removed by a geometry-plus-connectivity signature.

use super::RecoveredComponent;
use crate::mesh::{polygon_vector_area, HalfEdgeMesh, Normalization, PolyMesh};
use crate::metrics::{analyze_component, ComplexMode};
use glam::DVec3;
use std::collections::HashSet;

/// Curation thresholds. [`Default`] is LoopQuad's (minimum 16 faces, loop simplicity 0.8);
/// [`CurateOptions::paper`] uses the paper's dataset threshold S_l ≥ 0.618.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurateOptions {
    /// Fewest faces a component may have (LoopQuad `-m`).
    pub min_faces: usize,
    /// Lowest loop simplicity S_l = min(S_fl, S_el) (LoopQuad `-q`).
    pub min_loop_simplicity: f64,
    /// Largest |Σ corner angles − 360°| of any quad, degrees (QuadQuality's planarity measure;
    /// the paper names the filter without a number).
    pub max_quad_planarity_deg: f64,
    /// Most charts N_c.
    pub max_charts: usize,
    /// Smallest chart area as a share of the total.
    pub min_chart_area_share: f64,
    /// Shortest chart side, in the normalised [-1, 1]³ frame.
    pub min_chart_side: f64,
    /// Most boundary loops.
    pub max_boundaries: usize,
}

impl Default for CurateOptions {
    fn default() -> Self {
        Self {
            min_faces: 16,
            min_loop_simplicity: 0.8,
            max_quad_planarity_deg: 20.0,
            max_charts: 1024,
            min_chart_area_share: 1.0 / 1024.0,
            min_chart_side: (1.0f64 / 1024.0).sqrt(),
            max_boundaries: 8,
        }
    }
}

impl CurateOptions {
    /// The paper's section 7.3 filter values (S_l ≥ 0.618, the golden ratio).
    pub fn paper() -> Self {
        Self { min_loop_simplicity: 0.618, ..Self::default() }
    }
}

/// Why a component was kept or rejected (the manifest's `reason` column).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// Passed every filter.
    Accepted,
    /// Preprocessing discarded the submesh as non-manifold.
    NonManifold,
    /// Triangles (or other polygons) are left after merging.
    NotAllQuad,
    /// Fewer faces than the minimum.
    TooFewFaces,
    /// More boundary loops than allowed.
    TooManyBoundaries,
    /// Layout analysis failed on the merged mesh.
    AnalysisFailed,
    /// Loop simplicity below the threshold.
    LowLoopSimplicity,
    /// A quad is too far from planar.
    NonPlanarQuads,
    /// More charts than allowed.
    TooManyCharts,
    /// A chart has too small a share of the area.
    SmallChart,
    /// A chart side is too short.
    ShortChartSide,
    /// An open mesh without any interior singularity (too simple a layout).
    NoInteriorSingularity,
    /// A near-duplicate of an earlier accepted component.
    Duplicate,
}

impl Reason {
    /// The manifest spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Reason::Accepted => "accepted",
            Reason::NonManifold => "non_manifold",
            Reason::NotAllQuad => "not_all_quad",
            Reason::TooFewFaces => "too_few_faces",
            Reason::TooManyBoundaries => "too_many_boundaries",
            Reason::AnalysisFailed => "analysis_failed",
            Reason::LowLoopSimplicity => "low_loop_simplicity",
            Reason::NonPlanarQuads => "non_planar_quads",
            Reason::TooManyCharts => "too_many_charts",
            Reason::SmallChart => "small_chart",
            Reason::ShortChartSide => "short_chart_side",
            Reason::NoInteriorSingularity => "no_interior_singularity",
            Reason::Duplicate => "duplicate",
        }
    }
}

/// The verdict on one component.
#[derive(Clone, Debug)]
pub struct Verdict {
    /// Why it was kept or rejected (the first failed filter).
    pub reason: Reason,
    /// Faces of the component.
    pub faces: usize,
    /// Charts N_c, when the layout was analysed.
    pub charts: Option<usize>,
    /// Loop simplicity S_l, when the layout was analysed.
    pub s_l: Option<f64>,
    /// The component in the normalised frame, when it was analysed.
    pub normalized: Option<PolyMesh>,
    /// Its near-duplicate signature, when it passed the quality filters.
    pub signature: Option<u64>,
}

impl Verdict {
    /// True when the component is kept.
    pub fn accepted(&self) -> bool {
        self.reason == Reason::Accepted
    }
    fn reject(reason: Reason, faces: usize) -> Self {
        Self { reason, faces, charts: None, s_l: None, normalized: None, signature: None }
    }
}

/// PCA-aligns `mesh` (the published normalisation's rotation) and scales it uniformly so its
/// bounding box is centred and its longest side spans [-1, 1].
pub fn normalize_to_cube(mesh: &PolyMesh) -> PolyMesh {
    let mut out = Normalization::fit_poly_surface(mesh).apply_mesh(mesh);
    if let Some((lo, hi)) = out.bounding_box() {
        let centre = (lo + hi) * 0.5;
        let half = ((hi - lo) * 0.5).max_element();
        let s = if half > 0.0 && half.is_finite() { 1.0 / half } else { 1.0 };
        for p in &mut out.positions {
            *p = (*p - centre) * s;
        }
    }
    out
}

/// QuadQuality's planarity of a quad: |Σ corner angles − 360°| in degrees (0 when planar and
/// convex).
fn planarity_deg(positions: &[DVec3], face: &[u32]) -> f64 {
    let n = face.len();
    let sum: f64 = (0..n)
        .map(|i| {
            let p = positions[face[i] as usize];
            let a = positions[face[(i + n - 1) % n] as usize] - p;
            let b = positions[face[(i + 1) % n] as usize] - p;
            super::geometry::angle_deg(a, b)
        })
        .sum();
    (sum - 360.0).abs()
}

/// Applies the quality filters to one recovered component (everything except duplicates).
pub fn judge(comp: &RecoveredComponent, opts: &CurateOptions) -> Verdict {
    let faces = comp.mesh.num_faces();
    if !comp.all_quad() {
        return Verdict::reject(Reason::NotAllQuad, faces);
    }
    if faces < opts.min_faces {
        return Verdict::reject(Reason::TooFewFaces, faces);
    }
    let mesh = normalize_to_cube(&comp.mesh);
    let Ok(he) = HalfEdgeMesh::new(&mesh) else {
        return Verdict::reject(Reason::AnalysisFailed, faces);
    };
    let boundaries = he.boundary_loops().len();
    if boundaries > opts.max_boundaries {
        return Verdict::reject(Reason::TooManyBoundaries, faces);
    }
    let Ok(analysed) =
        analyze_component(mesh.clone(), (0..faces as u32).collect(), ComplexMode::Layout)
    else {
        return Verdict::reject(Reason::AnalysisFailed, faces);
    };
    let metrics = analysed.metrics();
    let charts = analysed.complex.num_charts();
    let mut v = Verdict {
        reason: Reason::Accepted,
        faces,
        charts: Some(charts),
        s_l: Some(metrics.s_l),
        normalized: None,
        signature: None,
    };
    v.reason = (|| {
        if !(metrics.s_l >= opts.min_loop_simplicity) {
            return Reason::LowLoopSimplicity;
        }
        if mesh.faces().any(|f| planarity_deg(&mesh.positions, f) > opts.max_quad_planarity_deg) {
            return Reason::NonPlanarQuads;
        }
        if charts > opts.max_charts {
            return Reason::TooManyCharts;
        }
        let area: Vec<f64> =
            mesh.faces().map(|f| polygon_vector_area(&mesh.positions, f).length()).collect();
        let total: f64 = area.iter().sum();
        let che = &analysed.halfedges;
        for chart in analysed.complex.charts() {
            let a: f64 = chart.faces.iter().map(|f| area[f.idx()]).sum();
            if a < opts.min_chart_area_share * total {
                return Reason::SmallChart;
            }
            if let Some(grid) = chart.grid {
                for side in (0..4).map(|i| grid.side(i)) {
                    let len: f64 = side
                        .iter()
                        .map(|&h| {
                            mesh.positions[che.tail(h).idx()]
                                .distance(mesh.positions[che.head(h).idx()])
                        })
                        .sum();
                    if len < opts.min_chart_side {
                        return Reason::ShortChartSide;
                    }
                }
            }
        }
        if boundaries > 0 {
            let interior_singular = che.vertices().any(|v| {
                !che.is_boundary_vertex(v)
                    && che.vertex_halfedge(v).is_some()
                    && crate::metrics::is_irregular(che, v)
            });
            if !interior_singular {
                return Reason::NoInteriorSingularity;
            }
        }
        Reason::Accepted
    })();
    if v.accepted() {
        v.signature = Some(signature(&mesh, &he));
    }
    v.normalized = Some(mesh);
    v
}

/// A signature equal for rigid (and near-rigid) copies at any scale: counts, valence histogram
/// and boundary loops for connectivity; for geometry the first four moments of the vertices'
/// distances from their centroid over the largest such distance (rotation-invariant, so
/// symmetric shapes whose PCA axes are ambiguous still match), coarsely quantised.
pub fn signature(mesh: &PolyMesh, he: &HalfEdgeMesh) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (mesh.num_vertices(), mesh.num_faces(), he.num_edges(), he.boundary_loops().len()).hash(&mut h);
    let mut valence = [0usize; 9];
    for v in he.vertices() {
        valence[he.valence(v).min(8)] += 1;
    }
    valence.hash(&mut h);
    let n = mesh.num_vertices().max(1) as f64;
    let centre = mesh.positions.iter().copied().sum::<DVec3>() / n;
    let r: Vec<f64> = mesh.positions.iter().map(|p| p.distance(centre)).collect();
    let rmax = r.iter().copied().fold(0.0, f64::max);
    if rmax > 0.0 && rmax.is_finite() {
        let moments: [i64; 4] = std::array::from_fn(|k| {
            let m = r.iter().map(|x| (x / rmax).powi(k as i32 + 1)).sum::<f64>() / n;
            (m * 500.0).round() as i64
        });
        moments.hash(&mut h);
    }
    h.finish()
}

/// Remembers accepted signatures and marks later equal ones as duplicates.
#[derive(Debug, Default)]
pub struct Deduplicator {
    seen: HashSet<u64>,
}

impl Deduplicator {
    /// Turns an accepted verdict into [`Reason::Duplicate`] if its signature was seen before.
    pub fn check(&mut self, v: &mut Verdict) {
        if let (true, Some(s)) = (v.accepted(), v.signature) {
            if !self.seen.insert(s) {
                v.reason = Reason::Duplicate;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{recover, RecoverOptions};
    use super::*;
    use crate::mesh::shapes;

    fn one(mesh: &PolyMesh) -> RecoveredComponent {
        recover(mesh, &RecoverOptions::default()).unwrap().components.remove(0)
    }

    #[test]
    fn filters_reject_for_their_reason() {
        let opts = CurateOptions::default();
        // A closed subdivided cube: simple loops, 8 corners, 6 charts.
        let v = judge(&one(&shapes::cube(4)), &opts);
        assert_eq!(v.reason, Reason::Accepted, "{v:?}");
        assert_eq!(v.charts, Some(6));
        assert!((v.s_l.unwrap() - 1.0).abs() < 1e-9);
        let n = v.normalized.as_ref().unwrap();
        let (lo, hi) = n.bounding_box().unwrap();
        assert!(
            (hi - lo).max_element() > 1.999
                && lo.min_element() >= -1.0 - 1e-9
                && hi.max_element() <= 1.0 + 1e-9
        );
        // Too small.
        assert_eq!(judge(&one(&shapes::cube(1)), &opts).reason, Reason::TooFewFaces);
        // An open grid has no interior singularity.
        assert_eq!(judge(&one(&shapes::grid(8, 8)), &opts).reason, Reason::NoInteriorSingularity);
        // A long thin grid has a chart side shorter than 1/32 of the normalised size.
        assert_eq!(judge(&one(&shapes::grid(80, 1)), &opts).reason, Reason::ShortChartSide);
        // A helical strip's face loop spirals.
        assert_eq!(
            judge(&one(&shapes::helix_strip(12, 4)), &opts).reason,
            Reason::LowLoopSimplicity
        );
        // Triangles left.
        let tri = PolyMesh::from_faces(vec![DVec3::ZERO, DVec3::X, DVec3::Y], [[0u32, 1, 2]]);
        assert_eq!(judge(&one(&tri), &opts).reason, Reason::NotAllQuad);
    }

    #[test]
    fn rigid_copies_are_duplicates() {
        let a = shapes::cube(4);
        let mut b = a.clone();
        let rot = glam::DMat3::from_rotation_y(0.7) * glam::DMat3::from_rotation_x(0.3);
        for p in &mut b.positions {
            *p = rot * *p * 3.0 + DVec3::new(5.0, -2.0, 1.0);
        }
        let mut dedup = Deduplicator::default();
        let mut va = judge(&one(&a), &CurateOptions::default());
        let mut vb = judge(&one(&b), &CurateOptions::default());
        dedup.check(&mut va);
        dedup.check(&mut vb);
        assert_eq!((va.reason, vb.reason), (Reason::Accepted, Reason::Duplicate));
        let mut vc = judge(&one(&shapes::cube(5)), &CurateOptions::default());
        dedup.check(&mut vc);
        assert_eq!(vc.reason, Reason::Accepted);
    }
}
