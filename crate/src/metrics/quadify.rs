//! Pure-quad conversion of quad-dominant meshes before layout analysis (section 8 metrics on
//! artist meshes), as QuadQuality's `MeshSubdivision::SplitQuad` does for a component that is
//! not pure quad: every face, quads included, is split into as many quads as it has sides,
//! through its centroid and its edge midpoints (one Catmull–Clark step without smoothing).

use crate::mesh::{HalfEdgeMesh, PolyMesh};
use glam::DVec3;

/// Splits every face of `mesh` (whose connectivity is `he`) into quads through its vertex
/// centroid and edge midpoints. Original vertices keep their indices; edge midpoints follow in
/// edge order, then face centroids in face order.
pub fn split_into_quads(mesh: &PolyMesh, he: &HalfEdgeMesh) -> PolyMesh {
    let nv = mesh.num_vertices() as u32;
    let ne = he.num_edges() as u32;
    let mut positions = Vec::with_capacity(mesh.num_vertices() + he.num_edges() + mesh.num_faces());
    positions.extend_from_slice(&mesh.positions);
    positions.extend(he.edges().map(|e| {
        let [a, b] = he.edge_vertices(e);
        (mesh.positions[a.idx()] + mesh.positions[b.idx()]) * 0.5
    }));
    let mut faces = Vec::with_capacity(mesh.num_corners());
    for f in he.faces() {
        let corners: Vec<_> = he.face_halfedges(f).collect();
        let centroid = corners.iter().map(|&h| mesh.positions[he.tail(h).idx()]).sum::<DVec3>()
            / corners.len() as f64;
        positions.push(centroid);
        let c = nv + ne + f.0;
        let k = corners.len();
        for i in 0..k {
            let (h, prev) = (corners[i], corners[(i + k - 1) % k]);
            faces.push([he.tail(h).0, nv + he.edge(h).0, c, nv + he.edge(prev).0]);
        }
    }
    PolyMesh::from_faces(positions, faces)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::polygon_vector_area;

    #[test]
    fn triangle_and_pentagon_become_quads_with_same_area() {
        let p = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(3.0, 1.5, 0.0),
            DVec3::new(1.0, 3.0, 0.0),
            DVec3::new(-1.0, 1.5, 0.0),
            DVec3::new(1.0, -2.0, 0.0),
        ];
        let m = PolyMesh::from_faces(p, [vec![0, 1, 2, 3, 4], vec![1, 0, 5]]);
        let he = HalfEdgeMesh::new(&m).unwrap();
        let q = split_into_quads(&m, &he);
        assert_eq!(q.num_faces(), 8);
        assert!(q.is_all_quad());
        let area =
            |m: &PolyMesh| m.faces().map(|f| polygon_vector_area(&m.positions, f).z).sum::<f64>();
        assert!((area(&q) - area(&m)).abs() < 1e-12);
        let qh = HalfEdgeMesh::new(&q).unwrap();
        assert_eq!(qh.euler_characteristic(), he.euler_characteristic());
    }
}
