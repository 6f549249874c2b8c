//! Direction-aligned loop growing (paper section 7.1): seeds are taken in rectangularity order;
//! from each seed a priority queue grows merged quads across their sides, preferring the
//! candidate whose sides continue the current quad's face-opposite sides most straightly (the
//! misalignment score, figure "loopmerge" (a)), so merges follow face loops instead of scattering.

use super::candidates::{order_key, quad_sides, quad_vertices, Candidates, Pairing};
use super::geometry::angle_deg;
use crate::mesh::{EdgeId, HalfedgeId};
use glam::DVec3;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A candidate merge reached from a merged quad: (its [`Turns::order`] as an [`order_key`], the
/// edge's place among the seeds, the edge). The place orders like (rectangularity, edge), so the
/// heap pops in the order of (misalignment, rectangularity, edge) and compares integers only.
type Step = Reverse<(u64, u32, u32)>;

/// The two turns of a merge across a side from x to y: at x from the current quad's side
/// arriving there (`into_x`) to the candidate's side leaving there (`out_x`), and the same at y.
#[derive(Clone, Copy, Debug)]
struct Turns {
    into_x: DVec3,
    out_x: DVec3,
    into_y: DVec3,
    out_y: DVec3,
}

impl Turns {
    /// The misalignment score in degrees: the angles of both turns summed.
    fn degrees(&self) -> f64 {
        angle_deg(self.into_x, self.out_x) + angle_deg(self.into_y, self.out_y)
    }

    /// A number that orders like [`Self::degrees`], in [0, 4], with no trigonometry (the queue
    /// computes one per candidate, and the arctangents were a quarter of loop growing): each turn
    /// as a complex number `dot + i |cross|`, whose argument is its angle; their product, whose
    /// argument is the angle sum; that argument mapped monotonically to [0, 4], one per right
    /// angle (the "diamond angle").
    fn order(&self) -> f64 {
        let (x1, y1) = complex_turn(self.into_x, self.out_x);
        let (x2, y2) = complex_turn(self.into_y, self.out_y);
        if y1 == 0.0 && y2 == 0.0 && x1 < 0.0 && x2 < 0.0 {
            // Two half turns: the product is real and positive, but the sum is a full turn.
            return 4.0;
        }
        diamond_angle(x1 * x2 - y1 * y2, y1 * x2 + x1 * y2)
    }
}

/// The turn from `a` to `b` as a complex number whose argument is the angle between them,
/// in [0°, 180°]; a half turn where either is degenerate, as [`angle_deg`] gives 180° there.
fn complex_turn(a: DVec3, b: DVec3) -> (f64, f64) {
    let (sin, cos) = (a.cross(b).length(), a.dot(b));
    if !(sin.is_finite() && cos.is_finite()) || (sin == 0.0 && cos == 0.0) {
        return (-1.0, 0.0);
    }
    (cos, sin)
}

/// The argument of `x + i y`, taken in [0, 2π), mapped monotonically to [0, 4): 1 per right angle,
/// exactly 1, 2, 3 on the axes. The origin gives 2 (a half turn).
fn diamond_angle(x: f64, y: f64) -> f64 {
    let r = x.abs() + y.abs();
    if r == 0.0 || !r.is_finite() {
        return 2.0;
    }
    if y >= 0.0 {
        1.0 - x / r
    } else {
        3.0 + x / r
    }
}

/// The [`Turns::order`] of a misalignment of `deg` degrees (4 from a full turn on): the
/// queue's limit.
fn order_of_degrees(deg: f64) -> f64 {
    if deg.is_nan() || deg < 0.0 {
        return -1.0;
    }
    if deg >= 360.0 {
        return 4.0;
    }
    if deg % 90.0 == 0.0 {
        return deg / 90.0;
    }
    let r = deg.to_radians();
    diamond_angle(r.cos(), r.sin())
}

/// Misalignment (degrees) of merging across `side` (a side of the quad `current`) into the quad
/// of edge `cand`: at both ends of the side, the angle between the current quad's side that ends
/// there, continued outward, and the candidate's side that starts there.
pub(crate) fn misalignment(c: &Candidates, current: EdgeId, side: HalfedgeId, cand: EdgeId) -> f64 {
    turns(c, current, side, cand).map_or(f64::INFINITY, |t| t.degrees())
}

/// The [`Turns`] of [`misalignment`], or `None` if `side` is not a side of both quads.
fn turns(c: &Candidates, current: EdgeId, side: HalfedgeId, cand: EdgeId) -> Option<Turns> {
    let p = |v: u32| c.positions[v as usize];
    let q = quad_vertices(c.he, c.he.edge_halfedge(current));
    let n = quad_vertices(c.he, c.he.edge_halfedge(cand));
    let (x, y) = (c.he.tail(side).0, c.he.head(side).0);
    let at = |quad: &[u32; 4], v: u32| quad.iter().position(|&u| u == v);
    let (qx, qy) = (other(&q, at(&q, x)?, y), other(&q, at(&q, y)?, x));
    let (cx, cy) = (other(&n, at(&n, x)?, y), other(&n, at(&n, y)?, x));
    Some(Turns {
        into_x: p(x) - p(qx),
        out_x: p(cx) - p(x),
        into_y: p(y) - p(qy),
        out_y: p(cy) - p(y),
    })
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
    let seeds = c.sorted();
    let mut front = Front::new(c, &seeds, max_misalignment);
    // Once fewer than two triangles are free nothing can merge, so what is left queued is moot.
    let mut free = pairing.free_triangles(c);
    for (i, &seed) in seeds.iter().enumerate() {
        if free < 2 {
            return;
        }
        let (a, b) = c.faces(seed);
        if !(pairing.is_free(a) && pairing.is_free(b)) {
            continue;
        }
        front.heap.clear();
        front.heap.push(Reverse((order_key(0.0), i as u32, seed.0)));
        while let Some(Reverse((_, _, edge))) = front.heap.pop() {
            let edge = EdgeId(edge);
            let (a, b) = c.faces(edge);
            if !(pairing.is_free(a) && pairing.is_free(b)) {
                continue;
            }
            pairing.merge(a, b);
            free -= 2;
            if free < 2 {
                return;
            }
            front.queue_around(c, pairing, edge);
        }
    }
}

/// The merges queued while growing from one seed.
struct Front {
    /// Per edge, its place among the seeds (u32::MAX: not mergeable).
    place: Vec<u32>,
    /// Per edge, the least key queued for it (u64::MAX: none).
    queued: Vec<u64>,
    heap: BinaryHeap<Step>,
    /// The [`Turns::order`] of the largest misalignment grown.
    limit: f64,
}

impl Front {
    fn new(c: &Candidates, seeds: &[EdgeId], max_misalignment: f64) -> Self {
        let mut place = vec![u32::MAX; c.he.num_edges()];
        for (i, e) in seeds.iter().enumerate() {
            place[e.idx()] = i as u32;
        }
        Self {
            place,
            queued: vec![u64::MAX; c.he.num_edges()],
            heap: BinaryHeap::new(),
            limit: order_of_degrees(max_misalignment),
        }
    }

    /// Queues the merges of free triangles across the sides of the quad just merged at `edge`.
    fn queue_around(&mut self, c: &Candidates, pairing: &Pairing, edge: EdgeId) {
        let he = c.he;
        let h = he.edge_halfedge(edge);
        let q = quad_vertices(he, h);
        let at = q.map(|v| c.positions[v as usize]);
        for (i, side) in quad_sides(he, h).into_iter().enumerate() {
            // Side i runs from x = q[i] to y = q[i + 1]; the quad's sides arriving there start at
            // q[i - 1] and q[i + 2] (the corners differ: a mergeable quad is convex).
            let t = he.twin(side);
            let Some(g) = he.face(t) else { continue };
            if !c.is_triangle[g.idx()] || !pairing.is_free(g) {
                continue;
            }
            let (px, py) = (at[i], at[(i + 1) % 4]);
            let (into_x, into_y) = (px - at[(i + 3) % 4], py - at[(i + 2) % 4]);
            // The triangle across is (y, x, z), `t` running y → x. It can merge through x → z or
            // z → y with the triangle across that edge, whose far corner is w; the candidate
            // quad's sides then leave x towards w and y towards z, or x towards z and y towards w.
            let (to_z, from_z) = (he.next(t), he.prev(t));
            let z = c.positions[he.head(to_z).idx()];
            for (hc, through_xz) in [(to_z, true), (from_z, false)] {
                let e = he.edge(hc);
                let rank = self.place[e.idx()];
                if rank == u32::MAX {
                    continue;
                }
                let across = he.twin(hc);
                let Some(g2) = he.face(across) else { continue };
                if !pairing.is_free(g2) {
                    continue;
                }
                let w = c.positions[he.head(he.next(across)).idx()];
                let (cx, cy) = if through_xz { (w, z) } else { (z, w) };
                let m = Turns { into_x, out_x: cx - px, into_y, out_y: cy - py }.order();
                let key = order_key(m);
                if m <= self.limit && key < self.queued[e.idx()] {
                    self.queued[e.idx()] = key;
                    self.heap.push(Reverse((key, rank, e.0)));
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

    /// The loop growing this module replaced: every reachable merge queued, floats compared, and
    /// the turns found from the two quads' vertices.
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
                        let Some(turns) = turns(c, step.edge, side, e) else { continue };
                        let m = turns.order();
                        if m <= order_of_degrees(max_misalignment) {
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
    fn the_turn_order_orders_like_the_degrees() {
        let mut rng = StdRng::seed_from_u64(7);
        let v = |rng: &mut StdRng| {
            let d = DVec3::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            );
            // Now and then exactly straight on or exactly back, and now and then degenerate.
            match rng.gen_range(0..20) {
                0 => DVec3::ZERO,
                _ => d * 10f64.powf(rng.gen_range(-4.0..4.0)),
            }
        };
        let mut all: Vec<Turns> = Vec::new();
        for _ in 0..4000 {
            let (a, b) = (v(&mut rng), v(&mut rng));
            let (out_x, out_y) = match rng.gen_range(0..6) {
                0 => (a, b),
                1 => (-a * 2.0, b),
                _ => (v(&mut rng), v(&mut rng)),
            };
            all.push(Turns { into_x: a, out_x, into_y: b, out_y });
        }
        // Two half turns, one half turn, no turn: the axes of the order.
        let (x, y) = (DVec3::X, DVec3::Y);
        all.push(Turns { into_x: x, out_x: -x, into_y: y, out_y: -y });
        all.push(Turns { into_x: x, out_x: -x, into_y: y, out_y: y });
        all.push(Turns { into_x: x, out_x: x, into_y: y, out_y: y });
        for t in &all {
            let (d, o) = (t.degrees(), t.order());
            assert!((0.0..=4.0).contains(&o), "{t:?}: {o}");
            // The order at the degrees' own limit is the limit.
            assert!((order_of_degrees(d) - o).abs() < 1e-9, "{t:?}: {d}° orders as {o}");
        }
        for w in all.windows(2) {
            let (d0, d1) = (w[0].degrees(), w[1].degrees());
            if (d0 - d1).abs() > 1e-9 {
                assert_eq!(w[0].order() < w[1].order(), d0 < d1, "{:?} {:?}", w[0], w[1]);
            }
        }
        assert_eq!(order_of_degrees(90.0), 1.0);
        assert_eq!(order_of_degrees(180.0), 2.0);
        assert_eq!(order_of_degrees(400.0), 4.0);
        assert!(order_of_degrees(-1.0) < 0.0);
        let mut last = -1.0;
        for i in 0..=3600 {
            let o = order_of_degrees(i as f64 * 0.1);
            assert!(o > last, "{}°", i as f64 * 0.1);
            last = o;
        }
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
