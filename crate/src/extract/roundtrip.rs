//! The oracle round trip, the acceptance check of the extractor (paper sections 6.4 and 8): the
//! surface of a known quad layout is remeshed to triangles (graded by the layout's chart sizes,
//! [`super::chart_size`]), the oracle evaluates that layout's exact fields there (optionally with
//! seeded Gaussian noise on CDF and DCDF, [`NoisySource`]), the pipeline
//! ([`super::pipeline`]) extracts a quad mesh, and it is compared with the input by the section 8
//! metrics (charts counted as `squadgen metrics` does by default, QuadQuality's evaluation mode)
//! and the Hausdorff distance ([`super::report`]). Layouts plain fields cannot hold are retried
//! with densified oracle fields, the factor chosen by trial extractions
//! (`densify_choice`). `squadgen roundtrip` runs it; like the pipeline it needs no file system.

use super::chart_size::{chart_triangle_sizing, median_chart_side, ChartGrading};
use super::densify_choice::component_densify_factors;
use super::noise::NoisySource;
use super::pipeline::{extract_stages, timed, ExtractOptions, Extraction, Stage};
use super::report::{input_at_output_faces, InputAtOutputFaces, InputSummary, OutputSummary};
use super::{ExtractError, OracleSource};
use crate::discretize::{discretize, discretize_piecewise, DiscretizeOptions};
use crate::mesh::{PolyMesh, TriMesh};
use crate::metrics::{analyze, ComplexMode};

/// How [`roundtrip`] picks the remeshing target edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DiscretizeTarget {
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
    pub target: DiscretizeTarget,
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
            target: DiscretizeTarget::BboxFraction(0.002),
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
    /// The input's S_l at the output's resolution: what [`Self::accepted`] compares with.
    pub input_at_output_faces: InputAtOutputFaces,
}

impl RoundTrip {
    /// The acceptance rule: the input's chart and irregular-vertex counts, all quads, S_l at
    /// most 0.02 below the input's at the output's resolution, and a Hausdorff distance under
    /// 1 % of the diagonal. S_l depends on faces per chart (a 408-chart layout scores 0.49 at one
    /// face per chart and 0.43 subdivided twice, with the same loops), so it is compared at equal
    /// resolution.
    pub fn accepted(&self) -> bool {
        self.output.charts == self.input.charts
            && self.output.irregular_vertices == self.input.irregular_vertices
            && self.output.non_quads == 0
            && self.output.s_l >= self.input_at_output_faces.s_l - 0.02
            && self.output.hausdorff < 0.01
    }
}

/// Round trip of a quad layout (quad-dominant inputs split into quads; fewer than half quads is
/// [`ExtractError::NotQuadLayout`]): remesh its surface,
/// evaluate its fields by the oracle (plus noise), extract and refine, and measure input and
/// output the same way. The densification factors of `options.densify` are tried until one gives
/// a layout that traces, refines and can be measured, first the one whose unrefined layout is
/// closest to a clean quad layout (plain fields cannot represent a one-chart cylinder or torus,
/// paper section 6.4's implementation note).
pub fn roundtrip(quad: &PolyMesh, options: &RoundTripOptions) -> Result<RoundTrip, ExtractError> {
    roundtrip_reporting(quad, options, &|_| {})
}

/// [`roundtrip`], telling `report` each stage as it starts (trial extractions as one stage).
pub fn roundtrip_reporting(
    quad: &PolyMesh,
    options: &RoundTripOptions,
    report: &dyn Fn(Stage),
) -> Result<RoundTrip, ExtractError> {
    // A quad-dominant input is split into quads first (edge midpoints and centroids), the mesh
    // QuadQuality and `squadgen metrics` measure for it, so input figures are unchanged.
    let kinds = quad.face_kind_counts();
    if kinds.quads * 2 < quad.num_faces() {
        return Err(ExtractError::NotQuadLayout { quads: kinds.quads, faces: quad.num_faces() });
    }
    let split;
    let quad = if quad.is_all_quad() {
        quad
    } else {
        split = crate::cdf::prepare_quad_mesh(quad, true)?.mesh;
        &split
    };
    let input = input_summary(quad)?;
    // The oracle checks the input (pure quad, manifold, charts) before the costly remeshing.
    let mut oracle = OracleSource::new(quad, options.oracle_sharp_angle_deg)?;
    let (tris, triangle_faces) = quad.triangulated();
    let target_edge = remesh_target_edge(quad, &tris, options.target)?;
    // Remesh once; every densification attempt reuses the surface.
    let mut remesh_seconds = 0.0;
    let surface = remeshed_surface(
        quad,
        (&tris, &triangle_faces),
        target_edge,
        options,
        &mut remesh_seconds,
        report,
    )?;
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
    let finished = |extraction: Extraction,
                    output: OutputSummary,
                    densify: u32,
                    component_densify: Vec<u32>| {
        let matched = input_at_output_faces(quad, output.faces)
            .map_err(|e| layout_err("input at the output's resolution", e))?;
        Ok(RoundTrip {
            input,
            output,
            extraction,
            target_edge,
            densify,
            component_densify,
            input_at_output_faces: matched,
        })
    };
    // Several parts (a car body and its wheels): each part gets the first factor that traces it,
    // so that a one-chart wheel is densified and the body keeps its plain, larger charts.
    if factors.len() > 1 && oracle.num_components() > 1 {
        report(Stage::DensifyTrials);
        let per_component =
            component_densify_factors(&surface, &mut oracle, factors, &extract, options);
        oracle.set_component_densify(per_component.clone());
        let noisy = NoisySource { inner: &oracle, sigma: options.noise, seed: options.seed };
        if let Ok((extraction, output)) =
            measured(extract_stages(&surface, &noisy, &extract, 0, report))
        {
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
        if let Some(&best) =
            component_densify_factors(&surface, &mut oracle, factors, &extract, options).first()
        {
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

/// A layout error of `what` as an extraction error.
fn layout_err(what: &str, e: crate::metrics::LayoutError) -> ExtractError {
    ExtractError::Mesh(format!("{what}: {e}"))
}

/// The figures of the input layout `quad` (pure quads).
fn input_summary(quad: &PolyMesh) -> Result<InputSummary, ExtractError> {
    let input_metrics = analyze(quad, ComplexMode::Evaluation)
        .and_then(|a| a.metrics(None, 0))
        .map_err(|e| layout_err("input layout", e))?
        .totals;
    Ok(InputSummary {
        charts: input_metrics.charts,
        irregular_vertices: input_metrics.irregular_vertices,
        s_l: input_metrics.s_l,
    })
}

/// The remeshing target edge `target` gives for `quad` (triangulated: `tris`).
fn remesh_target_edge(
    quad: &PolyMesh,
    tris: &TriMesh,
    target: DiscretizeTarget,
) -> Result<f64, ExtractError> {
    let (lo, hi) =
        tris.bounding_box().ok_or_else(|| ExtractError::Mesh("the mesh has no vertices".into()))?;
    let diagonal = (hi - lo).length();
    let published = 0.002 * diagonal;
    Ok(match target {
        DiscretizeTarget::BboxFraction(f) => f * diagonal,
        DiscretizeTarget::ChartSide(f) => {
            median_chart_side(quad).map_or(published, |s| (f * s).max(published))
        }
    })
}

/// The surface `tris` of `quad` (its triangle `t` from face `triangle_faces[t]`) remeshed at
/// `target_edge` (graded by the charts when the options say so; as is without discretisation),
/// its time in `seconds`.
fn remeshed_surface(
    quad: &PolyMesh,
    (tris, triangle_faces): (&TriMesh, &[u32]),
    target_edge: f64,
    options: &RoundTripOptions,
    seconds: &mut f64,
    report: &dyn Fn(Stage),
) -> Result<TriMesh, ExtractError> {
    Ok(match &options.extract.discretize {
        Some(r) => {
            report(Stage::Remesh { triangles: tris.num_triangles(), target_edge });
            let r = DiscretizeOptions { target_edge: Some(target_edge), ..*r };
            match &options.grading {
                Some(g) => {
                    let sizing = chart_triangle_sizing(quad, triangle_faces, target_edge, g);
                    timed(seconds, || discretize_piecewise(tris, &r, &sizing))?.mesh
                }
                None => timed(seconds, || discretize(tris, &r))?.mesh,
            }
        }
        None => tris.clone(),
    })
}
