//! `squadgen nets`: the SQuadGen networks from the command line. `info` prints the module tree and
//! parameter counts of a config; `check DIR` runs the parity harness of `squadgen-nets` on a fixture
//! directory (layout of shared/parity) and exits 0 only when every tensor is within tolerance.
//! Argument parsing and printing only; the work is in the `squadgen_nets` library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Subcommand};
use squadgen_nets::{
    device, nets_info, run_parity, BackendKind, Ctx, Fixtures, NetsConfig, Precision,
};

/// Arguments of `squadgen nets`.
#[derive(Args, Debug)]
pub struct NetsArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: NetsCommand,
}

/// Subcommands of `squadgen nets`.
#[derive(Subcommand, Debug)]
pub enum NetsCommand {
    /// Module tree summary and parameter counts of a config.
    Info {
        /// `released`, `small`, `reduced` (shared/parity/reduced_config.json), or a path to a
        /// reduced_config.json or to a fixture directory holding one.
        #[arg(long, default_value = "released")]
        config: String,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Compare the networks with official-code fixtures; exit 0 only if every tensor passes.
    Check {
        /// Fixture directory (reduced_config.json and *_weights/_inputs/_outputs.safetensors).
        dir: PathBuf,
        /// Backend to run on.
        #[arg(long, default_value = "ndarray", value_parser = ["ndarray", "wgpu"])]
        backend: String,
        /// Float types: f32; f16-weights (weight matrices f16, activations f32); f16 (all f16).
        /// f16 needs wgpu on an adapter with shader-f16.
        #[arg(long, default_value = "f32", value_parser = ["f32", "f16-weights", "f16"])]
        precision: String,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Runs `squadgen nets ...`.
pub fn run(args: &NetsArgs) -> Result<ExitCode, String> {
    match &args.command {
        NetsCommand::Info { config, json } => info(config, *json),
        NetsCommand::Check { dir, backend, precision, json } => {
            check(dir, backend, precision, *json)
        }
    }
}

fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn info(config: &str, json: bool) -> Result<ExitCode, String> {
    let cfg = NetsConfig::resolve(config).map_err(|e| e.to_string())?;
    let info = nets_info(&cfg).map_err(|e| e.to_string())?;
    if json {
        println!("{}", serde_json::to_string_pretty(&info).map_err(|e| e.to_string())?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("config: {}", info.config);
    for m in &info.models {
        println!("\n{}: {} parameters", m.name, thousands(m.params));
        for (p, n) in &m.parts {
            println!("  {p}: {}", thousands(*n));
        }
        for g in &m.groups {
            println!("    {:<40} {:>5} tensors {:>14}", g.path, g.tensors, thousands(g.params));
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn check(
    dir: &std::path::Path,
    backend: &str,
    precision: &str,
    json: bool,
) -> Result<ExitCode, String> {
    let kind: BackendKind = backend.parse().map_err(|e: squadgen_nets::NetsError| e.to_string())?;
    let dev = device(kind).map_err(|e| e.to_string())?;
    let fx = Fixtures::from_dir(dir).map_err(|e| e.to_string())?;
    let precision: Precision =
        precision.parse().map_err(|e: squadgen_nets::NetsError| e.to_string())?;
    let ctx = Ctx::checked(dev, precision).map_err(|e| e.to_string())?;
    let report = run_parity(&fx, &ctx, backend).map_err(|e| e.to_string())?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?);
    } else {
        println!("{:<12} {:<44} {:>11} {:>7}  result", "group", "tensor", "max rel err", "tol");
        for e in &report.entries {
            println!(
                "{:<12} {:<44} {:>11.3e} {:>7.0e}  {}{}",
                e.group,
                e.name,
                e.max_rel,
                e.tol,
                if e.pass { "ok" } else { "FAIL" },
                if e.note.is_empty() { String::new() } else { format!("  ({})", e.note) }
            );
        }
        let failed = report.entries.iter().filter(|e| !e.pass).count();
        println!(
            "\n{} tensors on {}: {} passed, {} failed",
            report.entries.len(),
            backend,
            report.entries.len() - failed,
            failed
        );
    }
    Ok(if report.passed() { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
