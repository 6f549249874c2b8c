//! Browser bindings of the remeshing geometry (the geometry module has no burn): `Mesh.netInputs`
//! runs the published preprocessing on a loaded triangle mesh; the returned handle gives the
//! arrays the nets module (crate/nets-wasm) takes, the remeshed surface as a `Mesh`, and turns
//! the generated fields into the field file `Mesh.extract` reads.

use js_sys::{Float32Array, Object, Reflect};
use wasm_bindgen::prelude::*;

use super::error::{js_error, variant_name};
use super::Mesh;
use crate::io::MeshAttributes;
use crate::mesh::PolyMesh;
use crate::remesh::candidates::{best, CandidateSummary};
use crate::remesh::{
    field_safetensors, prepare, summarize_fields, NetFields, NetInputs, PrepareOptions, RemeshError,
};

/// A thrown `RemeshError` of the given kind.
fn error(kind: &str, message: &str) -> JsValue {
    js_error("RemeshError", kind, message)
}

/// Converts a [`RemeshError`] about the mesh `name` into a thrown `RemeshError`.
fn remesh_error(name: &str) -> impl Fn(RemeshError) -> JsValue + '_ {
    move |e| error(&variant_name(&e), &format!("{name}: {e}"))
}

/// The prepared network inputs of one mesh.
#[wasm_bindgen]
pub struct RemeshInputs {
    name: String,
    inputs: NetInputs,
}

fn flat(v: &[[f32; 3]]) -> Float32Array {
    let data: Vec<f32> = v.iter().flatten().copied().collect();
    Float32Array::from(data.as_slice())
}

#[wasm_bindgen]
impl Mesh {
    /// The published preprocessing (50,000 surface samples seed 0, normalisation, PCA, isotropic
    /// remesh at 0.2 % of the bounding-box diagonal whose triangle centres are the queries).
    /// `samples` and `targetFraction` override the sample count and the remesh's edge length
    /// (fraction of the diagonal), for quick runs and tests.
    #[wasm_bindgen(js_name = netInputs)]
    pub fn net_inputs(
        &self,
        samples: Option<u32>,
        target_fraction: Option<f64>,
    ) -> Result<RemeshInputs, JsValue> {
        let name = self.name();
        let poly = self.poly();
        if !poly.is_all_triangle() {
            return Err(error(
                "NotTriangles",
                &format!("{name}: not a triangle mesh (remeshing reads triangles)"),
            ));
        }
        let (tri, _) = poly.triangulated();
        let mut opt = PrepareOptions::default();
        if let Some(s) = samples {
            opt.samples = s as usize;
        }
        if let Some(f) = target_fraction {
            if !(f > 0.0 && f < 1.0) {
                return Err(error("BadOption", &format!("targetFraction {f} must be in (0, 1)")));
            }
            opt.discretize.target_fraction = f;
        }
        let inputs = prepare(&tri, &opt).map_err(remesh_error(&name))?;
        Ok(RemeshInputs { name, inputs })
    }
}

#[wasm_bindgen]
impl RemeshInputs {
    /// Surface samples in the network frame, flat xyz.
    #[wasm_bindgen(getter)]
    pub fn points(&self) -> Float32Array {
        flat(&self.inputs.points)
    }

    /// Their normals, flat xyz.
    #[wasm_bindgen(getter)]
    pub fn normals(&self) -> Float32Array {
        flat(&self.inputs.normals)
    }

    /// Query points (remeshed triangle centres) in the network frame, flat xyz.
    #[wasm_bindgen(getter)]
    pub fn queries(&self) -> Float32Array {
        flat(&self.inputs.queries)
    }

    /// The remeshed surface the fields belong to, as a mesh handle.
    pub fn surface(&self) -> Mesh {
        let m = &self.inputs.surface;
        let poly = PolyMesh::from_faces(m.positions.clone(), m.triangles.iter());
        Mesh::from_parts(format!("{} (remeshed)", self.name), poly, MeshAttributes::default())
    }

    /// `{centre, scale, invT}` of the network frame.
    pub fn frame(&self) -> Result<JsValue, JsValue> {
        let f = &self.inputs.frame;
        let o = Object::new();
        let c = js_sys::Array::of3(&f.centre.x.into(), &f.centre.y.into(), &f.centre.z.into());
        Reflect::set(&o, &"centre".into(), &c)?;
        Reflect::set(&o, &"scale".into(), &f.scale.into())?;
        let inv: Vec<f64> = f.inv_t().iter().flatten().copied().collect();
        Reflect::set(&o, &"invT".into(), &js_sys::Float64Array::from(inv.as_slice()))?;
        Ok(o.into())
    }

    /// The generated fields (`{fields: {name: Float32Array}, dims: {name: width}}`, as the nets
    /// module returns them) as an `extract_mesh.safetensors` file for `surface().extract(...)`.
    #[wasm_bindgen(js_name = fieldFile)]
    pub fn field_file(&self, generated: JsValue) -> Result<Vec<u8>, JsValue> {
        let fields = read_fields(&generated)?;
        field_safetensors(&self.inputs.frame, &fields, self.inputs.queries.len())
            .map_err(remesh_error(&self.name))
    }

    /// Per-field summaries (count, mean, mean_abs, min, max, weighted) of generated fields in the
    /// network frame, the same numbers `squadgen remesh --json` prints.
    #[wasm_bindgen(js_name = summarizeFields)]
    pub fn summarize(&self, generated: JsValue) -> Result<JsValue, JsValue> {
        let fields = read_fields(&generated)?;
        let s = summarize_fields(&fields);
        s.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
            .map_err(|e| error("Serialize", &e.to_string()))
    }
}

use serde::Serialize;

fn read_fields(generated: &JsValue) -> Result<NetFields, JsValue> {
    let fields = Reflect::get(generated, &"fields".into())?;
    let dims = Reflect::get(generated, &"dims".into())?;
    if !fields.is_object() || !dims.is_object() {
        return Err(error(
            "BadFields",
            "expected {fields: {name: Float32Array}, dims: {name: width}}",
        ));
    }
    let mut out = NetFields::new();
    for key in js_sys::Object::keys(fields.unchecked_ref::<Object>()).iter() {
        let name = key.as_string().unwrap_or_default();
        let arr = Reflect::get(&fields, &key)?;
        if !arr.is_instance_of::<Float32Array>() {
            return Err(error("BadFields", &format!("field `{name}` is not a Float32Array")));
        }
        let width = Reflect::get(&dims, &key)?
            .as_f64()
            .ok_or_else(|| error("BadFields", &format!("no width for field `{name}`")))?;
        out.insert(name, (width as usize, Float32Array::from(arr).to_vec()));
    }
    Ok(out)
}

/// Index of the candidate kept among `summaries` (an array of `{ seed, s_l, charts,
/// irregular_vertices, faces, error }`, as `squadgen remesh --json` lists them): the highest S_l,
/// ties to fewer charts, then the earlier one; `undefined` when none has a layout.
#[wasm_bindgen(js_name = bestCandidate)]
pub fn best_candidate(summaries: JsValue) -> Result<Option<usize>, JsValue> {
    let list: Vec<CandidateSummary> = serde_wasm_bindgen::from_value(summaries)
        .map_err(|e| super::error::argument_error(&format!("candidates: {e}")))?;
    Ok(best(&list))
}
