//! Input of the CDF stage: a pure-quad manifold mesh. Strict mode rejects anything else with a
//! typed error; repair mode runs the mesh validator's repairs (welding, dropping degenerate and
//! non-manifold faces, reorienting) and splits a mesh that is not pure quad into quads
//! (QuadQuality's SplitQuad, [`crate::metrics::quadify`]), reporting what it did.

use super::CdfError;
use crate::mesh::{HalfEdgeMesh, PolyMesh, Validation};
use crate::metrics::quadify::split_into_quads;

/// A mesh ready for [`super::ChartSplit::from_quad_mesh`], with what repair changed.
#[derive(Clone, Debug)]
pub struct PreparedMesh {
    /// The pure-quad manifold mesh.
    pub mesh: PolyMesh,
    /// One line per repair made (empty in strict mode or when nothing was needed).
    pub repairs: Vec<String>,
}

/// Checks (or with `repair`, repairs) `mesh` for the CDF stage.
pub fn prepare_quad_mesh(mesh: &PolyMesh, repair: bool) -> Result<PreparedMesh, CdfError> {
    if mesh.num_faces() == 0 {
        return Err(CdfError::Empty);
    }
    if !repair {
        if let Some((f, face)) = mesh.faces().enumerate().find(|(_, f)| f.len() != 4) {
            return Err(CdfError::NotQuad { face: f as u32, degree: face.len() });
        }
        let checked = Validation::strict().check(mesh)?;
        return Ok(PreparedMesh { mesh: checked.mesh, repairs: Vec::new() });
    }
    let checked = Validation::repair().check(mesh)?;
    let mut repairs: Vec<String> =
        checked.report.problems().into_iter().map(|p| format!("repaired: {p}")).collect();
    let mut out = checked.mesh;
    let non_quads = out.faces().filter(|f| f.len() != 4).count();
    if non_quads > 0 {
        let he = HalfEdgeMesh::new(&out)?;
        let before = out.num_faces();
        out = split_into_quads(&out, &he);
        repairs.push(format!(
            "split all {before} faces into {} quads through edge midpoints and centroids ({non_quads} were not quads)",
            out.num_faces()
        ));
    }
    Ok(PreparedMesh { mesh: out, repairs })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn strict_rejects_triangles_and_repair_splits_them() {
        let m = PolyMesh::from_faces(
            vec![
                DVec3::ZERO,
                DVec3::X,
                DVec3::new(1.0, 1.0, 0.0),
                DVec3::Y,
                DVec3::new(2.0, 0.5, 0.0),
            ],
            vec![vec![0u32, 1, 2, 3], vec![1, 4, 2]],
        );
        assert_eq!(
            prepare_quad_mesh(&m, false).unwrap_err(),
            CdfError::NotQuad { face: 1, degree: 3 }
        );
        let p = prepare_quad_mesh(&m, true).unwrap();
        assert!(p.mesh.is_all_quad());
        assert_eq!(p.mesh.num_faces(), 7);
        assert_eq!(p.repairs.len(), 1, "{:?}", p.repairs);
    }
}
