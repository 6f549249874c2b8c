//! Maximum-weight matching on a general graph (Edmonds' blossom algorithm with dual variables),
//! the fallback of loop-aware triangle merging (paper section 7.1: "in cases of failure, we fall
//! back to the Blossom algorithm").
//!
//! This follows the primal-dual formulation of Galil ("Efficient algorithms for finding maximum
//! matching in graphs", 1986) in the O(n³) form popularised by J. van Rantwijk's reference
//! implementation: S/T labels, nested blossoms with their child cycles and connecting edges,
//! four kinds of dual update, and blossom expansion. Weights are integers so all dual arithmetic
//! is exact (the duals live in half-units: slack = y_i + y_j − 2w). With `max_cardinality` the
//! result is a maximum-weight matching among the matchings of largest size, which is a
//! maximum-weight perfect matching whenever a perfect matching exists.

const NIL: usize = usize::MAX;

/// An undirected edge `(i, j, weight)` between vertices `i ≠ j`.
pub type WeightedEdge = (usize, usize, i64);

/// Maximum-weight matching of the graph on `num_vertices` vertices; `mate[v]` is the partner of
/// `v` or `None`. Self-loops are ignored; parallel edges are allowed.
pub fn max_weight_matching(
    num_vertices: usize,
    edges: &[WeightedEdge],
    max_cardinality: bool,
) -> Vec<Option<usize>> {
    let edges: Vec<WeightedEdge> = edges
        .iter()
        .copied()
        .filter(|&(i, j, _)| i != j && i < num_vertices && j < num_vertices)
        .collect();
    if edges.is_empty() || num_vertices == 0 {
        return vec![None; num_vertices];
    }
    let mut m = Matcher::new(num_vertices, edges, max_cardinality);
    m.solve();
    (0..num_vertices).map(|v| (m.mate[v] != NIL).then(|| m.endpoint[m.mate[v]])).collect()
}

struct Matcher {
    nv: usize,
    edges: Vec<WeightedEdge>,
    max_cardinality: bool,
    /// endpoint[p] is the vertex at end p of edge p/2.
    endpoint: Vec<usize>,
    /// Per vertex, the remote endpoints (p) of its incident edges.
    neighbend: Vec<Vec<usize>>,
    /// Per vertex, the remote endpoint of its matched edge, or NIL.
    mate: Vec<usize>,
    /// Per top-level blossom (and vertex): 0 free, 1 S, 2 T; bit 4 marks during scanning.
    label: Vec<u8>,
    /// The endpoint through which a labelled blossom got its label.
    labelend: Vec<usize>,
    inblossom: Vec<usize>,
    blossomparent: Vec<usize>,
    blossomchilds: Vec<Vec<usize>>,
    blossombase: Vec<usize>,
    blossomendps: Vec<Vec<usize>>,
    bestedge: Vec<usize>,
    blossombestedges: Vec<Option<Vec<usize>>>,
    unusedblossoms: Vec<usize>,
    dualvar: Vec<i64>,
    allowedge: Vec<bool>,
    queue: Vec<usize>,
}

impl Matcher {
    fn new(nv: usize, edges: Vec<WeightedEdge>, max_cardinality: bool) -> Self {
        let maxweight = edges.iter().map(|e| e.2).max().unwrap_or(0).max(0);
        let mut endpoint = Vec::with_capacity(2 * edges.len());
        let mut neighbend = vec![Vec::new(); nv];
        for (k, &(i, j, _)) in edges.iter().enumerate() {
            endpoint.push(i);
            endpoint.push(j);
            neighbend[i].push(2 * k + 1);
            neighbend[j].push(2 * k);
        }
        let ne = edges.len();
        Self {
            nv,
            max_cardinality,
            endpoint,
            neighbend,
            mate: vec![NIL; nv],
            label: vec![0; 2 * nv],
            labelend: vec![NIL; 2 * nv],
            inblossom: (0..nv).collect(),
            blossomparent: vec![NIL; 2 * nv],
            blossomchilds: vec![Vec::new(); 2 * nv],
            blossombase: (0..nv).chain(std::iter::repeat_n(NIL, nv)).collect(),
            blossomendps: vec![Vec::new(); 2 * nv],
            bestedge: vec![NIL; 2 * nv],
            blossombestedges: vec![None; 2 * nv],
            unusedblossoms: (nv..2 * nv).rev().collect(),
            dualvar: std::iter::repeat_n(maxweight, nv).chain(std::iter::repeat_n(0, nv)).collect(),
            allowedge: vec![false; ne],
            queue: Vec::new(),
            edges,
        }
    }

    fn slack(&self, k: usize) -> i64 {
        let (i, j, w) = self.edges[k];
        self.dualvar[i] + self.dualvar[j] - 2 * w
    }

    /// The vertices inside (possibly nested) blossom `b`.
    fn leaves(&self, b: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack = vec![b];
        while let Some(t) = stack.pop() {
            if t < self.nv {
                out.push(t);
            } else {
                // Reverse so the leaves come out in child order (keeps runs reproducible).
                stack.extend(self.blossomchilds[t].iter().rev());
            }
        }
        out
    }

    fn assign_label(&mut self, w: usize, t: u8, p: usize) {
        // Iterative: a T label immediately gives the base's mate an S label.
        let (mut w, mut t, mut p) = (w, t, p);
        loop {
            let b = self.inblossom[w];
            debug_assert!(self.label[w] == 0 && self.label[b] == 0);
            self.label[w] = t;
            self.label[b] = t;
            self.labelend[w] = p;
            self.labelend[b] = p;
            self.bestedge[w] = NIL;
            self.bestedge[b] = NIL;
            if t == 1 {
                let leaves = self.leaves(b);
                self.queue.extend(leaves);
                return;
            }
            let base = self.blossombase[b];
            let mb = self.mate[base];
            debug_assert!(mb != NIL);
            w = self.endpoint[mb];
            t = 1;
            p = mb ^ 1;
        }
    }

    /// Traces back from S-vertices v and w to find a common base (a new blossom) or NIL (an
    /// augmenting path).
    fn scan_blossom(&mut self, v: usize, w: usize) -> usize {
        let mut path = Vec::new();
        let mut base = NIL;
        let (mut v, mut w) = (v, w);
        while v != NIL || w != NIL {
            let mut b = self.inblossom[v];
            if self.label[b] & 4 != 0 {
                base = self.blossombase[b];
                break;
            }
            path.push(b);
            self.label[b] = 5;
            if self.labelend[b] == NIL {
                v = NIL;
            } else {
                v = self.endpoint[self.labelend[b]];
                b = self.inblossom[v];
                v = self.endpoint[self.labelend[b]];
            }
            if w != NIL {
                std::mem::swap(&mut v, &mut w);
            }
        }
        for b in path {
            self.label[b] = 1;
        }
        base
    }

    fn add_blossom(&mut self, base: usize, k: usize) {
        let (mut v, mut w, _) = self.edges[k];
        let bb = self.inblossom[base];
        let mut bv = self.inblossom[v];
        let mut bw = self.inblossom[w];
        let b = self.unusedblossoms.pop().expect("at most n/2 blossoms exist at once");
        self.blossombase[b] = base;
        self.blossomparent[b] = NIL;
        self.blossomparent[bb] = b;
        let mut path = Vec::new();
        let mut endps = Vec::new();
        while bv != bb {
            self.blossomparent[bv] = b;
            path.push(bv);
            endps.push(self.labelend[bv]);
            v = self.endpoint[self.labelend[bv]];
            bv = self.inblossom[v];
        }
        path.push(bb);
        path.reverse();
        endps.reverse();
        endps.push(2 * k);
        while bw != bb {
            self.blossomparent[bw] = b;
            path.push(bw);
            endps.push(self.labelend[bw] ^ 1);
            w = self.endpoint[self.labelend[bw]];
            bw = self.inblossom[w];
        }
        self.label[b] = 1;
        self.labelend[b] = self.labelend[bb];
        self.dualvar[b] = 0;
        for leaf in self.leaves_of_children(&path) {
            if self.label[self.inblossom[leaf]] == 2 {
                // T-vertices inside the new blossom become S-vertices.
                self.queue.push(leaf);
            }
            self.inblossom[leaf] = b;
        }
        // The least-slack edge from the new blossom to each other S-blossom.
        let mut bestedgeto = vec![NIL; 2 * self.nv];
        for &sub in &path {
            let lists: Vec<usize> = match self.blossombestedges[sub].take() {
                Some(list) => list,
                None => self
                    .leaves(sub)
                    .iter()
                    .flat_map(|&u| self.neighbend[u].iter().map(|p| p / 2))
                    .collect(),
            };
            for kk in lists {
                let (mut i, mut j, _) = self.edges[kk];
                if self.inblossom[j] == b {
                    std::mem::swap(&mut i, &mut j);
                }
                let _ = i;
                let bj = self.inblossom[j];
                if bj != b
                    && self.label[bj] == 1
                    && (bestedgeto[bj] == NIL || self.slack(kk) < self.slack(bestedgeto[bj]))
                {
                    bestedgeto[bj] = kk;
                }
            }
            self.bestedge[sub] = NIL;
        }
        let list: Vec<usize> = bestedgeto.into_iter().filter(|&kk| kk != NIL).collect();
        let mut best = NIL;
        for &kk in &list {
            if best == NIL || self.slack(kk) < self.slack(best) {
                best = kk;
            }
        }
        self.bestedge[b] = best;
        self.blossombestedges[b] = Some(list);
        self.blossomchilds[b] = path;
        self.blossomendps[b] = endps;
    }

    fn leaves_of_children(&self, children: &[usize]) -> Vec<usize> {
        children.iter().flat_map(|&c| self.leaves(c)).collect()
    }

    fn expand_blossom(&mut self, b: usize, endstage: bool) {
        let childs = self.blossomchilds[b].clone();
        for &s in &childs {
            self.blossomparent[s] = NIL;
            if s < self.nv {
                self.inblossom[s] = s;
            } else if endstage && self.dualvar[s] == 0 {
                self.expand_blossom(s, endstage);
            } else {
                for leaf in self.leaves(s) {
                    self.inblossom[leaf] = s;
                }
            }
        }
        if !endstage && self.label[b] == 2 {
            // Relabel the children on the even-length path from the entry child to the base.
            let len = childs.len() as isize;
            let entrychild = self.inblossom[self.endpoint[self.labelend[b] ^ 1]];
            let mut j =
                childs.iter().position(|&c| c == entrychild).expect("entry child in blossom")
                    as isize;
            let (jstep, endptrick) = if j & 1 == 1 {
                j -= len;
                (1isize, 0usize)
            } else {
                (-1isize, 1usize)
            };
            let at = |v: &Vec<usize>, j: isize| v[j.rem_euclid(len) as usize];
            let endps = self.blossomendps[b].clone();
            let mut p = self.labelend[b];
            while j != 0 {
                let e1 = self.endpoint[p ^ 1];
                self.label[e1] = 0;
                let q = at(&endps, j - endptrick as isize);
                self.label[self.endpoint[q ^ endptrick ^ 1]] = 0;
                self.assign_label(e1, 2, p);
                self.allowedge[q / 2] = true;
                j += jstep;
                p = at(&endps, j - endptrick as isize) ^ endptrick;
                self.allowedge[p / 2] = true;
                j += jstep;
            }
            let bv = at(&childs, j);
            let e1 = self.endpoint[p ^ 1];
            self.label[e1] = 2;
            self.label[bv] = 2;
            self.labelend[e1] = p;
            self.labelend[bv] = p;
            self.bestedge[bv] = NIL;
            j += jstep;
            while at(&childs, j) != entrychild {
                let bv = at(&childs, j);
                if self.label[bv] == 1 {
                    j += jstep;
                    continue;
                }
                let mut found = NIL;
                for leaf in self.leaves(bv) {
                    if self.label[leaf] != 0 {
                        found = leaf;
                        break;
                    }
                }
                if found != NIL {
                    self.label[found] = 0;
                    let mb = self.mate[self.blossombase[bv]];
                    self.label[self.endpoint[mb]] = 0;
                    let le = self.labelend[found];
                    self.assign_label(found, 2, le);
                }
                j += jstep;
            }
        }
        self.label[b] = 0;
        self.labelend[b] = NIL;
        self.blossomchilds[b] = Vec::new();
        self.blossomendps[b] = Vec::new();
        self.blossombase[b] = NIL;
        self.blossombestedges[b] = None;
        self.bestedge[b] = NIL;
        self.unusedblossoms.push(b);
    }

    /// Swaps matched and unmatched edges on the path through blossom `b` from vertex `v` to the
    /// base, making `v` the new base.
    fn augment_blossom(&mut self, b: usize, v: usize) {
        let mut t = v;
        while self.blossomparent[t] != b {
            t = self.blossomparent[t];
        }
        if t >= self.nv {
            self.augment_blossom(t, v);
        }
        let len = self.blossomchilds[b].len() as isize;
        let i = self.blossomchilds[b].iter().position(|&c| c == t).expect("child in blossom");
        let mut j = i as isize;
        let (jstep, endptrick) = if i & 1 == 1 {
            j -= len;
            (1isize, 0usize)
        } else {
            (-1isize, 1usize)
        };
        while j != 0 {
            j += jstep;
            let t = self.blossomchilds[b][j.rem_euclid(len) as usize];
            let p =
                self.blossomendps[b][(j - endptrick as isize).rem_euclid(len) as usize] ^ endptrick;
            if t >= self.nv {
                let e = self.endpoint[p];
                self.augment_blossom(t, e);
            }
            j += jstep;
            let t = self.blossomchilds[b][j.rem_euclid(len) as usize];
            if t >= self.nv {
                let e = self.endpoint[p ^ 1];
                self.augment_blossom(t, e);
            }
            let (a, c) = (self.endpoint[p], self.endpoint[p ^ 1]);
            self.mate[a] = p ^ 1;
            self.mate[c] = p;
        }
        self.blossomchilds[b].rotate_left(i);
        self.blossomendps[b].rotate_left(i);
        self.blossombase[b] = self.blossombase[self.blossomchilds[b][0]];
        debug_assert_eq!(self.blossombase[b], v);
    }

    fn augment_matching(&mut self, k: usize) {
        let (v, w, _) = self.edges[k];
        for (mut s, mut p) in [(v, 2 * k + 1), (w, 2 * k)] {
            loop {
                let bs = self.inblossom[s];
                if bs >= self.nv {
                    self.augment_blossom(bs, s);
                }
                self.mate[s] = p;
                if self.labelend[bs] == NIL {
                    break;
                }
                let t = self.endpoint[self.labelend[bs]];
                let bt = self.inblossom[t];
                s = self.endpoint[self.labelend[bt]];
                let j = self.endpoint[self.labelend[bt] ^ 1];
                if bt >= self.nv {
                    self.augment_blossom(bt, j);
                }
                self.mate[j] = self.labelend[bt];
                p = self.labelend[bt] ^ 1;
            }
        }
    }

    /// Runs stages until one finds no augmenting path; each stage that finds one grows the
    /// matching by one edge, so there are at most `nv` of them.
    fn solve(&mut self) {
        for _stage in 0..self.nv {
            self.start_stage();
            if !self.grow_trees_until_augmented() {
                break;
            }
            self.expand_zero_dual_blossoms();
        }
    }

    /// Clears the labels, least-slack edges and tight-edge marks of the last stage and labels
    /// every exposed vertex S (the roots of this stage's alternating trees).
    fn start_stage(&mut self) {
        let nv = self.nv;
        self.label.iter_mut().for_each(|l| *l = 0);
        self.bestedge.iter_mut().for_each(|e| *e = NIL);
        for b in nv..2 * nv {
            self.blossombestedges[b] = None;
        }
        self.allowedge.iter_mut().for_each(|a| *a = false);
        self.queue.clear();
        for v in 0..nv {
            if self.mate[v] == NIL && self.label[self.inblossom[v]] == 0 {
                self.assign_label(v, 1, NIL);
            }
        }
    }

    /// Alternates scanning along tight edges with dual updates until an augmenting path is found
    /// and used (true) or the duals show the matching is optimal (false).
    fn grow_trees_until_augmented(&mut self) -> bool {
        loop {
            if self.scan_queue() {
                return true;
            }
            // No augmenting path with tight edges: the dual update that keeps feasibility.
            let (delta, step) = self.choose_dual_step();
            self.update_duals(delta);
            match step {
                DualStep::Optimum => return false,
                DualStep::FreeEdge(k) => {
                    self.allowedge[k] = true;
                    let (mut i, j, _) = self.edges[k];
                    if self.label[self.inblossom[i]] == 0 {
                        i = j;
                    }
                    self.queue.push(i);
                }
                DualStep::SEdge(k) => {
                    self.allowedge[k] = true;
                    let (i, _, _) = self.edges[k];
                    self.queue.push(i);
                }
                DualStep::Expand(b) => self.expand_blossom(b, false),
            }
        }
    }

    /// Scans the queued S-vertices' edges; true as soon as one completes an augmenting path
    /// (which is then applied).
    fn scan_queue(&mut self) -> bool {
        while let Some(v) = self.queue.pop() {
            for idx in 0..self.neighbend[v].len() {
                if self.scan_edge(v, self.neighbend[v][idx]) {
                    return true;
                }
            }
        }
        false
    }

    /// Looks at the edge from S-vertex `v` to the far endpoint `p`: a tight edge labels a free
    /// blossom T, closes a new blossom, or augments (true); a loose one may become the least-
    /// slack edge of its blossom or vertex.
    fn scan_edge(&mut self, v: usize, p: usize) -> bool {
        let k = p / 2;
        let w = self.endpoint[p];
        if self.inblossom[v] == self.inblossom[w] {
            return false;
        }
        let mut kslack = 0;
        if !self.allowedge[k] {
            kslack = self.slack(k);
            if kslack <= 0 {
                self.allowedge[k] = true;
            }
        }
        if self.allowedge[k] {
            let bw = self.inblossom[w];
            if self.label[bw] == 0 {
                self.assign_label(w, 2, p ^ 1);
            } else if self.label[bw] == 1 {
                let base = self.scan_blossom(v, w);
                if base == NIL {
                    self.augment_matching(k);
                    return true;
                }
                self.add_blossom(base, k);
            } else if self.label[w] == 0 {
                self.label[w] = 2;
                self.labelend[w] = p ^ 1;
            }
        } else if self.label[self.inblossom[w]] == 1 {
            let b = self.inblossom[v];
            if self.bestedge[b] == NIL || kslack < self.slack(self.bestedge[b]) {
                self.bestedge[b] = k;
            }
        } else if self.label[w] == 0
            && (self.bestedge[w] == NIL || kslack < self.slack(self.bestedge[w]))
        {
            self.bestedge[w] = k;
        }
        false
    }

    /// The largest dual change that keeps every slack non-negative and every blossom dual
    /// non-negative, and what it makes tight (the four kinds of Galil's update, in his order).
    fn choose_dual_step(&self) -> (i64, DualStep) {
        let nv = self.nv;
        let mut best: Option<(i64, DualStep)> = None;
        let mut offer = |d: i64, step: DualStep| {
            if best.as_ref().is_none_or(|b| d < b.0) {
                best = Some((d, step));
            }
        };
        if !self.max_cardinality {
            offer(*self.dualvar[..nv].iter().min().expect("nv > 0"), DualStep::Optimum);
        }
        for v in 0..nv {
            if self.label[self.inblossom[v]] == 0 && self.bestedge[v] != NIL {
                offer(self.slack(self.bestedge[v]), DualStep::FreeEdge(self.bestedge[v]));
            }
        }
        for b in 0..2 * nv {
            if self.blossomparent[b] == NIL && self.label[b] == 1 && self.bestedge[b] != NIL {
                offer(self.slack(self.bestedge[b]) / 2, DualStep::SEdge(self.bestedge[b]));
            }
        }
        for b in nv..2 * nv {
            if self.blossombase[b] != NIL && self.blossomparent[b] == NIL && self.label[b] == 2 {
                offer(self.dualvar[b], DualStep::Expand(b));
            }
        }
        // Nothing else bounds the update: maximum cardinality reached, one last update to reach
        // optimality.
        best.unwrap_or_else(|| {
            ((*self.dualvar[..nv].iter().min().expect("nv > 0")).max(0), DualStep::Optimum)
        })
    }

    /// Moves the duals by `delta`: S-vertices down and T-vertices up, top-level S-blossoms up
    /// and T-blossoms down, which keeps tight tree edges tight.
    fn update_duals(&mut self, delta: i64) {
        let nv = self.nv;
        for v in 0..nv {
            match self.label[self.inblossom[v]] {
                1 => self.dualvar[v] -= delta,
                2 => self.dualvar[v] += delta,
                _ => {}
            }
        }
        for b in nv..2 * nv {
            if self.blossombase[b] != NIL && self.blossomparent[b] == NIL {
                match self.label[b] {
                    1 => self.dualvar[b] += delta,
                    2 => self.dualvar[b] -= delta,
                    _ => {}
                }
            }
        }
    }

    /// End of stage: top-level S-blossoms whose dual reached zero are expanded.
    fn expand_zero_dual_blossoms(&mut self) {
        for b in self.nv..2 * self.nv {
            if self.blossomparent[b] == NIL
                && self.blossombase[b] != NIL
                && self.label[b] == 1
                && self.dualvar[b] == 0
            {
                self.expand_blossom(b, true);
            }
        }
    }
}

/// What a dual update makes tight (Galil's four kinds of update).
enum DualStep {
    /// Kind 1: the S-vertices' duals reach zero (or nothing else bounds the update): the
    /// matching is optimal.
    Optimum,
    /// Kind 2: an edge from an S-vertex to a free vertex.
    FreeEdge(usize),
    /// Kind 3: an edge between two S-blossoms.
    SEdge(usize),
    /// Kind 4: a T-blossom's dual reaches zero; it is expanded.
    Expand(usize),
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    /// Best (cardinality, weight) over all matchings, by exhaustive search.
    fn brute(n: usize, edges: &[WeightedEdge], maxcard: bool) -> (usize, i64) {
        fn go(
            v: usize,
            n: usize,
            adj: &[Vec<(usize, i64)>],
            used: &mut Vec<bool>,
            card: usize,
            w: i64,
            best: &mut Vec<(usize, i64)>,
        ) {
            if v == n {
                best.push((card, w));
                return;
            }
            if used[v] {
                return go(v + 1, n, adj, used, card, w, best);
            }
            go(v + 1, n, adj, used, card, w, best);
            used[v] = true;
            for &(u, wt) in &adj[v] {
                if !used[u] {
                    used[u] = true;
                    go(v + 1, n, adj, used, card + 1, w + wt, best);
                    used[u] = false;
                }
            }
            used[v] = false;
        }
        let mut adj = vec![Vec::new(); n];
        for &(i, j, w) in edges {
            adj[i].push((j, w));
            adj[j].push((i, w));
        }
        let mut all = Vec::new();
        go(0, n, &adj, &mut vec![false; n], 0, 0, &mut all);
        if maxcard {
            *all.iter().max().unwrap()
        } else {
            (0, all.iter().map(|a| a.1).max().unwrap())
        }
    }

    fn value(edges: &[WeightedEdge], mate: &[Option<usize>]) -> (usize, i64) {
        let mut card = 0;
        let mut w = 0;
        for (v, m) in mate.iter().enumerate() {
            if let Some(u) = *m {
                assert_eq!(mate[u], Some(v), "mate must be symmetric");
                if v < u {
                    card += 1;
                    // Parallel edges: the matching may use the heaviest of them.
                    w += edges
                        .iter()
                        .filter(|e| (e.0 == v && e.1 == u) || (e.0 == u && e.1 == v))
                        .map(|e| e.2)
                        .max()
                        .unwrap();
                }
            }
        }
        (card, w)
    }

    #[test]
    fn small_known_cases() {
        // Path a-b-c-d with a heavy middle edge: weight wants {b,c}, cardinality wants {ab, cd}.
        let e = [(0, 1, 5), (1, 2, 11), (2, 3, 5)];
        let m = max_weight_matching(4, &e, false);
        assert_eq!(m, vec![None, Some(2), Some(1), None]);
        let m = max_weight_matching(4, &e, true);
        assert_eq!(m, vec![Some(1), Some(0), Some(3), Some(2)]);
        // A triangle with a pendant forces a blossom.
        let e = [(0, 1, 6), (1, 2, 6), (0, 2, 6), (2, 3, 1)];
        let m = max_weight_matching(4, &e, true);
        assert_eq!(value(&e, &m).0, 2);
        assert!(max_weight_matching(0, &[], true).is_empty());
        assert_eq!(max_weight_matching(2, &[(0, 0, 3)], true), vec![None, None]);
    }

    #[test]
    fn agrees_with_brute_force_on_random_graphs() {
        let mut rng = StdRng::seed_from_u64(7);
        for case in 0..1500 {
            let n = rng.gen_range(1..=10);
            let p = rng.gen_range(0.15..0.9);
            let mut edges = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    if rng.gen_bool(p) {
                        let w =
                            if case % 3 == 0 { rng.gen_range(1..4) } else { rng.gen_range(1..100) };
                        edges.push((i, j, w));
                    }
                }
            }
            if edges.is_empty() {
                continue;
            }
            for maxcard in [false, true] {
                let mate = max_weight_matching(n, &edges, maxcard);
                let got = value(&edges, &mate);
                let want = brute(n, &edges, maxcard);
                if maxcard {
                    assert_eq!(got, want, "case {case} n={n} edges={edges:?}");
                } else {
                    assert_eq!(got.1, want.1, "case {case} n={n} edges={edges:?}");
                }
            }
        }
    }
}
