//! `squadgen metrics`: the section 8 evaluation of a quad layout (S_l, N_c, N_I, SJ, d_h) per
//! connected component and pooled, as one serde-serialisable [`LayoutMetrics`].
//!
//! As in QuadQuality, every edge-connected component is measured on its own, and one that is
//! not pure quad is first split into quads; face counts describe the input, everything else the
//! measured pure-quad mesh. Pooled scores add the loop weights (areas) of all components.

use super::complex::{BaseComplex, ComplexMode};
use super::error::LayoutError;
use super::hausdorff::{hausdorff_distance, poly_triangles};
use super::loops::LoopSet;
use super::quadify::split_into_quads;
use super::scores::{face_areas, loop_scores, scaled_jacobians, RatioSums};
use crate::mesh::{HalfEdgeMesh, PolyMesh, TriMesh};
use glam::DVec3;
use serde::Serialize;

/// Settings of [`layout_metrics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricsOptions {
    /// Which base complex the chart count uses (QuadQuality's evaluation mode by default).
    pub mode: ComplexMode,
    /// Surface samples per mesh for the Hausdorff distance.
    pub hausdorff_samples: usize,
}

impl Default for MetricsOptions {
    fn default() -> Self {
        Self { mode: ComplexMode::Evaluation, hausdorff_samples: 100_000 }
    }
}

/// The paper's variant of the simplicity scores: simple means rotation index ≤ 1 (not 1.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PaperScores {
    /// S_fl with the paper's threshold.
    pub s_fl: f64,
    /// S_el with the paper's threshold.
    pub s_el: f64,
    /// min(S_fl, S_el) with the paper's threshold.
    pub s_l: f64,
}

/// Metrics of one component, or the pooled totals; serialises to the JSON keys.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComponentMetrics {
    /// Input faces.
    pub faces: usize,
    /// Input quads.
    pub quads: usize,
    /// Input faces that are not quads.
    pub non_quads: usize,
    /// Irregular vertices of the measured mesh (N_I).
    pub irregular_vertices: usize,
    /// Base-complex charts (N_c).
    pub charts: usize,
    /// Area share of simple face loops (QuadQuality's Fratio).
    pub s_fl: f64,
    /// Area share of simple edge loops (Eratio).
    pub s_el: f64,
    /// Loop simplicity min(S_fl, S_el).
    pub s_l: f64,
    /// Area share of face loops without self-intersection (FratioN).
    pub s_fl_si: f64,
    /// Area share of edge loops without self-intersection (EratioN).
    pub s_el_si: f64,
    /// Area share of face loops with rotation index ≥ 1.1 (Fspiral).
    pub f_spiral: f64,
    /// Area share of edge loops with rotation index ≥ 1.1 (Espiral).
    pub e_spiral: f64,
    /// Mean over faces of the per-face minimum scaled Jacobian (QuadQuality's SJ).
    pub sj_mean: f64,
    /// Minimum scaled Jacobian over all faces.
    pub sj_min: f64,
    /// The scores with the paper's rotation-index threshold (not in the JSON).
    #[serde(skip)]
    pub paper: PaperScores,
    /// Face-loop weight sums (for pooling).
    #[serde(skip)]
    pub face_sums: RatioSums,
    /// Edge-loop weight sums (for pooling).
    #[serde(skip)]
    pub edge_sums: RatioSums,
    /// Sum of per-face scaled Jacobians and the number of measured faces (for pooling).
    #[serde(skip)]
    pub sj_sum: (f64, usize),
}

/// Metrics of a whole mesh: pooled totals, Hausdorff distance, and per-component metrics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LayoutMetrics {
    /// Totals over all components (areas pooled).
    #[serde(flatten)]
    pub totals: ComponentMetrics,
    /// Symmetric Hausdorff distance to the reference, in reference bounding-box diagonals.
    pub hausdorff: Option<f64>,
    /// Per connected component.
    pub components: Vec<ComponentMetrics>,
}

/// One connected component prepared for layout analysis.
#[derive(Clone, Debug)]
pub struct AnalyzedComponent {
    /// The measured pure-quad mesh (the input component, split into quads if it was not pure).
    pub mesh: PolyMesh,
    /// Its connectivity.
    pub halfedges: HalfEdgeMesh,
    /// Per measured face, the input face it comes from.
    pub source_faces: Vec<u32>,
    /// Input faces, quads, non-quads of the component.
    pub input_counts: [usize; 3],
    /// Its edge loops and face loops.
    pub loops: LoopSet,
    /// Its base complex.
    pub complex: BaseComplex,
}

/// All components of a mesh, analysed.
#[derive(Clone, Debug)]
pub struct LayoutAnalysis {
    /// Components in order of their first input face.
    pub components: Vec<AnalyzedComponent>,
}

/// Analyses one connected component: splits it into quads unless it is pure quad, traces its
/// loops and builds its base complex in `mode`. `source_faces` maps its faces to input faces.
pub fn analyze_component(
    mesh: PolyMesh,
    source_faces: Vec<u32>,
    mode: ComplexMode,
) -> Result<AnalyzedComponent, LayoutError> {
    let he = HalfEdgeMesh::new(&mesh)?;
    analyze_connected(mesh, he, source_faces, mode)
}

/// [`analyze_component`] with the component's connectivity already built.
fn analyze_connected(
    mesh: PolyMesh,
    he: HalfEdgeMesh,
    source_faces: Vec<u32>,
    mode: ComplexMode,
) -> Result<AnalyzedComponent, LayoutError> {
    let counts = mesh.face_kind_counts();
    let input_counts = [mesh.num_faces(), counts.quads, mesh.num_faces() - counts.quads];
    let (mesh, halfedges, source_faces) = if mesh.is_all_quad() {
        (mesh, he, source_faces)
    } else {
        split_component(mesh, he, &source_faces)?
    };
    let loops = LoopSet::trace(&halfedges);
    let complex = match mode {
        ComplexMode::Evaluation => BaseComplex::evaluation(&halfedges, &loops),
        ComplexMode::Layout => BaseComplex::layout(&halfedges, &mesh.positions, &loops),
    };
    Ok(AnalyzedComponent { mesh, halfedges, source_faces, input_counts, loops, complex })
}

/// The component split into quads (section 8), with its connectivity and, per split face, its
/// input face. The unsplit mesh and its connectivity are freed before the split's connectivity
/// is built, so the two never take memory at once.
fn split_component(
    mesh: PolyMesh,
    he: HalfEdgeMesh,
    source_faces: &[u32],
) -> Result<(PolyMesh, HalfEdgeMesh, Vec<u32>), LayoutError> {
    let split = split_into_quads(&mesh, &he);
    let mut src = Vec::with_capacity(split.num_faces());
    for (f, face) in mesh.faces().enumerate() {
        src.extend(std::iter::repeat_n(source_faces[f], face.len()));
    }
    drop(he);
    drop(mesh);
    let she = HalfEdgeMesh::new(&split)?;
    Ok((split, she, src))
}

/// Splits `mesh` into edge-connected components and analyses each.
pub fn analyze(mesh: &PolyMesh, mode: ComplexMode) -> Result<LayoutAnalysis, LayoutError> {
    if mesh.num_faces() == 0 {
        return Err(LayoutError::Empty);
    }
    let he = HalfEdgeMesh::new(mesh)?;
    for face in mesh.faces() {
        for &v in face {
            if !mesh.positions[v as usize].is_finite() {
                return Err(LayoutError::NonFinitePosition { vertex: v as usize });
            }
        }
    }
    let (comp, n) = he.face_components();
    let mut components = Vec::with_capacity(n);
    if n == 1 {
        let src = (0..mesh.num_faces() as u32).collect();
        components.push(analyze_connected(mesh.clone(), he, src, mode)?);
        return Ok(LayoutAnalysis { components });
    }
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (f, &c) in comp.iter().enumerate() {
        faces_of[c as usize].push(f as u32);
    }
    let mut remap = vec![u32::MAX; mesh.num_vertices()];
    for faces in faces_of {
        let mut positions = Vec::new();
        let mut sub = PolyMesh::new();
        let mut local = Vec::new();
        for &f in &faces {
            local.clear();
            for &v in mesh.face(f as usize) {
                if remap[v as usize] == u32::MAX {
                    remap[v as usize] = positions.len() as u32;
                    positions.push(mesh.positions[v as usize]);
                }
                local.push(remap[v as usize]);
            }
            sub.push_face(&local);
        }
        for &f in &faces {
            for &v in mesh.face(f as usize) {
                remap[v as usize] = u32::MAX;
            }
        }
        sub.positions = positions;
        components.push(analyze_component(sub, faces, mode)?);
    }
    Ok(LayoutAnalysis { components })
}

impl AnalyzedComponent {
    /// The section 8 metrics of this component.
    pub fn metrics(&self) -> ComponentMetrics {
        let he = &self.halfedges;
        let positions = &self.mesh.positions;
        let (areas, sj) =
            rayon::join(|| face_areas(he, positions), || scaled_jacobians(he, positions));
        let scores = loop_scores(he, positions, &self.loops, &areas);
        let sj_sum = (sj.iter().sum::<f64>(), sj.len());
        let sj_min = sj.iter().copied().fold(f64::INFINITY, f64::min);
        let irregular = self.loops.irregular.iter().filter(|&&s| s).count();
        let [faces, quads, non_quads] = self.input_counts;
        ComponentMetrics::from_sums(
            [faces, quads, non_quads, irregular, self.complex.num_charts()],
            scores.face,
            scores.edge,
            sj_sum,
            sj_min,
        )
    }
}

impl ComponentMetrics {
    /// Metrics from counts `[faces, quads, non_quads, irregular, charts]` and weight sums.
    fn from_sums(
        counts: [usize; 5],
        face: RatioSums,
        edge: RatioSums,
        sj_sum: (f64, usize),
        sj_min: f64,
    ) -> Self {
        let s_fl = face.ratio(face.simple);
        let s_el = edge.ratio(edge.simple);
        let paper_fl = face.ratio(face.simple_paper);
        let paper_el = edge.ratio(edge.simple_paper);
        Self {
            faces: counts[0],
            quads: counts[1],
            non_quads: counts[2],
            irregular_vertices: counts[3],
            charts: counts[4],
            s_fl,
            s_el,
            s_l: s_fl.min(s_el),
            s_fl_si: face.ratio(face.no_self_intersection),
            s_el_si: edge.ratio(edge.no_self_intersection),
            f_spiral: face.ratio(face.spiral),
            e_spiral: edge.ratio(edge.spiral),
            sj_mean: if sj_sum.1 > 0 { sj_sum.0 / sj_sum.1 as f64 } else { 0.0 },
            sj_min: if sj_min.is_finite() { sj_min } else { 0.0 },
            paper: PaperScores { s_fl: paper_fl, s_el: paper_el, s_l: paper_fl.min(paper_el) },
            face_sums: face,
            edge_sums: edge,
            sj_sum,
        }
    }

    /// Pooled totals of several components: counts added, loop areas and face SJs pooled.
    pub fn pooled(components: &[ComponentMetrics]) -> Self {
        let mut counts = [0usize; 5];
        let (mut face, mut edge) = (RatioSums::default(), RatioSums::default());
        let (mut sj_sum, mut sj_min) = ((0.0, 0usize), f64::INFINITY);
        for c in components {
            for (acc, v) in counts.iter_mut().zip([
                c.faces,
                c.quads,
                c.non_quads,
                c.irregular_vertices,
                c.charts,
            ]) {
                *acc += v;
            }
            face = face.merged(c.face_sums);
            edge = edge.merged(c.edge_sums);
            sj_sum = (sj_sum.0 + c.sj_sum.0, sj_sum.1 + c.sj_sum.1);
            sj_min = sj_min.min(c.sj_min);
        }
        Self::from_sums(counts, face, edge, sj_sum, sj_min)
    }
}

impl LayoutAnalysis {
    /// Section 8 metrics of every component and pooled; the Hausdorff distance when a
    /// reference triangle mesh is given.
    pub fn metrics(
        &self,
        reference: Option<&TriMesh>,
        hausdorff_samples: usize,
    ) -> Result<LayoutMetrics, LayoutError> {
        let components: Vec<ComponentMetrics> =
            self.components.iter().map(AnalyzedComponent::metrics).collect();
        let hausdorff = match reference {
            None => None,
            Some(r) => {
                let surface: Vec<[DVec3; 3]> =
                    self.components.iter().flat_map(|c| poly_triangles(&c.mesh)).collect();
                let reference: Vec<[DVec3; 3]> =
                    (0..r.num_triangles()).map(|t| r.triangle_positions(t)).collect();
                Some(
                    hausdorff_distance(&surface, &reference, hausdorff_samples)
                        .ok_or(LayoutError::DegenerateReference)?,
                )
            }
        };
        Ok(LayoutMetrics { totals: ComponentMetrics::pooled(&components), hausdorff, components })
    }

    /// The measured meshes of all components merged into one, with per-face global chart ids.
    pub fn chart_mesh(&self) -> (PolyMesh, Vec<u32>) {
        let mut out = PolyMesh::new();
        let mut chart_ids = Vec::new();
        let mut chart_offset = 0u32;
        let mut buf = Vec::new();
        for c in &self.components {
            let base = out.positions.len() as u32;
            out.positions.extend_from_slice(&c.mesh.positions);
            for (f, face) in c.mesh.faces().enumerate() {
                buf.clear();
                buf.extend(face.iter().map(|&v| v + base));
                out.push_face(&buf);
                chart_ids.push(chart_offset + c.complex.face_chart[f]);
            }
            chart_offset += c.complex.num_charts() as u32;
        }
        (out, chart_ids)
    }
}

/// Section 8 metrics of `mesh` (optionally against a reference triangle mesh).
pub fn layout_metrics(
    mesh: &PolyMesh,
    reference: Option<&TriMesh>,
    options: &MetricsOptions,
) -> Result<LayoutMetrics, LayoutError> {
    analyze(mesh, options.mode)?.metrics(reference, options.hausdorff_samples)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use glam::{DQuat, EulerRot};
    use rand::{rngs::StdRng, seq::SliceRandom, SeedableRng};

    fn metrics(m: &PolyMesh) -> LayoutMetrics {
        layout_metrics(m, None, &MetricsOptions::default()).unwrap()
    }

    fn layout_charts(m: &PolyMesh) -> usize {
        let o = MetricsOptions { mode: ComplexMode::Layout, ..MetricsOptions::default() };
        layout_metrics(m, None, &o).unwrap().totals.charts
    }

    #[test]
    fn planar_grid_is_one_simple_chart() {
        let t = metrics(&shapes::grid(7, 4)).totals;
        assert_eq!((t.faces, t.quads, t.non_quads, t.charts), (28, 28, 0, 1));
        assert_eq!(t.irregular_vertices, 4, "the four corners (valence 2)");
        assert_eq!((t.s_fl, t.s_el, t.s_l, t.s_fl_si, t.s_el_si), (1.0, 1.0, 1.0, 1.0, 1.0));
        assert_eq!((t.f_spiral, t.e_spiral), (0.0, 0.0));
        assert!((t.sj_mean - 1.0).abs() < 1e-9 && (t.sj_min - 1.0).abs() < 1e-9);
        assert_eq!(layout_charts(&shapes::grid(7, 4)), 1);
    }

    #[test]
    fn cube_has_six_charts_and_eight_singularities() {
        for k in [1, 2, 5] {
            let t = metrics(&shapes::cube(k)).totals;
            assert_eq!((t.charts, t.irregular_vertices), (6, 8), "k = {k}");
            assert_eq!(t.s_l, 1.0);
            assert_eq!(layout_charts(&shapes::cube(k)), 6);
        }
    }

    #[test]
    fn torus_and_band_are_regular_and_simple() {
        // Evaluation mode (QuadQuality): no separatrix, so one chart each. Layout mode: the
        // torus gets two cuts and the band one, leaving one 4-sided chart each.
        let torus = shapes::torus(32, 16, 3.0, 1.0);
        let t = metrics(&torus).totals;
        assert_eq!((t.irregular_vertices, t.charts), (0, 1));
        assert_eq!(t.s_l, 1.0);
        assert_eq!(layout_charts(&torus), 1);
        let band = shapes::cylinder(24, 6, 2.0, 3.0);
        let b = metrics(&band).totals;
        assert_eq!((b.irregular_vertices, b.charts), (0, 1));
        assert_eq!(b.s_l, 1.0);
        assert_eq!(layout_charts(&band), 1);
    }

    #[test]
    fn helical_strip_spirals() {
        let m = shapes::helix_strip(32, 4);
        let a = analyze(&m, ComplexMode::Evaluation).unwrap();
        let c = &a.components[0];
        let s = loop_scores(
            &c.halfedges,
            &c.mesh.positions,
            &c.loops,
            &face_areas(&c.halfedges, &c.mesh.positions),
        );
        let (long, stats) = c
            .loops
            .face_loops
            .iter()
            .zip(&s.face_loops)
            .max_by_key(|(l, _)| l.faces.len())
            .unwrap();
        assert_eq!(long.faces.len(), 128);
        assert!((stats.rotation_index - 4.0).abs() < 0.1, "{}", stats.rotation_index);
        let t = metrics(&m).totals;
        assert!(t.s_fl < 0.6, "S_fl {}", t.s_fl);
        assert!(t.f_spiral > 0.4);
        assert_eq!(t.s_fl_si, 1.0);
    }

    #[test]
    fn self_intersecting_face_loop_lowers_si_score() {
        let t = metrics(&shapes::figure_eight_ribbon(10)).totals;
        assert!(t.s_fl_si < 1.0);
        assert_eq!(t.s_fl_si, 0.0, "the ribbon's only face loop crosses itself");
        assert_eq!(t.f_spiral, 0.0);
    }

    #[test]
    fn quad_dominant_input_is_split_and_components_pool() {
        // A cube and a separate grid with a triangle fan glued on: two components.
        let cube = shapes::cube(2);
        let grid = shapes::grid(2, 1);
        let mut positions = cube.positions.clone();
        let off = positions.len() as u32;
        positions.extend(grid.positions.iter().map(|p| *p + DVec3::new(5.0, 0.0, 0.0)));
        positions.push(DVec3::new(6.0, -1.0, 0.0));
        let apex = positions.len() as u32 - 1;
        let mut faces: Vec<Vec<u32>> = cube.faces().map(|f| f.to_vec()).collect();
        faces.extend(grid.faces().map(|f| f.iter().map(|v| v + off).collect()));
        faces.push(vec![off + 1, off, apex]);
        faces.push(vec![off + 2, off + 1, apex]);
        let m = PolyMesh::from_faces(positions, faces);
        let r = metrics(&m);
        assert_eq!(r.components.len(), 2);
        assert_eq!((r.totals.faces, r.totals.quads, r.totals.non_quads), (24 + 4, 26, 2));
        assert_eq!(r.components[1].non_quads, 2);
        assert_eq!(r.totals.charts, r.components[0].charts + r.components[1].charts);
        assert_eq!(r.components[0].charts, 6);
        let json = serde_json::to_value(&r).unwrap();
        let keys: Vec<&str> = json.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        let expected = [
            "faces",
            "quads",
            "non_quads",
            "irregular_vertices",
            "charts",
            "s_fl",
            "s_el",
            "s_l",
            "s_fl_si",
            "s_el_si",
            "f_spiral",
            "e_spiral",
            "sj_mean",
            "sj_min",
            "hausdorff",
            "components",
        ];
        let mut sorted_keys = keys.clone();
        sorted_keys.sort();
        let mut sorted_expected = expected.to_vec();
        sorted_expected.sort();
        assert_eq!(sorted_keys, sorted_expected);
        assert!(json["hausdorff"].is_null());
        assert_eq!(json["components"].as_array().unwrap().len(), 2);
    }

    #[test]
    fn non_manifold_input_is_a_typed_error() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, DVec3::ONE];
        let m = PolyMesh::from_faces(p, [[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
        assert!(matches!(
            layout_metrics(&m, None, &MetricsOptions::default()),
            Err(LayoutError::Topology(_))
        ));
        assert_eq!(
            layout_metrics(&PolyMesh::new(), None, &MetricsOptions::default()),
            Err(LayoutError::Empty)
        );
        let bad =
            PolyMesh::from_faces(vec![DVec3::ZERO, DVec3::X, DVec3::splat(f64::NAN)], [[0, 1, 2]]);
        assert!(matches!(
            layout_metrics(&bad, None, &MetricsOptions::default()),
            Err(LayoutError::NonFinitePosition { vertex: 2 })
        ));
    }

    #[test]
    fn hausdorff_against_itself_and_a_shifted_copy() {
        let m = shapes::cube(3);
        let (tri, _) = m.triangulated();
        let same = layout_metrics(
            &m,
            Some(&tri),
            &MetricsOptions { hausdorff_samples: 5000, ..Default::default() },
        )
        .unwrap();
        assert!(same.hausdorff.unwrap() < 1e-12);
        let mut shifted = tri.clone();
        for p in &mut shifted.positions {
            *p += DVec3::new(0.0, 0.0, 0.1);
        }
        let d = layout_metrics(
            &m,
            Some(&shifted),
            &MetricsOptions { hausdorff_samples: 5000, ..Default::default() },
        )
        .unwrap();
        // Top and bottom faces are 0.1 apart; the reference bbox diagonal is √12.
        let expected = 0.1 / 12f64.sqrt();
        assert!((d.hausdorff.unwrap() - expected).abs() < 1e-9, "{:?} vs {expected}", d.hausdorff);
    }

    /// The scores of a mesh as a comparable tuple (floats rounded to 1e-9).
    fn fingerprint(m: &PolyMesh) -> Vec<i64> {
        let t = metrics(m).totals;
        let r = |x: f64| (x * 1e9).round() as i64;
        vec![
            t.faces as i64,
            t.irregular_vertices as i64,
            t.charts as i64,
            r(t.s_fl),
            r(t.s_el),
            r(t.s_fl_si),
            r(t.s_el_si),
            r(t.f_spiral),
            r(t.e_spiral),
            r(t.sj_mean),
            r(t.sj_min),
            layout_charts(m) as i64,
        ]
    }

    #[test]
    fn invariant_under_similarity_and_renumbering() {
        let mut rng = StdRng::seed_from_u64(7);
        // A bumpy cube and the helix, so rotation indices and Jacobians are not trivial.
        let mut bumpy = shapes::cube(4);
        for (i, p) in bumpy.positions.iter_mut().enumerate() {
            *p *= 1.0 + 0.05 * ((i * 7919) % 13) as f64 / 13.0;
        }
        for m in [
            bumpy,
            shapes::helix_strip(20, 3),
            shapes::figure_eight_ribbon(7),
            shapes::torus(20, 12, 3.0, 1.0),
        ] {
            let base = fingerprint(&m);
            let q = DQuat::from_euler(EulerRot::XYZ, 0.7, -0.3, 2.1);
            let moved = PolyMesh::from_faces(
                m.positions.iter().map(|p| q * (*p * 3.7) + DVec3::new(12.0, -40.0, 7.5)).collect(),
                m.faces(),
            );
            assert_eq!(fingerprint(&moved), base, "rigid motion + scale");
            let mut vperm: Vec<u32> = (0..m.num_vertices() as u32).collect();
            vperm.shuffle(&mut rng);
            let mut positions = vec![DVec3::ZERO; m.num_vertices()];
            for (old, &new) in vperm.iter().enumerate() {
                positions[new as usize] = m.positions[old];
            }
            let mut faces: Vec<Vec<u32>> =
                m.faces().map(|f| f.iter().map(|&v| vperm[v as usize]).collect()).collect();
            faces.shuffle(&mut rng);
            let renumbered = PolyMesh::from_faces(positions, faces);
            assert_eq!(fingerprint(&renumbered), base, "renumbering");
        }
    }
}
