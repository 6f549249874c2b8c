//! Cluster boundaries on the triangle mesh (paper section 6.4, "Layout Extraction": chart
//! boundaries are obtained by traversing cluster boundaries): boundary half-edges, their loops
//! per cluster, and the patch corners on them. Shared by the topology repair at the end of
//! clustering ([`super::cluster`]) and by layout tracing ([`super::layout`]).
//!
//! A vertex is a patch corner when three or more clusters meet there, when it lies on the mesh
//! boundary and two clusters meet there, or when the mesh boundary turns there by more than
//! [`BOUNDARY_CORNER_DEG`] (a one-chart open grid still has four corners).

use super::adjacency::TriAdjacency;
use crate::mesh::{head, next, prev, tail, NONE};
use glam::DVec3;
use rayon::prelude::*;

/// Mesh-boundary vertices turning by more than this (degrees) are corners.
pub const BOUNDARY_CORNER_DEG: f64 = 40.0;

/// One boundary loop of one cluster.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Loop {
    /// Its cluster.
    pub cluster: u32,
    /// A half-edge of it; a corner's outgoing half-edge when the loop has corners.
    pub first: u32,
    /// Number of half-edges.
    pub len: u32,
    /// Number of corner vertices met (with repetition).
    pub corners: u32,
}

/// Boundary structure of a face labelling.
#[derive(Clone, Debug)]
pub struct Boundaries {
    /// Per vertex: a patch corner.
    pub is_corner: Vec<bool>,
    /// Per half-edge: the next half-edge of its cluster's boundary loop ([`NONE`] if interior).
    pub succ: Vec<u32>,
    /// All loops.
    pub loops: Vec<Loop>,
    /// Per cluster, its loop ids.
    pub cluster_loops: Vec<Vec<u32>>,
}

impl Boundaries {
    /// Boundaries of the labelling `label` (values < `count`) of the triangles `tris`.
    pub fn new(
        tris: &[[u32; 3]],
        positions: &[DVec3],
        adj: &TriAdjacency,
        label: &[u32],
        count: usize,
    ) -> Self {
        let nh = adj.twin.len();
        let nv = positions.len();
        let is_bnd = |h: u32| {
            let t = adj.twin[h as usize];
            t == NONE || label[(t / 3) as usize] != label[(h / 3) as usize]
        };
        let cos_turn = BOUNDARY_CORNER_DEG.to_radians().cos();
        let is_corner: Vec<bool> = (0..nv as u32)
            .into_par_iter()
            .map(|v| {
                let out = adj.out(v);
                let mut seen = [NONE; 3];
                let mut n = 0;
                let (mut out_b, mut in_b, mut nb) = (NONE, NONE, 0);
                for &h in out {
                    let k = label[(h / 3) as usize];
                    if !seen[..n].contains(&k) && n < 3 {
                        seen[n] = k;
                        n += 1;
                    }
                    if adj.twin[h as usize] == NONE {
                        out_b = h;
                        nb += 1;
                    }
                    if adj.twin[prev(h) as usize] == NONE {
                        in_b = prev(h);
                        nb += 1;
                    }
                }
                if n >= 3 {
                    return true;
                }
                if nb == 0 {
                    return false;
                }
                if n >= 2 || nb != 2 || out_b == NONE || in_b == NONE {
                    return true;
                }
                let p = positions[tail(tris, in_b) as usize];
                let q = positions[head(tris, out_b) as usize];
                let x = positions[v as usize];
                let (d0, d1) = ((x - p).normalize_or_zero(), (q - x).normalize_or_zero());
                d0.dot(d1) < cos_turn
            })
            .collect();
        let succ: Vec<u32> = (0..nh as u32)
            .into_par_iter()
            .map(|h| {
                if !is_bnd(h) {
                    return NONE;
                }
                // Rotate around the head inside the cluster until the next boundary half-edge.
                let mut g = next(h);
                let limit = adj.out(head(tris, h)).len() + 1;
                for _ in 0..limit {
                    if is_bnd(g) {
                        return g;
                    }
                    g = next(adj.twin[g as usize]);
                }
                NONE
            })
            .collect();
        let mut loop_of = vec![NONE; nh];
        let mut loops = Vec::new();
        let mut cluster_loops = vec![Vec::new(); count];
        for h0 in 0..nh as u32 {
            if succ[h0 as usize] == NONE || loop_of[h0 as usize] != NONE {
                continue;
            }
            let id = loops.len() as u32;
            let (mut len, mut corners, mut first) = (0u32, 0u32, h0);
            let mut h = h0;
            loop {
                loop_of[h as usize] = id;
                len += 1;
                if is_corner[tail(tris, h) as usize] {
                    if corners == 0 {
                        first = h;
                    }
                    corners += 1;
                }
                h = succ[h as usize];
                if h == NONE || h == h0 || loop_of[h as usize] != NONE {
                    break;
                }
            }
            let k = label[(h0 / 3) as usize];
            loops.push(Loop { cluster: k, first, len, corners });
            if let Some(c) = cluster_loops.get_mut(k as usize) {
                c.push(id);
            }
        }
        Self { is_corner, succ, loops, cluster_loops }
    }

    /// The half-edges of loop `l` from its first.
    pub fn loop_halfedges(&self, l: u32) -> impl Iterator<Item = u32> + '_ {
        let lp = self.loops[l as usize];
        let mut h = lp.first;
        (0..lp.len).map(move |_| {
            let cur = h;
            h = self.succ[h as usize];
            cur
        })
    }
}
