//! `squadgen metrics`: the section 8 evaluation of a quad layout (S_l, N_c, N_I, SJ, d_h) per
//! connected component and pooled, as one serde-serialisable [`LayoutMetrics`].
//!
//! As in QuadQuality, every edge-connected component is measured on its own, and one that is
//! not pure quad is first split into quads; face counts describe the input, everything else the
//! measured pure-quad mesh. Pooled scores add the loop weights (areas) of all components.

use super::complex::{BaseComplex, ComplexMode};
use super::error::LayoutError;
use super::hausdorff::hausdorff_distance;
use super::loops::LoopSet;
use super::quadify::split_into_quads;
use super::scores::{face_areas, loop_scores, scaled_jacobians, RatioSums};
use super::singularity::irregular_vertices;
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
    let counts = mesh.face_kind_counts();
    let input_counts = [mesh.num_faces(), counts.quads, mesh.num_faces() - counts.quads];
    let he = HalfEdgeMesh::new(&mesh)?;
    let (mesh, halfedges, source_faces) = if mesh.is_all_quad() {
        (mesh, he, source_faces)
    } else {
        let split = split_into_quads(&mesh, &he);
        let mut src = Vec::with_capacity(split.num_faces());
        for (f, face) in mesh.faces().enumerate() {
            src.extend(std::iter::repeat(source_faces[f]).take(face.len()));
        }
        let she = HalfEdgeMesh::new(&split)?;
        (split, she, src)
    };
    let loops = LoopSet::trace(&halfedges);
    let complex = match mode {
        ComplexMode::Evaluation => BaseComplex::evaluation(&halfedges, &loops),
        ComplexMode::Layout => BaseComplex::layout(&halfedges, &mesh.positions, &loops),
    };
    Ok(AnalyzedComponent { mesh, halfedges, source_faces, input_counts, loops, complex })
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
        components.push(analyze_component(mesh.clone(), src, mode)?);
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
        let areas = face_areas(he, positions);
        let scores = loop_scores(he, positions, &self.loops, &areas);
        let sj = scaled_jacobians(he, positions);
        let sj_sum = (sj.iter().sum::<f64>(), sj.len());
        let sj_min = sj.iter().copied().fold(f64::INFINITY, f64::min);
        let irregular = irregular_vertices(he).iter().filter(|&&s| s).count();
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
    fn from_sums(counts: [usize; 5], face: RatioSums, edge: RatioSums, sj_sum: (f64, usize), sj_min: f64) -> Self {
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
            for (acc, v) in counts.iter_mut().zip([c.faces, c.quads, c.non_quads, c.irregular_vertices, c.charts]) {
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
    pub fn metrics(&self, reference: Option<&TriMesh>, hausdorff_samples: usize) -> Result<LayoutMetrics, LayoutError> {
        let components: Vec<ComponentMetrics> = self.components.iter().map(AnalyzedComponent::metrics).collect();
        let hausdorff = match reference {
            None => None,
            Some(r) => {
                let surface: Vec<[DVec3; 3]> = self.components.iter().flat_map(|c| triangles_of(&c.mesh)).collect();
                let reference: Vec<[DVec3; 3]> = (0..r.num_triangles()).map(|t| r.triangle_positions(t)).collect();
                Some(hausdorff_distance(&surface, &reference, hausdorff_samples).ok_or(LayoutError::DegenerateReference)?)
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

fn triangles_of(mesh: &PolyMesh) -> Vec<[DVec3; 3]> {
    let (tri, _) = mesh.triangulated();
    (0..tri.num_triangles()).map(|t| tri.triangle_positions(t)).collect()
}

/// Section 8 metrics of `mesh` (optionally against a reference triangle mesh).
pub fn layout_metrics(mesh: &PolyMesh, reference: Option<&TriMesh>, options: &MetricsOptions) -> Result<LayoutMetrics, LayoutError> {
    analyze(mesh, options.mode)?.metrics(reference, options.hausdorff_samples)
}
