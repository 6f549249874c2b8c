//! Regular and irregular (singular) vertices of a quad mesh (paper section 4.1), the first step
//! of the layout analysis: separatrices start at irregular vertices and edge loops stop there.
//!
//! QuadQuality's rule: an interior vertex is regular iff it has 4 incident edges, a boundary
//! vertex iff it has 3. Boundary corners (2 edges) are therefore irregular, as in the paper's
//! definition; unreferenced vertices are neither and are not counted.

use crate::mesh::{HalfEdgeMesh, VertexId};

/// Per vertex: true for an irregular vertex (unreferenced vertices are false).
pub fn irregular_vertices(mesh: &HalfEdgeMesh) -> Vec<bool> {
    mesh.vertices().map(|v| is_irregular(mesh, v)).collect()
}

/// True when `v` is referenced and not regular (interior valence ≠ 4, boundary valence ≠ 3).
pub fn is_irregular(mesh: &HalfEdgeMesh, v: VertexId) -> bool {
    if mesh.vertex_halfedge(v).is_none() {
        return false;
    }
    let regular_valence = if mesh.is_boundary_vertex(v) { 3 } else { 4 };
    mesh.valence(v) != regular_valence
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    #[test]
    fn grid_corners_and_cube_corners_are_irregular() {
        let g = HalfEdgeMesh::new(&shapes::grid(3, 2)).unwrap();
        assert_eq!(irregular_vertices(&g).iter().filter(|&&s| s).count(), 4);
        let c = HalfEdgeMesh::new(&shapes::cube(3)).unwrap();
        assert_eq!(irregular_vertices(&c).iter().filter(|&&s| s).count(), 8);
        let t = HalfEdgeMesh::new(&shapes::torus(6, 5, 3.0, 1.0)).unwrap();
        assert!(irregular_vertices(&t).iter().all(|&s| !s));
    }
}
