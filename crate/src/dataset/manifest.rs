//! `manifest.tsv`: one row per input file or synthetic shape, accepted or not, with the reason
//! and the shard that holds its sample.

use std::fmt::Write as _;

/// One row of the manifest.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ManifestRow {
    /// File path, or `family:seed`.
    pub source: String,
    /// Synthetic family, or `file`.
    pub family: String,
    /// Whether a sample was written.
    pub accepted: bool,
    /// `ok`, or why not.
    pub reason: String,
    /// Faces of the quad mesh, when it was read.
    pub faces: Option<usize>,
    /// Charts of the layout (layout mode, as the fields encode it).
    pub charts: Option<usize>,
    /// Loop simplicity S_l (evaluation mode).
    pub s_l: Option<f64>,
    /// Index of the shard file holding the sample.
    pub shard: Option<usize>,
}

/// The header line of the manifest.
pub const HEADER: &str = "source\tfamily\taccepted\treason\tfaces\tcharts\ts_l\tshard";

/// The manifest as TSV text (tabs and newlines inside fields become spaces).
pub fn to_tsv(rows: &[ManifestRow]) -> String {
    let clean = |s: &str| s.replace(['\t', '\n', '\r'], " ");
    let opt = |v: Option<usize>| v.map_or(String::new(), |x| x.to_string());
    let mut out = String::from(HEADER);
    out.push('\n');
    for r in rows {
        let _ = writeln!(
            out,
            "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}",
            clean(&r.source),
            clean(&r.family),
            r.accepted,
            clean(&r.reason),
            opt(r.faces),
            opt(r.charts),
            r.s_l.map_or(String::new(), |s| format!("{s:.6}")),
            opt(r.shard),
        );
    }
    out
}
