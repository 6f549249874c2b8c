//! Candidate merges and the pairing state (paper section 7.1, "Edge Sorting"): every interior
//! edge between two triangles is a candidate whose quad is scored by rectangularity; edges with
//! a dihedral angle below the threshold (120° by default) or a non-convex projected quad are
//! never merged. [`Pairing`] holds which triangle is merged with which and builds the output.

use super::geometry::{convex_rectangularity, SharpTest};
use crate::mesh::{polygon_vector_area, EdgeId, FaceId, HalfEdgeMesh, HalfedgeId, PolyMesh};
use glam::DVec3;
use rayon::prelude::*;

pub(crate) const UNMATCHED: u32 = u32::MAX;

/// The candidate table of one component: per edge its rectangularity, or `None` if the edge
/// cannot be merged.
pub(crate) struct Candidates<'a> {
    pub he: &'a HalfEdgeMesh,
    pub positions: &'a [DVec3],
    pub is_triangle: Vec<bool>,
    pub rect: Vec<Option<f64>>,
    /// Whether the fallback may merge any two adjacent triangles (at the lowest weight).
    pub fallback_any_pair: bool,
}

impl<'a> Candidates<'a> {
    /// Scores every edge of `he` whose two faces are triangles.
    pub fn new(
        he: &'a HalfEdgeMesh,
        positions: &'a [DVec3],
        min_dihedral_deg: f64,
        fallback_any_pair: bool,
    ) -> Self {
        let is_triangle: Vec<bool> = he.faces().map(|f| he.face_degree(f) == 3).collect();
        // Faces and edges are scored independently, so rayon may split them any way: the indexed
        // collects give the same tables on any thread count.
        let normals: Vec<DVec3> = (0..he.num_faces() as u32)
            .into_par_iter()
            .with_min_len(PAR_MIN_LEN)
            .map(|f| face_normal(he, positions, FaceId(f)))
            .collect();
        let sharp = SharpTest::new(min_dihedral_deg);
        let rect = (0..he.num_edges() as u32)
            .into_par_iter()
            .with_min_len(PAR_MIN_LEN)
            .map(|e| {
                let h = he.edge_halfedge(EdgeId(e));
                let (f1, f2) = (he.face(h)?, he.face(he.twin(h))?);
                if !(is_triangle[f1.idx()] && is_triangle[f2.idx()]) {
                    return None;
                }
                if sharp.is_sharp(normals[f1.idx()], normals[f2.idx()]) {
                    return None;
                }
                convex_rectangularity(quad_vertices(he, h).map(|v| positions[v as usize]))
            })
            .collect();
        Self { he, positions, is_triangle, rect, fallback_any_pair }
    }

    /// The two faces of a mergeable edge.
    pub fn faces(&self, e: EdgeId) -> (FaceId, FaceId) {
        let h = self.he.edge_halfedge(e);
        (
            self.he.face(h).expect("candidate edges are interior"),
            self.he.face(self.he.twin(h)).expect("interior"),
        )
    }

    /// Mergeable edges, best (lowest rectangularity) first, ties by edge id.
    pub fn sorted(&self) -> Vec<EdgeId> {
        let es: Vec<(u64, u32)> = self
            .rect
            .iter()
            .enumerate()
            .filter_map(|(e, r)| r.map(|r| (order_key(r), e as u32)))
            .collect();
        // Listed by edge id, so a stable sort by key alone breaks ties by edge id.
        radix_sort(es).into_iter().map(|(_, e)| EdgeId(e)).collect()
    }
}

/// Stable sort by the `u64` key, least significant 16 bits first; a digit that is the same in
/// every key is skipped (rectangularity keys share their top bits).
fn radix_sort(mut v: Vec<(u64, u32)>) -> Vec<(u64, u32)> {
    let mut buf = vec![(0u64, 0u32); v.len()];
    let mut count = vec![0usize; 1 << 16];
    for shift in (0..64).step_by(16) {
        count.iter_mut().for_each(|c| *c = 0);
        for &(k, _) in &v {
            count[(k >> shift) as usize & 0xffff] += 1;
        }
        if count.contains(&v.len()) {
            continue;
        }
        let mut at = 0;
        for c in count.iter_mut() {
            (*c, at) = (at, at + *c);
        }
        for &x in &v {
            let slot = &mut count[(x.0 >> shift) as usize & 0xffff];
            buf[*slot] = x;
            *slot += 1;
        }
        std::mem::swap(&mut v, &mut buf);
    }
    v
}

/// Fewest faces or edges per rayon task: small components stay on one thread.
const PAR_MIN_LEN: usize = 4096;

/// The vector area of face `f` ([`polygon_vector_area`], without collecting its corners for
/// faces of up to eight sides).
fn face_normal(he: &HalfEdgeMesh, positions: &[DVec3], f: FaceId) -> DVec3 {
    let n = he.face_degree(f);
    if n > 8 {
        return polygon_vector_area(
            positions,
            &he.face_vertices(f).map(|v| v.0).collect::<Vec<_>>(),
        );
    }
    let mut vs = [0u32; 8];
    for (slot, v) in vs.iter_mut().zip(he.face_vertices(f)) {
        *slot = v.0;
    }
    polygon_vector_area(positions, &vs[..n])
}

/// A key whose unsigned order is `f64::total_cmp`'s order.
pub(crate) fn order_key(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | 1 << 63
    }
}

/// The quad formed by removing the edge of `h` (from `a = tail` to `b = head`) between triangles
/// (a, b, c) and (b, a, d): `[a, d, b, c]`, oriented like the triangles.
pub(crate) fn quad_vertices(he: &HalfEdgeMesh, h: HalfedgeId) -> [u32; 4] {
    let t = he.twin(h);
    [he.tail(h).0, he.head(he.next(t)).0, he.head(h).0, he.head(he.next(h)).0]
}

/// The four sides of that quad as half-edges, in the order a→d, d→b, b→c, c→a; side `i` and side
/// `i + 2` are face-opposite.
pub(crate) fn quad_sides(he: &HalfEdgeMesh, h: HalfedgeId) -> [HalfedgeId; 4] {
    let t = he.twin(h);
    [he.next(t), he.prev(t), he.next(h), he.prev(h)]
}

/// Which triangle is merged with which.
#[derive(Clone)]
pub(crate) struct Pairing {
    /// Per face its partner triangle, or [`UNMATCHED`].
    pub mate: Vec<u32>,
}

impl Pairing {
    pub fn new(num_faces: usize) -> Self {
        Self { mate: vec![UNMATCHED; num_faces] }
    }
    pub fn is_free(&self, f: FaceId) -> bool {
        self.mate[f.idx()] == UNMATCHED
    }
    pub fn merge(&mut self, a: FaceId, b: FaceId) {
        self.mate[a.idx()] = b.0;
        self.mate[b.idx()] = a.0;
    }
    pub fn split(&mut self, a: FaceId) {
        let b = self.mate[a.idx()];
        if b != UNMATCHED {
            self.mate[b as usize] = UNMATCHED;
        }
        self.mate[a.idx()] = UNMATCHED;
    }
    /// Triangles without a partner.
    pub fn free_triangles(&self, c: &Candidates) -> usize {
        (0..self.mate.len()).filter(|&f| c.is_triangle[f] && self.mate[f] == UNMATCHED).count()
    }
    /// The polygon mesh: merged pairs become quads (at the first triangle's place), everything else
    /// stays as it was.
    pub fn to_mesh(&self, c: &Candidates) -> PolyMesh {
        let he = c.he;
        let mut out = PolyMesh::from_faces(c.positions.to_vec(), std::iter::empty::<[u32; 3]>());
        out.reserve(he.num_faces(), he.num_halfedges());
        for f in he.faces() {
            let m = self.mate[f.idx()];
            if m == UNMATCHED {
                let vs: Vec<u32> = he.face_vertices(f).map(|v| v.0).collect();
                out.push_face(&vs);
            } else if f.0 < m {
                let h = he
                    .face_halfedges(f)
                    .find(|&h| he.face(he.twin(h)) == Some(FaceId(m)))
                    .expect("partners are adjacent");
                out.push_face(&quad_vertices(he, h));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    #[test]
    fn radix_sort_is_the_stable_sort_by_key() {
        let mut rng = StdRng::seed_from_u64(3);
        for n in [0, 1, 2, 17, 1000] {
            // Few distinct keys, so ties are common; some bytes vary, some do not.
            let v: Vec<(u64, u32)> =
                (0..n).map(|i| (order_key(rng.gen_range(0..40) as f64 * 0.25), i)).collect();
            let mut want = v.clone();
            want.sort_by_key(|x| x.0);
            assert_eq!(radix_sort(v), want);
        }
    }

    #[test]
    fn order_keys_sort_like_total_cmp() {
        let xs = [f64::NEG_INFINITY, -2.5, -0.0, 0.0, 1e-300, 0.5, 90.0, 91.0, f64::INFINITY];
        for w in xs.windows(2) {
            assert!(order_key(w[0]) < order_key(w[1]), "{} < {}", w[0], w[1]);
        }
    }
}
