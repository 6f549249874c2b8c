//! Browser bindings of the core (wasm-bindgen), compiled only for `wasm32`.
//!
//! The page's Web Worker (`web/src/worker.js`) is the only caller: it loads a mesh from the bytes
//! of dropped files into a [`Mesh`] handle that stays in wasm memory, asks it for its summary,
//! render buffers and exports, and runs the layout stages on it. Results cross into JavaScript
//! as plain objects (serde-wasm-bindgen, JSON-compatible so they survive `postMessage`) or typed
//! arrays; every failure becomes a JS `Error` whose `name` is the Rust error type and whose
//! `kind` is the variant, so the page shows the same typed message the CLI prints. Each stage
//! adds methods on [`Mesh`] in a file of its own (`metrics.rs`, `recover.rs`, `cdf.rs`, `remesh.rs`,
//! `extract.rs`; later the nets), following the split of burn's mnist-inference-web example.

mod cdf;
// The typed JS errors, also for the remeshing bindings (crate::wasm::remesh).
pub(crate) mod error;
mod extract;
mod mesh;
mod metrics;
mod recover;
mod remesh;

pub use self::cdf::CdfResult;
pub use self::extract::Extracted;
pub use self::mesh::{load_mesh, Mesh};
pub use self::metrics::Layout;
pub use self::recover::Recovered;
pub use self::remesh::{best_candidate, RemeshInputs};

/// The threaded build (`threads` feature, atomics + shared memory) exports `initThreadPool(n)`,
/// which starts `n` Web Workers on the same module and memory and makes them rayon's global
/// pool; the worker awaits it once before the first request. The plain build has no pool:
/// rayon then runs every `join` and parallel iterator on the calling thread, with the same
/// results.
#[cfg(feature = "threads")]
pub use wasm_bindgen_rayon::init_thread_pool;

use wasm_bindgen::prelude::*;

/// Installs the panic hook once, when the module is instantiated, so a bug shows its Rust
/// message in the console instead of `unreachable executed`.
#[wasm_bindgen(start)]
pub fn start() {
    console_error_panic_hook::set_once();
}

/// The crate version, shown by the page so bug reports name the build.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_owned()
}

/// File extensions (without the dot) that [`load_mesh`] reads and [`Mesh::export_mesh`] writes.
#[wasm_bindgen(js_name = supportedFormats)]
pub fn supported_formats() -> Vec<String> {
    crate::io::MeshFormat::ALL.iter().map(|f| f.extension().to_owned()).collect()
}

/// Threads rayon runs on: the pool size after `initThreadPool` in the threaded build, 1 in the
/// plain build. In the threaded build, call it only after `initThreadPool`: asking rayon first
/// makes it set up a one-thread global pool, and the real pool can then no longer start.
#[wasm_bindgen(js_name = numThreads)]
pub fn num_threads() -> usize {
    rayon::current_num_threads()
}

/// Whether this module was built with threads (shared memory, `initThreadPool`).
#[wasm_bindgen]
pub fn threaded() -> bool {
    cfg!(feature = "threads")
}
