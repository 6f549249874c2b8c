//! Typed errors of the nets crate: checkpoint loading, configs, fixtures and shape mismatches at the
//! API boundary. Every fallible public function returns [`NetsError`]; nothing panics on user input.

use thiserror::Error;

/// Every failure the nets crate reports.
#[derive(Debug, Error)]
pub enum NetsError {
    /// The checkpoint's keys or shapes disagree with the module tree.
    #[error("checkpoint does not match the model: {0}")]
    KeyMismatch(KeyMismatch),
    /// The safetensors byte stream is malformed.
    #[error("malformed safetensors data: {0}")]
    Format(String),
    /// A tensor has a dtype this loader cannot convert.
    #[error("tensor `{key}` has unsupported dtype {dtype}")]
    Dtype {
        /// Tensor name.
        key: String,
        /// The dtype found in the file.
        dtype: String,
    },
    /// A config (JSON or preset) is invalid.
    #[error("invalid config: {0}")]
    Config(String),
    /// A named input/fixture tensor is missing.
    #[error("missing tensor `{0}`")]
    MissingTensor(String),
    /// An input tensor has the wrong shape.
    #[error("tensor `{name}` has shape {got:?}, expected {expected}")]
    Shape {
        /// Tensor name.
        name: String,
        /// The shape found.
        got: Vec<usize>,
        /// Description of the expected shape.
        expected: String,
    },
    /// The requested backend is unavailable (not compiled in or no adapter).
    #[error("backend unavailable: {0}")]
    Backend(String),
    /// A numeric procedure failed (e.g. the ODE solver did not converge).
    #[error("numerical failure: {0}")]
    Numeric(String),
    /// Training data that cannot be used (a shard of the wrong form, an empty folder).
    #[error("training data: {0}")]
    Dataset(String),
    /// Reading a file failed.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

/// Missing, unexpected and mis-shaped keys found when matching a checkpoint with a module tree.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct KeyMismatch {
    /// Keys the model needs that the file lacks.
    pub missing: Vec<String>,
    /// Keys in the file that the model does not use.
    pub unexpected: Vec<String>,
    /// (key, shape in file, shape expected).
    pub misshaped: Vec<(String, Vec<usize>, Vec<usize>)>,
}

impl KeyMismatch {
    /// True when nothing disagrees.
    pub fn is_empty(&self) -> bool {
        self.missing.is_empty() && self.unexpected.is_empty() && self.misshaped.is_empty()
    }
}

impl std::fmt::Display for KeyMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Long lists are cut so the message stays readable; counts are always complete.
        fn list(v: &[String]) -> String {
            let mut s = v.iter().take(8).cloned().collect::<Vec<_>>().join(", ");
            if v.len() > 8 {
                s.push_str(&format!(", ... ({} more)", v.len() - 8));
            }
            s
        }
        let mut parts = Vec::new();
        if !self.missing.is_empty() {
            parts.push(format!("{} missing key(s): {}", self.missing.len(), list(&self.missing)));
        }
        if !self.unexpected.is_empty() {
            parts.push(format!(
                "{} unexpected key(s): {}",
                self.unexpected.len(),
                list(&self.unexpected)
            ));
        }
        if !self.misshaped.is_empty() {
            let v: Vec<String> = self
                .misshaped
                .iter()
                .map(|(k, got, want)| format!("{k} (file {got:?}, model {want:?})"))
                .collect();
            parts.push(format!("{} mis-shaped key(s): {}", v.len(), list(&v)));
        }
        write!(f, "{}", parts.join("; "))
    }
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, NetsError>;
