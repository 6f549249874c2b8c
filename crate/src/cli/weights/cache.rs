//! The Hugging Face cache on disk, laid out as the hub's own tools lay it out, so a checkpoint
//! downloaded by either is found by both:
//!
//! ```text
//! $HF_HUB_CACHE (default $HF_HOME/hub, $HF_HOME default ~/.cache/huggingface)
//!   models--microsoft--SQuadGen/
//!     blobs/<sha256>               the file, named by its content hash
//!     blobs/<sha256>.incomplete    a download in progress (resumed from its length)
//!     snapshots/<commit>/ckpts/F   a relative symlink to ../../../blobs/<sha256>
//!     refs/main                    the commit `main` pointed at when last asked
//!   .locks/models--microsoft--SQuadGen/<sha256>.lock   held while a blob is written
//! ```
//!
//! A file is a cache hit when `refs/main` names a commit whose snapshot holds it; the hub is
//! then not asked at all.

use std::fs::File;
use std::path::{Path, PathBuf};

use super::error::FetchError;

/// The repository on the hub.
pub const REPO: &str = "microsoft/SQuadGen";
/// The repository's folder name in the cache.
const REPO_FOLDER: &str = "models--microsoft--SQuadGen";
/// The revision fetched.
pub const REVISION: &str = "main";

/// The hub cache folder (`$HF_HUB_CACHE`, else `$HF_HOME/hub`, else
/// `$XDG_CACHE_HOME/huggingface/hub`, else `~/.cache/huggingface/hub`).
pub fn hub_cache_dir() -> PathBuf {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    if let Some(p) = var("HF_HUB_CACHE").or_else(|| var("HUGGINGFACE_HUB_CACHE")) {
        return p;
    }
    hf_home().join("hub")
}

/// `$HF_HOME`, else `$XDG_CACHE_HOME/huggingface`, else `~/.cache/huggingface`.
pub fn hf_home() -> PathBuf {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    var("HF_HOME")
        .or_else(|| var("XDG_CACHE_HOME").map(|p| p.join("huggingface")))
        .or_else(|| var("HOME").map(|p| p.join(".cache/huggingface")))
        .unwrap_or_else(|| PathBuf::from(".cache/huggingface"))
}

/// The repository's part of the hub cache.
#[derive(Debug, Clone)]
pub struct RepoCache {
    root: PathBuf,
    locks: PathBuf,
}

impl RepoCache {
    /// The cache of [`REPO`] under `hub_cache` (a folder as [`hub_cache_dir`] gives).
    pub fn new(hub_cache: &Path) -> Self {
        Self {
            root: hub_cache.join(REPO_FOLDER),
            locks: hub_cache.join(".locks").join(REPO_FOLDER),
        }
    }

    /// The repository's folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The snapshot file of `file` (a path in the repository) when `refs/main` and the snapshot
    /// both exist; reads two small things, asks nobody.
    pub fn cached(&self, file: &str) -> Option<PathBuf> {
        let refs = std::fs::read_to_string(self.root.join("refs").join(REVISION)).ok()?;
        let commit = refs.trim();
        if commit.is_empty() || commit.contains(['/', '\\']) {
            return None;
        }
        let path = self.snapshot(commit, file);
        // `is_file` follows the symlink: a link to a blob that is gone is a miss.
        path.is_file().then_some(path)
    }

    /// `blobs/<sha256>`.
    pub fn blob(&self, sha256: &str) -> PathBuf {
        self.root.join("blobs").join(sha256)
    }

    /// `blobs/<sha256>.incomplete`.
    pub fn incomplete(&self, sha256: &str) -> PathBuf {
        self.root.join("blobs").join(format!("{sha256}.incomplete"))
    }

    fn snapshot(&self, commit: &str, file: &str) -> PathBuf {
        self.root.join("snapshots").join(commit).join(file)
    }

    /// Takes the blob's lock file (the hub's tools lock the same file), waiting while another
    /// process holds it; released when the returned file is dropped.
    pub fn lock(&self, sha256: &str) -> Result<File, FetchError> {
        std::fs::create_dir_all(&self.locks).map_err(FetchError::io(&self.locks))?;
        std::fs::create_dir_all(self.root.join("blobs")).map_err(FetchError::io(&self.root))?;
        let path = self.locks.join(format!("{sha256}.lock"));
        let lock = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(FetchError::io(&path))?;
        lock.lock().map_err(FetchError::io(&path))?;
        Ok(lock)
    }

    /// Points `snapshots/<commit>/<file>` at the blob and `refs/main` at `commit`; returns the
    /// snapshot path.
    pub fn record(&self, commit: &str, file: &str, sha256: &str) -> Result<PathBuf, FetchError> {
        let link = self.snapshot(commit, file);
        let dir = link.parent().unwrap_or(&self.root).to_path_buf();
        std::fs::create_dir_all(&dir).map_err(FetchError::io(&dir))?;
        // From snapshots/<commit>/<file>: up past the file's folders and the commit.
        let depth = file.split('/').count() + 1;
        let target: PathBuf =
            std::iter::repeat_n("..", depth).chain(["blobs", sha256]).collect::<PathBuf>();
        if link.symlink_metadata().is_ok() {
            std::fs::remove_file(&link).map_err(FetchError::io(&link))?;
        }
        link_file(&target, &self.blob(sha256), &link).map_err(FetchError::io(&link))?;
        let refs = self.root.join("refs");
        std::fs::create_dir_all(&refs).map_err(FetchError::io(&refs))?;
        let head = refs.join(REVISION);
        squadgen::io::write_atomically(&head, commit.as_bytes()).map_err(FetchError::io(&head))?;
        Ok(link)
    }
}

/// A relative symlink `link` → `target` (Unix); elsewhere a hard link to `blob`, or a copy.
fn link_file(target: &Path, blob: &Path, link: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        let _ = blob;
        std::os::unix::fs::symlink(target, link)
    }
    #[cfg(not(unix))]
    {
        let _ = target;
        std::fs::hard_link(blob, link).or_else(|_| std::fs::copy(blob, link).map(|_| ()))
    }
}
