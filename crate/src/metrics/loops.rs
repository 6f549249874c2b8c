//! Edge loops, separatrices, edge rings and face loops of a quad mesh (paper section 4.1), traced
//! exactly as QuadQuality's `looptravel` does so that loop-simplicity scores (section 4.2) and
//! chart counts compare with the paper's Table 1.
//!
//! Edge loops follow vertex-opposite edges: straight across interior vertices of valence 4 and
//! along the boundary through boundary vertices of valence 3, stopping at irregular vertices and
//! at edges already used by another loop. Separatrices are traced first, from every irregular
//! vertex; every remaining edge then starts an ordinary loop, so each edge lies on exactly one
//! edge loop. Face loops follow face-opposite edges (the crossed edges form the edge ring).

use super::singularity::irregular_vertices;
use crate::mesh::{FaceId, HalfEdgeMesh, HalfedgeId};
use glam::DVec3;

/// An edge loop: a polyline of half-edges, each starting where the previous one ends.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeLoop {
    /// Half-edges in travel order.
    pub halfedges: Vec<HalfedgeId>,
    /// True when the last half-edge ends where the first starts (QuadQuality's test, so a
    /// separatrix returning to its irregular vertex counts as closed).
    pub closed: bool,
    /// True for a separatrix (traced from an irregular vertex; part of the base complex).
    pub separatrix: bool,
}

/// A face loop: faces crossed in order through face-opposite edges.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceLoop {
    /// Faces in travel order (a face crossed twice appears twice).
    pub faces: Vec<FaceId>,
    /// Per face, the half-edge of that face through which the loop enters it; the loop leaves
    /// through the face-opposite half-edge. Together they give the edge ring.
    pub entries: Vec<HalfedgeId>,
    /// QuadQuality's closedness test: the first face has an edge shared with the last face.
    pub closed: bool,
}

/// All edge loops and face loops of a pure-quad mesh.
#[derive(Clone, Debug)]
pub struct LoopSet {
    /// Edge loops, separatrices first.
    pub edge_loops: Vec<EdgeLoop>,
    /// Face loops with at least two faces (shorter ones are discarded, as in QuadQuality).
    pub face_loops: Vec<FaceLoop>,
    /// Per edge, the index of the edge loop it lies on.
    pub edge_loop_of: Vec<u32>,
    /// Per edge, true when it lies on a separatrix.
    pub separatrix_edge: Vec<bool>,
    /// Per vertex, true when it is irregular (where separatrices start).
    pub irregular: Vec<bool>,
}

impl EdgeLoop {
    /// Writes the loop's polyline into `out` (cleared first), as QuadQuality measures it: the
    /// start of every half-edge, and for an open loop the end of the last one.
    pub fn points_into(&self, mesh: &HalfEdgeMesh, positions: &[DVec3], out: &mut Vec<DVec3>) {
        out.clear();
        out.extend(self.halfedges.iter().map(|&h| positions[mesh.tail(h).idx()]));
        if let (false, Some(&last)) = (self.closed, self.halfedges.last()) {
            out.push(positions[mesh.head(last).idx()]);
        }
    }
}

impl FaceLoop {
    /// The edge ring of the loop: entry edge of every face, then the exit edge of the last face.
    pub fn ring(&self, mesh: &HalfEdgeMesh) -> Vec<HalfedgeId> {
        let mut ring = self.entries.clone();
        if let Some(&last) = self.entries.last() {
            if !self.closed {
                ring.push(mesh.next(mesh.next(last)));
            }
        }
        ring
    }
}

impl LoopSet {
    /// Traces every edge loop and face loop of `mesh`; faces that are not quads stop face loops.
    pub fn trace(mesh: &HalfEdgeMesh) -> Self {
        let irregular = irregular_vertices(mesh);
        // Edge and face loops use separate tags, so the two traversals run side by side.
        let ((edge_loops, edge_loop_of), face_loops) =
            rayon::join(|| trace_edge_loops(mesh, &irregular), || trace_face_loops(mesh));
        let mut separatrix_edge = vec![false; mesh.num_edges()];
        for l in edge_loops.iter().filter(|l| l.separatrix) {
            for &h in &l.halfedges {
                separatrix_edge[mesh.edge(h).idx()] = true;
            }
        }
        Self { edge_loops, face_loops, edge_loop_of, separatrix_edge, irregular }
    }

    /// The separatrices (edge loops traced from irregular vertices).
    pub fn separatrices(&self) -> impl Iterator<Item = &EdgeLoop> {
        self.edge_loops.iter().filter(|l| l.separatrix)
    }
}

/// Number of vertices an edge loop passes more than once (QuadQuality: endpoint occurrences
/// counted over all edges, more than 2 means a repeat). `scratch` holds one zero per vertex and
/// is left zeroed.
pub fn edge_loop_self_intersections(
    mesh: &HalfEdgeMesh,
    l: &EdgeLoop,
    scratch: &mut [u32],
) -> usize {
    for &h in &l.halfedges {
        scratch[mesh.tail(h).idx()] += 1;
        scratch[mesh.head(h).idx()] += 1;
    }
    let mut repeats = 0;
    for &h in &l.halfedges {
        for v in [mesh.tail(h), mesh.head(h)] {
            let c = &mut scratch[v.idx()];
            if *c > 2 {
                repeats += 1;
            }
            *c = 0;
        }
    }
    repeats
}

/// Number of faces a face loop crosses more than once. `scratch` holds one zero per face and is
/// left zeroed.
pub fn face_loop_self_intersections(l: &FaceLoop, scratch: &mut [u32]) -> usize {
    for f in &l.faces {
        scratch[f.idx()] += 1;
    }
    let mut repeats = 0;
    for f in &l.faces {
        let c = &mut scratch[f.idx()];
        if *c > 1 {
            repeats += 1;
        }
        *c = 0;
    }
    repeats
}

fn trace_edge_loops(mesh: &HalfEdgeMesh, irregular: &[bool]) -> (Vec<EdgeLoop>, Vec<u32>) {
    let valence: Vec<u32> = mesh.vertices().map(|v| mesh.valence(v) as u32).collect();
    let boundary_edge: Vec<bool> = mesh.edges().map(|e| mesh.is_boundary_edge(e)).collect();
    let walker = EdgeWalker { mesh, irregular, valence: &valence, boundary_edge: &boundary_edge };
    let mut tagged = vec![false; mesh.num_edges()];
    let mut loops = Vec::new();
    for v in mesh.vertices().filter(|v| irregular[v.idx()]) {
        for h in mesh.outgoing(v) {
            if !tagged[mesh.edge(h).idx()] && mesh.face(h).is_some() {
                loops.push(walker.edge_loop(h, &mut tagged, true));
            }
        }
    }
    for e in mesh.edges() {
        if !tagged[e.idx()] {
            loops.push(walker.edge_loop(mesh.edge_halfedge(e), &mut tagged, false));
        }
    }
    // A split triangle mesh has about one loop per two faces: the doubling slack is sizeable.
    loops.shrink_to_fit();
    let mut edge_loop_of = vec![u32::MAX; mesh.num_edges()];
    for (i, l) in loops.iter().enumerate() {
        for &h in &l.halfedges {
            edge_loop_of[mesh.edge(h).idx()] = i as u32;
        }
    }
    (loops, edge_loop_of)
}

/// QuadQuality's `edge_travel` with per-vertex valences and per-edge boundary flags cached.
struct EdgeWalker<'a> {
    mesh: &'a HalfEdgeMesh,
    irregular: &'a [bool],
    valence: &'a [u32],
    boundary_edge: &'a [bool],
}

impl EdgeWalker<'_> {
    /// The loop through `h`, traced forward and, unless it closes, backward.
    fn edge_loop(&self, h: HalfedgeId, tagged: &mut [bool], separatrix: bool) -> EdgeLoop {
        let m = self.mesh;
        tagged[m.edge(h).idx()] = true;
        let mut forward = Vec::new();
        if self.travel(h, tagged, &mut forward) {
            let mut halfedges = Vec::with_capacity(forward.len() + 1);
            halfedges.push(h);
            halfedges.extend(forward);
            return EdgeLoop { halfedges, closed: true, separatrix };
        }
        let mut backward = Vec::new();
        self.travel(m.twin(h), tagged, &mut backward);
        let mut halfedges = Vec::with_capacity(backward.len() + forward.len() + 1);
        halfedges.extend(backward.iter().rev().map(|&b| m.twin(b)));
        halfedges.push(h);
        halfedges.extend(forward);
        // QuadQuality calls a loop closed when its ends meet, even at an irregular vertex.
        let closed = m.tail(halfedges[0]) == m.head(halfedges[halfedges.len() - 1]);
        EdgeLoop { halfedges, closed, separatrix }
    }

    /// The vertex-opposite continuation of `cur` through its head, `None` where QuadQuality stops.
    fn step(&self, cur: HalfedgeId) -> Option<HalfedgeId> {
        let m = self.mesh;
        let v = m.head(cur);
        if self.irregular[v.idx()] {
            return None;
        }
        if self.boundary_edge[m.edge(cur).idx()] {
            // Along the boundary: the other boundary edge around the head.
            let mut e2 = m.twin(cur);
            for _ in 0..self.valence[v.idx()] {
                e2 = m.rotate_outgoing(e2);
                if self.boundary_edge[m.edge(e2).idx()] {
                    return (e2 != m.twin(cur)).then_some(e2);
                }
            }
            None
        } else if self.valence[v.idx()] == 4 {
            Some(m.rotate_outgoing(m.next(cur)))
        } else {
            None
        }
    }

    /// Appends the continuation of `start` until a stop; true when the walk returns to `start`.
    fn travel(&self, start: HalfedgeId, tagged: &mut [bool], out: &mut Vec<HalfedgeId>) -> bool {
        let m = self.mesh;
        let mut cur = start;
        while let Some(next) = self.step(cur) {
            if next == start {
                return true;
            }
            let e = m.edge(next).idx();
            if tagged[e] {
                return false;
            }
            tagged[e] = true;
            out.push(next);
            cur = next;
        }
        false
    }
}

fn trace_face_loops(mesh: &HalfEdgeMesh) -> Vec<FaceLoop> {
    let mut tagged = vec![false; mesh.num_halfedges()];
    let mut loops = Vec::new();
    let mut forward = (Vec::new(), Vec::new());
    let mut backward = (Vec::new(), Vec::new());
    for h in mesh.halfedges() {
        if mesh.face(h).is_none() || tagged[h.idx()] || tagged[mesh.twin(h).idx()] {
            continue;
        }
        face_travel(mesh, h, &mut tagged, &mut forward);
        face_travel(mesh, mesh.twin(h), &mut tagged, &mut backward);
        let n = forward.0.len() + backward.0.len();
        if n < 2 {
            continue;
        }
        let mut faces = Vec::with_capacity(n);
        let mut entries = Vec::with_capacity(n);
        faces.extend(backward.0.iter().rev());
        // Walked backward, a face is entered through the opposite side of where the walk came in.
        entries.extend(backward.1.iter().rev().map(|&e| mesh.next(mesh.next(e))));
        faces.extend(forward.0.iter());
        entries.extend(forward.1.iter());
        let (first, last) = (faces[0], faces[n - 1]);
        let closed = mesh.face_halfedges(first).any(|e| mesh.face(mesh.twin(e)) == Some(last));
        loops.push(FaceLoop { faces, entries, closed });
    }
    loops.shrink_to_fit();
    loops
}

/// QuadQuality's `face_travel`: crosses quads through face-opposite half-edges, tagging both,
/// until a tagged half-edge, a boundary, a non-quad face or the start.
fn face_travel(
    mesh: &HalfEdgeMesh,
    start: HalfedgeId,
    tagged: &mut [bool],
    out: &mut (Vec<FaceId>, Vec<HalfedgeId>),
) {
    out.0.clear();
    out.1.clear();
    let mut e = start;
    loop {
        if tagged[e.idx()] {
            break;
        }
        let Some(f) = mesh.face(e) else { break };
        let Some(opposite) = mesh.face_opposite(e) else { break };
        if tagged[opposite.idx()] {
            break;
        }
        out.0.push(f);
        out.1.push(e);
        tagged[e.idx()] = true;
        tagged[opposite.idx()] = true;
        e = mesh.twin(opposite);
        if e == start {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    #[test]
    fn grid_loops_are_rows_and_columns() {
        let g = HalfEdgeMesh::new(&shapes::grid(4, 3)).unwrap();
        let loops = LoopSet::trace(&g);
        // Edge lines: 4 horizontal lines (2 of them boundary) + 5 vertical, where the boundary
        // lines are cut into separatrices at the corners.
        let lens: Vec<usize> = loops.edge_loops.iter().map(|l| l.halfedges.len()).collect();
        assert_eq!(lens.iter().sum::<usize>(), g.num_edges());
        assert!(loops.edge_loop_of.iter().all(|&i| i != u32::MAX));
        // Face loops: 3 rows of 4 faces, 4 columns of 3 faces.
        let mut fl: Vec<usize> = loops.face_loops.iter().map(|l| l.faces.len()).collect();
        fl.sort();
        assert_eq!(fl, vec![3, 3, 3, 3, 4, 4, 4]);
        assert!(loops.face_loops.iter().all(|l| !l.closed));
        // Separatrices are exactly the four boundary sides, from corner to corner.
        let sep: Vec<&EdgeLoop> = loops.separatrices().collect();
        assert_eq!(sep.len(), 4);
        assert!(sep.iter().all(|l| l.halfedges.iter().all(|&h| g.is_boundary_edge(g.edge(h)))));
        // Every interior edge loop is a straight boundary-to-boundary line of 4 or 3 edges.
        for l in loops.edge_loops.iter().filter(|l| !l.separatrix) {
            assert!(!l.closed);
            assert!(l.halfedges.len() == 3 || l.halfedges.len() == 4);
            for w in l.halfedges.windows(2) {
                assert_eq!(g.head(w[0]), g.tail(w[1]));
            }
        }
    }

    #[test]
    fn torus_loops_close() {
        let t = HalfEdgeMesh::new(&shapes::torus(8, 5, 3.0, 1.0)).unwrap();
        let loops = LoopSet::trace(&t);
        assert_eq!(loops.separatrices().count(), 0);
        assert_eq!(loops.edge_loops.len(), 8 + 5);
        assert!(loops.edge_loops.iter().all(|l| l.closed));
        assert_eq!(loops.face_loops.len(), 8 + 5);
        assert!(loops.face_loops.iter().all(|l| l.closed));
        let mut s = vec![0; t.num_faces()];
        assert!(loops.face_loops.iter().all(|l| face_loop_self_intersections(l, &mut s) == 0));
        let ring = loops.face_loops[0].ring(&t);
        assert_eq!(ring.len(), loops.face_loops[0].faces.len());
    }

    #[test]
    fn ribbon_face_loop_crosses_itself() {
        let r = HalfEdgeMesh::new(&shapes::figure_eight_ribbon(8)).unwrap();
        let loops = LoopSet::trace(&r);
        assert_eq!(loops.face_loops.len(), 1);
        let l = &loops.face_loops[0];
        assert_eq!(l.faces.len(), 18);
        let mut s = vec![0; r.num_faces()];
        assert_eq!(face_loop_self_intersections(l, &mut s), 1);
        assert!(s.iter().all(|&c| c == 0));
    }
}
