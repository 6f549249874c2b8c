//! Why a checkpoint could not be fetched. Every variant names the URL or the file; the one for an
//! unreachable hub also says how to do without it (the files by hand, `--vae`/`--sit`).

use std::fmt;

/// How to get the checkpoints without this command: the two URLs, the cache folder, the flags.
#[derive(Debug)]
pub struct ByHand {
    /// The `resolve` URLs of both checkpoints.
    pub urls: Vec<String>,
    /// The repository's folder in the Hugging Face cache.
    pub cache: String,
}

impl fmt::Display for ByHand {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "Fetch the checkpoints by hand:")?;
        for url in &self.urls {
            writeln!(f, "  {url}")?;
        }
        write!(
            f,
            "and pass them as `squadgen remesh MESH --model released --vae sqvae_geomae.safetensors \
             --sit sqdiffuse.safetensors -o OUT`, or put them in the Hugging Face cache at {} \
             (e.g. with `hf download microsoft/SQuadGen`), where they are found without a request.",
            self.cache
        )
    }
}

/// A failed fetch.
#[derive(Debug, thiserror::Error)]
pub enum FetchError {
    /// Offline, connection refused, no such host, a timeout, or `HF_HUB_OFFLINE` set.
    #[error("cannot reach {endpoint}: {cause}\n{by_hand}")]
    Unreachable {
        /// The hub's endpoint (`HF_ENDPOINT`).
        endpoint: String,
        /// The transport's error.
        cause: String,
        /// The way round.
        by_hand: ByHand,
    },
    /// The hub answered with an error status.
    #[error("{url}: HTTP {status}{hint}")]
    Status {
        /// The URL asked.
        url: String,
        /// The status code.
        status: u16,
        /// What to do about it, when known.
        hint: &'static str,
    },
    /// The answer lacks the hub's headers.
    #[error("{url}: the answer has no {header} header; is HF_ENDPOINT a Hugging Face hub?")]
    NotAHub {
        /// The URL asked.
        url: String,
        /// The header that is missing.
        header: &'static str,
    },
    /// The hub published no SHA-256 (an LFS file's X-Linked-Etag) to check the file against.
    #[error(
        "{url}: the hub publishes no SHA-256 for this file (ETag {etag}), so it cannot be verified"
    )]
    NoSha256 {
        /// The URL asked.
        url: String,
        /// The ETag it gave instead.
        etag: String,
    },
    /// The bytes received are not the file the hub published; they were deleted.
    #[error(
        "{url}: the {bytes} bytes received have SHA-256 {actual}, not the hub's {expected}; \
         the download was deleted (run again to fetch it afresh)"
    )]
    Corrupt {
        /// Where the bytes came from.
        url: String,
        /// How many bytes there were.
        bytes: u64,
        /// The hub's SHA-256.
        expected: String,
        /// The SHA-256 of what arrived.
        actual: String,
    },
    /// The transfer kept breaking off; what arrived is kept for the next run to resume.
    #[error(
        "{url}: the download broke off after {bytes} bytes ({tries} tries): {cause}; run again to \
         resume from {partial}"
    )]
    Interrupted {
        /// The URL read.
        url: String,
        /// Bytes on disk.
        bytes: u64,
        /// How many requests were made.
        tries: usize,
        /// The last transport error.
        cause: String,
        /// The partial file.
        partial: String,
    },
    /// The cache could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// The system error.
        source: std::io::Error,
    },
}

impl FetchError {
    /// An [`FetchError::Io`] error on `path`.
    pub fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| FetchError::Io { path: path.display().to_string(), source }
    }
}
