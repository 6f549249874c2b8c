//! Value parsers of the numeric options, shared by every subcommand.
//!
//! Each numeric option is checked when the command line is parsed: finite and inside the range its
//! help states, so no command runs with a NaN angle, and no count is large enough to ask for more
//! memory than the machine has (`cdf --samples 1000000000000`). Defaults go through the same
//! parsers, so a default outside its range fails every parse (see the tests).

use clap::builder::{RangedU64ValueParser, TypedValueParser};
use std::ffi::OsStr;

/// Most samples `cdf` draws (and the largest farthest-point subset): each sample keeps about a
/// hundred bytes of position, fields and offsets, so the limit is about a gigabyte.
pub const MAX_SAMPLES: u64 = 10_000_000;
/// Most vertex rings of the extractor's seed test; the test's cost grows with the ring's area.
pub const MAX_RING_SIZE: u64 = 64;
/// Most refinement levels (each multiplies the faces by four; `--max-faces` stops earlier).
pub const MAX_LEVELS: u64 = squadgen::refine::MAX_LEVELS as u64;
/// Most smoothing rounds per refinement level.
pub const MAX_SMOOTH: u64 = 1_000;
/// Largest `--max-faces` of the refinement: a refined mesh of this size takes a few gigabytes.
pub const MAX_REFINED_FACES: u64 = squadgen::refine::MAX_FACES as u64;
/// Largest face count a mesh can have (`u32` indices), the top of `curate --min-faces`.
pub const MAX_MESH_FACES: u64 = u32::MAX as u64;
/// Most latent tokens of `remesh` (the context is four times as long; the published inference
/// uses 4096 or 8192).
#[cfg(feature = "nets")]
pub const MAX_LATENTS: u64 = 16_384;
/// Most steps of the fixed-step samplers of `remesh`.
#[cfg(feature = "nets")]
pub const MAX_STEPS: u64 = 10_000;
/// Most surface samples `remesh` feeds the networks (published 50 000).
#[cfg(feature = "nets")]
pub const MAX_NET_SAMPLES: u64 = 1_000_000;
/// Most target edges across a chart when grading the remeshing.
pub const MAX_EDGES_ACROSS: f64 = 64.0;

/// A `usize` count in `min..=max`.
pub fn count(min: u64, max: u64) -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::new().range(min..=max)
}

/// A `u32` count in `min..=max`.
pub fn count_u32(min: u64, max: u64) -> RangedU64ValueParser<u32> {
    RangedU64ValueParser::new().range(min..=max)
}

/// A finite real number in an interval whose ends may be open.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Real {
    lo: f64,
    hi: f64,
    lo_open: bool,
    hi_open: bool,
}

/// Angles in degrees: (0, 180].
pub const ANGLE_DEG: Real = Real::open_closed(0.0, 180.0);
/// Fractions of a length: (0, 1].
pub const FRACTION: Real = Real::open_closed(0.0, 1.0);
/// Shares and probabilities: [0, 1].
pub const UNIT: Real = Real::closed(0.0, 1.0);
/// Thresholds on fields in [0, 1] that must leave some values above them: [0, 1).
pub const THRESHOLD: Real = Real::closed_open(0.0, 1.0);
/// Learning rates: (0, 1] (only `train` takes one).
#[cfg(feature = "train")]
pub const LEARNING_RATE: Real = Real::open_closed(0.0, 1.0);
/// Target edges across a chart; 0 turns grading off: [0, 64].
pub const EDGES_ACROSS: Real = Real::closed(0.0, MAX_EDGES_ACROSS);

impl Real {
    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self { lo, hi, lo_open: false, hi_open: false }
    }

    /// `(lo, hi]`.
    pub const fn open_closed(lo: f64, hi: f64) -> Self {
        Self { lo, hi, lo_open: true, hi_open: false }
    }

    /// `[lo, hi)`.
    pub const fn closed_open(lo: f64, hi: f64) -> Self {
        Self { lo, hi, lo_open: false, hi_open: true }
    }

    /// Whether `x` lies in the interval (NaN never does).
    pub fn contains(&self, x: f64) -> bool {
        let above = if self.lo_open { x > self.lo } else { x >= self.lo };
        let below = if self.hi_open { x < self.hi } else { x <= self.hi };
        above && below
    }

    /// Parses `text` as a number in the interval; the error says which rule it breaks.
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        let x: f64 = text.trim().parse().map_err(|_| format!("{text:?} is not a number"))?;
        if !x.is_finite() {
            return Err(format!("{text} is not a finite number"));
        }
        if !self.contains(x) {
            return Err(format!("{text} is not in {self}"));
        }
        Ok(x)
    }
}

pub use squadgen::refine::Length;

impl std::fmt::Display for Real {
    /// Interval notation: `(0, 180]`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (open, close) =
            (if self.lo_open { '(' } else { '[' }, if self.hi_open { ')' } else { ']' });
        write!(f, "{open}{}, {}{close}", self.lo, self.hi)
    }
}

impl TypedValueParser for Real {
    type Value = f64;

    /// Delegates to clap's parser of plain functions, so the message names the option and the
    /// value the way every other clap error does.
    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<f64, clap::Error> {
        let real = *self;
        let parse = move |text: &str| real.parse(text);
        parse.parse_ref(cmd, arg, value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_must_be_finite_and_inside_their_interval() {
        assert_eq!(ANGLE_DEG.parse("180"), Ok(180.0));
        assert_eq!(ANGLE_DEG.parse("0.5"), Ok(0.5));
        for (text, why) in [
            ("nan", "nan is not a finite number"),
            ("inf", "inf is not a finite number"),
            ("1e400", "1e400 is not a finite number"),
            ("0", "0 is not in (0, 180]"),
            ("180.01", "180.01 is not in (0, 180]"),
            ("-5", "-5 is not in (0, 180]"),
            ("ten", "\"ten\" is not a number"),
        ] {
            assert_eq!(ANGLE_DEG.parse(text), Err(why.to_owned()), "{text}");
        }
        assert_eq!(FRACTION.parse("1"), Ok(1.0));
        assert!(FRACTION.parse("0").is_err());
        assert_eq!(UNIT.parse("0"), Ok(0.0));
        assert!(UNIT.parse("1.5").is_err());
        assert_eq!(THRESHOLD.parse("0"), Ok(0.0));
        assert_eq!(THRESHOLD.parse("1"), Err("1 is not in [0, 1)".to_owned()));
        assert_eq!(EDGES_ACROSS.parse("0"), Ok(0.0));
        assert!(EDGES_ACROSS.parse("65").is_err());
        assert_eq!(THRESHOLD.to_string(), "[0, 1)");
    }

    #[test]
    fn lengths_are_absolute_or_a_percentage_of_the_diagonal() {
        assert_eq!(Length::parse("0.05"), Ok(Length::Absolute(0.05)));
        assert_eq!(Length::parse("1%"), Ok(Length::DiagonalPercent(1.0)));
        assert_eq!(Length::parse("1%").unwrap().resolve(3.0), 0.03);
        assert_eq!(Length::parse("2.5").unwrap().resolve(3.0), 2.5);
        assert_eq!(Length::parse("0"), Err("0 is not a positive finite length".to_owned()));
        assert_eq!(Length::parse("nan"), Err("nan is not a positive finite length".to_owned()));
        assert_eq!(Length::parse("101%"), Err("101 is not in (0, 100]".to_owned()));
        assert_eq!(Length::parse("0%"), Err("0 is not in (0, 100]".to_owned()));
        assert!(Length::parse("1d").unwrap_err().contains("is not a length"));
    }

    #[test]
    fn counts_are_bounded_when_parsed() {
        let cmd = clap::Command::new("t")
            .arg(clap::Arg::new("n").long("n").value_parser(count(1, MAX_SAMPLES)));
        let get = |v: &str| {
            cmd.clone()
                .try_get_matches_from(["t", &format!("--n={v}")])
                .map(|m| *m.get_one::<usize>("n").unwrap())
        };
        assert_eq!(get("10000000").unwrap(), 10_000_000);
        for bad in ["0", "10000001", "1000000000000", "1e12", "-1", "nan"] {
            let e = get(bad).unwrap_err();
            assert_eq!(e.kind(), clap::error::ErrorKind::ValueValidation, "{bad}");
            assert!(
                e.to_string().contains(&format!("invalid value '{bad}' for '--n <n>'")),
                "{bad}: {e}"
            );
        }
        let cmd =
            clap::Command::new("t").arg(clap::Arg::new("a").long("a").value_parser(ANGLE_DEG));
        let e = cmd.try_get_matches_from(["t", "--a", "nan"]).unwrap_err();
        assert!(
            e.to_string().contains("invalid value 'nan' for '--a <a>': nan is not a finite number"),
            "{e}"
        );
    }
}
