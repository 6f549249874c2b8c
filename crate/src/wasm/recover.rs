//! Triangle-to-quad recovery (paper section 7.1) on a loaded mesh: the merged mesh as a new
//! handle and the report `squadgen recover --json` prints.

use super::error::{argument_error, js_error, variant_name};
use super::mesh::{to_js_object, Mesh};
use crate::io::MeshAttributes;
use crate::mesh::{repaired_surface, ReportWithRepairs};
use crate::recover::{recover, RecoverOptions, RecoverySummary};
use wasm_bindgen::prelude::*;

/// A recovered quad mesh and its report.
#[wasm_bindgen]
pub struct Recovered {
    mesh: Option<Mesh>,
    report: RecoverySummary,
    /// What was repaired in the input before recovery.
    repairs: Vec<String>,
}

#[wasm_bindgen]
impl Mesh {
    /// Pairs triangles back into quads (the paper's defaults) after repairing the mesh as
    /// `squadgen recover` does; fails when no manifold component is left to recover, as the CLI
    /// does.
    #[wasm_bindgen(js_name = recoverQuads)]
    pub fn recover_quads(&self) -> Result<Recovered, JsValue> {
        let name = self.name();
        let surface = repaired_surface(self.poly().clone())
            .map_err(|e| js_error("MeshError", &variant_name(&e), &format!("{name}: {e}")))?;
        let r = recover(&surface.mesh, &RecoverOptions::default())
            .map_err(|e| js_error("RecoverError", &variant_name(&e), &format!("{name}: {e}")))?;
        r.ensure_recovered()
            .map_err(|e| js_error("RecoverError", &variant_name(&e), &format!("{name}: {e}")))?;
        let report = r.summary();
        let mesh = Mesh::from_parts(name, r.mesh(), MeshAttributes::default());
        Ok(Recovered { mesh: Some(mesh), report, repairs: surface.repairs })
    }
}

#[wasm_bindgen]
impl Recovered {
    /// The report, as a plain object.
    pub fn report(&self) -> Result<JsValue, JsValue> {
        to_js_object(&ReportWithRepairs { report: &self.report, repairs: &self.repairs })
    }

    /// Moves the recovered mesh out (once; later calls throw), so it lives on as its own handle.
    #[wasm_bindgen(js_name = takeMesh)]
    pub fn take_mesh(&mut self) -> Result<Mesh, JsValue> {
        self.mesh.take().ok_or_else(|| argument_error("the recovered mesh was already taken"))
    }
}
