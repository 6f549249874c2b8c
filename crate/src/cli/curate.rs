//! `squadgen curate INPUT... -o DIR [--json]`: dataset curation (paper section 7, LoopQuad's
//! defaults): recovers quads in every input, judges each component, writes the accepted ones as
//! normalised OBJ files and one `DIR/manifest.tsv` row per component.

use super::args::{self, MAX_MESH_FACES};
use super::input::read_surface;
use super::{print_json, UserError};
use squadgen::io::{write_mesh_path, MeshAttributes};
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
}

/// The JSON shape of `curate --json`.
#[derive(serde::Serialize)]
struct CurateJson {
    inputs: usize,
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
    for input in &args.inputs {
        let source = input.display().to_string();
        let mesh = read_surface(input)?;
        let r = recover(&mesh, &RecoverOptions::default())
            .map_err(|e| UserError(format!("{source}: {e}")))?;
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
            });
        }
    }
    let mut tsv = String::from("source\tcomponent\taccepted\treason\tfaces\tcharts\ts_l\n");
    for r in &rows {
        let charts = r.charts.map_or(String::new(), |c| c.to_string());
        let s_l = r.s_l.map_or(String::new(), |s| format!("{s:.6}"));
        let _ = writeln!(
            tsv,
            "{}\t{}\t{}\t{}\t{}\t{}\t{}",
            r.source, r.component, r.accepted, r.reason, r.faces, charts, s_l
        );
    }
    let manifest = args.output.join("manifest.tsv");
    std::fs::write(&manifest, tsv)
        .map_err(|e| UserError(format!("{}: {e}", manifest.display())))?;
    let accepted = rows.iter().filter(|r| r.accepted).count();
    if args.json {
        print_json(&CurateJson {
            inputs: args.inputs.len(),
            components: rows.len(),
            accepted,
            manifest: manifest.display().to_string(),
            rows,
        })?;
    } else {
        println!(
            "{} inputs, {} components, {} accepted -> {}",
            args.inputs.len(),
            rows.len(),
            accepted,
            manifest.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
