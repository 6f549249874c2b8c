//! Run-time backend choice. burn 0.22 carries the backend in its `Device`, so every model runs the
//! same code on each backend; this module only maps a name (`ndarray`, `wgpu`) to a device and
//! reports an unavailable backend (not compiled in, or no wgpu adapter) as an error, not a panic.

use std::str::FromStr;

use burn::tensor::Device;

use crate::error::{NetsError, Result};

/// A burn backend selectable at run time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendKind {
    /// burn's ndarray CPU backend.
    Ndarray,
    /// burn's wgpu backend (Vulkan/Metal/DX12 natively, WebGPU in the browser).
    Wgpu,
}

impl FromStr for BackendKind {
    type Err = NetsError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "ndarray" | "cpu" => Ok(Self::Ndarray),
            "wgpu" => Ok(Self::Wgpu),
            other => Err(NetsError::Backend(format!("unknown backend `{other}` (ndarray, wgpu)"))),
        }
    }
}

impl std::fmt::Display for BackendKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Ndarray => "ndarray",
            Self::Wgpu => "wgpu",
        })
    }
}

/// The device of a backend; errors if it is not compiled in or has no adapter.
pub fn device(kind: BackendKind) -> Result<Device> {
    match kind {
        BackendKind::Ndarray => ndarray_device(),
        BackendKind::Wgpu => wgpu_device(),
    }
}

#[cfg(feature = "ndarray")]
fn ndarray_device() -> Result<Device> {
    #[allow(deprecated)] // ndarray is still burn 0.22's CPU backend with the widest op coverage
    Ok(Device::ndarray())
}

#[cfg(not(feature = "ndarray"))]
fn ndarray_device() -> Result<Device> {
    Err(NetsError::Backend("squadgen-nets was built without the `ndarray` feature".into()))
}

#[cfg(all(feature = "wgpu", not(target_family = "wasm")))]
fn wgpu_device() -> Result<Device> {
    use std::sync::OnceLock;
    // The runtime can be initialised only once per process; keep the outcome.
    static DEV: OnceLock<std::result::Result<Device, String>> = OnceLock::new();
    DEV.get_or_init(|| Device::wgpu_options().init().map_err(|e| format!("no wgpu adapter: {e}")))
        .clone()
        .map_err(NetsError::Backend)
}

#[cfg(all(feature = "wgpu", target_family = "wasm"))]
fn wgpu_device() -> Result<Device> {
    // In the browser the adapter must be acquired asynchronously (`Device::wgpu_options().init_async()`)
    // by the caller before any model is built.
    Err(NetsError::Backend(
        "in the browser, initialise wgpu with init_async and pass its Device".into(),
    ))
}

#[cfg(not(feature = "wgpu"))]
fn wgpu_device() -> Result<Device> {
    Err(NetsError::Backend("squadgen-nets was built without the `wgpu` feature".into()))
}
