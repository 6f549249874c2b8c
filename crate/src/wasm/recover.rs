//! Triangle-to-quad recovery (paper section 7.1) on a loaded mesh: the merged mesh as a new
//! handle and the report `squadgen recover --json` prints.

use super::error::{argument_error, js_error, variant_name};
use super::mesh::{to_js_object, Mesh};
use crate::io::MeshAttributes;
use crate::recover::{recover, DroppedComponent, RecoverOptions};
use serde::Serialize;
use wasm_bindgen::prelude::*;

/// What recovery did, with the keys of `squadgen recover --json` (timing is the caller's).
#[derive(Serialize)]
struct RecoverReport {
    triangles_in: usize,
    quads_out: usize,
    triangles_left: usize,
    components: usize,
    components_all_quad: usize,
    /// True when no triangle is left.
    all_quad: bool,
    dropped_components: usize,
    invalid_faces: usize,
    welded_vertices: usize,
    /// The dropped submeshes and why (the CLI prints these in its text output).
    dropped: Vec<DroppedComponent>,
}

/// A recovered quad mesh and its report.
#[wasm_bindgen]
pub struct Recovered {
    mesh: Option<Mesh>,
    report: RecoverReport,
}

#[wasm_bindgen]
impl Mesh {
    /// Pairs triangles back into quads (the paper's defaults); fails when no manifold component
    /// is left to recover, as the CLI does.
    #[wasm_bindgen(js_name = recoverQuads)]
    pub fn recover_quads(&self) -> Result<Recovered, JsValue> {
        let name = self.name();
        let r = recover(self.poly(), &RecoverOptions::default())
            .map_err(|e| js_error("RecoverError", &variant_name(&e), &format!("{name}: {e}")))?;
        if r.components.is_empty() {
            let message = format!(
                "{name}: no manifold component left to recover ({} submeshes dropped, {} invalid faces)",
                r.preprocess.dropped.len(),
                r.preprocess.invalid_faces
            );
            return Err(js_error("RecoverError", "NothingToRecover", &message));
        }
        let report = RecoverReport {
            triangles_in: r.triangles_in,
            quads_out: r.quads_out(),
            triangles_left: r.triangles_left(),
            components: r.components.len(),
            components_all_quad: r.components.iter().filter(|c| c.all_quad()).count(),
            all_quad: r.triangles_left() == 0,
            dropped_components: r.preprocess.dropped.len(),
            invalid_faces: r.preprocess.invalid_faces,
            welded_vertices: r.preprocess.welded_vertices,
            dropped: r.preprocess.dropped.clone(),
        };
        let mesh = Mesh::from_parts(name, r.mesh(), MeshAttributes::default());
        Ok(Recovered { mesh: Some(mesh), report })
    }
}

#[wasm_bindgen]
impl Recovered {
    /// The report, as a plain object.
    pub fn report(&self) -> Result<JsValue, JsValue> {
        to_js_object(&self.report)
    }

    /// Moves the recovered mesh out (once; later calls throw), so it lives on as its own handle.
    #[wasm_bindgen(js_name = takeMesh)]
    pub fn take_mesh(&mut self) -> Result<Mesh, JsValue> {
        self.mesh.take().ok_or_else(|| argument_error("the recovered mesh was already taken"))
    }
}
