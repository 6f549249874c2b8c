//! Direction-aligned loop growing (paper section 7.1): seeds are taken in rectangularity order;
//! from each seed a priority queue grows merged quads across their sides, preferring the
//! candidate whose sides continue the current quad's face-opposite sides most straightly (the
//! misalignment score, figure "loopmerge" (a)), so merges follow face loops instead of scattering.

use super::candidates::{quad_sides, quad_vertices, Candidates, Pairing};
use super::geometry::angle_deg;
use crate::mesh::{EdgeId, HalfedgeId};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A candidate merge reached from a merged quad, ordered so the heap pops the best first.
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
        // Reversed: BinaryHeap is a max-heap and the lowest misalignment must come out first.
        o.misalignment
            .total_cmp(&self.misalignment)
            .then(o.rect.total_cmp(&self.rect))
            .then(o.edge.cmp(&self.edge))
    }
}

/// Misalignment (degrees) of merging across `side` (a side of the quad `current`) into the quad
/// of edge `cand`: at both ends of the side, the angle between the current quad's side that ends
/// there, continued outward, and the candidate's side that starts there.
pub(crate) fn misalignment(c: &Candidates, current: EdgeId, side: HalfedgeId, cand: EdgeId) -> f64 {
    let he = c.he;
    let p = |v: u32| c.positions[v as usize];
    let q = quad_vertices(he, he.edge_halfedge(current));
    let n = quad_vertices(he, he.edge_halfedge(cand));
    let (x, y) = (he.tail(side).0, he.head(side).0);
    let (Some(ix), Some(iy)) = (q.iter().position(|&v| v == x), n.iter().position(|&v| v == x)) else {
        return f64::INFINITY;
    };
    let (Some(jy), Some(ny)) = (q.iter().position(|&v| v == y), n.iter().position(|&v| v == y)) else {
        return f64::INFINITY;
    };
    // In the current quad the neighbour of x other than y (and of y other than x).
    let other = |quad: &[u32; 4], i: usize, not: u32| {
        let (a, b) = (quad[(i + 3) % 4], quad[(i + 1) % 4]);
        if a == not {
            b
        } else {
            a
        }
    };
    let (qx, qy) = (other(&q, ix, y), other(&q, jy, x));
    let (cx, cy) = (other(&n, iy, y), other(&n, ny, x));
    angle_deg(p(x) - p(qx), p(cx) - p(x)) + angle_deg(p(y) - p(qy), p(cy) - p(y))
}

/// Grows merges over the whole component; `max_misalignment` (degrees, summed over both ends)
/// bounds how far a grown merge may turn away from the loop it continues.
pub(crate) fn grow_loops(c: &Candidates, pairing: &mut Pairing, max_misalignment: f64) {
    let he = c.he;
    let mut heap = BinaryHeap::new();
    for seed in c.sorted() {
        let (a, b) = c.faces(seed);
        if !(pairing.is_free(a) && pairing.is_free(b)) {
            continue;
        }
        heap.clear();
        heap.push(Step { misalignment: 0.0, rect: c.rect[seed.idx()].unwrap_or(f64::INFINITY), edge: seed });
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
                // The triangle across the side can merge through either of its other two edges.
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
