//! `squadgen train geom-ae|sq-vae|sit --data DIR --out DIR`: trains one net on the shards of
//! `squadgen dataset` (paper §8; squadgen_nets::train): a progress bar with loss, steps/s and
//! ETA, checkpoints every `--checkpoint-every` steps and at the end, `--resume`, and the loss
//! curves as `loss.png` beside `loss.csv`. Argument parsing and printing only.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use serde::Serialize;
use squadgen::io::write_atomically;
use squadgen_nets::train::checkpoint::read_safetensors;
use squadgen_nets::train::{Dataset, Net, Session, TrainConfig};
use squadgen_nets::{BackendKind, Ctx, HostTensor, NetsConfig};

use super::args::{self, MAX_LATENTS};
use super::loss_plot::loss_plot;
use super::{print_json, UserError};

/// The most optimiser steps one run may be asked for.
const MAX_TRAIN_STEPS: u64 = 100_000_000;

/// Arguments of `squadgen train`.
#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// Which net: geom-ae, then sq-vae (on the trained Geom-AE), then sit (on the SQ-VAE).
    #[arg(value_parser = ["geom-ae", "sq-vae", "sit"])]
    net: String,
    /// Folder of dataset shards (`squadgen dataset synth|build -o DIR`); repeat for several.
    #[arg(long, required = true)]
    data: Vec<PathBuf>,
    /// Output folder: checkpoint, config.json, train_state.safetensors, loss.csv, loss.png.
    #[arg(long)]
    out: PathBuf,
    /// Network sizes: `compact` (our shipped model), `small`, `released`, or a
    /// reduced_config.json / its folder.
    #[arg(long, default_value = "compact")]
    config: String,
    /// The frozen nets' checkpoint: geom_ae.safetensors for sq-vae, sqvae_geomae.safetensors for
    /// sit (from the earlier runs).
    #[arg(long)]
    conditioning: Option<PathBuf>,
    /// Optimiser steps in all (the cosine schedule ends here; 1 to 10^8).
    #[arg(long, default_value_t = 2000, value_parser = args::count(1, MAX_TRAIN_STEPS))]
    steps: usize,
    /// Shapes per batch (1 to 1024).
    #[arg(long, default_value_t = 8, value_parser = args::count(1, 1024))]
    batch: usize,
    /// Latent tokens n (context set 4n; default: the config's).
    #[arg(long, value_parser = args::count(1, MAX_LATENTS))]
    latents: Option<usize>,
    /// Queries per shape: the Geom-AE's UDF queries (split 2:1:1 over surface, near and box;
    /// published 4096) or the SQ-VAE's field queries (published 8192). Default: published.
    #[arg(long, value_parser = args::count(4, 1 << 20))]
    queries: Option<usize>,
    /// Peak learning rate (published 1e-4).
    #[arg(long, default_value_t = 1e-4, value_parser = args::LEARNING_RATE)]
    lr: f64,
    /// Seed of initialisation, batches and noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Steps between checkpoints (1 to 10^8).
    #[arg(long, default_value_t = 100, value_parser = args::count(1, MAX_TRAIN_STEPS))]
    checkpoint_every: usize,
    /// Continue the run in --out from its last checkpoint (its settings win).
    #[arg(long)]
    resume: bool,
    /// Stop after this many steps of this invocation (the schedule still spans --steps).
    #[arg(long, value_parser = args::count(1, MAX_TRAIN_STEPS))]
    max_steps_now: Option<usize>,
    /// Backend of the networks.
    #[arg(long, default_value = "ndarray", value_parser = ["ndarray", "wgpu"])]
    backend: String,
    /// Print one JSON summary instead of text.
    #[arg(long)]
    json: bool,
}

/// The JSON shape of `train --json`.
#[derive(Serialize)]
struct TrainJson {
    net: String,
    samples: usize,
    parameters: usize,
    first_step: usize,
    steps_done: usize,
    steps_total: usize,
    first_loss: Option<f64>,
    last_loss: Option<f64>,
    steps_per_second: f64,
    checkpoint: String,
}

/// Runs `train`.
pub fn run(args: &TrainArgs) -> Result<ExitCode, UserError> {
    let net: Net =
        args.net.parse().map_err(|e: squadgen_nets::NetsError| UserError(e.to_string()))?;
    let kind: BackendKind =
        args.backend.parse().map_err(|e: squadgen_nets::NetsError| UserError(e.to_string()))?;
    let device = squadgen_nets::device(kind).map_err(|e| UserError(e.to_string()))?;
    let ctx = Ctx::new(device.autodiff());
    let data = Dataset::open_all(&args.data).map_err(|e| UserError(e.to_string()))?;
    let conditioning = match &args.conditioning {
        Some(p) => Some(read_conditioning(p)?),
        None => None,
    };
    let mut session = if args.resume {
        Session::resume(&args.out, conditioning, &ctx)
    } else {
        let nets = NetsConfig::resolve(&args.config).map_err(|e| UserError(e.to_string()))?;
        let latents = args.latents.unwrap_or(nets.num_latents);
        let mut cfg = TrainConfig::new(net, args.steps, args.batch, latents, args.seed);
        cfg.optim.lr = args.lr;
        if let Some(q) = args.queries {
            cfg.udf_queries = [q / 2, q / 4, q - q / 2 - q / 4];
            cfg.field_queries = q;
        }
        if net == Net::Sit {
            cfg.optim.lr_min = args.lr;
        }
        Session::start(cfg, nets, conditioning, &data, &args.out, &ctx)
    }
    .map_err(|e| UserError(format!("{}: {e}", args.out.display())))?;
    if session.config().net != net {
        return Err(UserError(format!(
            "{}: the run there trains {:?}, not {}",
            args.out.display(),
            session.config().net,
            args.net
        )));
    }
    let summary = train_loop(&mut session, &data, args)?;
    write_plot(&args.out)?;
    if args.json {
        print_json(&summary)?;
    } else {
        println!(
            "{} on {} samples: steps {}..{} of {}, loss {} -> {}, {:.3} steps/s, {} parameters",
            summary.net,
            summary.samples,
            summary.first_step,
            summary.steps_done,
            summary.steps_total,
            fmt_loss(summary.first_loss),
            fmt_loss(summary.last_loss),
            summary.steps_per_second,
            summary.parameters
        );
        println!("  checkpoint {}", summary.checkpoint);
    }
    Ok(ExitCode::SUCCESS)
}

fn fmt_loss(l: Option<f64>) -> String {
    l.map_or("-".into(), |v| format!("{v:.5}"))
}

fn read_conditioning(path: &Path) -> Result<BTreeMap<String, HostTensor>, UserError> {
    read_safetensors(path)
        .map(|(t, _)| t)
        .map_err(|e| UserError(format!("{}: {e}", path.display())))
}

/// Steps until the schedule's end (or `--max-steps-now`), checkpointing on the way.
fn train_loop(
    session: &mut Session,
    data: &Dataset,
    args: &TrainArgs,
) -> Result<TrainJson, UserError> {
    let total = session.config().steps;
    let first_step = session.step_index();
    let end = args.max_steps_now.map_or(total, |m| (first_step + m).min(total));
    let bar = indicatif::ProgressBar::new(total as u64).with_position(first_step as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} loss {msg} {per_sec} ETA {eta}",
        )
        .map_err(|e| UserError(e.to_string()))?,
    );
    if args.json {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let start = Instant::now();
    let (mut first_loss, mut last_loss) = (None, None);
    let fail = |e: squadgen_nets::NetsError| UserError(format!("{}: {e}", args.out.display()));
    while session.step_index() < end {
        let r = session.train_step(data).map_err(fail)?;
        first_loss.get_or_insert(r.loss);
        last_loss = Some(r.loss);
        bar.set_message(format!("{:.5}", r.loss));
        bar.inc(1);
        if session.step_index().is_multiple_of(args.checkpoint_every) {
            session.save().map_err(fail)?;
        }
    }
    session.save().map_err(fail)?;
    bar.finish_and_clear();
    let done = session.step_index() - first_step;
    let cfg = session.config();
    Ok(TrainJson {
        net: args.net.clone(),
        samples: data.len(),
        parameters: session.trainable_parameters(),
        first_step,
        steps_done: session.step_index(),
        steps_total: cfg.steps,
        first_loss,
        last_loss,
        steps_per_second: done as f64 / start.elapsed().as_secs_f64().max(1e-9),
        checkpoint: args.out.join(cfg.net.checkpoint_name()).display().to_string(),
    })
}

/// `loss.png` from `loss.csv`.
fn write_plot(dir: &Path) -> Result<(), UserError> {
    let csv = dir.join("loss.csv");
    let text =
        std::fs::read_to_string(&csv).map_err(|e| UserError(format!("{}: {e}", csv.display())))?;
    let png = dir.join("loss.png");
    write_atomically(&png, &loss_plot(&text).to_png())
        .map_err(|e| UserError(format!("{}: {e}", png.display())))
}
