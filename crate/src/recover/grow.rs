//! Direction-aligned loop growing (paper section 7.1): seeds are taken in rectangularity order;
//! from each seed a priority queue grows merged quads across their sides, preferring the
//! candidate whose sides continue the current quad's face-opposite sides most straightly (the
//! misalignment score, figure "loopmerge" (a)), so merges follow face loops instead of scattering.

use super::candidates::{order_key, quad_sides, quad_vertices, Candidates, Pairing};
use super::geometry::angle_deg;
use crate::mesh::{EdgeId, HalfedgeId};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A candidate merge reached from a merged quad: (misalignment as an [`order_key`], the edge's
/// place among the seeds, the edge). The place orders like (rectangularity, edge), so the heap
/// pops in the order of (misalignment, rectangularity, edge) and compares integers only.
type Step = Reverse<(u64, u32, u32)>;

/// Misalignment (degrees) of merging across `side` (a side of the quad `current`) into the quad
/// of edge `cand`: at both ends of the side, the angle between the current quad's side that ends
/// there, continued outward, and the candidate's side that starts there.
pub(crate) fn misalignment(c: &Candidates, current: EdgeId, side: HalfedgeId, cand: EdgeId) -> f64 {
    misalignment_from(c, &quad_vertices(c.he, c.he.edge_halfedge(current)), side, cand)
}

/// [`misalignment`] with the current quad given by its vertices `q` ([`quad_vertices`]).
fn misalignment_from(c: &Candidates, q: &[u32; 4], side: HalfedgeId, cand: EdgeId) -> f64 {
    let (x, y) = (c.he.tail(side).0, c.he.head(side).0);
    let (Some(ix), Some(jy)) = (q.iter().position(|&v| v == x), q.iter().position(|&v| v == y))
    else {
        return f64::INFINITY;
    };
    let (qx, qy) = (other(q, ix, y), other(q, jy, x));
    continued(c, [x, y], [qx, qy], cand)
}

/// [`misalignment`] across side `i` of the current quad `q`, the quad of a mergeable edge: its
/// corners differ (it is strictly convex), so side `i` ([`quad_sides`] order) runs from `q[i]`
/// to `q[i + 1]` and the sides ending there start at `q[i - 1]` and `q[i + 2]`.
fn misalignment_at(c: &Candidates, q: &[u32; 4], i: usize, cand: EdgeId) -> f64 {
    debug_assert!((0..4).all(|k| !q[..k].contains(&q[k])), "quad corners differ");
    continued(c, [q[i], q[(i + 1) % 4]], [q[(i + 3) % 4], q[(i + 2) % 4]], cand)
}

/// The misalignment score at the ends `[x, y]` of a side, where the current quad's sides come
/// from `[qx, qy]`, into the quad of `cand`.
fn continued(c: &Candidates, [x, y]: [u32; 2], [qx, qy]: [u32; 2], cand: EdgeId) -> f64 {
    let p = |v: u32| c.positions[v as usize];
    let n = quad_vertices(c.he, c.he.edge_halfedge(cand));
    let (Some(iy), Some(ny)) = (n.iter().position(|&v| v == x), n.iter().position(|&v| v == y))
    else {
        return f64::INFINITY;
    };
    let (cx, cy) = (other(&n, iy, y), other(&n, ny, x));
    angle_deg(p(x) - p(qx), p(cx) - p(x)) + angle_deg(p(y) - p(qy), p(cy) - p(y))
}

/// In a quad, the neighbour of corner `i` other than `not`.
fn other(quad: &[u32; 4], i: usize, not: u32) -> u32 {
    let (a, b) = (quad[(i + 3) % 4], quad[(i + 1) % 4]);
    if a == not {
        b
    } else {
        a
    }
}

/// Grows merges over the whole component; `max_misalignment` (degrees, summed over both ends)
/// bounds how far a grown merge may turn away from the loop it continues.
///
/// Only merges whose two triangles are free are queued, and a merge that pops with both free is
/// made at once. So while an edge's triangles are free, every entry queued for it is still in
/// the heap (and none from an earlier seed exists: that heap ran empty), and an entry no better
/// than one already queued for the same edge can never be the one that merges it: it is not
/// queued at all, with the result of queueing everything.
pub(crate) fn grow_loops(c: &Candidates, pairing: &mut Pairing, max_misalignment: f64) {
    let he = c.he;
    let seeds = c.sorted();
    // Per edge, its place in `seeds` (u32::MAX: not mergeable).
    let mut place = vec![u32::MAX; he.num_edges()];
    for (i, e) in seeds.iter().enumerate() {
        place[e.idx()] = i as u32;
    }
    let mut heap: BinaryHeap<Step> = BinaryHeap::new();
    // Per edge, the least misalignment key queued for it (u64::MAX: none).
    let mut queued: Vec<u64> = vec![u64::MAX; he.num_edges()];
    for (i, &seed) in seeds.iter().enumerate() {
        let (a, b) = c.faces(seed);
        if !(pairing.is_free(a) && pairing.is_free(b)) {
            continue;
        }
        heap.clear();
        heap.push(Reverse((order_key(0.0), i as u32, seed.0)));
        while let Some(Reverse((_, _, edge))) = heap.pop() {
            let edge = EdgeId(edge);
            let (a, b) = c.faces(edge);
            if !(pairing.is_free(a) && pairing.is_free(b)) {
                continue;
            }
            pairing.merge(a, b);
            let q = quad_vertices(he, he.edge_halfedge(edge));
            for (i, side) in quad_sides(he, he.edge_halfedge(edge)).into_iter().enumerate() {
                let Some(g) = he.face(he.twin(side)) else { continue };
                if !c.is_triangle[g.idx()] || !pairing.is_free(g) {
                    continue;
                }
                // The triangle across the side can merge through either of its other two edges.
                for h in he.face_halfedges(g) {
                    let e = he.edge(h);
                    if e == he.edge(side) {
                        continue;
                    }
                    let rank = place[e.idx()];
                    if rank == u32::MAX {
                        continue;
                    }
                    let Some(g2) = he.face(he.twin(h)) else { continue };
                    if !pairing.is_free(g2) {
                        continue;
                    }
                    let m = misalignment_at(c, &q, i, e);
                    let key = order_key(m);
                    if m <= max_misalignment && key < queued[e.idx()] {
                        queued[e.idx()] = key;
                        heap.push(Reverse((key, rank, e.0)));
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::preprocess::{diagonal, split_components};
    use super::*;
    use crate::io::read_mesh_path;
    use crate::mesh::{shapes, PolyMesh};
    use rand::{rngs::StdRng, Rng, SeedableRng};
    use std::cmp::Ordering;

    /// A heap entry of the loop growing this module replaced.
    struct Step {
        misalignment: f64,
        rect: f64,
        edge: EdgeId,
    }
    impl PartialEq for Step {
        fn eq(&self, o: &Self) -> bool {
            self.cmp(o) == Ordering::Equal
        }
    }
    impl Eq for Step {}
    impl PartialOrd for Step {
        fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Step {
        fn cmp(&self, o: &Self) -> Ordering {
            o.misalignment
                .total_cmp(&self.misalignment)
                .then(o.rect.total_cmp(&self.rect))
                .then(o.edge.cmp(&self.edge))
        }
    }

    /// The loop growing this module replaced: every reachable merge queued, floats compared.
    fn reference_grow_loops(c: &Candidates, pairing: &mut Pairing, max_misalignment: f64) {
        let he = c.he;
        let mut heap = BinaryHeap::new();
        let mut seeds: Vec<(f64, EdgeId)> =
            he.edges().filter_map(|e| c.rect[e.idx()].map(|r| (r, e))).collect();
        seeds.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (_, seed) in seeds {
            let (a, b) = c.faces(seed);
            if !(pairing.is_free(a) && pairing.is_free(b)) {
                continue;
            }
            heap.clear();
            heap.push(Step {
                misalignment: 0.0,
                rect: c.rect[seed.idx()].unwrap_or(f64::INFINITY),
                edge: seed,
            });
            while let Some(step) = heap.pop() {
                let (a, b) = c.faces(step.edge);
                if !(pairing.is_free(a) && pairing.is_free(b)) {
                    continue;
                }
                pairing.merge(a, b);
                for side in quad_sides(he, he.edge_halfedge(step.edge)) {
                    let Some(g) = he.face(he.twin(side)) else { continue };
                    if !c.is_triangle[g.idx()] || !pairing.is_free(g) {
                        continue;
                    }
                    for h in he.face_halfedges(g) {
                        let e = he.edge(h);
                        if e == he.edge(side) {
                            continue;
                        }
                        let Some(rect) = c.rect[e.idx()] else { continue };
                        let Some(g2) = he.face(he.twin(h)) else { continue };
                        if !pairing.is_free(g2) {
                            continue;
                        }
                        let m = misalignment(c, step.edge, side, e);
                        if m <= max_misalignment {
                            heap.push(Step { misalignment: m, rect, edge: e });
                        }
                    }
                }
            }
        }
    }

    fn split(mesh: &PolyMesh, seed: u64) -> PolyMesh {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut out = PolyMesh::from_faces(mesh.positions.clone(), std::iter::empty::<[u32; 3]>());
        for f in mesh.faces() {
            match *f {
                [a, b, c, d] if rng.gen_bool(0.5) => {
                    out.push_face(&[a, b, c]) + out.push_face(&[a, c, d])
                }
                [a, b, c, d] => out.push_face(&[a, b, d]) + out.push_face(&[b, c, d]),
                _ => out.push_face(f),
            };
        }
        out
    }

    #[test]
    fn pruned_queue_grows_the_same_pairing_as_the_full_queue() {
        let shared = crate::shared_data::shared_dir().join("meshes");
        let read = |p: &str| read_mesh_path(shared.join(p)).unwrap_or_else(|e| panic!("{p}: {e}"));
        let meshes = [
            split(&shapes::torus(40, 25, 3.0, 1.0), 1),
            split(&shapes::cube(6), 2),
            split(&shapes::bent_tube(12, 30, 0.5, 2.0, 2.0), 3),
            split(&read("B_quad/fandisk_quads.obj"), 4),
            read("A_tri/goathead.obj"),
            read("C_artist/Duck.glb"),
            read("D_cad/fandisk.obj"),
        ];
        for (i, mesh) in meshes.iter().enumerate() {
            // The largest component, as preprocessing hands it on.
            let (built, _, _) = split_components(mesh, 1e-6 * diagonal(mesh));
            let comp = built
                .into_iter()
                .max_by_key(|b| b.component.mesh.num_faces())
                .expect("a component");
            let (mesh, he) = (&comp.component.mesh, comp.halfedges.expect("connectivity"));
            for (dihedral, max_mis) in [(120.0, 90.0), (60.0, 30.0), (150.0, 180.0)] {
                let c = Candidates::new(&he, &mesh.positions, dihedral, true);
                let (mut fast, mut reference) =
                    (Pairing::new(he.num_faces()), Pairing::new(he.num_faces()));
                grow_loops(&c, &mut fast, max_mis);
                reference_grow_loops(&c, &mut reference, max_mis);
                assert_eq!(
                    fast.mate, reference.mate,
                    "mesh {i}, dihedral {dihedral}, misalignment {max_mis}"
                );
                assert!(
                    fast.free_triangles(&c) < he.num_faces() / 4,
                    "mesh {i}: loop growing merged little"
                );
            }
        }
    }
}
