pub mod mesh;
pub mod io;
pub mod cdf;
pub mod layout;
#[cfg(target_arch = "wasm32")]
pub mod wasm;
pub mod recover;
