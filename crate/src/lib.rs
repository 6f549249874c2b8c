pub mod mesh;
pub mod io;
pub mod layout;
pub mod cdf;
#[cfg(target_arch = "wasm32")]
pub mod wasm;
pub mod recover;
pub mod remesh;
