//! Flat-array triangle adjacency for the extraction hot loops (face clustering and layout
//! tracing, paper section 6.4, run on the ~500k-triangle remeshed surface): half-edge `3f + i`
//! runs from corner `i` to corner `i + 1` of triangle `f`; `twin` pairs half-edges of
//! manifold edges; vertex stars are a CSR list of outgoing half-edges. No hashing, so building
//! it is a counting sort plus a parallel twin search within each vertex star.

use super::ExtractError;
use crate::mesh::{edge_key, head, prev, tail, TriMesh, NONE};
use rayon::prelude::*;

/// Twins and vertex stars of a triangle mesh.
#[derive(Clone, Debug)]
pub struct TriAdjacency {
    /// Per half-edge, its opposite half-edge, or [`NONE`] on boundary and non-manifold edges.
    pub twin: Vec<u32>,
    /// `star[star_start[v]..star_start[v + 1]]` are the half-edges leaving vertex `v`.
    pub star_start: Vec<u32>,
    /// Outgoing half-edges grouped by tail vertex.
    pub star: Vec<u32>,
}

impl TriAdjacency {
    /// Builds the adjacency; vertex indices must be in range (callers check).
    pub fn new(mesh: &TriMesh) -> Self {
        let tris = &mesh.triangles;
        let nv = mesh.positions.len();
        let nh = 3 * tris.len();
        let mut star_start = vec![0u32; nv + 1];
        for t in tris {
            for &v in t {
                star_start[v as usize + 1] += 1;
            }
        }
        for v in 0..nv {
            star_start[v + 1] += star_start[v];
        }
        let mut fill = star_start.clone();
        let mut star = vec![0u32; nh];
        // Star slot of each half-edge; written in half-edge order, so it costs no extra misses.
        let mut slot_of = vec![0u32; nh];
        for (f, t) in tris.iter().enumerate() {
            for (i, &v) in t.iter().enumerate() {
                let slot = &mut fill[v as usize];
                star[*slot as usize] = 3 * f as u32 + i as u32;
                slot_of[3 * f + i] = *slot;
                *slot += 1;
            }
        }
        // Per star slot of half-edge a→b: b, and the tail of its face's half-edge into a. The
        // half-edges into a are exactly the predecessors of those leaving a, so both sides of
        // every edge at a are in a's star: the twin search reads one contiguous slice per vertex.
        let ends: Vec<[u32; 2]> = star
            .par_iter()
            .map(|&h| {
                let t = tris[(h / 3) as usize];
                let i = (h % 3) as usize;
                [t[(i + 1) % 3], t[(i + 2) % 3]]
            })
            .collect();
        // Half-edge a→b is twinned when exactly one a→b and exactly one b→a exist (a manifold,
        // consistently oriented edge); the rule is symmetric, so both sides agree.
        let slot_twin: Vec<u32> = (0..nv)
            .into_par_iter()
            .flat_map_iter(|v| {
                let range = star_start[v] as usize..star_start[v + 1] as usize;
                let ends = &ends[range.clone()];
                let star = &star[range];
                ends.iter().map(move |&[b, _]| {
                    if ends.iter().filter(|e| e[0] == b).count() != 1 {
                        return NONE;
                    }
                    let mut found = NONE;
                    for (j, e) in ends.iter().enumerate() {
                        if e[1] == b {
                            if found != NONE {
                                return NONE;
                            }
                            found = prev(star[j]);
                        }
                    }
                    found
                })
            })
            .collect();
        let twin: Vec<u32> = slot_of.par_iter().map(|&j| slot_twin[j as usize]).collect();
        Self { twin, star_start, star }
    }

    /// The adjacency of `mesh`, after checking that it can be built (faces exist, fit the
    /// half-edge indexes, and name existing vertices).
    pub fn checked(mesh: &TriMesh) -> Result<Self, ExtractError> {
        let nf = mesh.triangles.len();
        if nf == 0 {
            return Err(ExtractError::Mesh("no faces".into()));
        }
        if nf >= (u32::MAX / 3) as usize {
            return Err(ExtractError::Mesh(format!("{nf} faces are more than clustering indexes")));
        }
        let nv = mesh.positions.len();
        if let Some(t) = mesh.triangles.iter().position(|t| t.iter().any(|&v| v as usize >= nv)) {
            return Err(ExtractError::Mesh(format!(
                "triangle {t} has a vertex index out of range"
            )));
        }
        Ok(Self::new(mesh))
    }

    /// Whether this adjacency was built for a mesh of `mesh`'s size (a cheap guard for
    /// adjacencies handed in by the caller).
    pub fn fits(&self, mesh: &TriMesh) -> bool {
        self.twin.len() == 3 * mesh.triangles.len()
            && self.star_start.len() == mesh.positions.len() + 1
    }

    /// Half-edges leaving `v`.
    #[inline]
    pub fn out(&self, v: u32) -> &[u32] {
        &self.star[self.star_start[v as usize] as usize..self.star_start[v as usize + 1] as usize]
    }

    /// Faces sharing a vertex with face `f` (with repetition, `f` itself included): the face
    /// neighbourhood that vertex-ring searches step through.
    #[inline]
    pub fn vertex_neighbours<'a>(
        &'a self,
        tris: &'a [[u32; 3]],
        f: u32,
    ) -> impl Iterator<Item = u32> + 'a {
        tris[f as usize].iter().flat_map(move |&v| self.out(v).iter().map(|&h| h / 3))
    }

    /// Sharp edges of `mesh` (built this adjacency): edges without a twin (boundary,
    /// non-manifold, inconsistently oriented) and twinned edges whose face normals differ by more
    /// than `deviation_deg`, as vertex pairs, smaller first, sorted. Reads the twins, so it needs
    /// no sort of all edge keys.
    pub fn sharp_edges(&self, mesh: &TriMesh, deviation_deg: f64) -> Vec<[u32; 2]> {
        let cos_max = deviation_deg.to_radians().cos();
        let tris = &mesh.triangles;
        let normals: Vec<glam::DVec3> = (0..tris.len())
            .into_par_iter()
            .map(|t| {
                let [a, b, c] = mesh.triangle_positions(t);
                (b - a).cross(c - a).normalize_or_zero()
            })
            .collect();
        let mut out: Vec<[u32; 2]> = (0..self.twin.len() as u32)
            .into_par_iter()
            .filter_map(|h| {
                let t = self.twin[h as usize];
                // A twinned edge is read from its smaller half-edge.
                if t != NONE && t < h {
                    return None;
                }
                let sharp =
                    t == NONE || normals[(h / 3) as usize].dot(normals[(t / 3) as usize]) < cos_max;
                sharp.then(|| {
                    let (a, b) = (tail(tris, h), head(tris, h));
                    edge_key(a, b)
                })
            })
            .collect();
        // Several half-edges of one non-manifold edge each report it.
        out.par_sort_unstable();
        out.dedup();
        out
    }

    /// Per half-edge: the edge is one of `features` (vertex pairs, either order; pairs that are
    /// not mesh edges or out of range are ignored).
    pub fn mark_edges(&self, tris: &[[u32; 3]], features: &[[u32; 2]]) -> Vec<bool> {
        let nv = self.star_start.len() - 1;
        let mut mark = vec![false; self.twin.len()];
        for &[a, b] in features {
            if a as usize >= nv || b as usize >= nv {
                continue;
            }
            for (x, y) in [(a, b), (b, a)] {
                for &g in self.out(x) {
                    if head(tris, g) == y {
                        mark[g as usize] = true;
                    }
                }
            }
        }
        mark
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// The twin rule by brute force over all half-edge pairs.
    fn reference_twins(tris: &[[u32; 3]]) -> Vec<u32> {
        let nh = 3 * tris.len() as u32;
        let ends = |h: u32| (tail(tris, h), head(tris, h));
        (0..nh)
            .map(|h| {
                let (a, b) = ends(h);
                let same = (0..nh).filter(|&g| ends(g) == (a, b)).count();
                let opposite: Vec<u32> = (0..nh).filter(|&g| ends(g) == (b, a)).collect();
                if same == 1 && opposite.len() == 1 {
                    opposite[0]
                } else {
                    NONE
                }
            })
            .collect()
    }

    #[test]
    fn twins_match_the_rule_on_boundary_nonmanifold_and_flipped_edges() {
        // A fan with a boundary, a fin on edge 0–1 (three faces), a face flipped against its
        // neighbour, a repeated vertex and an unused vertex.
        let tris = vec![
            [0, 1, 2],
            [1, 0, 3],
            [0, 1, 4],
            [2, 1, 5],
            [5, 6, 2],
            [2, 6, 7],
            [7, 6, 2],
            [8, 8, 9],
            [9, 8, 2],
        ];
        let mesh = TriMesh { positions: vec![DVec3::ZERO; 11], triangles: tris.clone() };
        let adj = TriAdjacency::new(&mesh);
        assert_eq!(adj.twin, reference_twins(&tris));
        for v in 0..11u32 {
            let mut expected: Vec<u32> =
                (0..3 * tris.len() as u32).filter(|&h| tail(&tris, h) == v).collect();
            expected.sort();
            assert_eq!(adj.out(v), &expected[..]);
        }
    }
}
