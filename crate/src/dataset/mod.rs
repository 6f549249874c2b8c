//! Training data for the SQ-VAE and SQ-Diffuse (paper §7 "Dataset", §8 "SQ-VAE and SQ-Diffuse
//! Training"): quad meshes with a known simple layout turned into stacked safetensors shards of
//! network-frame samples, the contract with the training code in `squadgen-nets`
//! (`docs/dataset.md`).
//!
//! Place in the pipeline: it sits after [`crate::recover`] (curated pure-quad meshes, `squadgen
//! curate`) and [`crate::cdf`] (their fields), and applies the inference's normalisation
//! ([`crate::remesh::Frame`]) so that training sees what inference feeds the networks.
//!
//! ```text
//! curated OBJ ─► io ─► cdf::prepare_quad_mesh ─┐
//!                                              ├─► sample (ChartSplit::sample, Frame, FPS, UDF)
//! synth (families, mesh::shapes) ──────────────┘        │
//!                                      writer ─► DIR/shard-00000.safetensors, DIR/manifest.tsv
//! ```
//!
//! One file per job: [`synth`] the procedural families whose layout is known by construction,
//! [`sample`] one training sample of a mesh, [`shard`] the shard file format, [`manifest`] the
//! per-input table, [`inputs`] input lists and `--shard i/n` selection, [`build`] the per-input
//! work of both commands, [`writer`] batching samples into shards.

pub mod build;
mod error;
pub mod inputs;
pub mod manifest;
pub mod sample;
pub mod shard;
pub mod synth;
#[cfg(test)]
mod tests;
pub mod writer;

pub use error::DatasetError;
pub use inputs::ShardSpec;
pub use manifest::ManifestRow;
pub use sample::{build_sample, Sample};
pub use shard::{shard_bytes, FORMAT, TENSOR_NAMES};
pub use synth::{synth_shape, Expected, Family, SynthShape};
pub use writer::{DatasetWriter, WriterOptions};

/// Default surface samples per training sample (`--points`).
pub const DEFAULT_POINTS: usize = 4096;
/// Default samples per shard file (`--per-shard`).
pub const DEFAULT_PER_SHARD: usize = 64;
/// Largest farthest-point prefix stored per sample (`fps` is `[M, min(P, MAX_FPS)]`).
pub const MAX_FPS: usize = 2048;

/// SplitMix64's finaliser: a well-mixed 64-bit function of its input.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of item `index` under the global seed `seed` (sample `index` of a run, or one
/// random stream of a sample): independent of how the run is sharded.
pub fn derive_seed(seed: u64, index: u64) -> u64 {
    splitmix64(splitmix64(seed) ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03))
}
