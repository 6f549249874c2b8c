//! `squadgen recover MESH -o OUT.obj [--json]`: loop-aware triangle-to-quad recovery (paper
//! section 7.1) of any supported mesh file; writes the merged mesh and reports what is left.

use super::{print_json, UserError};
use squadgen::io::{read_mesh_path, write_mesh_path, MeshAttributes};
use squadgen::recover::{recover, RecoverOptions};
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
}

/// The JSON shape of `recover --json`.
#[derive(serde::Serialize)]
struct RecoverJson {
    triangles_in: usize,
    quads_out: usize,
    triangles_left: usize,
    components: usize,
    components_all_quad: usize,
    /// True when no triangle is left.
    all_quad: bool,
    dropped_components: usize,
    invalid_faces: usize,
    welded_vertices: usize,
    seconds: f64,
}

/// Runs `recover`.
pub fn run(args: &RecoverArgs) -> Result<ExitCode, UserError> {
    let mesh = read_mesh_path(&args.mesh)?;
    let start = Instant::now();
    let r = recover(&mesh, &RecoverOptions::default()).map_err(|e| UserError(format!("{}: {e}", args.mesh.display())))?;
    let seconds = start.elapsed().as_secs_f64();
    if r.components.is_empty() {
        return Err(UserError(format!(
            "{}: no manifold component left to recover ({} submeshes dropped, {} invalid faces)",
            args.mesh.display(),
            r.preprocess.dropped.len(),
            r.preprocess.invalid_faces
        )));
    }
    write_mesh_path(&args.output, &r.mesh(), &MeshAttributes::default())?;
    let out = RecoverJson {
        triangles_in: r.triangles_in,
        quads_out: r.quads_out(),
        triangles_left: r.triangles_left(),
        components: r.components.len(),
        components_all_quad: r.components.iter().filter(|c| c.all_quad()).count(),
        all_quad: r.triangles_left() == 0,
        dropped_components: r.preprocess.dropped.len(),
        invalid_faces: r.preprocess.invalid_faces,
        welded_vertices: r.preprocess.welded_vertices,
        seconds,
    };
    if args.json {
        print_json(&out)?;
    } else {
        println!("{} -> {}", args.mesh.display(), args.output.display());
        println!("  triangles in        {}", out.triangles_in);
        println!("  quads out           {}", out.quads_out);
        println!("  triangles left      {}", out.triangles_left);
        println!("  components          {} ({} all-quad)", out.components, out.components_all_quad);
        for d in &r.preprocess.dropped {
            println!("  dropped submesh     {} faces: {}", d.faces, d.reason);
        }
        println!("  seconds             {:.3}", out.seconds);
    }
    Ok(ExitCode::SUCCESS)
}
