//! The whole extraction pipeline of paper section 6.4 ("Quad Layout Extraction") in one call,
//! with the published QuadExtraction defaults (`--ringsize=8 -a 150 -t 0.1 -s 3 -r 15`):
//! discretisation ([`crate::discretize`], 0.2 % of the bounding-box diagonal, 10° features), fields
//! at triangle centres from any [`FieldSource`], face clustering ([`cluster_faces`]), layout
//! tracing ([`trace_layout`]) and refinement ([`crate::refine`], at most 20k faces).
//!
//! [`roundtrip`] is the acceptance check of the extractor: the surface of a known quad layout is
//! remeshed to triangles, the oracle evaluates that layout's exact fields there (optionally with
//! seeded Gaussian noise on CDF and DCDF), and the extracted quad mesh is compared with the input
//! by the section 8 metrics (charts counted as `squadgen metrics` does by default, QuadQuality's
//! evaluation mode) and the Hausdorff distance. Everything here also runs in the browser: no file
//! system, and the clock is `Date.now()` on wasm32.

use super::adjacency::TriAdjacency;
use super::cluster::cluster_faces_with;
use super::trace::trace_layout_with;
use super::{ClusterOptions, Clustering, ExtractError, FieldSource, FieldValue, OracleSource, TracedLayout};
use crate::metrics::{analyze, ComplexMode};
use crate::mesh::{PolyMesh, TriMesh};
use crate::refine::{refine, LayoutInput, RefineOptions, Target};
use crate::discretize::{discretize, discretize_graded, DiscretizeOptions};
pub use super::chart_size::{median_chart_side, ChartGrading};
use glam::DVec3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::collections::VecDeque;

/// Settings of [`extract_quad_mesh`] (published defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct ExtractOptions {
    /// Discretisation; `None` when the input already is the dense mesh the fields belong to
    /// (a field file has one row per face of it).
    pub discretize: Option<DiscretizeOptions>,
    /// Face clustering (ring size 8, threshold 0.1).
    pub cluster: ClusterOptions,
    /// QuadExtraction's sharp angle in degrees (dihedral, 180 = flat; published 150): edges at
    /// or below it are features that clustering avoids crossing and refinement follows.
    pub sharp_angle_deg: f64,
    /// Refinement (3 levels, 15 smoothing rounds, at most 20k faces); `None` returns the layout.
    pub refine: Option<RefineOptions>,
}

impl Default for ExtractOptions {
    fn default() -> Self {
        Self {
            discretize: Some(DiscretizeOptions::default()),
            cluster: ClusterOptions::default(),
            sharp_angle_deg: 150.0,
            refine: Some(RefineOptions::default()),
        }
    }
}

/// Wall-clock seconds per stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StageSeconds {
    /// Isotropic remeshing (0 when skipped).
    pub remesh: f64,
    /// Field queries at the triangle centres (oracle or file).
    pub fields: f64,
    /// Face clustering, including the sharp-edge detection it uses.
    pub cluster: f64,
    /// Layout tracing.
    pub layout: f64,
    /// Refinement (0 when skipped).
    pub refine: f64,
}

/// A pipeline stage as it starts, for progress display ([`extract_quad_mesh_reporting`],
/// [`roundtrip_reporting`]): remeshing a large mesh takes a minute, and a silent CLI looks hung.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// Isotropic remeshing of `triangles` input triangles towards `target_edge`.
    Remesh { triangles: usize, target_edge: f64 },
    /// Round trip: trial extractions (no refinement) that pick the densification factor.
    DensifyTrials,
    /// Field queries at `points` triangle centres; `densify` is the round trip's factor (0
    /// outside it, or for plain fields).
    Fields { points: usize, densify: u32 },
    /// Face clustering of `triangles` triangles.
    Cluster { triangles: usize },
    /// Layout tracing of `clusters` clusters.
    Layout { clusters: usize },
    /// Refinement of a layout of `faces` faces.
    Refine { faces: usize },
    /// Round trip: charts, irregular vertices, S_l and the Hausdorff distance of the output.
    Measure,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Stage::Remesh { triangles, target_edge } => write!(f, "remeshing {triangles} triangles at edge {target_edge:.3e}"),
            Stage::DensifyTrials => write!(f, "tracing trial layouts to choose the densification"),
            Stage::Fields { points, densify: 0 } => write!(f, "fields at {points} triangle centres"),
            Stage::Fields { points, densify } => write!(f, "fields at {points} triangle centres, densified by {densify}"),
            Stage::Cluster { triangles } => write!(f, "clustering {triangles} triangles"),
            Stage::Layout { clusters } => write!(f, "tracing the layout of {clusters} clusters"),
            Stage::Refine { faces } => write!(f, "refining a layout of {faces} faces"),
            Stage::Measure => write!(f, "measuring the output (charts, S_l, Hausdorff distance)"),
        }
    }
}

/// Everything [`extract_quad_mesh`] produced.
#[derive(Clone, Debug)]
pub struct Extraction {
    /// The result: the refined all-quad mesh, or the layout itself without refinement.
    pub mesh: PolyMesh,
    /// Edges of `mesh` on sharp features (vertex pairs, smaller first).
    pub mesh_features: Vec<[u32; 2]>,
    /// Subdivision levels refinement performed.
    pub levels: u32,
    /// Charts whose interior refinement re-placed because projection had folded them.
    pub unfolded_charts: usize,
    /// The traced layout (one polygon per cluster).
    pub layout: TracedLayout,
    /// The discretised surface the fields were queried on.
    pub surface: TriMesh,
    /// Its sharp edges at `sharp_angle_deg` (vertex pairs, smaller first, sorted).
    pub surface_features: Vec<[u32; 2]>,
    /// The face clustering of `surface`.
    pub clustering: Clustering,
    /// Time per stage.
    pub seconds: StageSeconds,
}

/// Seconds since an arbitrary origin: std's monotonic clock natively, `Date.now()` in the
/// browser (std's `Instant` panics on wasm32-unknown-unknown).
fn now() -> f64 {
    #[cfg(target_arch = "wasm32")]
    {
        js_sys::Date::now() / 1000.0
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        static ORIGIN: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
        ORIGIN.get_or_init(std::time::Instant::now).elapsed().as_secs_f64()
    }
}

fn timed<T>(seconds: &mut f64, f: impl FnOnce() -> T) -> T {
    let start = now();
    let out = f();
    *seconds = now() - start;
    out
}

/// Centres of the triangles of `mesh`, where the fields are queried.
pub fn triangle_centres(mesh: &TriMesh) -> Vec<DVec3> {
    (0..mesh.num_triangles()).map(|t| mesh.triangle_positions(t).iter().sum::<DVec3>() / 3.0).collect()
}

/// Extracts a quad mesh from `tri` and the fields `source` gives at its (remeshed) triangle
/// centres.
pub fn extract_quad_mesh(tri: &TriMesh, source: &dyn FieldSource, options: &ExtractOptions) -> Result<Extraction, ExtractError> {
    extract_quad_mesh_reporting(tri, source, options, &|_| {})
}

/// [`extract_quad_mesh`], telling `report` each stage as it starts.
pub fn extract_quad_mesh_reporting(
    tri: &TriMesh,
    source: &dyn FieldSource,
    options: &ExtractOptions,
    report: &dyn Fn(Stage),
) -> Result<Extraction, ExtractError> {
    extract_stages(tri, source, options, 0, report)
}

/// The stages of [`extract_quad_mesh`]; `densify` only labels the fields stage.
fn extract_stages(
    tri: &TriMesh,
    source: &dyn FieldSource,
    options: &ExtractOptions,
    densify: u32,
    report: &dyn Fn(Stage),
) -> Result<Extraction, ExtractError> {
    if !(options.sharp_angle_deg > 0.0 && options.sharp_angle_deg <= 180.0) {
        return Err(ExtractError::Mesh(format!("sharp angle {} must be in (0, 180]", options.sharp_angle_deg)));
    }
    let mut seconds = StageSeconds::default();
    let surface = match &options.discretize {
        Some(o) => {
            report(Stage::Remesh { triangles: tri.num_triangles(), target_edge: o.target_edge_on(tri).unwrap_or(f64::NAN) });
            timed(&mut seconds.remesh, || discretize(tri, o))?.mesh
        }
        None => {
            check_triangles(tri)?;
            tri.clone()
        }
    };
    report(Stage::Fields { points: surface.num_triangles(), densify });
    let fields = timed(&mut seconds.fields, || source.fields(&triangle_centres(&surface)))?;
    report(Stage::Cluster { triangles: surface.num_triangles() });
    let clustering = timed(&mut seconds.cluster, || {
        let adj = TriAdjacency::checked(&surface)?;
        // QuadExtraction's dihedral angle ≤ sharp angle is a normal deviation ≥ 180 − sharp.
        let features = adj.sharp_edges(&surface, 180.0 - options.sharp_angle_deg);
        let c = cluster_faces_with(&surface, &adj, &fields, &features, &options.cluster)?;
        Ok::<_, ExtractError>((features, c, adj))
    });
    let (surface_features, clustering, adjacency) = clustering?;
    report(Stage::Layout { clusters: clustering.count });
    let layout = timed(&mut seconds.layout, || trace_layout_with(&surface, &adjacency, &clustering, &surface_features))?;
    drop(adjacency);
    let (mesh, mesh_features, levels, unfolded_charts) = match &options.refine {
        None => (layout.mesh.clone(), layout.feature_edges.clone(), 0, 0),
        Some(o) => {
            report(Stage::Refine { faces: layout.mesh.num_faces() });
            let r = timed(&mut seconds.refine, || refine_layout(&layout, &surface, &surface_features, &clustering, o))?;
            (r.mesh, r.feature_edges, r.levels, r.unfolded_charts)
        }
    };
    Ok(Extraction { mesh, mesh_features, levels, unfolded_charts, layout, surface, surface_features, clustering, seconds })
}

/// Sharp edges of `mesh`: interior edges whose face normals differ by more than
/// `deviation_deg`, boundary and non-manifold edges (smaller vertex first, sorted); the same set
/// as [`crate::discretize::feature_edges`] on a consistently oriented mesh, read from the twins of
/// [`TriAdjacency`] (no hashing or sorting of every edge, which matters at half a million
/// triangles). Empty when the mesh has no faces or an index out of range.
pub fn sharp_edges(mesh: &TriMesh, deviation_deg: f64) -> Vec<[u32; 2]> {
    TriAdjacency::checked(mesh).map_or_else(|_| Vec::new(), |adj| adj.sharp_edges(mesh, deviation_deg))
}

fn check_triangles(tri: &TriMesh) -> Result<(), ExtractError> {
    if tri.triangles.is_empty() {
        return Err(ExtractError::Mesh("the mesh has no triangles".into()));
    }
    let n = tri.positions.len();
    if let Some(t) = tri.triangles.iter().position(|t| t.iter().any(|&v| v as usize >= n)) {
        return Err(ExtractError::Mesh(format!("triangle {t} refers to a vertex that does not exist")));
    }
    if let Some(v) = tri.positions.iter().position(|p| !p.is_finite()) {
        return Err(ExtractError::Mesh(format!("vertex {v} has a non-finite position")));
    }
    Ok(())
}

fn refine_layout(
    layout: &TracedLayout,
    surface: &TriMesh,
    features: &[[u32; 2]],
    clustering: &Clustering,
    options: &RefineOptions,
) -> Result<crate::refine::Refined, ExtractError> {
    let side_paths: Vec<Vec<Vec<DVec3>>> = layout
        .sides
        .iter()
        .map(|face| face.iter().map(|side| side.iter().map(|&v| surface.positions[v as usize]).collect()).collect())
        .collect();
    let side_paths = (side_paths.len() == layout.mesh.num_faces()).then_some(side_paths);
    let triangle_face = triangle_layout_faces(surface, clustering, &layout.face_cluster);
    let input = LayoutInput {
        mesh: &layout.mesh,
        feature_edges: &layout.feature_edges,
        fixed: &layout.feature_vertices,
        side_paths: side_paths.as_deref(),
    };
    let target = Target { surface, surface_features: features, triangle_face: Some(&triangle_face) };
    Ok(refine(&input, &target, options)?)
}

/// Per surface triangle, the layout face of its cluster; triangles whose cluster has no layout
/// face (dropped while tracing) take the face of the nearest triangle across edges, so that
/// refinement projects them somewhere sensible rather than nowhere.
pub fn triangle_layout_faces(surface: &TriMesh, clustering: &Clustering, face_cluster: &[u32]) -> Vec<u32> {
    const NONE: u32 = u32::MAX;
    let mut of_cluster = vec![NONE; clustering.count];
    for (f, &k) in face_cluster.iter().enumerate() {
        if let Some(slot) = of_cluster.get_mut(k as usize) {
            *slot = f as u32;
        }
    }
    let mut out: Vec<u32> =
        clustering.face_cluster.iter().map(|&k| of_cluster.get(k as usize).copied().unwrap_or(NONE)).collect();
    if out.iter().all(|&f| f != NONE) {
        return out;
    }
    // Breadth-first from every assigned triangle across shared edges.
    let mut edge_owner: std::collections::HashMap<[u32; 2], u32> = std::collections::HashMap::new();
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); surface.triangles.len()];
    for (t, tri) in surface.triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            match edge_owner.entry([a.min(b), a.max(b)]) {
                std::collections::hash_map::Entry::Occupied(e) => {
                    adj[t].push(*e.get());
                    adj[*e.get() as usize].push(t as u32);
                }
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(t as u32);
                }
            }
        }
    }
    let mut queue: VecDeque<u32> = (0..out.len() as u32).filter(|&t| out[t as usize] != NONE).collect();
    while let Some(t) = queue.pop_front() {
        for &u in &adj[t as usize] {
            if out[u as usize] == NONE {
                out[u as usize] = out[t as usize];
                queue.push_back(u);
            }
        }
    }
    out
}

/// A field source with seeded Gaussian noise of standard deviation `sigma` added to CDF and
/// DCDF, clamped to [0, 1] as QuadExtraction clamps file values; offsets are passed through.
pub struct NoisySource<'a> {
    /// The exact fields.
    pub inner: &'a dyn FieldSource,
    /// Standard deviation of the noise.
    pub sigma: f64,
    /// Seed of the generator (the same seed and queries give the same values).
    pub seed: u64,
}

impl FieldSource for NoisySource<'_> {
    fn fields(&self, points: &[DVec3]) -> Result<Vec<FieldValue>, ExtractError> {
        let mut values = self.inner.fields(points)?;
        if self.sigma > 0.0 {
            let mut rng = StdRng::seed_from_u64(self.seed);
            for v in &mut values {
                let (a, b) = gaussian_pair(&mut rng);
                v.cdf = (v.cdf + self.sigma * a).clamp(0.0, 1.0);
                v.dcdf = (v.dcdf + self.sigma * b).clamp(0.0, 1.0);
            }
        }
        Ok(values)
    }
}

/// Two independent standard normal numbers (Box–Muller; rand_distr is not a dependency here).
fn gaussian_pair(rng: &mut StdRng) -> (f64, f64) {
    // 1 − U lies in (0, 1], so the logarithm is finite.
    let u = 1.0 - rng.gen::<f64>();
    let v = rng.gen::<f64>();
    let r = (-2.0 * u.ln()).sqrt();
    let a = std::f64::consts::TAU * v;
    (r * a.cos(), r * a.sin())
}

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
pub fn input_at_output_faces(quad: &PolyMesh, faces: usize) -> Result<InputAtOutputFaces, crate::metrics::LayoutError> {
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
    pub fn measure(mesh: &PolyMesh, reference: &TriMesh, hausdorff_samples: usize) -> Result<Self, crate::metrics::LayoutError> {
        let m = analyze(mesh, ComplexMode::Evaluation)?.metrics(Some(reference), hausdorff_samples)?;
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
    /// Time per stage.
    pub seconds: StageSeconds,
}

impl ExtractReport {
    /// Measures `extraction`, made from fields on `tri`.
    pub fn new(tri: &TriMesh, extraction: &Extraction) -> Result<Self, crate::metrics::LayoutError> {
        Ok(Self {
            triangles: tri.num_triangles(),
            clusters: extraction.clustering.count,
            layout_faces: extraction.layout.mesh.num_faces(),
            levels: extraction.levels,
            unfolded_charts: extraction.unfolded_charts,
            output: OutputSummary::measure(&extraction.mesh, tri, 100_000)?,
            seconds: extraction.seconds,
        })
    }
}

/// How [`roundtrip`] picks the remeshing target edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RemeshTarget {
    /// The published rule: this fraction of the bounding-box diagonal (0.002).
    BboxFraction(f64),
    /// This fraction of the median chart extent ([`median_chart_side`]) of the input's layout
    /// (a coarser discretisation for quick checks that keeps every chart many rings wide),
    /// never finer than 0.2 % of the diagonal.
    ChartSide(f64),
}

/// Settings of [`roundtrip`].
#[derive(Clone, Debug, PartialEq)]
pub struct RoundTripOptions {
    /// The extraction settings; its remeshing target edge is replaced by `target`.
    pub extract: ExtractOptions,
    /// Remeshing target edge rule.
    pub target: RemeshTarget,
    /// Finer triangles on narrow charts of the input layout (default: at least 8 target edges
    /// across every chart, down to 1/8 of the target; None: the uniform target).
    pub grading: Option<ChartGrading>,
    /// Standard deviation of the Gaussian noise on CDF and DCDF (0: exact fields).
    pub noise: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Sharp angle (dihedral degrees) at which the oracle cuts charts (CDFGen: 130).
    pub oracle_sharp_angle_deg: f64,
    /// Surface samples per mesh for the Hausdorff distance.
    pub hausdorff_samples: usize,
    /// Densification factors of the oracle fields (appendix A.2) tried in order.
    pub densify: Vec<u32>,
}

impl Default for RoundTripOptions {
    fn default() -> Self {
        Self {
            extract: ExtractOptions::default(),
            target: RemeshTarget::BboxFraction(0.002),
            grading: Some(ChartGrading::default()),
            noise: 0.0,
            seed: 0,
            oracle_sharp_angle_deg: crate::metrics::SHARP_DIHEDRAL_DEG,
            hausdorff_samples: 100_000,
            densify: vec![0, 1, 2],
        }
    }
}

/// The outcome of [`roundtrip`].
#[derive(Clone, Debug)]
pub struct RoundTrip {
    /// The input layout's figures.
    pub input: InputSummary,
    /// The extracted mesh's figures.
    pub output: OutputSummary,
    /// The extraction itself.
    pub extraction: Extraction,
    /// The remeshing target edge used (mesh units).
    pub target_edge: f64,
    /// The densification factor of the oracle fields that worked (the largest one when the
    /// components have their own, `component_densify`).
    pub densify: u32,
    /// Per quad-mesh component its densification factor, when they were chosen per component
    /// (empty: `densify` everywhere).
    pub component_densify: Vec<u32>,
    /// The input's S_l at the output's resolution (report only; not part of [`Self::accepted`]).
    pub input_at_output_faces: InputAtOutputFaces,
}

impl RoundTrip {
    /// Same chart count and irregular vertex count as the input, all quads, S_l at most 0.02
    /// below the input's and Hausdorff distance under 1 % of the diagonal (the acceptance rule).
    pub fn accepted(&self) -> bool {
        self.output.charts == self.input.charts
            && self.output.irregular_vertices == self.input.irregular_vertices
            && self.output.non_quads == 0
            && self.output.s_l >= self.input.s_l - 0.02
            && self.output.hausdorff < 0.01
    }
}

/// Round trip of a quad layout (quad-dominant inputs split into quads): remesh its surface,
/// evaluate its fields by the oracle (plus noise), extract and refine, and measure input and
/// output the same way. The densification factors of `options.densify` are tried until one gives
/// a layout that traces, refines and can be measured, first the one whose unrefined layout is
/// closest to a clean quad layout (plain fields cannot represent a one-chart cylinder or torus,
/// paper section 6.4's implementation note).
pub fn roundtrip(quad: &PolyMesh, options: &RoundTripOptions) -> Result<RoundTrip, ExtractError> {
    roundtrip_reporting(quad, options, &|_| {})
}

/// [`roundtrip`], telling `report` each stage as it starts (trial extractions as one stage).
pub fn roundtrip_reporting(quad: &PolyMesh, options: &RoundTripOptions, report: &dyn Fn(Stage)) -> Result<RoundTrip, ExtractError> {
    // A quad-dominant input is split into quads first (edge midpoints and centroids), the mesh
    // QuadQuality and `squadgen metrics` measure for it, so input figures are unchanged.
    let split;
    let quad = if quad.is_all_quad() {
        quad
    } else {
        split = crate::cdf::prepare_quad_mesh(quad, true)?.mesh;
        &split
    };
    let layout_err = |what: &str, e: crate::metrics::LayoutError| ExtractError::Mesh(format!("{what}: {e}"));
    let input_metrics = analyze(quad, ComplexMode::Evaluation)
        .and_then(|a| a.metrics(None, 0))
        .map_err(|e| layout_err("input layout", e))?
        .totals;
    let input = InputSummary { charts: input_metrics.charts, irregular_vertices: input_metrics.irregular_vertices, s_l: input_metrics.s_l };
    // The oracle checks the input (pure quad, manifold, charts) before the costly remeshing.
    let mut oracle = OracleSource::new(quad, options.oracle_sharp_angle_deg)?;
    let (tris, _) = quad.triangulated();
    let (lo, hi) = tris.bounding_box().ok_or_else(|| ExtractError::Mesh("the mesh has no vertices".into()))?;
    let diagonal = (hi - lo).length();
    let published = 0.002 * diagonal;
    let target_edge = match options.target {
        RemeshTarget::BboxFraction(f) => f * diagonal,
        RemeshTarget::ChartSide(f) => median_chart_side(quad).map_or(published, |s| (f * s).max(published)),
    };
    // Remesh once; every densification attempt reuses the surface.
    let mut remesh_seconds = 0.0;
    let surface = match &options.extract.discretize {
        Some(r) => {
            report(Stage::Remesh { triangles: tris.num_triangles(), target_edge });
            let r = DiscretizeOptions { target_edge: Some(target_edge), ..*r };
            match &options.grading {
                Some(g) => timed(&mut remesh_seconds, || discretize_graded(&tris, &r, &super::chart_size::chart_sizing(quad, target_edge, g)))?.mesh,
                None => timed(&mut remesh_seconds, || discretize(&tris, &r))?.mesh,
            }
        }
        None => tris.clone(),
    };
    let extract = ExtractOptions { discretize: None, ..options.extract.clone() };
    let factors: &[u32] = if options.densify.is_empty() { &[0] } else { &options.densify };
    let measured = |extraction: Result<Extraction, ExtractError>| {
        extraction.and_then(|mut extraction| {
            extraction.seconds.remesh = remesh_seconds;
            report(Stage::Measure);
            let output = OutputSummary::measure(&extraction.mesh, &tris, options.hausdorff_samples)
                .map_err(|e| layout_err("extracted mesh", e))?;
            Ok((extraction, output))
        })
    };
    // The report figure is computed once, for the extraction returned, and never decides which
    // attempt succeeds.
    let finished = |extraction: Extraction, output: OutputSummary, densify: u32, component_densify: Vec<u32>| {
        let matched = input_at_output_faces(quad, output.faces).map_err(|e| layout_err("input at the output's resolution", e))?;
        Ok(RoundTrip { input, output, extraction, target_edge, densify, component_densify, input_at_output_faces: matched })
    };
    // Several parts (a car body and its wheels): each part gets the first factor that traces it,
    // so that a one-chart wheel is densified and the body keeps its plain, larger charts.
    if factors.len() > 1 && oracle.num_components() > 1 {
        report(Stage::DensifyTrials);
        let per_component = component_densify_factors(&surface, &mut oracle, factors, &extract, options);
        oracle.set_component_densify(per_component.clone());
        let noisy = NoisySource { inner: &oracle, sigma: options.noise, seed: options.seed };
        if let Ok((extraction, output)) = measured(extract_stages(&surface, &noisy, &extract, 0, report)) {
            let densify = per_component.iter().copied().max().unwrap_or(0);
            return finished(extraction, output, densify, per_component);
        }
        oracle.set_component_densify(Vec::new());
    }
    // One part: the factor whose trial layout is cleanest goes first, the rest keep their order as
    // fallbacks. Plain fields can trace a one-chart torus into a twisted five-face layout that
    // refines into a valid mesh whose loops all spiral; the densified fields give its quads.
    let mut order = factors.to_vec();
    if factors.len() > 1 && oracle.num_components() == 1 {
        report(Stage::DensifyTrials);
        if let Some(&best) = component_densify_factors(&surface, &mut oracle, factors, &extract, options).first() {
            order.retain(|&n| n != best);
            order.insert(0, best);
        }
    }
    let mut last_error = None;
    for n in order {
        oracle.set_densify(n);
        let noisy = NoisySource { inner: &oracle, sigma: options.noise, seed: options.seed };
        match measured(extract_stages(&surface, &noisy, &extract, n, report)) {
            Ok((extraction, output)) => return finished(extraction, output, n, Vec::new()),
            Err(e) => last_error = Some(e),
        }
    }
    Err(last_error.unwrap_or_else(|| ExtractError::Mesh("no densification factor to try".into())))
}

/// Per component of the quad mesh, the first of `factors` whose oracle fields trace a clean quad
/// layout on that component's part of `surface` alone, else the one with the fewest defects
/// (clustering and tracing, no refinement; 0 when none traces). A component with a chart that
/// shares all its corners is not tried plain when a densified factor is on offer. Leaves
/// `oracle` plain.
fn component_densify_factors(
    surface: &TriMesh,
    oracle: &mut OracleSource,
    factors: &[u32],
    extract: &ExtractOptions,
    options: &RoundTripOptions,
) -> Vec<u32> {
    let trial = ExtractOptions { refine: None, ..extract.clone() };
    let (part_of, parts) = crate::mesh::face_components(surface.num_vertices(), surface.triangles.iter());
    let mut per_component = vec![0u32; oracle.num_components()];
    let needs_densify = oracle.components_needing_densify();
    for sub in part_meshes(surface, &part_of, parts) {
        let Some(component) = sub.triangles.first().and_then(|_| oracle.component_at(sub.triangle_positions(0).iter().sum::<DVec3>() / 3.0)) else {
            continue;
        };
        // The first factor whose layout is a clean quad layout, else the one with the fewest
        // defects (the first of those): finer triangles let plain fields trace a one-chart tube,
        // but into pentagons and valence-2 corners, where the densified fields give its quads.
        // A one-chart torus traced from plain fields into five faces, two of them non-quads,
        // refines into one twisted grid whose loops all spiral; the first traced factor took it.
        // A part whose layout plain fields cannot describe (a chart sharing all its corners) may
        // still trace plain by chance: the car's one-chart steering wheel traced into five quads
        // with no defect, twisted into a helix (S_l 0.555). Such parts skip the plain fields.
        let skip_plain = needs_densify[component as usize] && factors.iter().any(|&n| n > 0);
        let mut traced: Option<(usize, u32)> = None;
        for &n in factors.iter().filter(|&&n| !(skip_plain && n == 0)) {
            oracle.set_densify(n);
            let noisy = NoisySource { inner: &*oracle, sigma: options.noise, seed: options.seed };
            let Ok(x) = extract_quad_mesh(&sub, &noisy, &trial) else { continue };
            if analyze(&x.layout.mesh, ComplexMode::Evaluation).is_err() {
                continue;
            }
            let defects = quad_layout_defects(&x.layout.mesh);
            if traced.map_or(true, |(best, _)| defects < best) {
                traced = Some((defects, n));
            }
            if defects == 0 {
                break;
            }
        }
        // A part no factor traces alone keeps the plain fields; the whole surface decides.
        let Some((_, n)) = traced else {
            continue;
        };
        let slot = &mut per_component[component as usize];
        *slot = (*slot).max(n);
    }
    oracle.set_densify(0);
    per_component
}

/// How far `layout` is from a clean quad layout: its faces that are not quads plus its vertices
/// inside the surface that join fewer than three faces (degenerate corners, which refinement
/// turns into spurious singularities). 0 for a clean quad layout.
pub(crate) fn quad_layout_defects(layout: &PolyMesh) -> usize {
    let mut faces = vec![0u32; layout.num_vertices()];
    let mut edges: std::collections::HashMap<[u32; 2], u32> = std::collections::HashMap::new();
    for face in layout.faces() {
        for (i, &v) in face.iter().enumerate() {
            faces[v as usize] += 1;
            let w = face[(i + 1) % face.len()];
            *edges.entry([v.min(w), v.max(w)]).or_default() += 1;
        }
    }
    // Vertices on the boundary, where two faces (or one) are a legitimate corner.
    let mut boundary = vec![false; layout.num_vertices()];
    for (e, n) in &edges {
        if *n == 1 {
            boundary[e[0] as usize] = true;
            boundary[e[1] as usize] = true;
        }
    }
    let non_quads = layout.faces().filter(|f| f.len() != 4).count();
    non_quads + faces.iter().zip(&boundary).filter(|&(&n, &b)| !b && n != 0 && n < 3).count()
}

/// The connected parts of `mesh` as meshes of their own (`part_of` per triangle, `parts` of
/// them), with only the vertices each uses, in one pass.
fn part_meshes(mesh: &TriMesh, part_of: &[u32], parts: usize) -> Vec<TriMesh> {
    // A vertex belongs to one vertex-connected part, so one index map serves all of them.
    let mut index = vec![u32::MAX; mesh.num_vertices()];
    let mut out = vec![TriMesh::default(); parts];
    for (tri, &part) in mesh.triangles.iter().zip(part_of) {
        let sub = &mut out[part as usize];
        sub.triangles.push(tri.map(|v| {
            if index[v as usize] == u32::MAX {
                index[v as usize] = sub.positions.len() as u32;
                sub.positions.push(mesh.positions[v as usize]);
            }
            index[v as usize]
        }));
    }
    out
}
