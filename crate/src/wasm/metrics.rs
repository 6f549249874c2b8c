//! The layout analysis (paper sections 4 and 8) on a loaded mesh: metrics and chart colouring.

use super::error::{argument_error, js_error, to_js, variant_name};
use super::mesh::{to_js_object, Mesh};
use crate::io::MeshAttributes;
use crate::mesh::{repaired_surface, ReportWithRepairs};
use crate::metrics::{analyze, irregular_vertices, ComplexMode, LayoutAnalysis, LayoutMetrics};
use wasm_bindgen::prelude::*;

/// An analysed quad layout: its metrics and the measured mesh with one chart id per face.
#[wasm_bindgen]
pub struct Layout {
    analysis: LayoutAnalysis,
    metrics: LayoutMetrics,
    /// What was repaired in the mesh before it was measured (`repairs` of the metrics).
    repairs: Vec<String>,
    name: String,
}

fn parse_mode(mode: Option<String>) -> Result<ComplexMode, JsValue> {
    match mode.as_deref() {
        None | Some("evaluation") => Ok(ComplexMode::Evaluation),
        Some("layout") => Ok(ComplexMode::Layout),
        Some(other) => Err(argument_error(&format!(
            "unknown complex mode {other:?} (expected evaluation or layout)"
        ))),
    }
}

#[wasm_bindgen]
impl Mesh {
    /// Analyses the mesh as a quad layout, repaired first as `squadgen metrics` does (a non-quad
    /// mesh is then split into quads); `mode` is `evaluation` (QuadQuality's chart count, the
    /// default) or `layout`.
    #[wasm_bindgen(js_name = analyzeLayout)]
    pub fn analyze_layout(&self, mode: Option<String>) -> Result<Layout, JsValue> {
        let mode = parse_mode(mode)?;
        let name = self.name();
        let surface = repaired_surface(self.poly().clone())
            .map_err(|e| js_error("MeshError", &variant_name(&e), &format!("{name}: {e}")))?;
        let analysis = analyze(&surface.mesh, mode).map_err(to_js("LayoutError"))?;
        // No reference mesh in the browser yet, so no Hausdorff distance (and no sampling cost).
        let metrics = analysis.metrics(None, 0).map_err(to_js("LayoutError"))?;
        Ok(Layout { analysis, metrics, repairs: surface.repairs, name })
    }

    /// The section 8 metrics alone (what `squadgen metrics --json` prints), for callers that
    /// need no chart colouring.
    pub fn metrics(&self, mode: Option<String>) -> Result<JsValue, JsValue> {
        self.analyze_layout(mode)?.metrics()
    }
}

#[wasm_bindgen]
impl Layout {
    /// The section 8 metrics (S_l, N_c, N_I, SJ, ...) pooled and per component, with the keys
    /// of `squadgen metrics --json`.
    pub fn metrics(&self) -> Result<JsValue, JsValue> {
        to_js_object(&ReportWithRepairs { report: &self.metrics, repairs: &self.repairs })
    }

    /// The measured pure-quad mesh of all components (what the charts and metrics describe).
    #[wasm_bindgen(js_name = chartMesh)]
    pub fn chart_mesh(&self) -> Mesh {
        let (mesh, _) = self.analysis.chart_mesh();
        Mesh::from_parts(self.name.clone(), mesh, MeshAttributes::default())
    }

    /// Per face of [`Layout::chart_mesh`], its global chart id.
    #[wasm_bindgen(js_name = faceCharts)]
    pub fn face_charts(&self) -> Vec<u32> {
        self.analysis.chart_mesh().1
    }

    /// Number of charts over all components.
    #[wasm_bindgen(getter, js_name = numCharts)]
    pub fn num_charts(&self) -> usize {
        self.analysis.components.iter().map(|c| c.complex.num_charts()).sum()
    }

    /// Indices (into [`Layout::chart_mesh`]'s vertices) of the irregular vertices.
    #[wasm_bindgen(js_name = irregularVertices)]
    pub fn irregular_vertices(&self) -> Vec<u32> {
        let mut out = Vec::new();
        let mut base = 0u32;
        // chart_mesh concatenates the components' vertices in this order, so offsets agree.
        for c in &self.analysis.components {
            for (v, irregular) in irregular_vertices(&c.halfedges).into_iter().enumerate() {
                if irregular {
                    out.push(base + v as u32);
                }
            }
            base += c.mesh.num_vertices() as u32;
        }
        out
    }
}
