//! Loop shifting (paper section 7.1, figure "loopmerge" (b)): a strip of merged quads with a
//! dangling triangle at one end is re-merged one triangle over, so the dangling triangle is
//! absorbed and the strip's far end becomes the free one, or, when the far end meets another
//! free triangle, both are absorbed. A shift is applied only if (1) it increases the number of
//! quads, or (2) it keeps the count and lowers the strip's misalignment score; shifts are applied
//! again from every newly freed triangle until none applies.

use super::candidates::{quad_sides, Candidates, Pairing, UNMATCHED};
use super::grow::misalignment;
use crate::mesh::{EdgeId, FaceId, HalfedgeId};
use std::collections::{HashSet, VecDeque};

/// A walk along a strip from a free triangle.
struct Strip {
    /// Merges after the shift, in strip order (the first absorbs the free triangle).
    new_pairs: Vec<EdgeId>,
    /// Merges before the shift, in strip order.
    old_pairs: Vec<EdgeId>,
    /// True when the far end met another free triangle (one more quad).
    augments: bool,
}

/// Walks the face loop that enters the merged quad next to free triangle `u` through its side
/// `hu` (a half-edge of `u`).
fn walk(c: &Candidates, p: &Pairing, u: FaceId, hu: HalfedgeId, max_len: usize) -> Option<Strip> {
    let he = c.he;
    let first = he.edge(hu);
    c.rect[first.idx()]?;
    let t1 = he.face(he.twin(hu))?;
    let t2 = p.mate[t1.idx()];
    if t2 == UNMATCHED {
        return None;
    }
    let mut strip = Strip { new_pairs: vec![first], old_pairs: Vec::new(), augments: false };
    let mut visited: HashSet<FaceId> = [u, t1, FaceId(t2)].into_iter().collect();
    let (mut a, mut entry) = (t1, he.twin(hu));
    while strip.old_pairs.len() < max_len {
        let b = FaceId(p.mate[a.idx()]);
        let diag = he.face_halfedges(a).find(|&h| he.face(he.twin(h)) == Some(b))?;
        strip.old_pairs.push(he.edge(diag));
        let sides = quad_sides(he, diag);
        let i = sides.iter().position(|&s| s == entry)?;
        let exit = sides[(i + 2) % 4];
        let Some(x) = he.face(he.twin(exit)) else { break };
        if c.rect[he.edge(exit).idx()].is_none() || visited.contains(&x) {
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
fn strip_score(c: &Candidates, pairs: &[EdgeId]) -> f64 {
    let he = c.he;
    pairs
        .windows(2)
        .map(|w| {
            let (fa, fb) = c.faces(w[0]);
            let (ga, gb) = c.faces(w[1]);
            // The side the two quads share: an edge of one quad's triangle into the other's.
            let shared = [fa, fb].into_iter().flat_map(|f| he.face_halfedges(f)).find(|&h| {
                let o = he.face(he.twin(h));
                o == Some(ga) || o == Some(gb)
            });
            match shared {
                Some(s) => misalignment(c, w[0], s, w[1]),
                None => f64::INFINITY,
            }
        })
        .sum()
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
    let mut queue: VecDeque<FaceId> = he.faces().filter(|&f| c.is_triangle[f.idx()] && p.is_free(f)).collect();
    let budget = 8 * he.num_faces() + 16;
    let mut applied = 0;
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
            let Some(s) = walk(c, p, u, hu, max_strip) else { continue };
            let before = strip_score(c, &s.old_pairs);
            let after = strip_score(c, &s.new_pairs);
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
