//! Rust errors as JavaScript exceptions that keep their type.
//!
//! wasm-bindgen turns an `Err(JsValue)` into a thrown value; a plain string would lose which
//! error it was, so every error becomes a `js_sys::Error` with `name` set to the Rust type
//! (`MeshIoError`, `MeshError`, `LayoutError`, ...) and a `kind` property naming the variant.
//! The message is the error's `Display`, which already names the file and line.

use std::fmt::{Debug, Display};
use wasm_bindgen::JsValue;

/// A JS `Error` with the given type name, variant and message.
pub(crate) fn js_error(type_name: &str, kind: &str, message: &str) -> JsValue {
    let e = js_sys::Error::new(message);
    e.set_name(type_name);
    // Setting a property on a fresh Error object cannot fail; ignore the Result for that reason.
    let _ = js_sys::Reflect::set(&e, &JsValue::from_str("kind"), &JsValue::from_str(kind));
    e.into()
}

/// The variant name of an error enum, taken from its `Debug` form (`IndexOutOfRange { .. }` →
/// `IndexOutOfRange`); the io errors are `#[non_exhaustive]`, so matching them here would break
/// whenever a reader adds a variant.
pub(crate) fn variant_name<E: Debug>(e: &E) -> String {
    let debug = format!("{e:?}");
    debug.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect()
}

/// Converts a typed Rust error into a thrown JS `Error` named `type_name`.
pub(crate) fn to_js<E: Debug + Display>(type_name: &'static str) -> impl Fn(E) -> JsValue {
    move |e| js_error(type_name, &variant_name(&e), &e.to_string())
}

/// A thrown error for bad arguments from JavaScript (a wrong format name, a non-buffer value).
pub(crate) fn argument_error(message: &str) -> JsValue {
    js_error("ArgumentError", "InvalidArgument", message)
}
