//! Faces as one flat index list, and their undirected edges sorted, for preprocessing: the
//! boundary test of seam welding and the split into edge-connected components both read runs of
//! equal edges, so neither needs a hash map keyed by edge (the cost that dominated preprocessing
//! of large meshes).

/// Faces (vertex index lists) in one buffer, each with the input face it came from.
#[derive(Clone, Debug)]
pub(crate) struct FaceList {
    starts: Vec<u32>,
    corners: Vec<u32>,
    source: Vec<u32>,
}

impl FaceList {
    /// An empty list with room for `faces` faces of `corners` corners in all.
    pub fn with_capacity(faces: usize, corners: usize) -> Self {
        let mut starts = Vec::with_capacity(faces + 1);
        starts.push(0);
        Self { starts, corners: Vec::with_capacity(corners), source: Vec::with_capacity(faces) }
    }
    pub fn len(&self) -> usize {
        self.source.len()
    }
    pub fn face(&self, i: usize) -> &[u32] {
        &self.corners[self.starts[i] as usize..self.starts[i + 1] as usize]
    }
    /// The input face of face `i`.
    pub fn source(&self, i: usize) -> u32 {
        self.source[i]
    }
    /// The flat corner buffer (every face's corners in order).
    pub fn corners(&self) -> &[u32] {
        &self.corners
    }

    /// Appends `face` with every corner replaced by `map(corner)`, without consecutive repeats;
    /// false (and nothing appended) if a corner is rejected by `ok` (before mapping), fewer than
    /// three distinct corners remain, or a corner repeats.
    pub fn push_clean(&mut self, source: u32, face: &[u32], ok: impl Fn(u32) -> bool, map: impl Fn(u32) -> u32) -> bool {
        if !face.iter().all(|&v| ok(v)) {
            return false;
        }
        let start = self.corners.len();
        for &v in face {
            let m = map(v);
            if self.corners.len() == start || self.corners[self.corners.len() - 1] != m {
                self.corners.push(m);
            }
        }
        while self.corners.len() - start > 1 && self.corners[start] == self.corners[self.corners.len() - 1] {
            self.corners.pop();
        }
        let vs = &self.corners[start..];
        let repeat = vs.iter().enumerate().any(|(i, v)| vs[..i].contains(v));
        if vs.len() < 3 || repeat {
            self.corners.truncate(start);
            return false;
        }
        self.starts.push(self.corners.len() as u32);
        self.source.push(source);
        true
    }
}

/// Every face side as `(edge key, face)` with key `lo << 32 | hi` (`lo < hi` its endpoints),
/// sorted by key and then face: the sides of one edge are consecutive.
pub(crate) fn sorted_sides(faces: &[&[u32]], num_vertices: usize) -> Vec<(u64, u32)> {
    let key = |f: &[u32], k: usize| {
        let (a, b) = (f[k], f[(k + 1) % f.len()]);
        (u64::from(a.min(b)) << 32) | u64::from(a.max(b))
    };
    let sides: usize = faces.iter().map(|f| f.len()).sum();
    if 4 * sides < num_vertices {
        // Few faces on many vertices (the retry of a small submesh): a comparison sort is cheaper
        // than buckets for every vertex.
        let mut out: Vec<(u64, u32)> = Vec::with_capacity(sides);
        for (i, f) in faces.iter().enumerate() {
            out.extend((0..f.len()).map(|k| (key(f, k), i as u32)));
        }
        out.sort_unstable();
        return out;
    }
    // Counting sort on the smaller endpoint, then a sort of each (small) bucket; no side repeats
    // (key, face), so the unstable sorts give one order.
    let mut bucket = vec![0u32; num_vertices + 1];
    for f in faces {
        for k in 0..f.len() {
            bucket[(key(f, k) >> 32) as usize + 1] += 1;
        }
    }
    for v in 0..num_vertices {
        bucket[v + 1] += bucket[v];
    }
    let mut fill = bucket.clone();
    let mut out = vec![(0u64, 0u32); sides];
    for (i, f) in faces.iter().enumerate() {
        for k in 0..f.len() {
            let s = key(f, k);
            let slot = &mut fill[(s >> 32) as usize];
            out[*slot as usize] = (s, i as u32);
            *slot += 1;
        }
    }
    for w in bucket.windows(2) {
        out[w[0] as usize..w[1] as usize].sort_unstable();
    }
    out
}

/// Per vertex, whether it lies on an edge used by exactly one face of `sides`
/// ([`sorted_sides`]).
pub(crate) fn boundary_vertices(sides: &[(u64, u32)], num_vertices: usize) -> Vec<bool> {
    let mut boundary = vec![false; num_vertices];
    for run in sides.chunk_by(|a, b| a.0 == b.0) {
        if run.len() == 1 {
            boundary[(run[0].0 >> 32) as usize] = true;
            boundary[run[0].0 as u32 as usize] = true;
        }
    }
    boundary
}

/// Groups of face indices connected through shared edges (any number of faces per edge), from
/// the faces' `sides` ([`sorted_sides`]); each group in increasing order, groups ordered by
/// their first face.
pub(crate) fn edge_components(num_faces: usize, sides: &[(u64, u32)]) -> Vec<Vec<usize>> {
    let mut parent: Vec<u32> = (0..num_faces as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for run in sides.chunk_by(|a, b| a.0 == b.0) {
        for s in &run[1..] {
            let (ra, rb) = (find(&mut parent, run[0].1), find(&mut parent, s.1));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut slot = vec![u32::MAX; num_faces];
    for i in 0..num_faces {
        let r = find(&mut parent, i as u32) as usize;
        if slot[r] == u32::MAX {
            slot[r] = groups.len() as u32;
            groups.push(Vec::new());
        }
        groups[slot[r] as usize].push(i);
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, Rng, SeedableRng};
    use std::collections::HashMap;

    /// The cleaning this module replaced (a new vector per face).
    fn reference_clean(face: &[u32], ok: impl Fn(u32) -> bool) -> Option<Vec<u32>> {
        if !face.iter().all(|&v| ok(v)) {
            return None;
        }
        let mut vs = face.to_vec();
        vs.dedup();
        while vs.len() > 1 && vs.first() == vs.last() {
            vs.pop();
        }
        let repeat = vs.iter().enumerate().any(|(i, v)| vs[..i].contains(v));
        (vs.len() >= 3 && !repeat).then_some(vs)
    }

    /// Boundary vertices and edge components as computed before, with a hash map keyed by edge.
    fn reference_boundary_and_components(faces: &[&[u32]], nv: usize) -> (Vec<bool>, Vec<Vec<usize>>) {
        let key = |f: &[u32], k: usize| {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            (a.min(b), a.max(b))
        };
        let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
        let mut first: HashMap<(u32, u32), usize> = HashMap::new();
        let mut parent: Vec<usize> = (0..faces.len()).collect();
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                x = p[x];
            }
            x
        }
        for (i, f) in faces.iter().enumerate() {
            for k in 0..f.len() {
                *uses.entry(key(f, k)).or_default() += 1;
                let o = *first.entry(key(f, k)).or_insert(i);
                let (ra, rb) = (find(&mut parent, o), find(&mut parent, i));
                if ra != rb {
                    parent[ra.max(rb)] = ra.min(rb);
                }
            }
        }
        let mut boundary = vec![false; nv];
        for (&(a, b), &n) in &uses {
            if n == 1 {
                boundary[a as usize] = true;
                boundary[b as usize] = true;
            }
        }
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut slot: HashMap<usize, usize> = HashMap::new();
        for i in 0..faces.len() {
            let r = find(&mut parent, i);
            let s = *slot.entry(r).or_insert_with(|| {
                groups.push(Vec::new());
                groups.len() - 1
            });
            groups[s].push(i);
        }
        (boundary, groups)
    }

    #[test]
    fn agrees_with_the_hash_map_version_on_random_face_soups() {
        let mut rng = StdRng::seed_from_u64(27);
        for case in 0..400 {
            // Few vertices make shared, non-manifold and repeated edges common; many vertices
            // (case % 4 == 0) take the comparison-sort path of `sorted_sides`.
            let nv = if case % 4 == 0 { 5000 } else { rng.gen_range(3..30) };
            let used = rng.gen_range(3..30).min(nv) as u32;
            let mut list = FaceList::with_capacity(0, 0);
            let mut want = Vec::new();
            for f in 0..rng.gen_range(1..40) {
                let len = rng.gen_range(1..7);
                let face: Vec<u32> = (0..len).map(|_| rng.gen_range(0..used + 2)).collect();
                let ok = |v: u32| v < used;
                let got = list.push_clean(f, &face, ok, |v| v);
                let r = reference_clean(&face, ok);
                assert_eq!(got, r.is_some(), "case {case} face {face:?}");
                if let Some(r) = r {
                    assert_eq!(list.face(list.len() - 1), &r[..]);
                    want.push(r);
                }
            }
            let faces: Vec<&[u32]> = (0..list.len()).map(|i| list.face(i)).collect();
            let sides = sorted_sides(&faces, nv);
            let (boundary, groups) = reference_boundary_and_components(&faces, nv);
            assert_eq!(boundary_vertices(&sides, nv), boundary, "case {case}");
            assert_eq!(edge_components(faces.len(), &sides), groups, "case {case}");
        }
    }

    #[test]
    fn cleaning_drops_repeats_and_rejects_degenerate_faces() {
        let mut l = FaceList::with_capacity(0, 0);
        assert!(l.push_clean(0, &[3, 3, 4, 5, 3], |_| true, |v| v));
        assert_eq!(l.face(0), &[3, 4, 5]);
        assert!(!l.push_clean(1, &[1, 2, 1, 3], |_| true, |v| v), "a corner repeats");
        assert!(!l.push_clean(2, &[1, 2, 2], |_| true, |v| v), "two distinct corners");
        assert!(!l.push_clean(3, &[1, 2, 9], |v| v < 5, |v| v), "rejected corner");
        // Mapping happens after the check: 7 and 8 both become 6 and collapse.
        assert!(l.push_clean(4, &[7, 8, 1, 2], |v| v < 9, |v| if v > 5 { 6 } else { v }));
        assert_eq!((l.len(), l.face(1), l.source(1)), (2, &[6u32, 1, 2][..], 4));
    }

    #[test]
    fn components_and_boundary_of_two_squares_and_a_lone_triangle() {
        // Two triangles sharing edge 1-2, a triangle touching them at vertex 2 only, and one more
        // sharing edge 2-5 with the third.
        let faces: [&[u32]; 4] = [&[0, 1, 2], &[2, 1, 3], &[2, 4, 5], &[5, 4, 6]];
        for nv in [7, 1000] {
            // 1000 vertices take the comparison-sort path; both give the same order.
            let sides = sorted_sides(&faces, nv);
            assert!(sides.windows(2).all(|w| w[0] < w[1]));
            assert_eq!(edge_components(4, &sides), vec![vec![0, 1], vec![2, 3]]);
            let b = boundary_vertices(&sides, nv);
            assert_eq!(&b[..7], &[true; 7]);
        }
        // A closed tetrahedron has no boundary.
        let tet: [&[u32]; 4] = [&[0, 2, 1], &[0, 1, 3], &[1, 2, 3], &[2, 0, 3]];
        let sides = sorted_sides(&tet, 4);
        assert_eq!(boundary_vertices(&sides, 4), vec![false; 4]);
        assert_eq!(edge_components(4, &sides), vec![vec![0, 1, 2, 3]]);
    }
}
