//! Why an input or a synthetic shape gave no sample; the message is the manifest's `reason`.

use thiserror::Error;

/// A failure of the dataset stage.
#[derive(Debug, Error)]
pub enum DatasetError {
    /// The input could not be read or has no surface.
    #[error("read: {0}")]
    Read(String),
    /// The mesh is not a pure-quad manifold layout the CDF stage accepts.
    #[error("cdf: {0}")]
    Cdf(#[from] crate::cdf::CdfError),
    /// The layout analysis failed.
    #[error("metrics: {0}")]
    Layout(#[from] crate::metrics::LayoutError),
    /// The network frame could not be fitted (no area).
    #[error("frame: {0}")]
    Frame(#[from] crate::remesh::RemeshError),
    /// A synthetic family drew no valid shape within its attempts.
    #[error("{family}: no valid shape in {attempts} attempts (last: {last})")]
    Synth { family: &'static str, attempts: u32, last: String },
    /// A bad option (points, shard spec, input list).
    #[error("{0}")]
    Option(String),
    /// Writing a file failed.
    #[error("write {path}: {message}")]
    Write { path: String, message: String },
}

impl DatasetError {
    /// A write error naming its file.
    pub fn write(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        Self::Write { path: path.display().to_string(), message: e.to_string() }
    }
}
