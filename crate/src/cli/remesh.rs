//! `squadgen remesh MESH [--model compact|released] [--vae W --sit W] -o OUT`: the published
//! inference (paper §6, official-architecture.md §5) from a triangle mesh to a quad mesh. The
//! checkpoints come first: given by hand, or the model's own (`--model released` fetches them
//! from the Hugging Face hub on first use, super::weights), and their headers are checked against
//! the config (squadgen::remesh::checkpoint) before the mesh is read. Then preprocessing
//! (crate::remesh), generation by the networks (squadgen_nets), the fields mapped back and
//! written as `extract_mesh.safetensors` when asked, and extraction (crate::extract) on the
//! remeshed surface. Argument parsing and printing only.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use serde::Serialize;
use squadgen::extract::{extract_quad_mesh_reporting, ExtractOptions, ExtractReport};
use squadgen::io::{write_atomically, write_mesh_path, MeshAttributes};
use squadgen::remesh::checkpoint::{check_checkpoint, CheckpointError, Role};
use squadgen::remesh::generate::{generate, Models};
use squadgen::remesh::{
    field_safetensors, field_source, prepare, summarize_fields, FieldSummary, Frame, PrepareOptions,
};
use squadgen_nets::pipeline::GenerateOptions;
use squadgen_nets::sampler::Sampler;
use squadgen_nets::taubin::TaubinParams;
use squadgen_nets::{BackendKind, Ctx, NetsConfig};

use super::args::{self, MAX_LATENTS, MAX_NET_SAMPLES, MAX_STEPS};
use super::extract::StageArgs;
use super::input::read_surface;
use super::weights::{self, Model, Progress};
use super::{print_json, UserError};

/// Arguments of `squadgen remesh`.
#[derive(clap::Args, Debug)]
pub struct RemeshArgs {
    /// Triangle mesh (.obj, .ply, .stl, .off, .gltf, .glb).
    mesh: PathBuf,
    /// The networks: `compact` (no compact model ships yet: give --vae and --sit) or `released`
    /// (the authors' checkpoints, fetched from the Hugging Face hub on first use, as `squadgen
    /// weights pull` does).
    #[arg(long, value_enum, default_value = "compact")]
    model: Model,
    /// A joint VAE checkpoint (Geom-AE + SQ-VAE; released: sqvae_geomae.safetensors) instead of
    /// the model's; with --sit.
    #[arg(long, requires = "sit")]
    vae: Option<PathBuf>,
    /// A SiT checkpoint (released: sqdiffuse.safetensors) instead of the model's; with --vae.
    #[arg(long, requires = "vae")]
    sit: Option<PathBuf>,
    /// The networks' config: `compact`, `released`, `small`, `reduced` (shared/parity), or a
    /// reduced_config.json / its folder (default: the model's).
    #[arg(long)]
    config: Option<String>,
    /// Backend of the networks.
    #[arg(long, default_value = "ndarray", value_parser = ["ndarray", "wgpu"])]
    backend: String,
    /// Latent tokens n (context 4n; the published inference uses 4096 or 8192; 1 to 16 384).
    #[arg(long, default_value_t = 4096, value_parser = args::count(1, MAX_LATENTS))]
    latents: usize,
    /// ODE sampler.
    #[arg(long, default_value = "dopri5", value_parser = Sampler::NAMES)]
    sampler: String,
    /// Steps of euler or heun (1 to 10 000).
    #[arg(long, default_value_t = 25, value_parser = args::count(1, MAX_STEPS))]
    steps: usize,
    /// Noise seed (the published code uses the generation index).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Turn off the Taubin smoothing of the initial noise (`--use_latent_smoothing 0`).
    #[arg(long)]
    no_taubin: bool,
    /// Surface samples (published 50000; 1 to 1 000 000).
    #[arg(long, default_value_t = 50_000, value_parser = args::count(1, MAX_NET_SAMPLES))]
    samples: usize,
    /// Edge length of the remesh whose triangle centres are queried, as a fraction of the
    /// bounding-box diagonal (in (0, 1]; published 0.002).
    #[arg(long, default_value_t = 0.002, value_parser = args::FRACTION)]
    target_fraction: f64,
    /// Output quad mesh (.obj or .ply).
    #[arg(short, long)]
    output: PathBuf,
    /// Also write the fields (extract_mesh keys: cdf, dcdf, offset, offsetc, invT) here.
    #[arg(long)]
    fields_out: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    stages: StageArgs,
}

#[derive(Serialize)]
struct Seconds {
    prepare: f64,
    load: f64,
    generate: f64,
    extract: f64,
}

#[derive(Serialize)]
struct Report {
    input: String,
    model: Model,
    config: String,
    vae: String,
    sit: String,
    backend: String,
    samples: usize,
    queries: usize,
    remeshed_vertices: usize,
    frame: Frame,
    sampler: String,
    evaluations: usize,
    /// Per generated field, in the network frame.
    fields: std::collections::BTreeMap<String, FieldSummary>,
    /// The extraction's report, or `None` when it failed (then `extract_error` says why).
    extraction: Option<ExtractReport>,
    extract_error: Option<String>,
    seconds: Seconds,
}

/// Runs `remesh`.
pub fn run(args: &RemeshArgs) -> Result<ExitCode, UserError> {
    // The numbers were range-checked when parsed (super::args).
    // clap admits only Sampler::NAMES.
    let sampler = Sampler::from_name(&args.sampler, args.steps).unwrap_or_default();
    let at = |e: &dyn std::fmt::Display| UserError(format!("{}: {e}", args.mesh.display()));
    // The config and the checkpoints are checked before the mesh is read.
    let config = args.config.as_deref().unwrap_or(args.model.config_name());
    let cfg = NetsConfig::resolve(config).map_err(|e| UserError(format!("--config: {e}")))?;
    let (vae, sit) = checkpoint_paths(args)?;
    for (path, role) in [(&vae, Role::Vae), (&sit, Role::Sit)] {
        check_checkpoint(&cfg, path, role).map_err(|e| checkpoint_error(e, args, path, role))?;
    }
    let poly = read_surface(&args.mesh)?;
    let (tri, _) = poly.triangulated();
    let stage_options = args.stages.options(super::extract::diagonal(&tri.positions));
    let log = args.stages.stage_log();

    log.line(format_args!(
        "preparing {} triangles (remeshing, surface samples)",
        tri.num_triangles()
    ));
    let t = Instant::now();
    let mut prep = PrepareOptions { samples: args.samples, ..PrepareOptions::default() };
    prep.discretize.target_fraction = args.target_fraction;
    let inputs = prepare(&tri, &prep).map_err(|e| at(&e))?;
    let prepare_s = t.elapsed().as_secs_f64();

    log.line("loading the networks");
    let t = Instant::now();
    let kind: BackendKind =
        args.backend.parse().map_err(|e: squadgen_nets::NetsError| UserError(e.to_string()))?;
    let ctx = Ctx::new(squadgen_nets::device(kind).map_err(|e| UserError(e.to_string()))?);
    let models = Models::load(&cfg, &vae, &sit, &ctx)?;
    let load_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let options = GenerateOptions {
        num_latents: args.latents,
        seed: args.seed,
        sampler,
        taubin: (!args.no_taubin).then(TaubinParams::default),
        ..GenerateOptions::default()
    };
    log.line(format_args!(
        "generating fields ({} latents, {} sampler steps)",
        args.latents, args.steps
    ));
    let (fields, stats) = generate(&ctx, &models, &inputs, &options)?;
    let generate_s = t.elapsed().as_secs_f64();
    if let Some(path) = &args.fields_out {
        let bytes =
            field_safetensors(&inputs.frame, &fields, inputs.queries.len()).map_err(|e| at(&e))?;
        write_atomically(path, &bytes)
            .map_err(|e| UserError(format!("{}: {e}", path.display())))?;
    }

    let t = Instant::now();
    let source = field_source(&inputs.frame, &fields, &inputs.surface).map_err(|e| at(&e))?;
    let options = ExtractOptions { discretize: None, ..stage_options };
    let extracted =
        extract_quad_mesh_reporting(&inputs.surface, &source, &options, &|stage| log.line(stage));
    let (extraction, extract_error) = match extracted {
        Ok(x) => {
            write_mesh_path(&args.output, &x.mesh, &MeshAttributes::default())?;
            (Some(ExtractReport::new(&inputs.surface, &x).map_err(|e| at(&e))?), None)
        }
        Err(e) => (None, Some(e.to_string())),
    };
    let extract_s = t.elapsed().as_secs_f64();

    let report = Report {
        input: args.mesh.display().to_string(),
        model: args.model,
        config: cfg.name.clone(),
        vae: vae.display().to_string(),
        sit: sit.display().to_string(),
        backend: kind.to_string(),
        samples: inputs.points.len(),
        queries: inputs.queries.len(),
        remeshed_vertices: inputs.surface.num_vertices(),
        frame: inputs.frame,
        sampler: args.sampler.clone(),
        evaluations: stats.evaluations,
        fields: summarize_fields(&fields),
        extraction,
        extract_error,
        seconds: Seconds {
            prepare: prepare_s,
            load: load_s,
            generate: generate_s,
            extract: extract_s,
        },
    };
    if args.json {
        print_json(&report)?;
    } else {
        print_text(&report, &args.output);
    }
    match &report.extract_error {
        // The fields came out (and were written with --fields-out), but no layout could be
        // extracted from them: the user's weights or settings, not a bug.
        Some(e) => Err(UserError(format!(
            "{}: extraction from the generated fields: {e}",
            args.mesh.display()
        ))),
        None => Ok(ExitCode::SUCCESS),
    }
}

/// The checkpoints given by hand, else the model's own (fetched when not in the cache).
fn checkpoint_paths(args: &RemeshArgs) -> Result<(PathBuf, PathBuf), UserError> {
    if let (Some(vae), Some(sit)) = (&args.vae, &args.sit) {
        return Ok((vae.clone(), sit.clone()));
    }
    let progress = Progress::from_flags(args.stages.progress, args.stages.quiet);
    let got = weights::checkpoints(args.model, &progress)?;
    Ok((got.vae.path, got.sit.path))
}

/// A checkpoint error, with a hint when a file given for the compact default is a released one.
fn checkpoint_error(e: CheckpointError, args: &RemeshArgs, path: &Path, role: Role) -> UserError {
    let released = NetsConfig::released();
    let hint = matches!(e, CheckpointError::Mismatch { .. })
        && args.config.is_none()
        && args.model != Model::Released
        && check_checkpoint(&released, path, role).is_ok();
    if hint {
        UserError(format!("{e}\nIt is the released checkpoint: add --model released."))
    } else {
        UserError(e.to_string())
    }
}

/// The report as text on stdout.
fn print_text(report: &Report, output: &std::path::Path) {
    println!("{} -> {}", report.input, output.display());
    println!("  config / backend    {} / {}", report.config, report.backend);
    println!(
        "  samples, queries    {}, {} (remesh: {} vertices)",
        report.samples, report.queries, report.remeshed_vertices
    );
    println!(
        "  sampler             {} ({} velocity evaluations)",
        report.sampler, report.evaluations
    );
    for (k, s) in &report.fields {
        println!("  field {k:<13} mean {:>10.5}  min {:>10.5}  max {:>10.5}", s.mean, s.min, s.max);
    }
    if let Some(x) = &report.extraction {
        let o = &x.output;
        println!(
            "  faces               {} (quads {}, non-quads {})",
            o.faces, o.quads, o.non_quads
        );
        println!("  charts (N_c)        {}", o.charts);
        println!("  irregular (N_I)     {}", o.irregular_vertices);
    }
    let s = &report.seconds;
    println!(
        "  seconds             prepare {:.3}  load {:.3}  generate {:.3}  extract {:.3}",
        s.prepare, s.load, s.generate, s.extract
    );
}
