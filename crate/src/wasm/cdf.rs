//! Chart distance fields (paper section 5) on a loaded quad mesh: the mesh with per-vertex
//! `cdf`/`dcdf` and the red-to-blue colour map, as `squadgen cdf -o OUT.ply` writes it.

use super::error::{argument_error, js_error, variant_name};
use super::mesh::{to_js_object, Mesh};
use crate::cdf::write::{vertex_attributes, ColorField};
use crate::cdf::{prepare_quad_mesh, ChartSplit, DEFAULT_SHARP_ANGLE_DEG};
use serde::Serialize;
use wasm_bindgen::prelude::*;

/// What the CDF stage did.
#[derive(Serialize)]
struct CdfReport {
    charts: usize,
    vertices: usize,
    faces: usize,
    /// The repairs made (welds, dropped faces, split non-quads), one line each, as the CLI
    /// prints them.
    repairs: Vec<String>,
}

/// A quad mesh carrying its chart distance fields, and the report.
#[wasm_bindgen]
pub struct CdfResult {
    mesh: Option<Mesh>,
    report: CdfReport,
}

#[wasm_bindgen]
impl Mesh {
    /// Chart distance fields of the mesh as a quad layout; `repair` welds, drops bad faces and
    /// splits non-quads instead of failing (the CLI's `--repair`); `densify` is appendix A.2's
    /// N (0 = none); `color` picks the field the vertex colours show (`cdf`, the default, or
    /// `dcdf`).
    pub fn cdf(
        &self,
        repair: bool,
        densify: u32,
        color: Option<String>,
    ) -> Result<CdfResult, JsValue> {
        let color = match color.as_deref() {
            None | Some("cdf") => ColorField::Cdf,
            Some("dcdf") => ColorField::Dcdf,
            Some(other) => {
                return Err(argument_error(&format!(
                    "unknown colour field {other:?} (expected cdf or dcdf)"
                )))
            }
        };
        let name = self.name();
        let err = |e: crate::cdf::CdfError| {
            js_error("CdfError", &variant_name(&e), &format!("{name}: {e}"))
        };
        let prepared = prepare_quad_mesh(self.poly(), repair).map_err(err)?;
        let split =
            ChartSplit::from_quad_mesh(&prepared.mesh, DEFAULT_SHARP_ANGLE_DEG).map_err(err)?;
        let attributes = vertex_attributes(&split, densify, color);
        let report = CdfReport {
            charts: split.charts.len(),
            vertices: prepared.mesh.num_vertices(),
            faces: prepared.mesh.num_faces(),
            repairs: prepared.repairs,
        };
        Ok(CdfResult { mesh: Some(Mesh::from_parts(name, prepared.mesh, attributes)), report })
    }

    /// Per-vertex colours as `r, g, b` bytes, or an empty array when the mesh has none.
    #[wasm_bindgen(js_name = vertexColors)]
    pub fn vertex_colors(&self) -> Vec<u8> {
        self.attributes()
            .vertex_colors
            .as_ref()
            .map_or_else(Vec::new, |c| c.iter().flatten().copied().collect())
    }
}

#[wasm_bindgen]
impl CdfResult {
    /// The report, as a plain object.
    pub fn report(&self) -> Result<JsValue, JsValue> {
        to_js_object(&self.report)
    }

    /// Moves the mesh with its fields out (once; later calls throw).
    #[wasm_bindgen(js_name = takeMesh)]
    pub fn take_mesh(&mut self) -> Result<Mesh, JsValue> {
        self.mesh.take().ok_or_else(|| argument_error("the CDF mesh was already taken"))
    }
}
