//! The networks' checkpoints, before `squadgen remesh` can run: `squadgen weights pull [--model
//! released]` fetches the authors' released checkpoints from the Hugging Face hub
//! (`microsoft/SQuadGen`, `ckpts/`) into the hub's own cache, and `remesh --model released`
//! takes the same step on first use. Native only (the binary); the library and the browser
//! build have no networking.
//!
//! [`cache`]: the cache layout (shared with the hub's tools); [`hub`]: the HTTP side (metadata,
//! resumable download); [`fetch`]: one file from either, SHA-256 checked; [`progress`]: what
//! stderr shows.

mod cache;
mod error;
mod fetch;
mod hub;
mod progress;

use std::path::PathBuf;
use std::process::ExitCode;

use serde::Serialize;

pub use error::FetchError;
pub use fetch::Fetched;
pub use progress::{Progress, ProgressArgs};

use super::{print_json, UserError};

/// The released Geom-AE + SQ-VAE checkpoint, in the repository.
pub const VAE_FILE: &str = "ckpts/sqvae_geomae.safetensors";
/// The released SiT checkpoint, in the repository.
pub const SIT_FILE: &str = "ckpts/sqdiffuse.safetensors";

/// Which networks a command uses (`--model`).
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// The compact networks (config `compact`); no compact model ships yet.
    Compact,
    /// The authors' released checkpoints (config `released`), from the Hugging Face hub.
    Released,
}

impl Model {
    /// The name of the model's network config (`NetsConfig::resolve`); only `remesh` runs nets.
    #[cfg(feature = "nets")]
    pub fn config_name(self) -> &'static str {
        match self {
            Model::Compact => "compact",
            Model::Released => "released",
        }
    }
}

/// Why a model's checkpoints are not at hand.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// `--model compact` without files: nothing to fetch.
    #[error(
        "no compact model ships yet: use `--model released` (the authors' checkpoints, fetched \
         from the Hugging Face hub on first use) or give checkpoints with `--vae FILE --sit FILE`"
    )]
    NoCompact,
    /// The released checkpoints could not be fetched.
    #[error(transparent)]
    Fetch(#[from] FetchError),
}

/// The two checkpoint files of a model.
#[derive(Debug, Clone, Serialize)]
pub struct Checkpoints {
    /// Geom-AE + SQ-VAE.
    pub vae: Fetched,
    /// The SiT.
    pub sit: Fetched,
}

/// The model's checkpoints, from the cache or fetched (the released model only).
pub fn checkpoints(model: Model, progress: &Progress) -> Result<Checkpoints, ModelError> {
    match model {
        Model::Compact => Err(ModelError::NoCompact),
        Model::Released => Ok(released(progress)?),
    }
}

/// The released checkpoints, from the cache without a request when they are there.
fn released(progress: &Progress) -> Result<Checkpoints, FetchError> {
    let cache = cache::RepoCache::new(&cache::hub_cache_dir());
    let hub = hub::Hub::from_env(&[VAE_FILE, SIT_FILE], cache.root());
    let vae = fetch::fetch_file(&hub, &cache, VAE_FILE, progress)?;
    let sit = fetch::fetch_file(&hub, &cache, SIT_FILE, progress)?;
    Ok(Checkpoints { vae, sit })
}

/// Arguments of `squadgen weights`.
#[derive(clap::Args, Debug)]
pub struct WeightsArgs {
    #[command(subcommand)]
    command: WeightsCommand,
}

#[derive(clap::Subcommand, Debug)]
enum WeightsCommand {
    /// Fetch a model's checkpoints into the Hugging Face cache (resumable, SHA-256 checked).
    Pull(PullArgs),
}

/// Arguments of `squadgen weights pull`.
#[derive(clap::Args, Debug)]
struct PullArgs {
    /// The model whose checkpoints to fetch (only `released` ships).
    #[arg(long, value_enum, default_value = "released")]
    model: Model,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    progress: ProgressArgs,
}

#[derive(Serialize)]
struct PullReport {
    model: Model,
    cache: PathBuf,
    files: Vec<Fetched>,
}

/// Runs `weights`.
pub fn run(args: &WeightsArgs) -> Result<ExitCode, UserError> {
    let WeightsCommand::Pull(pull) = &args.command;
    let progress = Progress::from_flags(pull.progress.progress, pull.progress.quiet);
    let got = checkpoints(pull.model, &progress)?;
    let report = PullReport {
        model: pull.model,
        cache: cache::RepoCache::new(&cache::hub_cache_dir()).root().to_path_buf(),
        files: vec![got.vae, got.sit],
    };
    if pull.json {
        print_json(&report)?;
    } else {
        for f in &report.files {
            println!("{:<32} {:>14} bytes  {:<10} {}", f.file, f.bytes, f.source, f.path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
