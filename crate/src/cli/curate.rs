//! `squadgen curate INPUT... -o DIR [--json]`: dataset curation (paper section 7, LoopQuad's
//! defaults): recovers quads in every input, judges each component, writes the accepted ones as
//! normalised OBJ files and one `DIR/manifest.tsv` row per component. An input that cannot be
//! read or recovered gets one row with its error and the batch goes on (exit 1 at the end).

use super::args::{self, MAX_MESH_FACES};
use super::input::{read_repaired, RepairArgs};
use super::{print_json, UserError};
use squadgen::io::{write_atomically, write_mesh_path, MeshAttributes};
use squadgen::recover::curate::{judge, CurateOptions, Deduplicator, Reason};
use squadgen::recover::{recover, RecoverOptions};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `squadgen curate`.
#[derive(clap::Args, Debug)]
pub struct CurateArgs {
    /// Input meshes (.obj, .ply, .stl, .off, .gltf, .glb).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output folder for accepted components and manifest.tsv.
    #[arg(short, long)]
    output: PathBuf,
    /// Fewest faces per component (LoopQuad -m; 1 to 2^32-1).
    #[arg(long, default_value_t = CurateOptions::default().min_faces, value_parser = args::count(1, MAX_MESH_FACES))]
    min_faces: usize,
    /// Lowest loop simplicity S_l (LoopQuad -q; in [0, 1]; the paper's dataset used 0.618).
    #[arg(long, default_value_t = CurateOptions::default().min_loop_simplicity, value_parser = args::UNIT)]
    min_loop_simplicity: f64,
    #[command(flatten)]
    repair: RepairArgs,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    json: bool,
}

/// One manifest row.
#[derive(serde::Serialize)]
struct Row {
    source: String,
    component: usize,
    accepted: bool,
    reason: &'static str,
    faces: usize,
    charts: Option<usize>,
    s_l: Option<f64>,
    /// The error of an input that gave no components (`unreadable`); else empty.
    detail: String,
}

/// `reason` of an input that could not be read, repaired or recovered.
const UNREADABLE: &str = "unreadable";

/// One row for an input that contributed no component: component 0, no faces, and the error.
fn input_row(source: &str, reason: &'static str, detail: &str) -> Row {
    // The manifest is one line per row, tab-separated: the message may hold neither.
    let detail = detail.replace(['\t', '\n', '\r'], " ");
    Row {
        source: source.to_owned(),
        component: 0,
        accepted: false,
        reason,
        faces: 0,
        charts: None,
        s_l: None,
        detail,
    }
}

/// The JSON shape of `curate --json`.
#[derive(serde::Serialize)]
struct CurateJson {
    inputs: usize,
    /// Inputs that could not be read, repaired or recovered (one `unreadable` row each).
    failed: usize,
    components: usize,
    accepted: usize,
    manifest: String,
    rows: Vec<Row>,
}

/// Runs `curate`.
pub fn run(args: &CurateArgs) -> Result<ExitCode, UserError> {
    let opts = CurateOptions {
        min_faces: args.min_faces,
        min_loop_simplicity: args.min_loop_simplicity,
        ..CurateOptions::default()
    };
    std::fs::create_dir_all(&args.output)
        .map_err(|e| UserError(format!("{}: {e}", args.output.display())))?;
    let mut dedup = Deduplicator::default();
    let mut rows = Vec::new();
    let mut failed = 0;
    for input in &args.inputs {
        let source = input.display().to_string();
        let recovered = read_repaired(input, &args.repair).and_then(|surface| {
            recover(&surface.mesh, &RecoverOptions::default())
                .map_err(|e| UserError(format!("{source}: {e}")))
        });
        let r = match recovered {
            Ok(r) => r,
            Err(UserError(message)) => {
                eprintln!("squadgen: {message}");
                rows.push(input_row(&source, UNREADABLE, &message));
                failed += 1;
                continue;
            }
        };

        let stem = input
            .file_stem()
            .map_or_else(|| "mesh".to_owned(), |s| s.to_string_lossy().into_owned());
        for (i, comp) in r.components.iter().enumerate() {
            let mut v = judge(comp, &opts);
            dedup.check(&mut v);
            if v.accepted() {
                if let Some(m) = &v.normalized {
                    let path = args.output.join(format!("{stem}_{i:04}.obj"));
                    write_mesh_path(&path, m, &MeshAttributes::default())?;
                }
            }
            rows.push(Row {
                source: source.clone(),
                component: i,
                accepted: v.accepted(),
                reason: v.reason.as_str(),
                faces: v.faces,
                charts: v.charts,
                s_l: v.s_l,
                detail: String::new(),
            });
        }
        // Submeshes preprocessing discarded are numbered after the kept ones.
        for (k, d) in r.preprocess.dropped.iter().enumerate() {
            rows.push(Row {
                source: source.clone(),
                component: r.components.len() + k,
                accepted: false,
                reason: Reason::NonManifold.as_str(),
                faces: d.faces,
                charts: None,
                s_l: None,
                detail: String::new(),
            });
        }
    }
    let mut tsv = String::from("source\tcomponent\taccepted\treason\tfaces\tcharts\ts_l\tdetail\n");
    for r in &rows {
        let charts = r.charts.map_or(String::new(), |c| c.to_string());
        let s_l = r.s_l.map_or(String::new(), |s| format!("{s:.6}"));
        let _ = writeln!(
            tsv,
            "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}",
            r.source, r.component, r.accepted, r.reason, r.faces, charts, s_l, r.detail
        );
    }
    let manifest = args.output.join("manifest.tsv");
    write_atomically(&manifest, tsv.as_bytes())
        .map_err(|e| UserError(format!("{}: {e}", manifest.display())))?;
    let accepted = rows.iter().filter(|r| r.accepted).count();
    if args.json {
        print_json(&CurateJson {
            inputs: args.inputs.len(),
            failed,
            components: rows.len(),
            accepted,
            manifest: manifest.display().to_string(),
            rows,
        })?;
    } else {
        println!(
            "{} inputs ({failed} unreadable), {} components, {} accepted -> {}",
            args.inputs.len(),
            rows.len(),
            accepted,
            manifest.display()
        );
    }
    Ok(if failed > 0 { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
