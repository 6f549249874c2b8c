//! Ring-based edge lengths (paper section 5.1, "Edge length assignment"): every edge gets the
//! average length of the edge ring it belongs to (the face-opposite edges reached through quads,
//! across chart boundaries). Under this metric every chart is a rectangular grid, so the
//! midpoints of all edge loops crossing a chart in one direction line up and each subchart stays
//! a quadrilateral patch.

use crate::mesh::{EdgeId, HalfEdgeMesh};
use glam::DVec3;

/// Per edge, the average length of its edge ring.
#[derive(Clone, Debug, PartialEq)]
pub struct RingLengths {
    /// Indexed by [`EdgeId`].
    pub per_edge: Vec<f64>,
    /// Per edge, the index of its ring (rings numbered in order of their lowest edge).
    pub ring_of: Vec<u32>,
}

impl RingLengths {
    /// Computes ring averages; non-quad faces end a ring (they have no face-opposite edge).
    pub fn compute(mesh: &HalfEdgeMesh, positions: &[DVec3]) -> Self {
        let ne = mesh.num_edges();
        let mut ring_of = vec![u32::MAX; ne];
        let mut per_edge = vec![0.0; ne];
        let mut members: Vec<EdgeId> = Vec::new();
        let mut stack: Vec<EdgeId> = Vec::new();
        let mut rings = 0u32;
        for e in mesh.edges() {
            if ring_of[e.idx()] != u32::MAX {
                continue;
            }
            members.clear();
            ring_of[e.idx()] = rings;
            stack.push(e);
            while let Some(x) = stack.pop() {
                members.push(x);
                let h = mesh.edge_halfedge(x);
                for side in [h, mesh.twin(h)] {
                    if let Some(o) = mesh.face_opposite(side) {
                        let y = mesh.edge(o);
                        if ring_of[y.idx()] == u32::MAX {
                            ring_of[y.idx()] = rings;
                            stack.push(y);
                        }
                    }
                }
            }
            let total: f64 = members
                .iter()
                .map(|&x| {
                    let [a, b] = mesh.edge_vertices(x);
                    positions[a.idx()].distance(positions[b.idx()])
                })
                .sum();
            let avg = total / members.len() as f64;
            for &x in &members {
                per_edge[x.idx()] = avg;
            }
            rings += 1;
        }
        Self { per_edge, ring_of }
    }

    /// The ring-averaged length of edge `e`.
    pub fn length(&self, e: EdgeId) -> f64 {
        self.per_edge[e.idx()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    #[test]
    fn rings_of_a_distorted_grid_average_their_edges() {
        // A 3 × 2 unit grid whose corner vertex (3, 2) is lifted to (3, 3): the vertical edge it
        // ends becomes 2 long (its ring, row 1's vertical edges, averages 5/4) and the top edge
        // of column 2 becomes √2 long (its ring, column 2's horizontal edges, averages (2+√2)/3).
        let mut m = shapes::grid(3, 2);
        for p in m.positions.iter_mut() {
            if p.x > 2.5 && p.y > 1.5 {
                p.y = 3.0;
            }
        }
        let he = HalfEdgeMesh::new(&m).unwrap();
        let r = RingLengths::compute(&he, &m.positions);
        for e in he.edges() {
            let [a, b] = he.edge_vertices(e);
            let (pa, pb) = (m.positions[a.idx()], m.positions[b.idx()]);
            let vertical = (pa.x - pb.x).abs() < 1e-12;
            let want = if vertical {
                if pa.y.min(pb.y) > 0.5 {
                    1.25
                } else {
                    1.0
                }
            } else if pa.x.min(pb.x) > 1.5 {
                (2.0 + 2f64.sqrt()) / 3.0
            } else {
                1.0
            };
            assert!(
                (r.length(e) - want).abs() < 1e-12,
                "edge {pa} {pb}: {} want {want}",
                r.length(e)
            );
        }
        // 3 columns of horizontal edges + 2 rows of vertical edges = 5 rings.
        assert_eq!(*r.ring_of.iter().max().unwrap(), 4);
    }
}
