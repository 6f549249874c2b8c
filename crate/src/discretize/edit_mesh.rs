//! The mutable triangle mesh the remesher edits in place (paper section 6.4, "Discretization"):
//! corner-indexed half-edges (half-edge 3t + i runs from corner i to corner i + 1 of triangle t),
//! their opposites, per-half-edge feature flags and per-vertex kinds, with split, collapse and flip
//! kept local so a pass over half a million triangles costs a pass, not a rebuild. Each vertex
//! carries its target edge length: that of the input triangle (or feature segment) it was last
//! projected onto.

use super::{tri_normal, DiscretizeError};
use crate::mesh::bvh::Bvh;
use crate::mesh::{edge_key, morton_order, next, prev, TriMesh, NONE};
use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// Buffers the collapse checks reuse from edge to edge: a ring and two neighbour lists.
#[derive(Default)]
struct Scratch {
    ring: Vec<u32>,
    na: Vec<u32>,
    nb: Vec<u32>,
}

/// What may move a vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// Interior of a smooth region: relaxes tangentially, projects onto the surface.
    Free,
    /// On a feature line (two feature edges): relaxes along it, projects onto feature segments.
    Line,
    /// Feature corner: never moves, never removed.
    Corner,
}

pub(super) struct EditMesh {
    pos: Vec<DVec3>,
    kind: Vec<Kind>,
    vout: Vec<u32>,
    tri: Vec<[u32; 3]>,
    alive: Vec<bool>,
    opp: Vec<u32>,
    feat: Vec<bool>,
    surface: Bvh<[DVec3; 3]>,
    lines: Bvh<[DVec3; 2]>,
    /// Target edge length per vertex.
    size: Vec<f64>,
    /// Per vertex, the primitive of `surface` (free vertices) or `lines` (line vertices) it was
    /// last projected onto, or NONE: the next projection's starting bound.
    hint: Vec<u32>,
    /// The target edge length of each input triangle (indexed like `surface`).
    surface_size: Vec<f64>,
    /// The target edge length of each input feature segment (indexed like `lines`): the smaller
    /// of its two triangles' targets.
    line_size: Vec<f64>,
}

impl EditMesh {
    /// The editable copy of `mesh` with `triangle_size`, one target edge length per triangle,
    /// which projected points take. Vertices start at the largest target around them, so that
    /// the first round does not refine a large triangle towards a small neighbour's target (a
    /// vertex no triangle uses keeps the coarsest).
    pub(super) fn new(
        mesh: &TriMesh,
        triangle_size: &[f64],
        feature_angle_deg: f64,
        corner_angle_deg: f64,
    ) -> Result<Self, DiscretizeError> {
        let nt = mesh.triangles.len();
        let mut opp = vec![NONE; 3 * nt];
        let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * nt);
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for i in 0..3 {
                let (a, b) = (tri[i], tri[(i + 1) % 3]);
                if directed.insert((a, b), (3 * t + i) as u32).is_some() {
                    let [lo, hi] = edge_key(a, b);
                    return Err(DiscretizeError::NonManifoldEdge(lo, hi));
                }
            }
        }
        for (&(a, b), &h) in &directed {
            if let Some(&g) = directed.get(&(b, a)) {
                opp[h as usize] = g;
            }
        }
        let cos_max = feature_angle_deg.to_radians().cos();
        let normals: Vec<DVec3> = (0..nt)
            .map(|t| {
                let [a, b, c] = mesh.triangle_positions(t);
                tri_normal(a, b, c)
            })
            .collect();
        let mut feat = vec![false; 3 * nt];
        for h in 0..3 * nt {
            let g = opp[h];
            feat[h] = g == NONE || normals[h / 3].dot(normals[g as usize / 3]) < cos_max;
        }
        let nv = mesh.positions.len();
        let mut vout = vec![NONE; nv];
        let mut fdeg = vec![0u32; nv];
        let mut fnb: Vec<[u32; 2]> = vec![[NONE; 2]; nv];
        let mut segments = Vec::new();
        let mut line_size = Vec::new();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for i in 0..3 {
                let h = 3 * t + i;
                let (a, b) = (tri[i], tri[(i + 1) % 3]);
                vout[a as usize] = h as u32;
                // Count each feature edge once: boundary half-edges, or the smaller-index side.
                if feat[h] && (opp[h] == NONE || (h as u32) < opp[h]) {
                    segments.push([mesh.positions[a as usize], mesh.positions[b as usize]]);
                    let other = if opp[h] == NONE { t } else { opp[h] as usize / 3 };
                    line_size.push(triangle_size[t].min(triangle_size[other]));
                    for (v, o) in [(a, b), (b, a)] {
                        let k = fdeg[v as usize] as usize;
                        if k < 2 {
                            fnb[v as usize][k] = o;
                        }
                        fdeg[v as usize] += 1;
                    }
                }
            }
        }
        let cos_corner = corner_angle_deg.to_radians().cos();
        let kind: Vec<Kind> = (0..nv)
            .map(|v| match fdeg[v] {
                0 => Kind::Free,
                2 => {
                    let p = mesh.positions[v];
                    let d0 = (p - mesh.positions[fnb[v][0] as usize]).normalize_or_zero();
                    let d1 = (mesh.positions[fnb[v][1] as usize] - p).normalize_or_zero();
                    if d0.dot(d1) < cos_corner {
                        Kind::Corner
                    } else {
                        Kind::Line
                    }
                }
                _ => Kind::Corner,
            })
            .collect();
        let surface = Bvh::new((0..nt).map(|t| mesh.triangle_positions(t)).collect());
        let coarsest = triangle_size.iter().copied().fold(0.0, f64::max);
        let mut size = vec![0.0; nv];
        for (tri, &s) in mesh.triangles.iter().zip(triangle_size) {
            for &v in tri {
                size[v as usize] = f64::max(size[v as usize], s);
            }
        }
        for s in &mut size {
            if *s == 0.0 {
                *s = coarsest;
            }
        }
        let surface_size = triangle_size.to_vec();
        let lines = Bvh::new(segments);
        // An input vertex lies on its own triangles; line vertices find their segment in round 1.
        let hint = (0..nv)
            .map(|v| if kind[v] == Kind::Free && vout[v] != NONE { vout[v] / 3 } else { NONE })
            .collect();
        Ok(Self {
            pos: mesh.positions.clone(),
            kind,
            vout,
            tri: mesh.triangles.clone(),
            alive: vec![true; nt],
            opp,
            feat,
            surface,
            lines,
            size,
            hint,
            surface_size,
            line_size,
        })
    }

    /// Connectivity invariants (tests): opposites pair up reversed, outgoing half-edges live.
    #[cfg(test)]
    pub(super) fn check(&self) -> Result<(), String> {
        for h in 0..self.opp.len() as u32 {
            if !self.alive[h as usize / 3] {
                continue;
            }
            let o = self.opp[h as usize];
            if o != NONE {
                if !self.alive[o as usize / 3] {
                    return Err(format!("{h}: opposite {o} dead"));
                }
                if self.opp[o as usize] != h
                    || self.tail(o) != self.head(h)
                    || self.head(o) != self.tail(h)
                {
                    return Err(format!("{h}: bad opposite {o}"));
                }
                if self.feat[o as usize] != self.feat[h as usize] {
                    return Err(format!("{h}: feature flag differs from {o}"));
                }
            }
        }
        for (v, &h) in self.vout.iter().enumerate() {
            if h != NONE && (!self.alive[h as usize / 3] || self.tail(h) != v as u32) {
                return Err(format!("vertex {v}: bad outgoing {h}"));
            }
        }
        Ok(())
    }

    #[inline]
    fn tail(&self, h: u32) -> u32 {
        self.tri[h as usize / 3][h as usize % 3]
    }
    #[inline]
    fn head(&self, h: u32) -> u32 {
        self.tail(next(h))
    }
    #[inline]
    fn link(&mut self, a: u32, b: u32) {
        self.opp[a as usize] = b;
        if b != NONE {
            self.opp[b as usize] = a;
        }
    }
    fn len(&self, h: u32) -> f64 {
        (self.pos[self.tail(h) as usize] - self.pos[self.head(h) as usize]).length()
    }
    /// The target length of the edge of `h`: the mean of its ends' targets.
    fn target(&self, h: u32) -> f64 {
        0.5 * (self.size[self.tail(h) as usize] + self.size[self.head(h) as usize])
    }
    /// Length of the edge of `h` relative to its target.
    fn ratio(&self, h: u32) -> f64 {
        self.len(h) / self.target(h)
    }

    /// Outgoing half-edges of `v` in rotation order, and whether `v` is on the boundary.
    fn ring(&self, v: u32, out: &mut Vec<u32>) -> bool {
        out.clear();
        let h0 = self.vout[v as usize];
        if h0 == NONE {
            return false;
        }
        let mut h = h0;
        loop {
            out.push(h);
            let g = self.opp[prev(h) as usize];
            if g == NONE {
                break;
            }
            if g == h0 {
                return false;
            }
            h = g;
            if out.len() > 4096 {
                return false; // corrupted fan; callers treat it as a large closed ring
            }
        }
        // Hit the boundary: walk the other way from h0.
        let mut h = h0;
        loop {
            let g = self.opp[h as usize];
            if g == NONE {
                break;
            }
            h = next(g);
            out.insert(0, h);
            if out.len() > 4096 {
                break;
            }
        }
        true
    }

    /// The neighbours of `v` into `out`, in the order of [`EditMesh::ring`] (the heads of its
    /// outgoing half-edges, then on the boundary the far end of the incoming boundary edge), with
    /// `ring` as scratch; whether `v` is on the boundary.
    fn neighbours(&self, v: u32, ring: &mut Vec<u32>, out: &mut Vec<u32>) -> bool {
        let boundary = self.ring(v, ring);
        out.clear();
        out.extend(ring.iter().map(|&h| self.head(h)));
        if boundary {
            if let Some(&last) = ring.last() {
                out.push(self.tail(prev(last)));
            }
        }
        boundary
    }

    /// Visits the neighbours of `v` (those of [`EditMesh::neighbours`], in another order) without
    /// storing them, and returns their number and whether `v` is on the boundary: the flip pass
    /// asks this for every edge, where building the list would cost an allocation each.
    fn walk_neighbours(&self, v: u32, mut visit: impl FnMut(u32)) -> (usize, bool) {
        let h0 = self.vout[v as usize];
        if h0 == NONE {
            return (0, false);
        }
        // The same walk and the same 4096 cap as `ring`, so the counts agree with its list.
        let (mut h, mut count) = (h0, 0);
        let last = loop {
            visit(self.head(h));
            count += 1;
            let g = self.opp[prev(h) as usize];
            if g == NONE {
                break h;
            }
            if g == h0 || count > 4096 {
                return (count, false);
            }
            h = g;
        };
        let mut h = h0;
        loop {
            let g = self.opp[h as usize];
            if g == NONE {
                break;
            }
            h = next(g);
            visit(self.head(h));
            count += 1;
            if count > 4096 {
                break;
            }
        }
        visit(self.tail(prev(last)));
        (count + 1, true)
    }

    fn push_tri(&mut self, t: [u32; 3]) -> u32 {
        let id = self.tri.len() as u32;
        self.tri.push(t);
        self.alive.push(true);
        self.opp.extend_from_slice(&[NONE; 3]);
        self.feat.extend_from_slice(&[false; 3]);
        id
    }

    /// Splits the edge of half-edge `h` at its midpoint.
    fn split(&mut self, h: u32) {
        let (a, b) = (self.tail(h), self.head(h));
        let c = self.head(next(h));
        let hp = self.opp[h as usize];
        let f = self.feat[h as usize];
        let m = self.pos.len() as u32;
        self.pos.push(0.5 * (self.pos[a as usize] + self.pos[b as usize]));
        self.size.push(0.5 * (self.size[a as usize] + self.size[b as usize]));
        let kind = if f { Kind::Line } else { Kind::Free };
        self.kind.push(kind);
        // The midpoint lies on the primitive of an end of the same kind, or near it.
        let same = |v: u32| self.kind[v as usize] == kind && self.hint[v as usize] != NONE;
        let hint = [a, b].into_iter().find(|&v| same(v)).map_or(NONE, |v| self.hint[v as usize]);
        self.hint.push(hint);
        self.vout.push(NONE);
        let t0 = h / 3;
        let nh = next(h);
        let (x, xf) = (self.opp[nh as usize], self.feat[nh as usize]);
        self.tri[t0 as usize][(h % 3 + 1) as usize % 3] = m;
        let t2 = self.push_tri([m, b, c]);
        // t2: m→b (3t2), b→c (3t2+1), c→m (3t2+2).
        self.link(3 * t2 + 1, x);
        self.feat[3 * t2 as usize + 1] = xf;
        self.feat[nh as usize] = false;
        self.link(nh, 3 * t2 + 2);
        self.feat[3 * t2 as usize] = f;
        self.vout[b as usize] = 3 * t2 + 1;
        self.vout[m as usize] = 3 * t2;
        if hp == NONE {
            self.opp[3 * t2 as usize] = NONE;
            return;
        }
        let d = self.head(next(hp));
        let t1 = hp / 3;
        let php = prev(hp);
        let (y, yf) = (self.opp[php as usize], self.feat[php as usize]);
        self.tri[t1 as usize][(hp % 3) as usize] = m;
        let t3 = self.push_tri([b, m, d]);
        // t3: b→m (3t3), m→d (3t3+1), d→b (3t3+2).
        self.link(3 * t3 + 2, y);
        self.feat[3 * t3 as usize + 2] = yf;
        self.feat[php as usize] = false;
        self.link(php, 3 * t3 + 1);
        self.link(3 * t3, 3 * t2);
        self.feat[3 * t3 as usize] = f;
        // h (a→m) and hp (m→a) stay opposite.
        let _ = d;
    }

    /// Splits every edge longer than `hi` times its target, longest (relative to the target) first:
    /// longest-edge bisection keeps the triangles well shaped, where splitting in index order
    /// builds long fans that never settle. Returns the number of splits.
    pub(super) fn split_long(&mut self, hi: f64) -> usize {
        let mut count = 0;
        use std::collections::BinaryHeap;
        // Ratios are positive, so their bit patterns order like the values.
        let mut heap: BinaryHeap<(u64, u32, u32, u32)> = BinaryHeap::new();
        for h in 0..self.opp.len() as u32 {
            let o = self.opp[h as usize];
            if self.alive[h as usize / 3] && (o == NONE || h < o) {
                let l = self.ratio(h);
                if l > hi {
                    heap.push((l.to_bits(), h, self.tail(h), self.head(h)));
                }
            }
        }
        while let Some((_, h, a, b)) = heap.pop() {
            if !self.alive[h as usize / 3] || self.tail(h) != a || self.head(h) != b {
                continue;
            }
            let first_new = self.tri.len() as u32;
            let hp = self.opp[h as usize];
            self.split(h);
            count += 1;
            let mut touched = [NONE; 10];
            let mut n = 0;
            for g in [h, next(h)]
                .into_iter()
                .chain(if hp != NONE { [prev(hp), hp] } else { [NONE; 2] })
                .filter(|&g| g != NONE)
                .chain(3 * first_new..3 * self.tri.len() as u32)
            {
                touched[n] = g;
                n += 1;
            }
            for &g in &touched[..n] {
                let l = self.ratio(g);
                if l > hi {
                    heap.push((l.to_bits(), g, self.tail(g), self.head(g)));
                }
            }
        }
        count
    }

    /// Whether collapsing `h` (tail into head) is allowed; the checks of the module docs (no new
    /// edge longer than `hi` times its target). The checks are independent, so they run cheapest
    /// and most often failing first: on a graded mesh most short edges fail the length check,
    /// round after round (a tenth of all edges on `Dolphin_1`), and it needs only `a`'s ring.
    fn can_collapse(&self, h: u32, hi: f64, scratch: &mut Scratch) -> bool {
        let (a, b) = (self.tail(h), self.head(h));
        let feature = self.feat[h as usize];
        match self.kind[a as usize] {
            Kind::Corner => return false,
            Kind::Line if !feature => return false,
            Kind::Free if feature => return false,
            _ => {}
        }
        let hp = self.opp[h as usize];
        let c = self.head(next(h));
        let d = if hp == NONE { NONE } else { self.head(next(hp)) };
        let Scratch { ring, na, nb } = scratch;
        let pb = self.pos[b as usize];
        let (t0, t1) = (h / 3, if hp == NONE { NONE } else { hp / 3 });
        self.ring(a, ring);
        for &g in ring.iter() {
            let t = g / 3;
            if t == t0 || t == t1 {
                continue;
            }
            let other = self.head(g);
            let target = 0.5 * (self.size[other as usize] + self.size[b as usize]);
            if (self.pos[other as usize] - pb).length() > hi * target {
                return false;
            }
        }
        self.neighbours(a, ring, na);
        self.neighbours(b, ring, nb);
        // Link condition: the common neighbours are exactly the opposite vertices.
        let common = na.iter().filter(|v| nb.contains(v)).count();
        let expected = if d == NONE { 1 } else { 2 };
        if common != expected {
            return false;
        }
        for v in [c, d] {
            if v != NONE && self.walk_neighbours(v, |_| {}).0 <= 3 {
                return false;
            }
        }
        if na.len() + nb.len() < 7 {
            return false; // would leave a vertex of degree < 3
        }
        self.ring(a, ring);
        for &g in ring.iter() {
            let t = g / 3;
            if t == t0 || t == t1 {
                continue;
            }
            let [x, y, z] = self.tri[t as usize];
            let p = |v: u32| if v == a { pb } else { self.pos[v as usize] };
            let n_old =
                tri_normal(self.pos[x as usize], self.pos[y as usize], self.pos[z as usize]);
            let n_new = tri_normal(p(x), p(y), p(z));
            if n_old.dot(n_new) < 0.2 || n_new == DVec3::ZERO {
                return false;
            }
        }
        true
    }

    /// Collapses `h`, removing its tail vertex into its head (head keeps its position).
    fn collapse(&mut self, h: u32, scratch: &mut Vec<u32>) {
        let (a, b) = (self.tail(h), self.head(h));
        let hp = self.opp[h as usize];
        self.ring(a, scratch);
        let around: Vec<u32> = scratch.clone();
        let mut candidates = Vec::with_capacity(8);
        for (half, tri_dead) in [(h, h / 3), (hp, hp / 3)] {
            if half == NONE {
                continue;
            }
            let (n, p) = (next(half), prev(half));
            let (x, y) = (self.opp[n as usize], self.opp[p as usize]);
            let f = self.feat[n as usize] || self.feat[p as usize];
            if x != NONE {
                self.opp[x as usize] = y;
                self.feat[x as usize] = f;
                candidates.push(x);
            }
            if y != NONE {
                self.opp[y as usize] = x;
                self.feat[y as usize] = f;
                candidates.push(y);
            }
            self.alive[tri_dead as usize] = false;
        }
        for &g in &around {
            let t = g as usize / 3;
            if self.alive[t] {
                self.tri[t][g as usize % 3] = b;
            }
        }
        self.vout[a as usize] = NONE;
        // Repair the outgoing half-edges of the vertices that lost a triangle.
        let c = self.head(next(h));
        let d = if hp == NONE { NONE } else { self.head(next(hp)) };
        for v in [b, c, d] {
            if v == NONE {
                continue;
            }
            let cur = self.vout[v as usize];
            if cur != NONE && self.alive[cur as usize / 3] && self.tail(cur) == v {
                continue;
            }
            let found = candidates
                .iter()
                .flat_map(|&g| [g, next(g), prev(g)])
                .find(|&g| self.alive[g as usize / 3] && self.tail(g) == v);
            self.vout[v as usize] = found.unwrap_or(NONE);
        }
    }

    /// Collapses, in half-edge order, every edge shorter than `lo` times its target that
    /// [`EditMesh::can_collapse`] allows one way or the other. Returns the number of collapses.
    pub(super) fn collapse_short(&mut self, lo: f64, hi: f64) -> usize {
        let mut scratch = Scratch::default();
        let mut count = 0;
        for h in 0..self.opp.len() as u32 {
            let t = h as usize / 3;
            if !self.alive[t] {
                continue;
            }
            let o = self.opp[h as usize];
            if !(o == NONE || h < o) || self.ratio(h) >= lo {
                continue;
            }
            if self.can_collapse(h, hi, &mut scratch) {
                self.collapse(h, &mut scratch.ring);
                count += 1;
            } else if o != NONE && self.can_collapse(o, hi, &mut scratch) {
                self.collapse(o, &mut scratch.ring);
                count += 1;
            }
        }
        count
    }

    /// Valence and the valence aimed at (6 inside, 4 on the boundary) of `v`.
    fn valence(&self, v: u32) -> (i64, i64) {
        let (n, boundary) = self.walk_neighbours(v, |_| {});
        (n as i64, if boundary { 4 } else { 6 })
    }

    /// Flips, in half-edge order, every edge whose flip brings its four vertices closer to their
    /// aimed valence without folding a triangle. The valences are taken once for all vertices and
    /// retaken for the four of each flip, which are the only ones a flip changes. Returns the
    /// number of flips.
    pub(super) fn flip_to_valence(&mut self) -> usize {
        let mut valence: Vec<(i64, i64)> =
            (0..self.pos.len() as u32).into_par_iter().map(|v| self.valence(v)).collect();
        let mut count = 0;
        for h in 0..self.opp.len() as u32 {
            let o = self.opp[h as usize];
            if o == NONE || h > o || !self.alive[h as usize / 3] || self.feat[h as usize] {
                continue;
            }
            let (a, b) = (self.tail(h), self.head(h));
            let (c, d) = (self.head(next(h)), self.head(next(o)));
            if c == d {
                continue;
            }
            let vals = [a, b, c, d].map(|v| valence[v as usize]);
            if vals[0].0 <= 3 || vals[1].0 <= 3 {
                continue;
            }
            let dev = |x: &[(i64, i64)], delta: [i64; 4]| -> i64 {
                x.iter().zip(delta).map(|(&(n, t), dd)| (n + dd - t).abs()).sum()
            };
            if dev(&vals, [-1, -1, 1, 1]) >= dev(&vals, [0; 4]) {
                continue;
            }
            let mut adjacent = false;
            self.walk_neighbours(c, |u| adjacent |= u == d);
            if adjacent {
                continue;
            }
            let p = |v: u32| self.pos[v as usize];
            let n0 = tri_normal(p(a), p(b), p(c));
            let n1 = tri_normal(p(b), p(a), p(d));
            let m0 = tri_normal(p(c), p(a), p(d));
            let m1 = tri_normal(p(d), p(b), p(c));
            let avg = (n0 + n1).normalize_or_zero();
            if m0.dot(avg) < 0.5 || m1.dot(avg) < 0.5 || m0.dot(m1) < 0.5 {
                continue;
            }
            self.flip(h);
            for v in [a, b, c, d] {
                valence[v as usize] = self.valence(v);
            }
            count += 1;
        }
        count
    }

    fn flip(&mut self, h: u32) {
        let o = self.opp[h as usize];
        let (a, b) = (self.tail(h), self.head(h));
        let (c, d) = (self.head(next(h)), self.head(next(o)));
        let (t0, t1) = (h / 3, o / 3);
        let grab = |w: &Self, g: u32| (w.opp[g as usize], w.feat[g as usize]);
        let (ca, cf) = grab(self, prev(h));
        let (ad, af) = grab(self, next(o));
        let (db, df) = grab(self, prev(o));
        let (bc, bf) = grab(self, next(h));
        self.tri[t0 as usize] = [c, a, d];
        self.tri[t1 as usize] = [d, b, c];
        let (e0, e1) = (3 * t0, 3 * t1);
        for (g, (x, f)) in [(e0, (ca, cf)), (e0 + 1, (ad, af)), (e1, (db, df)), (e1 + 1, (bc, bf))]
        {
            self.link(g, x);
            self.feat[g as usize] = f;
        }
        self.link(e0 + 2, e1 + 2);
        self.feat[e0 as usize + 2] = false;
        self.feat[e1 as usize + 2] = false;
        self.vout[c as usize] = e0;
        self.vout[a as usize] = e0 + 1;
        self.vout[d as usize] = e1;
        self.vout[b as usize] = e1 + 1;
    }

    /// Tangential relaxation and projection of every vertex, Jacobi-style: each new position is
    /// computed from the old ones, so the vertices are independent and run in parallel, and the
    /// result does not depend on the number of threads.
    pub(super) fn relax_and_project(&mut self) {
        // Area-weighted vertex normals (in triangle order, as every round before).
        let mut normal = vec![DVec3::ZERO; self.pos.len()];
        for (t, tri) in self.tri.iter().enumerate() {
            if !self.alive[t] {
                continue;
            }
            let [a, b, c] = tri.map(|v| self.pos[v as usize]);
            let n = (b - a).cross(c - a);
            for &v in tri {
                normal[v as usize] += n;
            }
        }
        let moved: Vec<(DVec3, f64, u32)> = (0..self.pos.len() as u32)
            .into_par_iter()
            .map_init(Vec::new, |ring, v| self.relaxed(v, normal[v as usize], ring))
            .collect();
        for (v, (p, s, h)) in moved.into_iter().enumerate() {
            (self.pos[v], self.size[v], self.hint[v]) = (p, s, h);
        }
    }

    /// The new position and target of `v` (area-weighted normal `normal`, unnormalised), with
    /// `ring` as scratch: free vertices move to their neighbours' centroid in the tangent plane
    /// and onto the input surface, line vertices halfway to their line neighbours' midpoint and
    /// onto the input's feature lines; corners and removed vertices stay.
    fn relaxed(&self, v: u32, normal: DVec3, ring: &mut Vec<u32>) -> (DVec3, f64, u32) {
        let (p, s, hint) = (self.pos[v as usize], self.size[v as usize], self.hint[v as usize]);
        if self.vout[v as usize] == NONE {
            return (p, s, hint);
        }
        match self.kind[v as usize] {
            Kind::Corner => (p, s, hint),
            Kind::Free => {
                let boundary = self.ring(v, ring);
                if ring.is_empty() {
                    return (p, s, hint);
                }
                // The neighbours' sum in the order of `neighbours`, so it rounds as it did.
                let mut sum =
                    ring.iter().fold(DVec3::ZERO, |acc, &h| acc + self.pos[self.head(h) as usize]);
                let mut count = ring.len();
                if boundary {
                    sum += self.pos[self.tail(prev(ring[ring.len() - 1])) as usize];
                    count += 1;
                }
                let centroid = sum / count as f64;
                let n = normal.normalize_or_zero();
                let d = centroid - p;
                let q = p + (d - n * n.dot(d));
                match self.surface.closest_near(q, hint) {
                    Some(hit) => (hit.point, self.surface_size[hit.index as usize], hit.index),
                    None => (q, s, hint),
                }
            }
            Kind::Line => {
                self.ring(v, ring);
                let mut ends = [NONE; 2];
                let mut n_ends = 0;
                let mut add = |u: u32| {
                    // At most two distinct ends: a third makes the vertex stay.
                    if !ends[..n_ends.min(2)].contains(&u) {
                        if n_ends < 2 {
                            ends[n_ends] = u;
                        }
                        n_ends += 1;
                    }
                };
                for &g in ring.iter() {
                    if self.feat[g as usize] {
                        add(self.head(g));
                    }
                    // The incoming boundary half-edge is not in the ring's outgoing list.
                    let pv = prev(g);
                    if self.opp[pv as usize] == NONE && self.feat[pv as usize] {
                        add(self.tail(pv));
                    }
                }
                if n_ends != 2 {
                    return (p, s, hint);
                }
                let [e0, e1] = edge_key(ends[0], ends[1]);
                let q = 0.5 * (self.pos[e0 as usize] + self.pos[e1 as usize]);
                let q = p + 0.5 * (q - p);
                match self.lines.closest_near(q, hint) {
                    Some(hit) => (hit.point, self.line_size[hit.index as usize], hit.index),
                    None => (q, s, hint),
                }
            }
        }
    }

    /// The live triangles with compacted vertices, and the feature edges in the new indices.
    pub(super) fn finish(self) -> (TriMesh, Vec<[u32; 2]>) {
        let mut remap = vec![NONE; self.pos.len()];
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        let mut features = Vec::new();
        // Triangles in Z-order of their centres, vertices in order of first use: every later
        // stage walks neighbourhoods, and split order would scatter them through memory.
        let live: Vec<u32> =
            (0..self.tri.len() as u32).filter(|&t| self.alive[t as usize]).collect();
        let centres: Vec<DVec3> = live
            .iter()
            .map(|&t| {
                self.tri[t as usize].iter().map(|&v| self.pos[v as usize]).sum::<DVec3>() / 3.0
            })
            .collect();
        for k in morton_order(&centres) {
            let tri = &self.tri[live[k as usize] as usize];
            let mut out = [0u32; 3];
            for (k, &v) in tri.iter().enumerate() {
                if remap[v as usize] == NONE {
                    remap[v as usize] = positions.len() as u32;
                    positions.push(self.pos[v as usize]);
                }
                out[k] = remap[v as usize];
            }
            triangles.push(out);
        }
        for h in 0..self.opp.len() {
            let o = self.opp[h];
            if self.alive[h / 3] && self.feat[h] && (o == NONE || (h as u32) < o) {
                let (a, b) =
                    (remap[self.tail(h as u32) as usize], remap[self.head(h as u32) as usize]);
                features.push(edge_key(a, b));
            }
        }
        features.sort_unstable();
        features.dedup();
        (TriMesh { positions, triangles }, features)
    }
}
