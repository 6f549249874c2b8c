//! What a fetch shows on stderr: a line per file and a byte progress bar, as the other commands'
//! `--progress`/`--quiet` decide (shown by default when stderr is a terminal; the bar itself only
//! on a terminal, so a log gets the lines alone).

use std::io::IsTerminal;

/// `--progress` and `--quiet` of `squadgen weights pull`.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct ProgressArgs {
    /// Print what is fetched to stderr, with a progress bar on a terminal (the default when
    /// stderr is a terminal).
    #[arg(long, conflicts_with = "quiet")]
    pub progress: bool,
    /// Print nothing while fetching.
    #[arg(long)]
    pub quiet: bool,
}

/// The fetch's output on stderr.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    lines: bool,
    bar: bool,
}

impl Progress {
    /// Lines when `progress`, or unless `quiet` when stderr is a terminal; the bar only on a
    /// terminal.
    pub fn from_flags(progress: bool, quiet: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let lines = progress || (!quiet && terminal);
        Self { lines, bar: lines && terminal }
    }

    /// Prints one line when enabled.
    pub fn line(&self, what: impl std::fmt::Display) {
        if self.lines {
            eprintln!("squadgen: {what}");
        }
    }

    /// A byte bar at `start` of `total` (unknown: a spinner), hidden unless on a terminal.
    pub fn bar(&self, start: u64, total: Option<u64>) -> indicatif::ProgressBar {
        if !self.bar {
            return indicatif::ProgressBar::hidden();
        }
        let (bar, template) = match total {
            Some(t) => (
                indicatif::ProgressBar::new(t),
                "{bar:30} {bytes}/{total_bytes} {bytes_per_sec} ETA {eta}",
            ),
            None => (indicatif::ProgressBar::new_spinner(), "{spinner} {bytes} {bytes_per_sec}"),
        };
        if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
            bar.set_style(style);
        }
        bar.set_position(start);
        bar
    }
}
