//! The Blossom fallback (paper section 7.1: "in cases of failure, we fall back to the Blossom
//! algorithm when it can succeed"): a maximum-weight matching of maximum cardinality on the graph
//! whose nodes are triangles and whose edges are the mergeable candidates, weighted by how
//! rectangular their quad is, plus (by default) every other pair of adjacent triangles at the
//! lowest weight, so coarse meshes with strongly folded quads still find their perfect matching. Small components are re-matched whole; in large ones the
//! O(n³) matcher runs on growing neighbourhoods of the triangles loop growing left, with the rest
//! of the pairing held fixed.

use super::blossom::max_weight_matching;
use super::candidates::{Candidates, Pairing, UNMATCHED};
use crate::mesh::{FaceId, HalfedgeId};
use std::collections::VecDeque;

/// Integer weight of the edge between two triangles: higher for more rectangular quads; pairs
/// that loop growing may not merge (sharp or non-convex) weigh 1, so they are used only where
/// no perfect matching of proper candidates exists; `None` when the edge does not join two
/// triangles.
fn weight(c: &Candidates, h: HalfedgeId) -> Option<i64> {
    let he = c.he;
    let (f, g) = (he.face(h)?, he.face(he.twin(h))?);
    if !(c.is_triangle[f.idx()] && c.is_triangle[g.idx()]) {
        return None;
    }
    match c.rect[he.edge(h).idx()] {
        // Rectangularity of a convex quad is below 360°; 0.01° resolution, at least 100.
        Some(rect) => Some(((361.0 - rect.min(360.0)) * 100.0).round() as i64),
        None if c.fallback_any_pair => Some(1),
        None => None,
    }
}

/// Re-matches the triangles of `region` (closed under the pairing: partners of region triangles
/// are in the region) among themselves. Returns the new pairing of the region's triangles.
fn match_region(c: &Candidates, region: &[FaceId]) -> Vec<(FaceId, Option<FaceId>)> {
    let he = c.he;
    let mut local = vec![u32::MAX; he.num_faces()];
    for (i, f) in region.iter().enumerate() {
        local[f.idx()] = i as u32;
    }
    let mut edges = Vec::new();
    for &f in region {
        for h in he.face_halfedges(f) {
            let Some(w) = weight(c, h) else { continue };
            let Some(g) = he.face(he.twin(h)) else { continue };
            let (i, j) = (local[f.idx()], local[g.idx()]);
            if j != u32::MAX && i < j {
                edges.push((i as usize, j as usize, w));
            }
        }
    }
    let mate = max_weight_matching(region.len(), &edges, true);
    region.iter().zip(mate).map(|(&f, m)| (f, m.map(|j| region[j]))).collect()
}

/// Connected pieces of `faces` over the edges the fallback may merge.
fn pieces(c: &Candidates, inside: &[bool], faces: &[FaceId]) -> Vec<Vec<FaceId>> {
    let he = c.he;
    let mut seen = vec![false; he.num_faces()];
    let mut out = Vec::new();
    for &f in faces {
        if seen[f.idx()] {
            continue;
        }
        seen[f.idx()] = true;
        let mut piece = vec![f];
        let mut i = 0;
        while i < piece.len() {
            let g = piece[i];
            i += 1;
            for h in he.face_halfedges(g) {
                if weight(c, h).is_none() {
                    continue;
                }
                if let Some(n) = he.face(he.twin(h)) {
                    if inside[n.idx()] && !seen[n.idx()] {
                        seen[n.idx()] = true;
                        piece.push(n);
                    }
                }
            }
        }
        piece.sort();
        out.push(piece);
    }
    out
}

/// A maximum-cardinality, maximum-weight matching of all triangles of the component.
pub(crate) fn full_matching(c: &Candidates) -> Pairing {
    let he = c.he;
    let tris: Vec<FaceId> = he.faces().filter(|f| c.is_triangle[f.idx()]).collect();
    let mut p = Pairing::new(he.num_faces());
    for piece in pieces(c, &c.is_triangle, &tris) {
        for (f, m) in match_region(c, &piece) {
            if let Some(g) = m {
                p.mate[f.idx()] = g.0;
            }
        }
    }
    p
}

/// Improves `p` locally: neighbourhoods (by hops over edges the fallback may merge) of the free triangles, of radius
/// doubling from 4 while they stay under `max_region` triangles, are re-matched with the pairing
/// outside them fixed; a piece's new matching is kept only if it frees fewer triangles.
pub(crate) fn local_rematch(c: &Candidates, p: &mut Pairing, max_region: usize) {
    let he = c.he;
    let mut radius = 4usize;
    loop {
        let free: Vec<FaceId> =
            he.faces().filter(|&f| c.is_triangle[f.idx()] && p.is_free(f)).collect();
        if free.is_empty() {
            return;
        }
        // Breadth-first ball around all free triangles, closed under the pairing.
        let mut dist = vec![usize::MAX; he.num_faces()];
        let mut queue: VecDeque<FaceId> = free.iter().copied().collect();
        for &f in &free {
            dist[f.idx()] = 0;
        }
        let mut region = Vec::new();
        while let Some(f) = queue.pop_front() {
            region.push(f);
            let m = p.mate[f.idx()];
            if m != UNMATCHED && dist[m as usize] == usize::MAX {
                dist[m as usize] = dist[f.idx()];
                queue.push_front(FaceId(m));
            }
            if dist[f.idx()] >= radius {
                continue;
            }
            for h in he.face_halfedges(f) {
                if weight(c, h).is_none() {
                    continue;
                }
                if let Some(n) = he.face(he.twin(h)) {
                    if dist[n.idx()] == usize::MAX {
                        dist[n.idx()] = dist[f.idx()] + 1;
                        queue.push_back(n);
                    }
                }
            }
        }
        let inside: Vec<bool> = dist.iter().map(|&d| d != usize::MAX).collect();
        let mut any_small = false;
        for piece in pieces(c, &inside, &region) {
            if piece.len() > max_region {
                continue;
            }
            any_small = true;
            let before = piece.iter().filter(|f| p.is_free(**f)).count();
            if before == 0 {
                continue;
            }
            let result = match_region(c, &piece);
            let after = result.iter().filter(|(_, m)| m.is_none()).count();
            if after < before {
                for (f, m) in result {
                    p.mate[f.idx()] = m.map_or(UNMATCHED, |g| g.0);
                }
            }
        }
        if !any_small {
            return;
        }
        radius *= 2;
        if radius > he.num_faces() {
            return;
        }
    }
}
