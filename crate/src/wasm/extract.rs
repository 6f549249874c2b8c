//! Quad layout extraction (paper section 6.4) from a field file given per face of a loaded
//! triangle mesh, as `squadgen extract --json` does it: the file (`.npz`, the published
//! `extract_mesh.npz`, or `.safetensors` with the keys cdf, dcdf, offset, offsetc) belongs to the
//! mesh's own triangles, so the mesh is the discretisation as is; the work is in
//! `crate::extract::pipeline`.

use super::error::{argument_error, js_error, variant_name};
use super::mesh::{to_js_object, Mesh};
use crate::extract::{extract_quad_mesh, ExtractError, ExtractOptions, ExtractReport, FileFields};
use crate::io::MeshAttributes;
use crate::refine::{RefineOptions, RefineTarget};
use wasm_bindgen::prelude::*;

/// An extracted quad mesh and its report.
#[wasm_bindgen]
pub struct Extracted {
    mesh: Option<Mesh>,
    report: ExtractReport,
}

fn extract_error(prefix: &str, e: &ExtractError) -> JsValue {
    js_error("ExtractError", &variant_name(e), &format!("{prefix}: {e}"))
}

#[wasm_bindgen]
impl Mesh {
    /// Extracts a quad mesh from this triangle mesh and the per-triangle fields in the file
    /// `fields_name` (its extension, `.npz` or `.safetensors`, picks the reader) with the bytes
    /// `fields`, with `extract`'s defaults (the published ring size 8, threshold 0.1, sharp angle
    /// 150° and 15 smoothing rounds, at most 20k faces). The refinement target is the CLI's:
    /// `target_kind` `levels`, `faces`, `edge` or `max-deviation` with `target_value` as the flag
    /// takes it (`"5000"`, `"1%"`, `"0.002"`); without one, a Hausdorff distance of 0.5 % of the
    /// diagonal. Errors name the mesh or the field file, as the CLI's do.
    pub fn extract(
        &self,
        fields_name: &str,
        fields: &[u8],
        target_kind: Option<String>,
        target_value: Option<String>,
    ) -> Result<Extracted, JsValue> {
        let name = self.name();
        let poly = self.poly();
        if !poly.is_all_triangle() {
            let e =
                ExtractError::Mesh("not a triangle mesh (the fields are read per triangle)".into());
            return Err(extract_error(&name, &e));
        }
        let (tri, _) = poly.triangulated();
        let mut options = ExtractOptions { discretize: None, ..ExtractOptions::default() };
        if let (Some(kind), Some(value)) = (target_kind, target_value) {
            let diagonal = tri.bounding_box().map_or(0.0, |(lo, hi)| (hi - lo).length());
            let target = RefineTarget::parse(&kind, &value, diagonal)
                .map_err(|e| argument_error(&format!("refinement target {kind}: {e}")))?;
            options.refine = (target != RefineTarget::Levels(0))
                .then(|| RefineOptions { target, ..RefineOptions::default() });
        }
        let file = FileFields::from_named_bytes(
            fields_name,
            fields,
            tri.num_triangles(),
            tri.num_vertices(),
        )
        .map_err(|e| extract_error(fields_name, &e))?;
        let x = extract_quad_mesh(&tri, &file, &options).map_err(|e| extract_error(&name, &e))?;
        let report = ExtractReport::new(&tri, &x)
            .map_err(|e| js_error("LayoutError", &variant_name(&e), &format!("{name}: {e}")))?;
        let mesh = Mesh::from_parts(name, x.mesh, MeshAttributes::default());
        Ok(Extracted { mesh: Some(mesh), report })
    }
}

#[wasm_bindgen]
impl Extracted {
    /// The report (`squadgen extract --json`'s keys), as a plain object.
    pub fn report(&self) -> Result<JsValue, JsValue> {
        to_js_object(&self.report)
    }

    /// Moves the extracted mesh out (once; later calls throw), so it lives on as its own handle.
    #[wasm_bindgen(js_name = takeMesh)]
    pub fn take_mesh(&mut self) -> Result<Mesh, JsValue> {
        self.mesh.take().ok_or_else(|| argument_error("the extracted mesh was already taken"))
    }
}
