//! Input lists and sharding: a build over many meshes runs as `n` independent workers (a Slurm
//! array task, a Kubernetes indexed Job's pod), worker `i` taking the inputs whose index in the
//! sorted list is ≡ i (mod n). Seeds follow the index in the whole list, and worker `i` numbers
//! its shard files i, i + n, i + 2n, …, so the workers' outputs share one folder.

use super::DatasetError;
use std::path::{Path, PathBuf};

/// Worker `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShardSpec {
    /// This worker, `0..count`.
    pub index: usize,
    /// Number of workers.
    pub count: usize,
}

impl Default for ShardSpec {
    fn default() -> Self {
        Self { index: 0, count: 1 }
    }
}

impl ShardSpec {
    /// Parses `i/n` with `0 ≤ i < n`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (i, n) = text.split_once('/').ok_or_else(|| format!("{text:?} is not i/n"))?;
        let parse = |s: &str| s.trim().parse::<usize>().map_err(|_| format!("{text:?} is not i/n"));
        let (index, count) = (parse(i)?, parse(n)?);
        if count == 0 || index >= count {
            return Err(format!("{text}: need 0 <= i < n"));
        }
        Ok(Self { index, count })
    }

    /// Whether input `index` of the sorted list is this worker's.
    pub fn owns(&self, index: usize) -> bool {
        index % self.count == self.index
    }

    /// The file number of this worker's `local`-th shard.
    pub fn shard_number(&self, local: usize) -> usize {
        local * self.count + self.index
    }

    /// The manifest's file name: `manifest.tsv` for a whole build, one per worker otherwise.
    pub fn manifest_name(&self) -> String {
        if self.count == 1 {
            "manifest.tsv".into()
        } else {
            format!("manifest-{:05}-of-{:05}.tsv", self.index, self.count)
        }
    }
}

/// The paths listed in `file`, one per line (blank lines and lines starting with `#` skipped;
/// relative paths are taken as they are, relative to the working directory).
pub fn read_list(file: &Path) -> Result<Vec<PathBuf>, DatasetError> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| DatasetError::Option(format!("{}: {e}", file.display())))?;
    Ok(text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(PathBuf::from)
        .collect())
}

/// The sorted, de-duplicated inputs with their index in that list, restricted to `shard`'s.
pub fn select(mut inputs: Vec<PathBuf>, shard: ShardSpec) -> Vec<(usize, PathBuf)> {
    inputs.sort();
    inputs.dedup();
    inputs.into_iter().enumerate().filter(|(i, _)| shard.owns(*i)).collect()
}
