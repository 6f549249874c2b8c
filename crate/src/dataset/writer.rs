//! Batching accepted samples into shard files `DIR/shard-{n:05}.safetensors` of at most
//! `per_shard` samples, keeping synthetic meshes as `DIR/meshes/*.obj`, and writing the
//! manifest at the end. Items are computed in parallel a shard at a time and written in input
//! order, so the output does not depend on the thread count.

use super::build::Item;
use super::inputs::ShardSpec;
use super::manifest::{to_tsv, ManifestRow};
use super::sample::Sample;
use super::shard::shard_bytes;
use super::DatasetError;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Settings of a [`DatasetWriter`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriterOptions {
    /// Surface samples per sample (P).
    pub points: usize,
    /// The run's seed (metadata).
    pub seed: u64,
    /// Most samples per shard file.
    pub per_shard: usize,
    /// Which worker of a sharded build this is.
    pub shard: ShardSpec,
}

/// What a finished run wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Every manifest row, in input order.
    pub rows: Vec<ManifestRow>,
    /// The shard files written.
    pub shards: Vec<PathBuf>,
    /// The manifest file.
    pub manifest: PathBuf,
}

impl Summary {
    /// Rows that gave a sample.
    pub fn accepted(&self) -> usize {
        self.rows.iter().filter(|r| r.accepted).count()
    }
}

/// Writes samples into shards as they come.
pub struct DatasetWriter {
    dir: PathBuf,
    options: WriterOptions,
    pending: Vec<Sample>,
    pending_rows: Vec<usize>,
    rows: Vec<ManifestRow>,
    shards: Vec<PathBuf>,
}

impl DatasetWriter {
    /// A writer into `dir` (created, with `dir/meshes`).
    pub fn new(dir: &Path, options: WriterOptions) -> Result<Self, DatasetError> {
        if options.per_shard == 0 {
            return Err(DatasetError::Option("per-shard must be at least 1".into()));
        }
        std::fs::create_dir_all(dir).map_err(|e| DatasetError::write(dir, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            options,
            pending: Vec::new(),
            pending_rows: Vec::new(),
            rows: Vec::new(),
            shards: Vec::new(),
        })
    }

    /// Runs `make` for each of `items` (a shard's worth at a time, in parallel) and writes the
    /// results in order; `mesh_name` names the OBJ of an item that carries a mesh.
    pub fn run<T: Sync>(
        &mut self,
        items: &[T],
        make: impl Fn(&T) -> Item + Sync,
        mesh_name: impl Fn(&T, &Item) -> String,
    ) -> Result<(), DatasetError> {
        for chunk in items.chunks(self.options.per_shard) {
            let made: Vec<Item> = chunk.par_iter().map(&make).collect();
            for (t, item) in chunk.iter().zip(made) {
                let name = mesh_name(t, &item);
                self.add(item, &name)?;
            }
        }
        Ok(())
    }

    /// Adds one item: its mesh as `meshes/{mesh_name}`, its sample to the current shard.
    pub fn add(&mut self, item: Item, mesh_name: &str) -> Result<(), DatasetError> {
        if let Some(mesh) = &item.mesh {
            let dir = self.dir.join("meshes");
            std::fs::create_dir_all(&dir).map_err(|e| DatasetError::write(&dir, e))?;
            let path = dir.join(mesh_name);
            let bytes =
                crate::io::write_obj(mesh_name, mesh).map_err(|e| DatasetError::write(&path, e))?;
            crate::io::write_atomically(&path, &bytes)
                .map_err(|e| DatasetError::write(&path, e))?;
        }
        self.rows.push(item.row);
        if let Some(sample) = item.sample {
            self.pending.push(sample);
            self.pending_rows.push(self.rows.len() - 1);
            if self.pending.len() == self.options.per_shard {
                self.flush()?;
            }
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), DatasetError> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let number = self.options.shard.shard_number(self.shards.len());
        let path = self.dir.join(format!("shard-{number:05}.safetensors"));
        let bytes = shard_bytes(&self.pending, self.options.points, self.options.seed)?;
        crate::io::write_atomically(&path, &bytes).map_err(|e| DatasetError::write(&path, e))?;
        for &r in &self.pending_rows {
            self.rows[r].shard = Some(number);
        }
        self.pending.clear();
        self.pending_rows.clear();
        self.shards.push(path);
        Ok(())
    }

    /// Writes the last shard and the manifest.
    pub fn finish(mut self) -> Result<Summary, DatasetError> {
        self.flush()?;
        let manifest = self.dir.join(self.options.shard.manifest_name());
        crate::io::write_atomically(&manifest, to_tsv(&self.rows).as_bytes())
            .map_err(|e| DatasetError::write(&manifest, e))?;
        Ok(Summary { rows: self.rows, shards: self.shards, manifest })
    }
}
