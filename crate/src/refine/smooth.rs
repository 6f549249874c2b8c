//! One smoothing sweep (Jacobi: every vertex reads the previous positions, so the result does
//! not depend on vertex order and the sweep runs in parallel).
//!
//! Rules, as the published `quad_smoothing`: fixed vertices stay; vertices on a traced side
//! path stay at their even arc-length spacing (what the along-the-line mean converges to);
//! vertices on another layout line (feature, boundary) take the mean of their neighbours on
//! that same line, so they move only along it (projection puts them back on the curve); other boundary vertices use
//! only boundary neighbours; interior vertices use the one-ring rule (odd valence: plain mean;
//! even valence: midpoints of opposite neighbour pairs weighted by 1/(|p_j − p_opp|² + 1e-12)).
//!
//! Winslow (the paper's choice, Knupp 1999): at a regular interior vertex with neighbours
//! n0..n3 in rotation order and face-diagonal vertices d0..d3 (d_i between n_i and n_{i+1}),
//! the finite-difference form of α x_ξξ − 2β x_ξη + γ x_ηη = 0 with x_ξ = (n0 − n2)/2,
//! x_η = (n1 − n3)/2, α = |x_η|², β = x_ξ·x_η, γ = |x_ξ|², x_ξη = (d0 − d1 + d2 − d3)/4 is
//! solved for the centre: x = (α(n0 + n2) + γ(n1 + n3) − 2β x_ξη) / (2(α + γ)). The surface is
//! handled by solving in 3-D and projecting afterwards. Irregular vertices fall back to the
//! one-ring rule, which the discrete Winslow stencil does not cover.

use super::subdivide::{RefiningMesh, Role};
use super::Smoothing;
use crate::mesh::{edge_key, NONE};
use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RingKind {
    /// Interior vertex, neighbours in rotation order.
    Closed,
    /// Boundary vertex (fan of faces that does not close).
    Open,
    /// Non-manifold fan: neighbours unordered.
    Unordered,
}

#[derive(Clone, Debug)]
struct Ring {
    kind: RingKind,
    /// Neighbours (rotation order unless `Unordered`).
    nbrs: Vec<u32>,
    /// For `Closed`: per pair (n_i, n_{i+1}) the vertex opposite the centre in their quad (NONE if not a quad).
    diag: Vec<u32>,
    /// Neighbours used by line and boundary vertices.
    line: Vec<u32>,
}

/// Vertex neighbourhoods of one subdivision level (the topology does not change within a level).
pub(super) struct Topology {
    rings: Vec<Ring>,
}

impl Topology {
    /// Builds the neighbourhoods of `work.mesh`.
    pub fn new(work: &RefiningMesh) -> Self {
        let mesh = &work.mesh;
        let nv = mesh.num_vertices();
        // (prev, next, diagonal) per face corner, grouped by vertex.
        let mut fans: Vec<Vec<[u32; 3]>> = vec![Vec::new(); nv];
        let mut edge_faces: HashMap<[u32; 2], u32> = HashMap::with_capacity(2 * mesh.num_corners());
        for face in mesh.faces() {
            let n = face.len();
            for i in 0..n {
                let d = if n == 4 { face[(i + 2) % 4] } else { NONE };
                fans[face[i] as usize].push([face[(i + n - 1) % n], face[(i + 1) % n], d]);
                *edge_faces.entry(edge_key(face[i], face[(i + 1) % n])).or_insert(0) += 1;
            }
        }
        let rings = fans
            .par_iter()
            .enumerate()
            .map(|(v, fan)| {
                let v = v as u32;
                let mut ring = order_fan(fan);
                ring.line = match work.role[v as usize] {
                    Role::Line(r) => ring
                        .nbrs
                        .iter()
                        .copied()
                        .filter(|&u| work.edge_root.get(&edge_key(v, u)) == Some(&r))
                        .collect(),
                    _ => ring
                        .nbrs
                        .iter()
                        .copied()
                        .filter(|&u| edge_faces.get(&edge_key(v, u)) == Some(&1))
                        .collect(),
                };
                ring
            })
            .collect();
        Self { rings }
    }
}

/// Orders the faces around a vertex: face j follows face i when prev_j == next_i.
fn order_fan(fan: &[[u32; 3]]) -> Ring {
    let unordered = || {
        let mut nbrs: Vec<u32> = fan.iter().flat_map(|c| [c[0], c[1]]).collect();
        nbrs.sort_unstable();
        nbrs.dedup();
        Ring { kind: RingKind::Unordered, nbrs, diag: Vec::new(), line: Vec::new() }
    };
    let k = fan.len();
    if k == 0 {
        return unordered();
    }
    let follower = |i: usize| {
        let mut it = (0..k).filter(|&j| fan[j][0] == fan[i][1]);
        let first = it.next();
        if it.next().is_some() {
            None
        } else {
            first
        }
    };
    let starts: Vec<usize> = (0..k).filter(|&i| !fan.iter().any(|c| c[1] == fan[i][0])).collect();
    let (start, closed) = match starts.len() {
        0 => (0, true),
        1 => (starts[0], false),
        _ => return unordered(),
    };
    let mut order = Vec::with_capacity(k);
    let mut seen = vec![false; k];
    let mut i = start;
    loop {
        if seen[i] {
            return unordered();
        }
        seen[i] = true;
        order.push(i);
        if order.len() == k {
            break;
        }
        match follower(i) {
            Some(j) => i = j,
            None => return unordered(),
        }
    }
    if closed {
        if fan[order[k - 1]][1] != fan[order[0]][0] {
            return unordered();
        }
        let nbrs = order.iter().map(|&i| fan[i][0]).collect();
        let diag = order.iter().map(|&i| fan[i][2]).collect();
        Ring { kind: RingKind::Closed, nbrs, diag, line: Vec::new() }
    } else {
        let mut nbrs: Vec<u32> = order.iter().map(|&i| fan[i][0]).collect();
        nbrs.push(fan[order[k - 1]][1]);
        Ring { kind: RingKind::Open, nbrs, diag: Vec::new(), line: Vec::new() }
    }
}

fn mean(p: &[DVec3], ids: &[u32]) -> Option<DVec3> {
    if ids.is_empty() {
        return None;
    }
    Some(ids.iter().map(|&u| p[u as usize]).sum::<DVec3>() / ids.len() as f64)
}

/// The published one-ring rule for an interior vertex with neighbours in rotation order.
fn one_ring(p: &[DVec3], nbrs: &[u32]) -> Option<DVec3> {
    let n = nbrs.len();
    if n == 0 || n % 2 == 1 {
        return mean(p, nbrs);
    }
    let (mut sum, mut wsum) = (DVec3::ZERO, 0.0);
    for j in 0..n / 2 {
        let (a, b) = (p[nbrs[j] as usize], p[nbrs[j + n / 2] as usize]);
        let w = 1.0 / ((a - b).length_squared() + 1e-12);
        sum += w * 0.5 * (a + b);
        wsum += w;
    }
    Some(sum / wsum)
}

/// Discrete Winslow at a regular interior vertex (see the module docs).
fn winslow(p: &[DVec3], ring: &Ring) -> Option<DVec3> {
    if ring.nbrs.len() != 4 || ring.diag.contains(&NONE) {
        return None;
    }
    let n = |i: usize| p[ring.nbrs[i] as usize];
    let d = |i: usize| p[ring.diag[i] as usize];
    let (xi, eta) = (0.5 * (n(0) - n(2)), 0.5 * (n(1) - n(3)));
    let (alpha, beta, gamma) = (eta.length_squared(), xi.dot(eta), xi.length_squared());
    let denom = 2.0 * (alpha + gamma);
    if denom.is_nan() || denom <= 1e-300 {
        return None;
    }
    let cross = 0.25 * (d(0) - d(1) + d(2) - d(3));
    Some((alpha * (n(0) + n(2)) + gamma * (n(1) + n(3)) - 2.0 * beta * cross) / denom)
}

/// One Jacobi sweep of the chosen rule over all movable vertices.
pub(super) fn smooth(work: &mut RefiningMesh, topo: &Topology, rule: Smoothing) {
    let p = &work.mesh.positions;
    let (role, param) = (&work.role, &work.param);
    let next: Vec<DVec3> = (0..p.len())
        .into_par_iter()
        .map(|v| {
            let ring = &topo.rings[v];
            let moved = match role[v] {
                Role::Fixed => None,
                // Evenly spaced by arc length on its path already (see `RefiningMesh::param`).
                Role::Line(_) if param[v].is_finite() => None,
                Role::Line(_) => mean(p, &ring.line),
                Role::Surface(_) => match ring.kind {
                    RingKind::Closed => match rule {
                        Smoothing::Winslow => winslow(p, ring).or_else(|| one_ring(p, &ring.nbrs)),
                        Smoothing::OneRing => one_ring(p, &ring.nbrs),
                    },
                    RingKind::Open => mean(p, &ring.line),
                    RingKind::Unordered => mean(p, &ring.line).or_else(|| mean(p, &ring.nbrs)),
                },
            };
            moved.filter(|q| q.is_finite()).unwrap_or(p[v])
        })
        .collect();
    work.mesh.positions = next;
}
