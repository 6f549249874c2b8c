//! Face clustering (paper section 6.4, "Face Clustering"; QuadExtraction's
//! `identify_seed_faces`, `process_uncluster_faces` and its merge rule): seeds at local CDF
//! maxima over an r-ring of faces, walls below the threshold, priority-queue region growing by
//! the distance between predicted chart centres (face centre + offset to the chart centre),
//! manifold clusters, no growth across sharp feature edges while any other growth is possible,
//! walls absorbed afterwards, adjacent clusters merged when more than half of their shared
//! boundary has CDF above 0.5 on both sides.

use super::{ExtractError, FieldValue};
use crate::mesh::TriMesh;
use glam::DVec3;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Clustering parameters (published defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterOptions {
    /// Vertex rings for the local-maximum test (published pipeline: 8; the paper: 5).
    pub ring_size: usize,
    /// Faces with CDF below this are walls (published: 0.1).
    pub threshold: f64,
    /// Boundary faces count as "confused" above this CDF (0.5).
    pub merge_cdf: f64,
}

impl Default for ClusterOptions {
    fn default() -> Self {
        Self { ring_size: 8, threshold: 0.1, merge_cdf: 0.5 }
    }
}

/// A clustering of the faces.
#[derive(Clone, Debug, PartialEq)]
pub struct Clustering {
    /// Cluster of every face, 0..count.
    pub face_cluster: Vec<u32>,
    /// Number of clusters.
    pub count: usize,
    /// Seed faces found (before merging).
    pub seeds: Vec<u32>,
}

const NONE: u32 = u32::MAX;

/// Clusters the faces of `mesh` from per-face fields; `features` are sharp edges as vertex pairs.
pub fn cluster_faces(
    mesh: &TriMesh,
    fields: &[FieldValue],
    features: &[[u32; 2]],
    options: &ClusterOptions,
) -> Result<Clustering, ExtractError> {
    let nf = mesh.triangles.len();
    if fields.len() != nf {
        return Err(ExtractError::FieldCount { values: fields.len(), faces: nf });
    }
    if nf == 0 {
        return Err(ExtractError::Mesh("no faces".into()));
    }
    let nv = mesh.positions.len();
    if let Some(t) = mesh.triangles.iter().position(|t| t.iter().any(|&v| v as usize >= nv)) {
        return Err(ExtractError::Mesh(format!("triangle {t} has a vertex index out of range")));
    }
    let feature: std::collections::HashSet<[u32; 2]> = features.iter().map(|e| [e[0].min(e[1]), e[0].max(e[1])]).collect();
    // Face adjacency across edges: (neighbour, crosses a feature).
    let mut edge_faces: HashMap<[u32; 2], Vec<u32>> = HashMap::with_capacity(3 * nf / 2);
    for (f, t) in mesh.triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            edge_faces.entry([a.min(b), a.max(b)]).or_default().push(f as u32);
        }
    }
    let mut adj: Vec<Vec<(u32, bool)>> = vec![Vec::with_capacity(3); nf];
    for (e, fs) in &edge_faces {
        if fs.len() == 2 {
            let sharp = feature.contains(e);
            adj[fs[0] as usize].push((fs[1], sharp));
            adj[fs[1] as usize].push((fs[0], sharp));
        }
    }
    let mut vertex_faces: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for (f, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            vertex_faces[v as usize].push(f as u32);
        }
    }
    let centre: Vec<DVec3> = (0..nf).map(|t| mesh.triangle_positions(t).iter().sum::<DVec3>() / 3.0).collect();
    let predicted: Vec<DVec3> = (0..nf).map(|f| centre[f] + fields[f].to_centre).collect();

    // Seeds: jittered CDF (QuadExtraction jitters by 1e-8 to break ties) equal to its r-ring
    // maximum, computed as r rounds of a face → vertex → face max filter.
    let jitter = |f: usize| ((f as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as f64 / (1u64 << 24) as f64 * 1e-8;
    let value: Vec<f64> = (0..nf).map(|f| fields[f].cdf + jitter(f)).collect();
    let mut ring_max = value.clone();
    let mut vmax = vec![f64::NEG_INFINITY; nv];
    for _ in 0..options.ring_size.max(1) {
        vmax.iter_mut().for_each(|m| *m = f64::NEG_INFINITY);
        for (f, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                vmax[v as usize] = vmax[v as usize].max(ring_max[f]);
            }
        }
        for (f, t) in mesh.triangles.iter().enumerate() {
            ring_max[f] = t.iter().map(|&v| vmax[v as usize]).fold(ring_max[f], f64::max);
        }
    }
    let seeds: Vec<u32> =
        (0..nf).filter(|&f| value[f] >= ring_max[f] && fields[f].cdf >= options.threshold).map(|f| f as u32).collect();

    let mut cluster = vec![NONE; nf];
    let mut seed_centre: Vec<DVec3> = Vec::with_capacity(seeds.len());
    for (k, &s) in seeds.iter().enumerate() {
        cluster[s as usize] = k as u32;
        seed_centre.push(predicted[s as usize]);
    }
    let wall: Vec<bool> = fields.iter().map(|v| v.cdf < options.threshold).collect();

    // Adding face g to cluster k keeps k manifold at g's vertices when, at every vertex of g that
    // k already touches, g shares an edge with a face of k (no pinch at a lone vertex).
    let manifold_ok = |cluster: &[u32], g: usize, k: u32| -> bool {
        let t = mesh.triangles[g];
        for i in 0..3 {
            let w = t[i];
            if !vertex_faces[w as usize].iter().any(|&h| cluster[h as usize] == k) {
                continue;
            }
            let (u, x) = (t[(i + 1) % 3], t[(i + 2) % 3]);
            let via = |a: u32, b: u32| {
                edge_faces.get(&[a.min(b), a.max(b)]).is_some_and(|fs| fs.iter().any(|&h| h as usize != g && cluster[h as usize] == k))
            };
            if !via(w, u) && !via(w, x) {
                return false;
            }
        }
        true
    };

    // Growth phases: (walls allowed, features crossable, manifold enforced).
    let phases = [(false, false, true), (true, false, true), (true, true, true), (true, true, false)];
    for &(walls, cross, manifold) in &phases {
        let mut heap: BinaryHeap<(Reverse<u64>, u32, u32)> = BinaryHeap::new();
        let push = |heap: &mut BinaryHeap<(Reverse<u64>, u32, u32)>, cluster: &[u32], f: usize| {
            let k = cluster[f];
            for &(g, sharp) in &adj[f] {
                let gi = g as usize;
                if cluster[gi] != NONE || (sharp && !cross) || (wall[gi] && !walls) {
                    continue;
                }
                let d = (predicted[gi] - seed_centre[k as usize]).length();
                heap.push((Reverse(d.to_bits()), g, k));
            }
        };
        for f in 0..nf {
            if cluster[f] != NONE {
                push(&mut heap, &cluster, f);
            }
        }
        while let Some((_, g, k)) = heap.pop() {
            let gi = g as usize;
            if cluster[gi] != NONE || (manifold && !manifold_ok(&cluster, gi, k)) {
                continue;
            }
            cluster[gi] = k;
            push(&mut heap, &cluster, gi);
        }
        if cluster.iter().all(|&c| c != NONE) {
            break;
        }
    }
    if seeds.is_empty() {
        // No face reaches the threshold: one cluster per connected component is all we can say.
        return Err(ExtractError::Mesh("no CDF maximum above the threshold: no chart seeds".into()));
    }
    // Faces in components without a seed stay unclustered; give them their own clusters.
    let mut extra = seeds.len() as u32;
    for f in 0..nf {
        if cluster[f] == NONE {
            let mut stack = vec![f];
            cluster[f] = extra;
            seed_centre.push(predicted[f]);
            while let Some(x) = stack.pop() {
                for &(g, _) in &adj[x] {
                    if cluster[g as usize] == NONE {
                        cluster[g as usize] = extra;
                        stack.push(g as usize);
                    }
                }
            }
            extra += 1;
        }
    }

    // Merge rule: per adjacent cluster pair, shared edges and those with both faces confused.
    let mut shared: HashMap<(u32, u32), (usize, usize)> = HashMap::new();
    for fs in edge_faces.values() {
        if fs.len() != 2 {
            continue;
        }
        let (a, b) = (cluster[fs[0] as usize], cluster[fs[1] as usize]);
        if a == b {
            continue;
        }
        let e = shared.entry((a.min(b), a.max(b))).or_default();
        e.0 += 1;
        if fields[fs[0] as usize].cdf > options.merge_cdf && fields[fs[1] as usize].cdf > options.merge_cdf {
            e.1 += 1;
        }
    }
    let mut parent: Vec<u32> = (0..extra).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let mut pairs: Vec<_> = shared.into_iter().collect();
    pairs.sort_unstable();
    for ((a, b), (total, confused)) in pairs {
        if 2 * confused > total {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
    let mut label = vec![NONE; extra as usize];
    let mut count = 0u32;
    let face_cluster = cluster
        .iter()
        .map(|&c| {
            let r = find(&mut parent, c) as usize;
            if label[r] == NONE {
                label[r] = count;
                count += 1;
            }
            label[r]
        })
        .collect();
    Ok(Clustering { face_cluster, count: count as usize, seeds })
}
