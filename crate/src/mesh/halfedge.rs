//! Half-edge connectivity over a [`PolyMesh`].
//!
//! Every undirected edge `e` owns the half-edges `2e` and `2e + 1`, so `twin` is an xor and the
//! edge of a half-edge a shift. Boundaries get explicit half-edges without a face, linked into
//! loops, so one-ring walks and boundary traversals need no special cases. Construction rejects
//! what a half-edge structure cannot hold (edges with more than two faces, inconsistently
//! oriented neighbours, vertices whose faces form more than one fan); [`super::validate`]
//! repairs those first. The face-opposite and vertex-opposite relations are the paper's
//! section 4.1 vocabulary for loops.

use super::PolyMesh;
use thiserror::Error;

macro_rules! element_id {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
        pub struct $name(pub u32);
        impl $name {
            /// The index as `usize`, for indexing per-element arrays.
            #[inline]
            pub fn idx(self) -> usize {
                self.0 as usize
            }
        }
    };
}

element_id!(/// A vertex of a [`HalfEdgeMesh`].
    VertexId);
element_id!(/// A directed half-edge of a [`HalfEdgeMesh`].
    HalfedgeId);
element_id!(/// An undirected edge of a [`HalfEdgeMesh`] (half-edges `2e`, `2e + 1`).
    EdgeId);
element_id!(/// A face of a [`HalfEdgeMesh`], numbered as in the source [`PolyMesh`].
    FaceId);

use super::NONE;

/// Why a face list cannot be turned into half-edge connectivity.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum TopologyError {
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {vertex}, but the mesh has {num_vertices} vertices")]
    IndexOutOfRange { face: u32, vertex: u32, num_vertices: usize },
    /// A face has fewer than three corners or visits a vertex twice.
    #[error("face {face} is degenerate (fewer than 3 distinct corners or a repeated vertex)")]
    DegenerateFace { face: u32 },
    /// More than two faces share an edge.
    #[error("edge ({a}, {b}) is shared by more than two faces (non-manifold)")]
    NonManifoldEdge { a: u32, b: u32 },
    /// Two faces traverse their shared edge in the same direction.
    #[error("faces on edge ({a}, {b}) are inconsistently oriented")]
    InconsistentOrientation { a: u32, b: u32 },
    /// The faces around a vertex form more than one fan.
    #[error("vertex {vertex} is non-manifold (its faces form more than one fan)")]
    NonManifoldVertex { vertex: u32 },
}

/// Half-edge connectivity of a manifold polygon mesh (with or without boundary).
#[derive(Clone, Debug)]
pub struct HalfEdgeMesh {
    next: Vec<u32>,
    prev: Vec<u32>,
    tail: Vec<u32>,
    face: Vec<u32>,
    vertex_out: Vec<u32>,
    face_he: Vec<u32>,
    face_len: Vec<u32>,
}

impl HalfEdgeMesh {
    /// Builds connectivity for the faces of `mesh`.
    pub fn new(mesh: &PolyMesh) -> Result<Self, TopologyError> {
        Self::from_faces(mesh.num_vertices(), mesh.faces())
    }

    /// Builds connectivity from `num_vertices` and faces given as index lists.
    pub fn from_faces<'a>(
        num_vertices: usize,
        faces: impl IntoIterator<Item = &'a [u32]>,
    ) -> Result<Self, TopologyError> {
        let dir = DirectedHalfedges::new(num_vertices, faces)?;
        let (slot, num_edges) = dir.edge_slots(num_vertices)?;
        let nh = 2 * num_edges as usize;
        let mut next = vec![NONE; nh];
        let mut prev = vec![NONE; nh];
        let mut tail = vec![NONE; nh];
        let mut face = vec![NONE; nh];
        let num_faces = dir.face_start.len() - 1;
        let mut face_he = Vec::with_capacity(num_faces);
        let mut face_len = Vec::with_capacity(num_faces);
        for f in 0..num_faces {
            let (s, t) = (dir.face_start[f] as usize, dir.face_start[f + 1] as usize);
            face_he.push(slot[s]);
            face_len.push((t - s) as u32);
            for d in s..t {
                let h = slot[d] as usize;
                let dn = if d + 1 == t { s } else { d + 1 };
                next[h] = slot[dn];
                prev[slot[dn] as usize] = h as u32;
                tail[h] = dir.tail[d];
                face[h] = f as u32;
            }
        }
        let vertex_out = link_boundaries(num_vertices, &mut next, &mut prev, &mut tail, &face)?;
        let mesh = Self { next, prev, tail, face, vertex_out, face_he, face_len };
        mesh.check_vertex_fans()?;
        Ok(mesh)
    }

    /// A vertex whose outgoing half-edges do not all lie on one rotation is a pinched fan.
    fn check_vertex_fans(&self) -> Result<(), TopologyError> {
        let mut count = vec![0u32; self.vertex_out.len()];
        for &t in &self.tail {
            count[t as usize] += 1;
        }
        for (v, &start) in self.vertex_out.iter().enumerate() {
            if start == NONE {
                continue;
            }
            let ring = self.outgoing(VertexId(v as u32)).count();
            if ring as u32 != count[v] {
                return Err(TopologyError::NonManifoldVertex { vertex: v as u32 });
            }
        }
        Ok(())
    }

    /// Number of vertex slots (including unreferenced ones).
    pub fn num_vertices(&self) -> usize {
        self.vertex_out.len()
    }
    /// Number of faces.
    pub fn num_faces(&self) -> usize {
        self.face_he.len()
    }
    /// Number of undirected edges.
    pub fn num_edges(&self) -> usize {
        self.next.len() / 2
    }
    /// Number of half-edges, boundary ones included.
    pub fn num_halfedges(&self) -> usize {
        self.next.len()
    }
    /// Vertices referenced by at least one face.
    pub fn num_referenced_vertices(&self) -> usize {
        self.vertex_out.iter().filter(|&&h| h != NONE).count()
    }

    /// All vertex ids (including unreferenced ones).
    pub fn vertices(&self) -> impl ExactSizeIterator<Item = VertexId> {
        (0..self.vertex_out.len() as u32).map(VertexId)
    }
    /// All face ids.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = FaceId> {
        (0..self.face_he.len() as u32).map(FaceId)
    }
    /// All edge ids.
    pub fn edges(&self) -> impl ExactSizeIterator<Item = EdgeId> {
        (0..self.num_edges() as u32).map(EdgeId)
    }
    /// All half-edge ids.
    pub fn halfedges(&self) -> impl ExactSizeIterator<Item = HalfedgeId> {
        (0..self.next.len() as u32).map(HalfedgeId)
    }

    /// The next half-edge around the same face (or boundary loop).
    #[inline]
    pub fn next(&self, h: HalfedgeId) -> HalfedgeId {
        HalfedgeId(self.next[h.idx()])
    }
    /// The previous half-edge around the same face (or boundary loop).
    #[inline]
    pub fn prev(&self, h: HalfedgeId) -> HalfedgeId {
        HalfedgeId(self.prev[h.idx()])
    }
    /// The oppositely directed half-edge of the same edge.
    #[inline]
    pub fn twin(&self, h: HalfedgeId) -> HalfedgeId {
        HalfedgeId(h.0 ^ 1)
    }
    /// The vertex the half-edge leaves.
    #[inline]
    pub fn tail(&self, h: HalfedgeId) -> VertexId {
        VertexId(self.tail[h.idx()])
    }
    /// The vertex the half-edge points to.
    #[inline]
    pub fn head(&self, h: HalfedgeId) -> VertexId {
        VertexId(self.tail[(h.0 ^ 1) as usize])
    }
    /// The face left of the half-edge, `None` on a boundary.
    #[inline]
    pub fn face(&self, h: HalfedgeId) -> Option<FaceId> {
        let f = self.face[h.idx()];
        (f != NONE).then_some(FaceId(f))
    }
    /// The undirected edge of a half-edge.
    #[inline]
    pub fn edge(&self, h: HalfedgeId) -> EdgeId {
        EdgeId(h.0 >> 1)
    }
    /// One half-edge of an edge (the one created first, always inside a face).
    #[inline]
    pub fn edge_halfedge(&self, e: EdgeId) -> HalfedgeId {
        HalfedgeId(e.0 << 1)
    }
    /// The two endpoints of an edge.
    pub fn edge_vertices(&self, e: EdgeId) -> [VertexId; 2] {
        let h = self.edge_halfedge(e);
        [self.tail(h), self.head(h)]
    }
    /// True for a half-edge without a face.
    #[inline]
    pub fn is_boundary_halfedge(&self, h: HalfedgeId) -> bool {
        self.face[h.idx()] == NONE
    }
    /// True for an edge with a face on one side only.
    #[inline]
    pub fn is_boundary_edge(&self, e: EdgeId) -> bool {
        self.face[(2 * e.0 + 1) as usize] == NONE
    }
    /// True for a vertex on a boundary loop.
    pub fn is_boundary_vertex(&self, v: VertexId) -> bool {
        let h = self.vertex_out[v.idx()];
        h != NONE && self.face[h as usize] == NONE
    }
    /// The half-edge the one-ring walk of `v` starts at: the outgoing boundary half-edge on a
    /// boundary, `None` for an unreferenced vertex.
    pub fn vertex_halfedge(&self, v: VertexId) -> Option<HalfedgeId> {
        let h = self.vertex_out[v.idx()];
        (h != NONE).then_some(HalfedgeId(h))
    }
    /// A half-edge of face `f`.
    pub fn face_halfedge(&self, f: FaceId) -> HalfedgeId {
        HalfedgeId(self.face_he[f.idx()])
    }
    /// The number of sides of face `f`.
    pub fn face_degree(&self, f: FaceId) -> usize {
        self.face_len[f.idx()] as usize
    }

    /// The outgoing half-edge after `h` in the rotation around its tail.
    #[inline]
    pub fn rotate_outgoing(&self, h: HalfedgeId) -> HalfedgeId {
        self.next(self.twin(h))
    }

    /// Outgoing half-edges of `v` in rotation order, starting at [`Self::vertex_halfedge`].
    pub fn outgoing(&self, v: VertexId) -> OutgoingIter<'_> {
        let start = self.vertex_halfedge(v);
        OutgoingIter { mesh: self, start, current: start }
    }
    /// Neighbouring vertices of `v` in rotation order.
    pub fn vertex_neighbors(&self, v: VertexId) -> impl Iterator<Item = VertexId> + '_ {
        self.outgoing(v).map(move |h| self.head(h))
    }
    /// Faces around `v` in rotation order.
    pub fn vertex_faces(&self, v: VertexId) -> impl Iterator<Item = FaceId> + '_ {
        self.outgoing(v).filter_map(move |h| self.face(h))
    }
    /// Number of edges incident to `v`.
    pub fn valence(&self, v: VertexId) -> usize {
        self.outgoing(v).count()
    }

    /// Half-edges of face `f` in order.
    pub fn face_halfedges(&self, f: FaceId) -> impl Iterator<Item = HalfedgeId> + '_ {
        let start = self.face_halfedge(f);
        let mut h = start;
        (0..self.face_degree(f)).map(move |_| {
            let cur = h;
            h = self.next(h);
            cur
        })
    }
    /// Vertices of face `f` in order.
    pub fn face_vertices(&self, f: FaceId) -> impl Iterator<Item = VertexId> + '_ {
        self.face_halfedges(f).map(move |h| self.tail(h))
    }
    /// Faces sharing an edge with `f`.
    pub fn face_neighbors(&self, f: FaceId) -> impl Iterator<Item = FaceId> + '_ {
        self.face_halfedges(f).filter_map(move |h| self.face(self.twin(h)))
    }

    /// In a quad, the half-edge across the face from `h` (its face-opposite edge).
    pub fn face_opposite(&self, h: HalfedgeId) -> Option<HalfedgeId> {
        let f = self.face(h)?;
        (self.face_degree(f) == 4).then(|| self.next(self.next(h)))
    }
    /// For a quad, its two pairs of face-opposite half-edges; `None` for other faces.
    pub fn face_opposite_pairs(&self, f: FaceId) -> Option<[[HalfedgeId; 2]; 2]> {
        if self.face_degree(f) != 4 {
            return None;
        }
        let h0 = self.face_halfedge(f);
        let h1 = self.next(h0);
        Some([[h0, self.next(h1)], [h1, self.prev(h0)]])
    }

    /// The outgoing half-edge that continues straight through `v = tail(h)` from the edge of `h`:
    /// across an interior vertex with four edges, or along the boundary through a boundary vertex
    /// with three. `None` at irregular vertices and for the interior edge of a boundary vertex.
    pub fn vertex_opposite(&self, h: HalfedgeId) -> Option<HalfedgeId> {
        let v = self.tail(h);
        let val = self.valence(v);
        if self.is_boundary_vertex(v) {
            if val != 3 {
                return None;
            }
            let b_out = self.vertex_halfedge(v)?;
            let b_in_twin = self.twin(self.prev(b_out));
            if h == b_out {
                Some(b_in_twin)
            } else if h == b_in_twin {
                Some(b_out)
            } else {
                None
            }
        } else if val == 4 {
            Some(self.rotate_outgoing(self.rotate_outgoing(h)))
        } else {
            None
        }
    }
    /// For an interior vertex with four edges, its two pairs of vertex-opposite outgoing
    /// half-edges; for a boundary vertex with three edges, the boundary pair only.
    pub fn vertex_opposite_pairs(&self, v: VertexId) -> Vec<[HalfedgeId; 2]> {
        let Some(h0) = self.vertex_halfedge(v) else { return Vec::new() };
        let val = self.valence(v);
        if self.is_boundary_vertex(v) {
            if val == 3 {
                return vec![[h0, self.twin(self.prev(h0))]];
            }
            return Vec::new();
        }
        if val != 4 {
            return Vec::new();
        }
        let h1 = self.rotate_outgoing(h0);
        let h2 = self.rotate_outgoing(h1);
        let h3 = self.rotate_outgoing(h2);
        vec![[h0, h2], [h1, h3]]
    }

    /// Boundary loops, each as its boundary half-edges in order.
    pub fn boundary_loops(&self) -> Vec<Vec<HalfedgeId>> {
        let mut seen = vec![false; self.num_halfedges()];
        let mut loops = Vec::new();
        for h in self.halfedges() {
            if !self.is_boundary_halfedge(h) || seen[h.idx()] {
                continue;
            }
            let mut lp = Vec::new();
            let mut c = h;
            while !seen[c.idx()] {
                seen[c.idx()] = true;
                lp.push(c);
                c = self.next(c);
            }
            loops.push(lp);
        }
        loops
    }

    /// Edge-connected components: per face its component index, and the number of components.
    pub fn face_components(&self) -> (Vec<u32>, usize) {
        let mut comp = vec![NONE; self.num_faces()];
        let mut n = 0u32;
        let mut stack = Vec::new();
        for f in self.faces() {
            if comp[f.idx()] != NONE {
                continue;
            }
            comp[f.idx()] = n;
            stack.push(f);
            while let Some(g) = stack.pop() {
                for nb in self.face_neighbors(g) {
                    if comp[nb.idx()] == NONE {
                        comp[nb.idx()] = n;
                        stack.push(nb);
                    }
                }
            }
            n += 1;
        }
        (comp, n as usize)
    }

    /// Euler characteristic V − E + F over referenced vertices.
    pub fn euler_characteristic(&self) -> i64 {
        self.num_referenced_vertices() as i64 - self.num_edges() as i64 + self.num_faces() as i64
    }
}

/// Iterator over the outgoing half-edges of a vertex; see [`HalfEdgeMesh::outgoing`].
pub struct OutgoingIter<'a> {
    mesh: &'a HalfEdgeMesh,
    start: Option<HalfedgeId>,
    current: Option<HalfedgeId>,
}

impl Iterator for OutgoingIter<'_> {
    type Item = HalfedgeId;
    fn next(&mut self) -> Option<HalfedgeId> {
        let cur = self.current?;
        let n = self.mesh.rotate_outgoing(cur);
        self.current = if Some(n) == self.start { None } else { Some(n) };
        Some(cur)
    }
}

/// The directed face half-edges of a face list, in face order, before they are paired into
/// edges.
struct DirectedHalfedges {
    /// Tail vertex of each.
    tail: Vec<u32>,
    /// Head vertex of each.
    head: Vec<u32>,
    /// Per face, the index of its first half-edge (one more entry at the end).
    face_start: Vec<u32>,
}

impl DirectedHalfedges {
    /// The half-edges of `faces`; faces with fewer than three corners, a repeated vertex or a
    /// vertex out of range are errors.
    fn new<'a>(
        num_vertices: usize,
        faces: impl IntoIterator<Item = &'a [u32]>,
    ) -> Result<Self, TopologyError> {
        // Directed face half-edges in face order; their edge slots are decided after sorting.
        let faces = faces.into_iter();
        // Room for triangles (most inputs): pushing into empty vectors copies them as they grow.
        let guess = 3 * faces.size_hint().0;
        let mut dir_tail = Vec::with_capacity(guess);
        let mut dir_head = Vec::with_capacity(guess);
        let mut face_start = Vec::with_capacity(faces.size_hint().0 + 1);
        face_start.push(0u32);
        for (f, face) in faces.enumerate() {
            let f = f as u32;
            if face.len() < 3 {
                return Err(TopologyError::DegenerateFace { face: f });
            }
            for (i, &a) in face.iter().enumerate() {
                if a as usize >= num_vertices {
                    return Err(TopologyError::IndexOutOfRange {
                        face: f,
                        vertex: a,
                        num_vertices,
                    });
                }
                if face[..i].contains(&a) {
                    return Err(TopologyError::DegenerateFace { face: f });
                }
                dir_tail.push(a);
                dir_head.push(face[(i + 1) % face.len()]);
            }
            face_start.push(dir_tail.len() as u32);
        }
        Ok(Self { tail: dir_tail, head: dir_head, face_start })
    }

    /// Per directed half-edge its half-edge index (edges numbered by sorted vertex pair, the
    /// first of a pair `2e`, the second `2e + 1`), and the number of edges; an edge of more
    /// than two faces or two faces traversing it the same way is an error.
    fn edge_slots(&self, num_vertices: usize) -> Result<(Vec<u32>, u32), TopologyError> {
        let (dir_tail, dir_head) = (&self.tail, &self.head);
        let nd = dir_tail.len();
        // Directed half-edges ordered by (smaller vertex, larger vertex, index): a counting sort
        // on the smaller vertex, then a sort of each small bucket of `larger << 32 | index`
        // (integers, so the sort reads nothing else); linear, unlike a full sort.
        let lo = |d: usize| dir_tail[d].min(dir_head[d]);
        let hi = |d: usize| dir_tail[d].max(dir_head[d]);
        let mut bucket = vec![0u32; num_vertices + 1];
        for d in 0..nd {
            bucket[lo(d) as usize + 1] += 1;
        }
        for v in 0..num_vertices {
            bucket[v + 1] += bucket[v];
        }
        let mut fill = bucket.clone();
        let mut order = vec![0u64; nd];
        for d in 0..nd {
            let b = &mut fill[lo(d) as usize];
            order[*b as usize] = (u64::from(hi(d)) << 32) | d as u64;
            *b += 1;
        }
        // slot[d] = half-edge index of directed face half-edge d; edges numbered in key order.
        let mut slot = vec![NONE; nd];
        let mut num_edges = 0u32;
        for (a, w) in bucket.windows(2).enumerate() {
            let run = &mut order[w[0] as usize..w[1] as usize];
            run.sort_unstable();
            for same in run.chunk_by(|x, y| x >> 32 == y >> 32) {
                let (a, b) = (a as u32, (same[0] >> 32) as u32);
                let e = num_edges;
                num_edges += 1;
                match *same {
                    [d] => slot[d as u32 as usize] = 2 * e,
                    [d0, d1] => {
                        let (d0, d1) = (d0 as u32 as usize, d1 as u32 as usize);
                        if dir_tail[d0] == dir_tail[d1] {
                            return Err(TopologyError::InconsistentOrientation { a, b });
                        }
                        slot[d0] = 2 * e;
                        slot[d1] = 2 * e + 1;
                    }
                    _ => return Err(TopologyError::NonManifoldEdge { a, b }),
                }
            }
        }
        Ok((slot, num_edges))
    }
}

/// Gives the unfilled twins of one-sided edges their tails and links them into boundary loops
/// (`face` NONE marks them); returns an outgoing half-edge per vertex, the boundary one where
/// there is one. A vertex on two boundary stretches is non-manifold.
fn link_boundaries(
    num_vertices: usize,
    next: &mut [u32],
    prev: &mut [u32],
    tail: &mut [u32],
    face: &[u32],
) -> Result<Vec<u32>, TopologyError> {
    let nh = next.len();
    // Boundary half-edges: the unfilled twin of a one-sided edge runs head to tail.
    let mut boundary_out = vec![NONE; num_vertices];
    for h in 0..nh {
        if tail[h] == NONE {
            let t = h ^ 1;
            tail[h] = tail[next[t] as usize];
            let v = tail[h] as usize;
            if boundary_out[v] != NONE {
                return Err(TopologyError::NonManifoldVertex { vertex: v as u32 });
            }
            boundary_out[v] = h as u32;
        }
    }
    for h in 0..nh {
        if face[h] == NONE {
            // Boundary half-edge h ends where its twin starts; continue with the one leaving there.
            let head = tail[h ^ 1] as usize;
            let n = boundary_out[head];
            next[h] = n;
            prev[n as usize] = h as u32;
        }
    }
    let mut vertex_out = boundary_out;
    for h in 0..nh {
        let v = tail[h] as usize;
        if vertex_out[v] == NONE {
            vertex_out[v] = h as u32;
        }
    }
    Ok(vertex_out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The edge numbering as computed before its bucket sort read packed integers.
    fn reference_edge_slots(
        dir: &DirectedHalfedges,
        num_vertices: usize,
    ) -> Result<(Vec<u32>, u32), TopologyError> {
        let (dir_tail, dir_head) = (&dir.tail, &dir.head);
        let nd = dir_tail.len();
        let lo = |d: usize| dir_tail[d].min(dir_head[d]);
        let hi = |d: usize| dir_tail[d].max(dir_head[d]);
        let mut order: Vec<u32> = (0..nd as u32).collect();
        order.sort_by_key(|&d| (lo(d as usize), hi(d as usize), d));
        let keys: Vec<(u32, u32)> =
            order.iter().map(|&d| (lo(d as usize), hi(d as usize))).collect();
        let _ = num_vertices;
        let mut slot = vec![NONE; nd];
        let mut num_edges = 0u32;
        let mut i = 0;
        while i < nd {
            let k = keys[i];
            let mut j = i + 1;
            while j < nd && keys[j] == k {
                j += 1;
            }
            let e = num_edges;
            num_edges += 1;
            match j - i {
                1 => slot[order[i] as usize] = 2 * e,
                2 => {
                    let (d0, d1) = (order[i] as usize, order[i + 1] as usize);
                    if dir_tail[d0] == dir_tail[d1] {
                        return Err(TopologyError::InconsistentOrientation { a: k.0, b: k.1 });
                    }
                    slot[d0] = 2 * e;
                    slot[d1] = 2 * e + 1;
                }
                _ => return Err(TopologyError::NonManifoldEdge { a: k.0, b: k.1 }),
            }
            i = j;
        }
        Ok((slot, num_edges))
    }

    #[test]
    fn edge_slots_agree_with_a_full_sort() {
        use rand::{rngs::StdRng, seq::SliceRandom, Rng, SeedableRng};
        let mut rng = StdRng::seed_from_u64(5);
        let grid = crate::mesh::shapes::grid(7, 5);
        let mut cases: Vec<(usize, Vec<Vec<u32>>)> =
            vec![(grid.num_vertices(), grid.faces().map(|f| f.to_vec()).collect())];
        for _ in 0..300 {
            // Random triangles on few vertices: shared, non-manifold and misoriented edges.
            let nv = rng.gen_range(3..12);
            let faces = (0..rng.gen_range(1..12))
                .map(|_| {
                    let mut vs: Vec<u32> = (0..nv as u32).collect();
                    vs.shuffle(&mut rng);
                    vs.truncate(rng.gen_range(3..=nv.min(5)));
                    vs
                })
                .collect();
            cases.push((nv, faces));
        }
        let mut errors = 0;
        for (nv, faces) in &cases {
            let dir = DirectedHalfedges::new(*nv, faces.iter().map(|f| f.as_slice())).unwrap();
            let (got, want) = (dir.edge_slots(*nv), reference_edge_slots(&dir, *nv));
            errors += usize::from(want.is_err());
            assert_eq!(got, want, "faces {faces:?}");
        }
        assert!(errors > 50 && errors < cases.len() - 50, "{errors} of {} cases fail", cases.len());
    }
    use glam::DVec3;

    /// An n×m grid of quads in the plane, vertices row-major.
    fn grid(n: u32, m: u32) -> PolyMesh {
        let mut p = Vec::new();
        for j in 0..=m {
            for i in 0..=n {
                p.push(DVec3::new(i as f64, j as f64, 0.0));
            }
        }
        let mut faces = Vec::new();
        for j in 0..m {
            for i in 0..n {
                let v = j * (n + 1) + i;
                faces.push(vec![v, v + 1, v + n + 2, v + n + 1]);
            }
        }
        PolyMesh::from_faces(p, faces)
    }

    #[test]
    fn grid_connectivity() {
        let m = grid(3, 2);
        let he = HalfEdgeMesh::new(&m).unwrap();
        assert_eq!(he.num_faces(), 6);
        assert_eq!(he.num_edges(), 3 * 3 + 4 * 2);
        assert_eq!(he.euler_characteristic(), 1);
        let loops = he.boundary_loops();
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 10);
        // interior vertex (1,1) = index 5: valence 4, two vertex-opposite pairs
        let v = VertexId(5);
        assert!(!he.is_boundary_vertex(v));
        assert_eq!(he.valence(v), 4);
        for [a, b] in he.vertex_opposite_pairs(v) {
            let d = |h: HalfedgeId| m.positions[he.head(h).idx()] - m.positions[v.idx()];
            assert!((d(a) + d(b)).length() < 1e-12, "opposite edges point opposite ways");
            assert_eq!(he.vertex_opposite(a), Some(b));
        }
        // boundary vertex (1,0): valence 3, boundary pair opposite
        let b = VertexId(1);
        assert!(he.is_boundary_vertex(b));
        assert_eq!(he.valence(b), 3);
        let pairs = he.vertex_opposite_pairs(b);
        assert_eq!(pairs.len(), 1);
        // corner (0,0): valence 2
        assert_eq!(he.valence(VertexId(0)), 2);
        assert!(he.vertex_opposite_pairs(VertexId(0)).is_empty());
        // face-opposite pairs of a quad are parallel
        let [[a, b], _] = he.face_opposite_pairs(FaceId(0)).unwrap();
        let dir = |h: HalfedgeId| m.positions[he.head(h).idx()] - m.positions[he.tail(h).idx()];
        assert!((dir(a) + dir(b)).length() < 1e-12);
        for h in he.halfedges() {
            assert_eq!(he.next(he.prev(h)), h);
            assert_eq!(he.head(h), he.tail(he.next(h)));
        }
    }

    #[test]
    fn rejects_non_manifold() {
        let p = vec![DVec3::ZERO; 5];
        let m = PolyMesh::from_faces(p.clone(), [[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
        assert!(matches!(HalfEdgeMesh::new(&m), Err(TopologyError::NonManifoldEdge { .. })));
        let m = PolyMesh::from_faces(p.clone(), [[0, 1, 2], [0, 1, 3]]);
        assert!(matches!(
            HalfEdgeMesh::new(&m),
            Err(TopologyError::InconsistentOrientation { .. })
        ));
        // bowtie: two triangles sharing only vertex 0
        let m = PolyMesh::from_faces(p, [[0, 1, 2], [0, 3, 4]]);
        assert!(matches!(
            HalfEdgeMesh::new(&m),
            Err(TopologyError::NonManifoldVertex { vertex: 0 })
        ));
    }
}
