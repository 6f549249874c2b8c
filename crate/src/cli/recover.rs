//! `squadgen recover MESH -o OUT.obj [--json]`: loop-aware triangle-to-quad recovery (paper
//! section 7.1) of any supported mesh file; writes the merged mesh and reports what is left.

use super::input::{read_repaired, RepairArgs};
use super::{print_json, UserError};
use squadgen::io::{write_mesh_path, MeshAttributes};
use squadgen::recover::{recover, PhaseSeconds, RecoverOptions, RecoverySummary};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `squadgen recover`.
#[derive(clap::Args, Debug)]
pub struct RecoverArgs {
    /// Triangle mesh (.obj, .ply, .stl, .off, .gltf, .glb).
    mesh: PathBuf,
    /// Output mesh (format from the extension).
    #[arg(short, long)]
    output: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    repair: RepairArgs,
}

/// The JSON shape of `recover --json`: the library's summary plus the time taken, in all and
/// per phase.
#[derive(serde::Serialize)]
struct RecoverJson {
    #[serde(flatten)]
    summary: RecoverySummary,
    repairs: Vec<String>,
    seconds: f64,
    phase_seconds: PhaseSeconds,
}

/// Runs `recover`.
pub fn run(args: &RecoverArgs) -> Result<ExitCode, UserError> {
    let surface = read_repaired(&args.mesh, &args.repair)?;
    let mesh = surface.mesh;
    let start = Instant::now();
    let r = recover(&mesh, &RecoverOptions::default())
        .map_err(|e| UserError(format!("{}: {e}", args.mesh.display())))?;
    let seconds = start.elapsed().as_secs_f64();
    r.ensure_recovered().map_err(|e| UserError(format!("{}: {e}", args.mesh.display())))?;
    write_mesh_path(&args.output, &r.mesh(), &MeshAttributes::default())?;
    let out = RecoverJson {
        summary: r.summary(),
        repairs: surface.repairs,
        seconds,
        phase_seconds: r.seconds,
    };
    if args.json {
        print_json(&out)?;
    } else {
        println!("{} -> {}", args.mesh.display(), args.output.display());
        println!("  triangles in        {}", out.summary.triangles_in);
        println!("  quads out           {}", out.summary.quads_out);
        println!("  triangles left      {}", out.summary.triangles_left);
        println!(
            "  components          {} ({} all-quad)",
            out.summary.components, out.summary.components_all_quad
        );
        for d in &r.preprocess.dropped {
            println!("  dropped submesh     {} faces: {}", d.faces, d.reason);
        }
        println!("  seconds             {:.3}", out.seconds);
    }
    Ok(ExitCode::SUCCESS)
}
