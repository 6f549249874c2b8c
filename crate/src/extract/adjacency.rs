//! Flat-array triangle adjacency for the extraction hot loops (face clustering and layout
//! tracing, paper section 6.4, run on the ~500k-triangle remeshed surface): half-edge `3f + i`
//! runs from corner `i` to corner `i + 1` of triangle `f`; `twin` pairs half-edges of
//! manifold edges; vertex stars are a CSR list of outgoing half-edges. No hashing, so building
//! it is a counting sort plus a parallel twin search.

use crate::mesh::TriMesh;
use rayon::prelude::*;
use super::ExtractError;

/// Marks a missing twin (mesh boundary or an edge with more than two faces) or a missing id.
pub const NONE: u32 = u32::MAX;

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

/// Tail vertex of half-edge `h`.
#[inline]
pub fn tail(tris: &[[u32; 3]], h: u32) -> u32 {
    tris[(h / 3) as usize][(h % 3) as usize]
}

/// Head vertex of half-edge `h`.
#[inline]
pub fn head(tris: &[[u32; 3]], h: u32) -> u32 {
    tris[(h / 3) as usize][((h % 3 + 1) % 3) as usize]
}

/// The next half-edge of the same triangle.
#[inline]
pub fn next(h: u32) -> u32 {
    if h % 3 == 2 {
        h - 2
    } else {
        h + 1
    }
}

/// The previous half-edge of the same triangle.
#[inline]
pub fn prev(h: u32) -> u32 {
    if h % 3 == 0 {
        h + 2
    } else {
        h - 1
    }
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
        for (f, t) in tris.iter().enumerate() {
            for (i, &v) in t.iter().enumerate() {
                let slot = &mut fill[v as usize];
                star[*slot as usize] = 3 * f as u32 + i as u32;
                *slot += 1;
            }
        }
        // Heads next to the star, so the twin search reads contiguous memory.
        let star_head: Vec<u32> = star.par_iter().map(|&h| head(tris, h)).collect();
        let out_of = |v: u32| star_start[v as usize] as usize..star_start[v as usize + 1] as usize;
        // Half-edge a→b is twinned when exactly one a→b and exactly one b→a exist (a manifold,
        // consistently oriented edge); the rule is symmetric, so both sides agree.
        let mut twin = vec![NONE; nh];
        twin.par_chunks_mut(3).enumerate().for_each(|(f, tw)| {
            let t = tris[f];
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                if out_of(a).filter(|&j| star_head[j] == b).count() != 1 {
                    continue;
                }
                let mut found = NONE;
                for j in out_of(b) {
                    if star_head[j] == a {
                        if found != NONE {
                            found = NONE;
                            break;
                        }
                        found = star[j];
                    }
                }
                tw[i] = found;
            }
        });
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
            return Err(ExtractError::Mesh(format!("triangle {t} has a vertex index out of range")));
        }
        Ok(Self::new(mesh))
    }

    /// Whether this adjacency was built for a mesh of `mesh`'s size (a cheap guard for
    /// adjacencies handed in by the caller).
    pub fn fits(&self, mesh: &TriMesh) -> bool {
        self.twin.len() == 3 * mesh.triangles.len() && self.star_start.len() == mesh.positions.len() + 1
    }

    /// Half-edges leaving `v`.
    #[inline]
    pub fn out(&self, v: u32) -> &[u32] {
        &self.star[self.star_start[v as usize] as usize..self.star_start[v as usize + 1] as usize]
    }

    /// Faces sharing a vertex with face `f` (with repetition, `f` itself included): the face
    /// neighbourhood that vertex-ring searches step through.
    #[inline]
    pub fn vertex_neighbours<'a>(&'a self, tris: &'a [[u32; 3]], f: u32) -> impl Iterator<Item = u32> + 'a {
        tris[f as usize].iter().flat_map(move |&v| self.out(v).iter().map(|&h| h / 3))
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
