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
use squadgen::extract::Extraction;
use squadgen::extract::{extract_quad_mesh_reporting, ExtractOptions, ExtractReport};
use squadgen::io::{write_atomically, write_mesh_path, MeshAttributes};
use squadgen::remesh::candidates::{CandidateSummary, MAX_CANDIDATES};
use squadgen::remesh::checkpoint::{check_checkpoint, CheckpointError, Role};
use squadgen::remesh::generate::{generate, Models};
use squadgen::remesh::{
    field_safetensors, field_source, prepare, summarize_fields, FieldSummary, Frame, NetFields,
    NetInputs, PrepareOptions,
};
use squadgen_nets::pipeline::GenerateOptions;
use squadgen_nets::sampler::Sampler;
use squadgen_nets::taubin::TaubinParams;
use squadgen_nets::{BackendKind, Ctx, NetsConfig, Precision};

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
    /// Float types of the networks: f32; f16-weights (weight matrices in f16, half the device
    /// memory, activations f32); f16 (all f16, timings only: dopri5 cannot run); auto:
    /// f16-weights on a wgpu adapter with f16, else f32.
    #[arg(long, default_value = "auto", value_parser = ["auto", "f32", "f16-weights", "f16"])]
    precision: String,
    /// Latent tokens n (context 4n; the published inference uses 4096 or 8192; 1 to 16 384).
    #[arg(long, default_value_t = 4096, value_parser = args::count(1, MAX_LATENTS))]
    latents: usize,
    /// ODE sampler.
    #[arg(long, default_value = "dopri5", value_parser = Sampler::NAMES)]
    sampler: String,
    /// Steps of euler or heun (1 to 10 000).
    #[arg(long, default_value_t = 25, value_parser = args::count(1, MAX_STEPS))]
    steps: usize,
    /// Noise seed (the published code uses the generation index); candidates take this seed
    /// and the ones after it.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Generate and extract this many candidates (seeds --seed, --seed + 1, ...) and keep the
    /// layout with the highest S_l, ties to fewer charts (the paper keeps the best of 4; 1 to
    /// 16).
    #[arg(long, default_value_t = 1, value_parser = args::count(1, MAX_CANDIDATES as u64))]
    candidates: usize,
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
    precision: String,
    samples: usize,
    queries: usize,
    remeshed_vertices: usize,
    frame: Frame,
    sampler: String,
    evaluations: usize,
    /// Per generated field, in the network frame.
    fields: std::collections::BTreeMap<String, FieldSummary>,
    /// The kept candidate's extraction report, or `None` when every candidate's failed (then
    /// `extract_error` says why the kept one's did).
    extraction: Option<ExtractReport>,
    extract_error: Option<String>,
    /// Every candidate in seed order: its S_l, N_c, N_I and faces, or its error.
    candidates: Vec<CandidateSummary>,
    /// Index in `candidates` of the one written (the first when none gave a layout).
    chosen: usize,
    /// Summed over the candidates for `generate` and `extract`.
    seconds: Seconds,
}

/// One candidate's outcome: its fields and their extraction (or why it failed).
struct Candidate {
    fields: NetFields,
    stats: squadgen_nets::sampler::SolveStats,
    extracted: Result<(Extraction, ExtractReport), String>,
}

/// What the candidate loop leaves: the kept candidate, every summary, and the seconds spent.
struct Candidates {
    kept: Candidate,
    chosen: usize,
    summaries: Vec<CandidateSummary>,
    generate_s: f64,
    extract_s: f64,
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
    let device = squadgen_nets::device(kind).map_err(|e| UserError(e.to_string()))?;
    let precision = match args.precision.as_str() {
        "auto" if kind == BackendKind::Wgpu && device.supports_dtype(squadgen_nets::DType::F16) => {
            Precision::F16Weights
        }
        "auto" => Precision::F32,
        p => p.parse().map_err(|e: squadgen_nets::NetsError| UserError(e.to_string()))?,
    };
    let ctx = Ctx::checked(device, precision).map_err(|e| UserError(e.to_string()))?;
    let models = Models::load(&cfg, &vae, &sit, &ctx)?;
    let load_s = t.elapsed().as_secs_f64();

    let options = GenerateOptions {
        num_latents: args.latents,
        seed: args.seed,
        sampler,
        taubin: (!args.no_taubin).then(TaubinParams::default),
        ..GenerateOptions::default()
    };
    let extract_options = ExtractOptions { discretize: None, ..stage_options };
    let run = Candidates::run(args, &ctx, &models, &inputs, &options, &extract_options, &log)?;
    let (kept, stats) = (&run.kept, run.kept.stats);
    if let Some(path) = &args.fields_out {
        let bytes = field_safetensors(&inputs.frame, &kept.fields, inputs.queries.len())
            .map_err(|e| at(&e))?;
        write_atomically(path, &bytes)
            .map_err(|e| UserError(format!("{}: {e}", path.display())))?;
    }
    let (extraction, extract_error) = match &kept.extracted {
        Ok((x, report)) => {
            write_mesh_path(&args.output, &x.mesh, &MeshAttributes::default())?;
            (Some(report.clone()), None)
        }
        Err(e) => (None, Some(e.clone())),
    };
    let (fields, generate_s, extract_s) = (&kept.fields, run.generate_s, run.extract_s);

    let report = Report {
        input: args.mesh.display().to_string(),
        model: args.model,
        config: cfg.name.clone(),
        vae: vae.display().to_string(),
        sit: sit.display().to_string(),
        backend: kind.to_string(),
        precision: precision.to_string(),
        samples: inputs.points.len(),
        queries: inputs.queries.len(),
        remeshed_vertices: inputs.surface.num_vertices(),
        frame: inputs.frame,
        sampler: args.sampler.clone(),
        evaluations: stats.evaluations,
        fields: summarize_fields(fields),
        extraction,
        extract_error,
        candidates: run.summaries,
        chosen: run.chosen,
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

impl Candidates {
    /// Generates and extracts `args.candidates` seeds from `options.seed` on, keeping only the
    /// best so far ([`CandidateSummary::beats`]: highest S_l, then fewer charts, then the earlier
    /// seed), so that one candidate's fields and mesh are held at a time beside it.
    fn run(
        args: &RemeshArgs,
        ctx: &Ctx,
        models: &Models,
        inputs: &NetInputs,
        options: &GenerateOptions,
        extract_options: &ExtractOptions,
        log: &super::extract::StageLog,
    ) -> Result<Self, UserError> {
        let at = |e: &dyn std::fmt::Display| UserError(format!("{}: {e}", args.mesh.display()));
        let (mut generate_s, mut extract_s) = (0.0, 0.0);
        let mut summaries: Vec<CandidateSummary> = Vec::with_capacity(args.candidates);
        let mut kept: Option<(usize, Candidate)> = None;
        for i in 0..args.candidates {
            let seed = options.seed + i as u64;
            log.line(format_args!(
                "generating fields ({} latents, {} sampler steps, seed {seed}; candidate {} of {})",
                args.latents,
                args.steps,
                i + 1,
                args.candidates
            ));
            let t = Instant::now();
            let (fields, stats) =
                generate(ctx, models, inputs, &GenerateOptions { seed, ..options.clone() })?;
            generate_s += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let source =
                field_source(&inputs.frame, &fields, &inputs.surface).map_err(|e| at(&e))?;
            let extracted =
                extract_quad_mesh_reporting(&inputs.surface, &source, extract_options, &|stage| {
                    log.line(stage)
                })
                .map_err(|e| e.to_string())
                .and_then(|x| match ExtractReport::new(&inputs.surface, &x) {
                    Ok(report) => Ok((x, report)),
                    Err(e) => Err(e.to_string()),
                });
            extract_s += t.elapsed().as_secs_f64();
            let summary = CandidateSummary::new(
                seed,
                extracted.as_ref().map(|(_, r)| r).map_err(String::clone),
            );
            if kept.as_ref().is_none_or(|(k, _)| summary.beats(&summaries[*k])) {
                kept = Some((i, Candidate { fields, stats, extracted }));
            }
            summaries.push(summary);
        }
        let (chosen, kept) = kept.expect("at least one candidate (clap's range starts at 1)");
        Ok(Self { kept, chosen, summaries, generate_s, extract_s })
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
    if report.candidates.len() > 1 {
        for (i, c) in report.candidates.iter().enumerate() {
            let mark = if i == report.chosen { "kept" } else { "" };
            match (c.s_l, c.charts, c.irregular_vertices) {
                (Some(s_l), Some(n_c), Some(n_i)) => println!(
                    "  candidate seed {:<4} S_l {s_l:.4}  N_c {n_c}  N_I {n_i}  {mark}",
                    c.seed
                ),
                _ => println!(
                    "  candidate seed {:<4} no layout: {}",
                    c.seed,
                    c.error.as_deref().unwrap_or("")
                ),
            }
        }
    }
    let s = &report.seconds;
    println!(
        "  seconds             prepare {:.3}  load {:.3}  generate {:.3}  extract {:.3}",
        s.prepare, s.load, s.generate, s.extract
    );
}
