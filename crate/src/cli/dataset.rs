//! `squadgen dataset synth|build`: training shards for the SQ-VAE and SQ-Diffuse (paper §7,
//! §8; the format is `docs/dataset.md`). `synth` draws procedural shapes whose layout is known
//! by construction; `build` takes curated pure-quad meshes (`squadgen curate`'s output), all or
//! one worker's share (`--shard i/n`). Both write `DIR/shard-NNNNN.safetensors` and a manifest,
//! and exit 1 when any item gave no sample.

use super::args;
use super::UserError;
use squadgen::dataset::build::{file_item, synth_item};
use squadgen::dataset::writer::Summary;
use squadgen::dataset::{
    inputs, DatasetWriter, Family, ShardSpec, WriterOptions, DEFAULT_PER_SHARD, DEFAULT_POINTS,
};
use std::path::PathBuf;
use std::process::ExitCode;

/// Most surface samples per training sample.
const MAX_POINTS: u64 = 1_000_000;
/// Most samples per shard file.
const MAX_PER_SHARD: u64 = 65_536;
/// Most synthetic shapes per run.
const MAX_COUNT: u64 = 10_000_000;

/// Arguments of `squadgen dataset`.
#[derive(clap::Args, Debug)]
pub struct DatasetArgs {
    #[command(subcommand)]
    command: DatasetCommand,
}

#[derive(clap::Subcommand, Debug)]
enum DatasetCommand {
    /// Procedural pure-quad shapes with known simple layouts, as OBJ and training shards.
    Synth(SynthArgs),
    /// Training shards from pure-quad meshes (e.g. `squadgen curate` output).
    Build(BuildArgs),
}

/// Options both subcommands share.
#[derive(clap::Args, Debug)]
struct Common {
    /// Output folder (shards, manifest, meshes/).
    #[arg(short, long)]
    output: PathBuf,
    /// Surface samples per training sample (P; 4 to 1 000 000).
    #[arg(long, default_value_t = DEFAULT_POINTS, value_parser = args::count(4, MAX_POINTS))]
    points: usize,
    /// Samples per shard file (1 to 65 536).
    #[arg(long, default_value_t = DEFAULT_PER_SHARD, value_parser = args::count(1, MAX_PER_SHARD))]
    per_shard: usize,
    /// Global seed; each sample's seed derives from it and the sample's index.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// Arguments of `squadgen dataset synth`.
#[derive(clap::Args, Debug)]
struct SynthArgs {
    /// Number of shapes (cycling through the families).
    #[arg(long, value_parser = args::count(1, MAX_COUNT))]
    count: usize,
    /// Families to draw from, comma-separated (default all: polycube, deformed, revolved,
    /// tube, torus, genus, sheet).
    #[arg(long, value_delimiter = ',', value_parser = parse_family)]
    families: Vec<Family>,
    #[command(flatten)]
    common: Common,
}

/// Arguments of `squadgen dataset build`.
#[derive(clap::Args, Debug)]
struct BuildArgs {
    /// Pure-quad manifold meshes (.obj, .ply, .off, .gltf, .glb).
    inputs: Vec<PathBuf>,
    /// A file listing more inputs, one path per line.
    #[arg(long)]
    manifest: Option<PathBuf>,
    /// Process only inputs whose index in the sorted list is ≡ i (mod n), e.g.
    /// `$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`.
    #[arg(long, value_parser = ShardSpec::parse)]
    shard: Option<ShardSpec>,
    /// Repair each mesh (weld, drop bad faces, reorient) and split non-quads instead of
    /// rejecting it.
    #[arg(long)]
    repair: bool,
    #[command(flatten)]
    common: Common,
}

fn parse_family(text: &str) -> Result<Family, String> {
    Family::from_name(text).ok_or_else(|| {
        let names: Vec<&str> = Family::ALL.iter().map(|f| f.name()).collect();
        format!("{text:?} is not one of {}", names.join(", "))
    })
}

/// Runs `dataset`.
pub fn run(args: &DatasetArgs) -> Result<ExitCode, UserError> {
    let start = std::time::Instant::now();
    let summary = match &args.command {
        DatasetCommand::Synth(a) => synth(a)?,
        DatasetCommand::Build(a) => build(a)?,
    };
    let failed = summary.rows.len() - summary.accepted();
    println!(
        "{} items, {} accepted, {failed} failed; {} shards, {} ({:.1} s)",
        summary.rows.len(),
        summary.accepted(),
        summary.shards.len(),
        summary.manifest.display(),
        start.elapsed().as_secs_f64()
    );
    for r in summary.rows.iter().filter(|r| !r.accepted) {
        eprintln!("squadgen: {}: {}", r.source, r.reason);
    }
    Ok(if failed > 0 { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

fn writer(c: &Common, shard: ShardSpec) -> Result<DatasetWriter, UserError> {
    let options = WriterOptions { points: c.points, seed: c.seed, per_shard: c.per_shard, shard };
    DatasetWriter::new(&c.output, options).map_err(|e| UserError(e.to_string()))
}

fn synth(a: &SynthArgs) -> Result<Summary, UserError> {
    let families = if a.families.is_empty() { Family::ALL.to_vec() } else { a.families.clone() };
    let c = &a.common;
    let mut w = writer(c, ShardSpec::default())?;
    let indices: Vec<usize> = (0..a.count).collect();
    w.run(
        &indices,
        |&i| synth_item(&families, i, c.points, c.seed),
        |&i, item| format!("{}-{i:06}.obj", item.row.family),
    )
    .map_err(|e| UserError(e.to_string()))?;
    w.finish().map_err(|e| UserError(e.to_string()))
}

fn build(a: &BuildArgs) -> Result<Summary, UserError> {
    let mut list = a.inputs.clone();
    if let Some(m) = &a.manifest {
        list.extend(inputs::read_list(m).map_err(|e| UserError(e.to_string()))?);
    }
    if list.is_empty() {
        return Err(UserError("no inputs: give mesh files or --manifest FILE".into()));
    }
    let shard = a.shard.unwrap_or_default();
    let chosen = inputs::select(list, shard);
    let c = &a.common;
    let mut w = writer(c, shard)?;
    w.run(&chosen, |(i, p)| file_item(p, *i, c.points, c.seed, a.repair), |_, _| String::new())
        .map_err(|e| UserError(e.to_string()))?;
    w.finish().map_err(|e| UserError(e.to_string()))
}
