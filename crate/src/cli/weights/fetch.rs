//! One checkpoint from the cache or the hub: a cache hit is returned without a request;
//! otherwise the hub says what the file is, its blob is downloaded (unless another snapshot
//! holds it already) under the blob's lock, checked against the hub's SHA-256 (deleted when it
//! differs), renamed into place and linked from the snapshot.

use std::io::Read;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::cache::RepoCache;
use super::error::FetchError;
use super::hub::{Hub, Remote};
use super::progress::Progress;

/// Where a fetched file is, and whether the hub had to be asked.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Fetched {
    /// The path in the repository (`ckpts/...`).
    pub file: String,
    /// The snapshot path (a symlink into `blobs/`).
    pub path: PathBuf,
    /// Its length.
    pub bytes: u64,
    /// `cache` (no request), `linked` (blob already there) or `downloaded`.
    pub source: &'static str,
}

/// `file` of the repository, from the cache when it is there, else from `hub`.
pub fn fetch_file(
    hub: &Hub,
    cache: &RepoCache,
    file: &str,
    progress: &Progress,
) -> Result<Fetched, FetchError> {
    let done = |path: PathBuf, source| {
        let bytes = std::fs::metadata(&path).map_err(FetchError::io(&path))?.len();
        Ok(Fetched { file: file.to_string(), path, bytes, source })
    };
    if let Some(path) = cache.cached(file) {
        return done(path, "cache");
    }
    if offline() {
        return Err(
            hub.unreachable(format!("HF_HUB_OFFLINE is set and {file} is not in the cache"))
        );
    }
    let remote = hub.metadata(file)?;
    let _lock = cache.lock(&remote.sha256)?;
    let blob = cache.blob(&remote.sha256);
    let source = if blob.is_file() {
        "linked"
    } else {
        let partial = cache.incomplete(&remote.sha256);
        let size = remote.size.map_or("size unknown".into(), |s| format!("{s} bytes"));
        progress.line(format_args!("fetching {} ({size})", hub.resolve_url(file)));
        hub.download(&remote, &partial, progress)?;
        verify(&partial, &remote)?;
        std::fs::rename(&partial, &blob).map_err(FetchError::io(&blob))?;
        "downloaded"
    };
    let path = cache.record(&remote.commit, file, &remote.sha256)?;
    progress.line(format_args!("{file}: {}", path.display()));
    done(path, source)
}

/// Checks the downloaded bytes against the hub's SHA-256; a file that differs is deleted.
fn verify(partial: &Path, remote: &Remote) -> Result<(), FetchError> {
    let (actual, bytes) = sha256_file(partial).map_err(FetchError::io(partial))?;
    if actual == remote.sha256 {
        return Ok(());
    }
    std::fs::remove_file(partial).map_err(FetchError::io(partial))?;
    Err(FetchError::Corrupt {
        url: remote.location.clone(),
        bytes,
        expected: remote.sha256.clone(),
        actual,
    })
}

/// SHA-256 (lower-case hex) and length of a file, read in 1 MiB pieces.
fn sha256_file(path: &Path) -> std::io::Result<(String, u64)> {
    let mut f = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut total = 0u64;
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
        total += n as u64;
    }
    let hex = hasher.finalize().iter().map(|b| format!("{b:02x}")).collect();
    Ok((hex, total))
}

/// `HF_HUB_OFFLINE` set to a true value: only the cache is used.
fn offline() -> bool {
    std::env::var("HF_HUB_OFFLINE").is_ok_and(|v| {
        matches!(v.trim().to_ascii_lowercase().as_str(), "1" | "true" | "yes" | "on")
    })
}
