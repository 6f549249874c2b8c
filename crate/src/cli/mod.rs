//! Command-line front end: parses arguments, runs one pipeline stage, prints text or JSON.
//!
//! Exit codes: 0 success, 1 a check that ran but failed (e.g. parity out of tolerance),
//! 2 bad input or usage (the typed error goes to stderr), 70 an internal error (a bug: the
//! message asks for a report). No input makes the program exit with Rust's panic code 101.

mod args;
mod cdf;
mod curate;
mod dataset;
mod extract;
mod info;
mod input;
#[cfg(feature = "train")]
mod loss_plot;
mod metrics;
#[cfg(feature = "nets")]
mod nets;
mod recover;
#[cfg(feature = "nets")]
mod remesh;
mod roundtrip;
#[cfg(feature = "train")]
mod train;
mod weights;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Simple quad layouts from triangle meshes (SQuadGen).
#[derive(Parser, Debug)]
#[command(name = "squadgen", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print counts and topology of a mesh file.
    Info(info::InfoArgs),
    /// Loop simplicity and layout metrics of a quad mesh (paper §4, §8; QuadQuality conventions).
    Metrics(metrics::MetricsArgs),
    /// Recover the quads of a triangulated quad mesh (paper §7, LoopQuad).
    Recover(recover::RecoverArgs),
    /// Filter meshes into a training set of simple quad layouts (paper §7).
    Curate(curate::CurateArgs),
    /// Chart distance fields of a quad mesh: PLY for viewing, CSV or safetensors samples (paper §5).
    Cdf(cdf::CdfArgs),
    /// Training shards for the networks: synthetic shapes or curated quad meshes (paper §7, §8).
    Dataset(dataset::DatasetArgs),
    /// Extract a quad mesh from per-face fields of a triangle mesh (paper §6.4, QuadExtraction).
    Extract(extract::ExtractArgs),
    /// Oracle round trip of a quad mesh: remesh, exact fields (+ noise), extract, compare.
    Roundtrip(roundtrip::RoundTripArgs),
    /// Inspect the networks and check them against parity fixtures.
    #[cfg(feature = "nets")]
    Nets(nets::NetsArgs),
    /// Remesh a triangle mesh into quads with the networks (paper §6, the published inference).
    #[cfg(feature = "nets")]
    Remesh(remesh::RemeshArgs),
    /// Train one of the networks on dataset shards (paper §8).
    #[cfg(feature = "train")]
    Train(train::TrainArgs),
    /// Fetch the networks' checkpoints from the Hugging Face hub into its cache.
    Weights(weights::WeightsArgs),
}

/// A failure the user can act on: bad input or a bad argument (exit code 2).
#[derive(Debug)]
pub struct UserError(pub String);

impl<E: std::error::Error> From<E> for UserError {
    fn from(e: E) -> Self {
        UserError(e.to_string())
    }
}

/// Parses the command line, runs it, and maps the outcome to an exit code.
pub fn main() -> ExitCode {
    // `squadgen info x.obj | head` should end quietly like other Unix tools, not report a failed
    // write to a closed pipe as a panic: restore the default SIGPIPE action Rust turns off.
    #[cfg(unix)]
    // SAFETY: called once at start-up, before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    // A panic is a bug, never the user's fault; report it as such rather than as exit 101.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("squadgen: internal error: {info}\nThis is a bug; please report it with the input file.");
    }));
    match std::panic::catch_unwind(|| run(cli.command)) {
        Ok(Ok(code)) => code,
        Ok(Err(UserError(msg))) => {
            eprintln!("squadgen: error: {msg}");
            ExitCode::from(2)
        }
        Err(_) => ExitCode::from(70),
    }
}

fn run(command: Command) -> Result<ExitCode, UserError> {
    match command {
        Command::Info(args) => info::run(&args),
        Command::Metrics(args) => metrics::run(&args),
        Command::Recover(args) => recover::run(&args),
        Command::Curate(args) => curate::run(&args),
        Command::Cdf(args) => cdf::run(&args),
        Command::Dataset(args) => dataset::run(&args),
        Command::Extract(args) => extract::run(&args),
        Command::Roundtrip(args) => roundtrip::run(&args),
        #[cfg(feature = "nets")]
        Command::Nets(args) => nets::run(&args).map_err(UserError),
        #[cfg(feature = "nets")]
        Command::Remesh(args) => remesh::run(&args),
        #[cfg(feature = "train")]
        Command::Train(args) => train::run(&args),
        Command::Weights(args) => weights::run(&args),
    }
}

/// Prints a serialisable value as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<(), UserError> {
    let text = serde_json::to_string_pretty(value)?;
    println!("{text}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("squadgen").chain(args.iter().copied()))
    }

    #[test]
    fn every_default_is_inside_its_range() {
        // Defaults go through the value parsers: an out-of-range default would fail here.
        for args in [
            &["cdf", "m.obj", "-o", "o.ply"][..],
            &["curate", "m.obj", "-o", "dir"],
            &["dataset", "synth", "--count", "3", "-o", "dir"],
            &["dataset", "build", "m.obj", "-o", "dir", "--shard", "3/8"],
            &["extract", "m.obj", "--fields", "f.npz", "-o", "o.obj"],
            &["roundtrip", "m.obj", "-o", "o.obj"],
        ] {
            parse(args).unwrap_or_else(|e| panic!("{args:?}: {e}"));
        }
    }

    #[test]
    fn numeric_options_are_checked_when_parsed() {
        for (args, wrong) in [
            (
                &["cdf", "m.obj", "-o", "o.ply", "--sharp-angle", "nan"][..],
                "nan is not a finite number",
            ),
            (&["cdf", "m.obj", "-o", "o.ply", "--sharp-angle", "0"], "0 is not in (0, 180]"),
            (
                &["cdf", "m.obj", "-o", "o.ply", "--samples", "1000000000000"],
                "1000000000000 is not in 1..=10000000",
            ),
            (&["cdf", "m.obj", "-o", "o.ply", "--fps", "16,0"], "0 is not in 1..=10000000"),
            (&["cdf", "m.obj", "-o", "o.ply", "--densify", "65"], "65 is not in 0..=64"),
            (
                &["curate", "m.obj", "-o", "d", "--min-loop-simplicity", "1.5"],
                "1.5 is not in [0, 1]",
            ),
            (&["curate", "m.obj", "-o", "d", "--min-faces", "0"], "0 is not in 1..=4294967295"),
            (
                &["extract", "m.obj", "--fields", "f.npz", "-o", "o.obj", "--threshold", "1"],
                "1 is not in [0, 1)",
            ),
            (
                &["extract", "m.obj", "--fields", "f.npz", "-o", "o.obj", "--ring-size", "0"],
                "0 is not in 1..=64",
            ),
            (
                &[
                    "extract",
                    "m.obj",
                    "--fields",
                    "f.npz",
                    "-o",
                    "o.obj",
                    "--max-faces",
                    "99999999999",
                ],
                "is not in 1..=10000000",
            ),
            (
                &["roundtrip", "m.obj", "-o", "o.obj", "--noise", "inf"],
                "inf is not a finite number",
            ),
            (&["roundtrip", "m.obj", "-o", "o.obj", "--chart-side=-1"], "-1 is not in (0, 1]"),
            (
                &["roundtrip", "m.obj", "-o", "o.obj", "--edges-across", "1e400"],
                "1e400 is not a finite number",
            ),
            (&["roundtrip", "m.obj", "-o", "o.obj", "--levels", "17"], "17 is not in 0..=16"),
            (&["dataset", "synth", "--count", "0", "-o", "d"], "0 is not in 1..=10000000"),
            (
                &["dataset", "synth", "--count", "2", "-o", "d", "--points", "2"],
                "2 is not in 4..=1000000",
            ),
            (
                &["dataset", "synth", "--count", "2", "-o", "d", "--families", "cone"],
                "\"cone\" is not one of",
            ),
            (&["dataset", "build", "m.obj", "-o", "d", "--shard", "8/8"], "need 0 <= i < n"),
        ] {
            let e = parse(args).err().unwrap_or_else(|| panic!("{args:?} parsed"));
            assert_eq!(e.kind(), clap::error::ErrorKind::ValueValidation, "{args:?}");
            assert!(e.to_string().contains(wrong), "{args:?}: {e}");
        }
    }
}
