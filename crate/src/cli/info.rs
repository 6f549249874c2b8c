//! `squadgen info MESH [--json]`: counts and topology of a mesh as read (no repair).

use super::{print_json, UserError};
use squadgen::io::read_mesh_path;
use squadgen::mesh::{summarize, MeshInfo, MeshSummary};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `squadgen info`.
#[derive(clap::Args, Debug)]
pub struct InfoArgs {
    /// Mesh file (.obj, .ply, .stl, .off, .gltf, .glb).
    mesh: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `info`. A mesh without a surface is still described (that is what `info` is for), with
/// the reason the other commands refuse it.
pub fn run(args: &InfoArgs) -> Result<ExitCode, UserError> {
    let mesh = read_mesh_path(&args.mesh)?;
    if mesh.num_faces() == 0 {
        let e = squadgen::mesh::MeshError::Empty { vertices: mesh.num_vertices(), faces: 0 };
        return Err(UserError(format!("{}: {e}", args.mesh.display())));
    }
    let s = summarize(&mesh);
    let file = args.mesh.display().to_string();
    if args.json {
        print_json(&MeshInfo::new(&file, &s))?;
    } else {
        print_text(&file, &s);
    }
    Ok(ExitCode::SUCCESS)
}

fn print_text(file: &str, s: &MeshSummary) {
    println!("{file}");
    println!("  vertices            {} ({} unreferenced)", s.vertices, s.unreferenced_vertices);
    println!(
        "  faces               {} ({} triangles, {} quads, {} polygons)",
        s.faces, s.triangles, s.quads, s.polygons
    );
    println!(
        "  edges               {} ({} boundary, {} non-manifold)",
        s.edges, s.boundary_edges, s.non_manifold_edges
    );
    println!("  boundary loops      {}", s.boundary_loops);
    println!("  components          {}", s.components);
    let genus = match MeshInfo::new(file, s).genus {
        serde_json::Value::Array(per) => {
            let per: Vec<String> = per
                .iter()
                .map(|g| if g.is_null() { "undefined".into() } else { g.to_string() })
                .collect();
            format!("per component {}", per.join(", "))
        }
        serde_json::Value::Null => "undefined (not an orientable manifold surface)".to_owned(),
        g => g.to_string(),
    };
    println!("  genus               {genus}");
    if let Some([lo, hi]) = s.bbox {
        println!("  bbox min            {:.6} {:.6} {:.6}", lo[0], lo[1], lo[2]);
        println!("  bbox max            {:.6} {:.6} {:.6}", hi[0], hi[1], hi[2]);
    }
    if let Some(why) = &s.degenerate {
        println!("  degenerate          {why}");
    }
}
