//! The mesh a command processes: read, then refused when it has no surface.
//!
//! Every command that computes on geometry (all but `info`) reads its meshes here, so a file whose
//! faces all have zero area, or whose vertices are all at one point, gets the same clear error
//! everywhere instead of NaN metrics or an empty result.

use super::UserError;
use squadgen::io::read_mesh_path;
use squadgen::mesh::{check_has_area, PolyMesh};
use std::path::Path;

/// Reads the mesh at `path`; a mesh without faces or without a surface is an error naming the
/// file.
pub fn read_surface(path: &Path) -> Result<PolyMesh, UserError> {
    let mesh = read_mesh_path(path)?;
    if mesh.num_faces() == 0 {
        let e = squadgen::mesh::MeshError::Empty { vertices: mesh.num_vertices(), faces: 0 };
        return Err(UserError(format!("{}: {e}", path.display())));
    }
    check_has_area(&mesh).map_err(|e| UserError(format!("{}: {e}", path.display())))?;
    Ok(mesh)
}
