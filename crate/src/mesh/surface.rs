//! The surface a command processes (ahead of every stage that needs a manifold mesh: metrics,
//! CDF, recovery): the mesh as read when validation finds nothing, otherwise the mesh that
//! [`Validation::repair`] makes of it, with one line per kind of repair for the command's report
//! (`repairs` in every JSON report, a line each on stderr, a notice in the page). The CLI's
//! `--strict` skips this step, so a defect fails where it did before, with the same typed error.

use super::{MeshError, PolyMesh, Validation};

/// A mesh ready for processing and what was changed to make it so.
#[derive(Clone, Debug)]
pub struct RepairedSurface {
    /// The mesh to process: the input itself when nothing needed repair.
    pub mesh: PolyMesh,
    /// One line per kind of repair (`"repaired: 8 non-manifold edges (more than 2 faces) (first:
    /// 3-9)"`); empty when the input was processed as read.
    pub repairs: Vec<String>,
}

/// A stage's report with the repairs made to its input: `repairs` beside the report's own keys
/// (what `--json` prints and the browser module returns).
#[derive(Debug, serde::Serialize)]
pub struct ReportWithRepairs<'a, T> {
    /// The stage's own report.
    #[serde(flatten)]
    pub report: &'a T,
    /// [`RepairedSurface::repairs`].
    pub repairs: &'a [String],
}

/// `mesh` repaired for processing: non-finite vertices, bad, degenerate, zero-area and
/// duplicate faces dropped, exact duplicate vertices welded, the third and later faces on an
/// edge dropped, pinched vertices split, faces oriented consistently. A component that no
/// orientation makes consistent (a Möbius strip) is an error, since no repair fixes it.
/// Takes the mesh, so that a clean one is processed as read without a copy.
pub fn repaired_surface(mesh: PolyMesh) -> Result<RepairedSurface, MeshError> {
    let checked = Validation::repair().check(&mesh)?;
    let report = &checked.report;
    if report.non_orientable_components > 0 {
        return Err(MeshError::NotOrientable { components: report.non_orientable_components });
    }
    if report.is_clean() {
        return Ok(RepairedSurface { mesh, repairs: Vec::new() });
    }
    let repairs = report.problems().into_iter().map(|p| format!("repaired: {p}")).collect();
    Ok(RepairedSurface { mesh: checked.mesh, repairs })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    #[test]
    fn a_clean_mesh_is_processed_as_read() {
        let cube = shapes::cube(2);
        let r = repaired_surface(cube.clone()).unwrap();
        assert!(r.repairs.is_empty());
        assert_eq!(r.mesh, cube);
    }

    #[test]
    fn a_flipped_face_and_a_fin_are_repaired_and_reported() {
        let broken = shapes::with_fin_and_flipped_face(&shapes::cube(1));
        let r = repaired_surface(broken).unwrap();
        let text = r.repairs.join("\n");
        assert!(text.contains("non-manifold edges"), "{text}");
        assert!(text.contains("inconsistent orientation"), "{text}");
        assert_eq!(r.mesh.num_faces(), 6, "the fin dropped, the cube kept");
        crate::mesh::HalfEdgeMesh::new(&r.mesh).expect("manifold after repair");
    }

    #[test]
    fn a_moebius_strip_is_an_error_not_a_repair() {
        let strip = shapes::moebius_strip(8);
        match repaired_surface(strip) {
            Err(MeshError::NotOrientable { components: 1 }) => {}
            other => panic!("expected NotOrientable, got {other:?}"),
        }
    }
}
