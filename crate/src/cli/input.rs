//! The mesh a command processes: read, then refused when it has no surface, then (for the
//! commands that need a manifold surface) repaired unless `--strict`.
//!
//! Every command that computes on geometry (all but `info`) reads its meshes here, so a file whose
//! faces all have zero area, or whose vertices are all at one point, gets the same clear error
//! everywhere instead of NaN metrics or an empty result, and a repairable defect is repaired and
//! reported the same way everywhere (`squadgen::mesh::repaired_surface`).

use super::UserError;
use squadgen::io::read_mesh_path;
use squadgen::mesh::{
    check_has_area, repaired_surface, MeshError, PolyMesh, RepairedSurface, Validation,
    ValidationReport,
};
use std::path::Path;

/// `--strict`, shared by the commands that repair their input by default.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct RepairArgs {
    /// Refuse a mesh with defects (non-manifold edges or vertices, flipped faces, duplicates,
    /// degenerate faces) instead of repairing it and reporting the repairs.
    #[arg(long)]
    pub strict: bool,
}

/// Reads the mesh at `path` and repairs it for processing (unless `--strict`); prints one
/// `squadgen: FILE: repaired: ...` line per kind of repair on stderr.
pub fn read_repaired(path: &Path, repair: &RepairArgs) -> Result<RepairedSurface, UserError> {
    let mesh = read_surface(path)?;
    let located = |e: MeshError| UserError(format!("{}: {e}", path.display()));
    if repair.strict {
        // A Möbius strip is refused as not orientable, not with the stage's "inconsistently
        // oriented" edge that a flipped face also gets: the first has no repair, the second has.
        let report = Validation::repair().check(&mesh).map(|checked| checked.report);
        if let Ok(ValidationReport { non_orientable_components: components @ 1.., .. }) = report {
            return Err(located(MeshError::NotOrientable { components }));
        }
        return Ok(RepairedSurface { mesh, repairs: Vec::new() });
    }
    let surface = repaired_surface(mesh).map_err(located)?;
    for line in &surface.repairs {
        eprintln!("squadgen: {}: {line}", path.display());
    }
    Ok(surface)
}

/// Reads the mesh at `path`; a mesh without faces or without a surface is an error naming the
/// file.
pub fn read_surface(path: &Path) -> Result<PolyMesh, UserError> {
    let mesh = read_mesh_path(path)?;
    if mesh.num_faces() == 0 {
        let e = MeshError::Empty { vertices: mesh.num_vertices(), faces: 0 };
        return Err(UserError(format!("{}: {e}", path.display())));
    }
    check_has_area(&mesh).map_err(|e| UserError(format!("{}: {e}", path.display())))?;
    Ok(mesh)
}
