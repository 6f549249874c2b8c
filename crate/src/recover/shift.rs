//! Loop shifting (paper section 7.1, figure "loopmerge" (b)): a strip of merged quads with a
//! dangling triangle at one end is re-merged one triangle over, so the dangling triangle is
//! absorbed and the strip's far end becomes the free one, or, when the far end meets another
//! free triangle, both are absorbed. A shift is applied only if (1) it increases the number of
//! quads, or (2) it keeps the count and lowers the strip's misalignment score; shifts are applied
//! again from every newly freed triangle until none applies.

use super::candidates::{quad_sides, Candidates, Pairing, UNMATCHED};
use super::grow::misalignment;
use crate::mesh::{EdgeId, FaceId, HalfedgeId};
use std::collections::VecDeque;

/// A walk along a strip from a free triangle.
struct Strip {
    /// Merges after the shift, in strip order (the first absorbs the free triangle).
    new_pairs: Vec<EdgeId>,
    /// Merges before the shift, in strip order.
    old_pairs: Vec<EdgeId>,
    /// True when the far end met another free triangle (one more quad).
    augments: bool,
}

/// The faces a walk has passed, cleared in O(1) (a stamp per face): walks are many and short
/// beside the mesh.
struct Visited {
    stamp: Vec<u32>,
    now: u32,
}

impl Visited {
    fn new(num_faces: usize) -> Self {
        Self { stamp: vec![0; num_faces], now: 0 }
    }
    fn clear(&mut self) {
        if self.now == u32::MAX {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.now = 0;
        }
        self.now += 1;
    }
    fn insert(&mut self, f: FaceId) {
        self.stamp[f.idx()] = self.now;
    }
    fn contains(&self, f: FaceId) -> bool {
        self.stamp[f.idx()] == self.now
    }
}

/// The terms of [`strip_score`], each computed once: shifting walks the same strips again from
/// every triangle it frees. A term depends on its two merges only (the side they share is found
/// the same way every time).
struct Scores {
    /// Per edge, its row in `rows` (`u32::MAX`: none yet).
    row: Vec<u32>,
    /// Per merge met first in a pair: the merges met after it and their terms. A merge's quad has
    /// four sides and the triangle across each two other edges, so eight entries hold them all.
    rows: Vec<[(u32, f64); 8]>,
}

impl Scores {
    fn new(num_edges: usize) -> Self {
        Self { row: vec![u32::MAX; num_edges], rows: Vec::new() }
    }

    /// The term of merges `a` then `b`, from `compute` the first time.
    fn term(&mut self, a: EdgeId, b: EdgeId, compute: impl FnOnce() -> f64) -> f64 {
        if self.row[a.idx()] == u32::MAX {
            self.row[a.idx()] = self.rows.len() as u32;
            self.rows.push([(u32::MAX, 0.0); 8]);
        }
        let row = &mut self.rows[self.row[a.idx()] as usize];
        match row.iter().position(|&(e, _)| e == b.0 || e == u32::MAX) {
            Some(i) if row[i].0 == b.0 => row[i].1,
            Some(i) => {
                let t = compute();
                row[i] = (b.0, t);
                t
            }
            None => compute(),
        }
    }
}

/// Walks the face loop that enters the merged quad next to free triangle `u` through its side
/// `hu` (a half-edge of `u`).
fn walk(
    c: &Candidates,
    p: &Pairing,
    visited: &mut Visited,
    u: FaceId,
    hu: HalfedgeId,
    max_len: usize,
) -> Option<Strip> {
    let he = c.he;
    let first = he.edge(hu);
    c.rect[first.idx()]?;
    let t1 = he.face(he.twin(hu))?;
    let t2 = p.mate[t1.idx()];
    if t2 == UNMATCHED {
        return None;
    }
    let mut strip = Strip { new_pairs: vec![first], old_pairs: Vec::new(), augments: false };
    visited.clear();
    for f in [u, t1, FaceId(t2)] {
        visited.insert(f);
    }
    let (mut a, mut entry) = (t1, he.twin(hu));
    while strip.old_pairs.len() < max_len {
        let b = FaceId(p.mate[a.idx()]);
        let diag = he.face_halfedges(a).find(|&h| he.face(he.twin(h)) == Some(b))?;
        strip.old_pairs.push(he.edge(diag));
        let sides = quad_sides(he, diag);
        let i = sides.iter().position(|&s| s == entry)?;
        let exit = sides[(i + 2) % 4];
        let Some(x) = he.face(he.twin(exit)) else { break };
        if c.rect[he.edge(exit).idx()].is_none() || visited.contains(x) {
            break;
        }
        strip.new_pairs.push(he.edge(exit));
        if p.is_free(x) {
            strip.augments = true;
            break;
        }
        let y = FaceId(p.mate[x.idx()]);
        visited.insert(x);
        visited.insert(y);
        a = x;
        entry = he.twin(exit);
    }
    if !strip.augments && strip.new_pairs.len() > strip.old_pairs.len() {
        // Stopped by the length cap after taking a triangle from a merge not yet walked.
        strip.new_pairs.pop();
    }
    Some(strip)
}

/// Sum of misalignment between consecutive merges of a strip (joined across a shared edge).
fn strip_score(c: &Candidates, scores: &mut Scores, pairs: &[EdgeId]) -> f64 {
    pairs.windows(2).map(|w| scores.term(w[0], w[1], || pair_misalignment(c, w[0], w[1]))).sum()
}

/// Misalignment from merge `a` into merge `b` across the side their quads share.
fn pair_misalignment(c: &Candidates, a: EdgeId, b: EdgeId) -> f64 {
    let he = c.he;
    let (fa, fb) = c.faces(a);
    let (ga, gb) = c.faces(b);
    // The side the two quads share: an edge of one quad's triangle into the other's.
    let shared = [fa, fb].into_iter().flat_map(|f| he.face_halfedges(f)).find(|&h| {
        let o = he.face(he.twin(h));
        o == Some(ga) || o == Some(gb)
    });
    match shared {
        Some(s) => misalignment(c, a, s, b),
        None => f64::INFINITY,
    }
}

fn apply(c: &Candidates, p: &mut Pairing, s: &Strip) -> Option<FaceId> {
    let mut freed: Vec<FaceId> = Vec::new();
    for &e in &s.old_pairs {
        let (a, b) = c.faces(e);
        p.split(a);
        freed.extend([a, b]);
    }
    for &e in &s.new_pairs {
        let (a, b) = c.faces(e);
        p.merge(a, b);
    }
    freed.into_iter().find(|&f| p.is_free(f))
}

/// Applies loop shifts until none qualifies; returns how many were applied.
pub(crate) fn shift_loops(c: &Candidates, p: &mut Pairing, max_strip: usize) -> usize {
    let he = c.he;
    let mut queue: VecDeque<FaceId> =
        he.faces().filter(|&f| c.is_triangle[f.idx()] && p.is_free(f)).collect();
    let budget = 8 * he.num_faces() + 16;
    let mut applied = 0;
    if queue.is_empty() {
        return 0;
    }
    let mut visited = Visited::new(he.num_faces());
    let mut scores = Scores::new(he.num_edges());
    while let Some(u) = queue.pop_front() {
        if applied >= budget {
            break;
        }
        if !p.is_free(u) {
            continue;
        }
        // Best shift from u: any augmenting strip beats any plain shift; then the larger gain.
        let mut best: Option<(bool, f64, Strip)> = None;
        for hu in he.face_halfedges(u) {
            let Some(s) = walk(c, p, &mut visited, u, hu, max_strip) else { continue };
            let before = strip_score(c, &mut scores, &s.old_pairs);
            let after = strip_score(c, &mut scores, &s.new_pairs);
            let gain = before - after;
            if !s.augments && !(gain > 1e-9) {
                continue;
            }
            let better = match &best {
                None => true,
                Some((aug, g, _)) => (s.augments && !aug) || (s.augments == *aug && gain > *g),
            };
            if better {
                best = Some((s.augments, gain, s));
            }
        }
        if let Some((_, _, s)) = best {
            applied += 1;
            if let Some(f) = apply(c, p, &s) {
                queue.push_back(f);
            }
        }
    }
    applied
}
