//! Face clustering (paper section 6.4, "Face Clustering"; QuadExtraction's
//! `identify_seed_faces`, `process_uncluster_faces` and its merge rule), the step between the
//! fields at triangle centres ([`super::source`]) and layout tracing ([`super::trace`]): seeds
//! at local CDF maxima over an r-ring of faces, walls below the threshold, priority-queue region
//! growing by the distance between predicted chart centres (face centre + offset to the chart
//! centre), manifold clusters, no growth across sharp feature edges while any other growth is
//! possible, walls absorbed afterwards, adjacent clusters merged when more than half of their
//! shared boundary has CDF above 0.5 on both sides.
//!
//! Additions to the published recipe, all resolution-independent: (1) a higher face inside the
//! r-ring suppresses a maximum only when it predicts the same chart centre, and maxima whose
//! topographic persistence (peak CDF minus the highest saddle to a higher peak) reaches
//! `min_persistence` are seeds too, so a chart only a few triangles wide is not suppressed by a
//! neighbour's maximum inside the r-ring (the published ring size presumes charts many rings
//! wide); (2) growth orders candidates by their centre distance in bands of a few edge lengths
//! and, within a band, prefers plain faces, then crossing a feature edge, then entering a wall,
//! so a chart cut by a feature line its CDF does not see is still grown by its own seed before
//! neighbours tunnel through the walls, while a neighbour predicting a far centre never takes a
//! chart's faces only because it reaches them without crossing a feature; (3) adjacent clusters
//! whose mean predicted chart centres coincide are merged (one chart whose peak was sampled
//! twice: closer than 0.3 × the distance between the clusters and their radius); (4) each seed's distance band
//! is at most half the distance to the nearest other chart's seed centre, so neighbouring
//! small charts are told apart by distance before growth level. Last, clusters no polygon can
//! represent are merged into a neighbour: islands inside one other cluster, regions a cluster
//! encloses, and disks with fewer than three corners.

use super::adjacency::TriAdjacency;
use super::boundary::Boundaries;
use super::min_queue::MinQueue;
use super::{ExtractError, FieldValue};
use crate::mesh::TriMesh;
use crate::mesh::{find_root, packed_edge_key, NONE};
use glam::DVec3;
use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Clustering parameters (published defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterOptions {
    /// Vertex rings for the local-maximum test (published pipeline: 8; the paper: 5).
    pub ring_size: usize,
    /// Faces with CDF below this are walls (published: 0.1).
    pub threshold: f64,
    /// Boundary faces count as "confused" above this CDF (0.5).
    pub merge_cdf: f64,
    /// Maxima at least this persistent are seeds whatever the r-ring says (≥ 1 disables).
    pub min_persistence: f64,
    /// Region-growing priority adds the distance of predicted dual-chart centres (the paper's
    /// densified path: ‖c_f,c − c_s,c‖ + ‖c_f,dc − c_s,dc‖).
    pub dual_priority: bool,
}

impl Default for ClusterOptions {
    fn default() -> Self {
        Self {
            ring_size: 8,
            threshold: 0.1,
            merge_cdf: 0.5,
            min_persistence: 0.3,
            dual_priority: false,
        }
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

/// Clusters the faces of `mesh` from per-face fields; `features` are sharp edges as vertex pairs.
pub fn cluster_faces(
    mesh: &TriMesh,
    fields: &[FieldValue],
    features: &[[u32; 2]],
    options: &ClusterOptions,
) -> Result<Clustering, ExtractError> {
    cluster_faces_with(mesh, &TriAdjacency::checked(mesh)?, fields, features, options)
}

/// [`cluster_faces`] on the adjacency `adj` of `mesh`, built once by a caller that also traces.
pub fn cluster_faces_with(
    mesh: &TriMesh,
    adj: &TriAdjacency,
    fields: &[FieldValue],
    features: &[[u32; 2]],
    options: &ClusterOptions,
) -> Result<Clustering, ExtractError> {
    let nf = mesh.triangles.len();
    if fields.len() != nf {
        return Err(ExtractError::FieldCount { values: fields.len(), faces: nf });
    }
    if nf == 0 || !adj.fits(mesh) {
        return Err(ExtractError::Mesh("the adjacency does not belong to this mesh".into()));
    }
    let tris = &mesh.triangles;
    let sharp = adj.mark_edges(tris, features);
    // Non-finite values (a broken field source) count as walls, not as panics.
    let cdf: Vec<f64> =
        fields.par_iter().map(|v| if v.cdf.is_finite() { v.cdf } else { 0.0 }).collect();
    // Connected parts of the surface are clustered independently: their own mean edge sets the
    // growth band, and seeds on another part (a tyre inside its wheel arch) do not narrow it.
    // Labelling the parts is a sequential union-find, so it runs beside the seed search.
    let ((part, part_edge), (faces, seeds)) = rayon::join(
        || {
            let (part, parts) = crate::mesh::face_components(mesh.num_vertices(), tris.iter());
            let part_edge = mean_edge_lengths(mesh, &part, parts);
            (part, part_edge)
        },
        || {
            let faces = FacePredictions::new(mesh, fields, options.dual_priority);
            let seeds =
                find_seeds(tris, adj, &cdf, &faces.centres, &faces.predicted(options), options);
            (faces, seeds)
        },
    );
    let predicted = faces.predicted(options);
    if seeds.is_empty() {
        return Err(ExtractError::Mesh(
            "no CDF maximum above the threshold: no chart seeds".into(),
        ));
    }
    let mut cluster = grown_clusters(
        tris,
        adj,
        &sharp,
        &cdf,
        &faces.centres,
        &predicted,
        &seeds,
        &part,
        &part_edge,
        options,
    );
    let extra = label_unseeded(adj, &mut cluster, seeds.len() as u32);
    let shared = shared_boundaries(adj, &cluster, &cdf, options.merge_cdf);
    let mut parent: Vec<u32> = (0..extra).collect();
    merge_confused(&shared, &mut parent);
    merge_same_centre(&shared, &cluster, &faces, &predicted, options.dual_priority, &mut parent);
    let (label, count) = dense_roots(&mut parent);
    let mut face_cluster: Vec<u32> = cluster.par_iter().map(|&c| label[c as usize]).collect();
    let count = repair_topology(mesh, adj, &mut face_cluster, count as usize);
    Ok(Clustering { face_cluster, count, seeds })
}

/// Per face, its centre, area and the chart centres its fields predict.
struct FacePredictions {
    centres: Vec<DVec3>,
    areas: Vec<f64>,
    /// Face centre + offset to the chart centre.
    centre: Vec<DVec3>,
    /// Face centre + offset to the dual-chart centre; empty unless the priority uses it.
    dual: Vec<DVec3>,
}

impl FacePredictions {
    /// The predictions of `fields` on `mesh` (non-finite offsets read as zero); the dual
    /// centres only with `dual_priority`.
    fn new(mesh: &TriMesh, fields: &[FieldValue], dual_priority: bool) -> Self {
        let nf = mesh.triangles.len();
        let finite = |p: DVec3| if p.is_finite() { p } else { DVec3::ZERO };
        // One pass over the corners gives centres, predicted centres and areas: the vertex
        // reads are scattered, so each extra pass costs cache misses, not arithmetic.
        let (centres, (areas, predicted_centre)): (Vec<_>, (Vec<_>, Vec<_>)) = (0..nf)
            .into_par_iter()
            .map(|f| {
                let [a, b, c] = mesh.triangle_positions(f);
                let centre = (a + b + c) / 3.0;
                (
                    centre,
                    (0.5 * (b - a).cross(c - a).length(), centre + finite(fields[f].to_centre)),
                )
            })
            .unzip();
        // Dual centres apart: region growing reads only the chart centres unless the
        // priority is the densified one, and half the bytes per face is half the cache
        // misses there.
        let predicted_dual: Vec<DVec3> = match dual_priority {
            true => {
                centres.par_iter().zip(fields).map(|(&c, v)| c + finite(v.to_dual_centre)).collect()
            }
            false => Vec::new(),
        };
        Self { centres, areas, centre: predicted_centre, dual: predicted_dual }
    }

    /// The predictions as the priority reads them.
    fn predicted(&self, options: &ClusterOptions) -> Predicted<'_> {
        Predicted { centre: &self.centre, dual: &self.dual, use_dual: options.dual_priority }
    }
}

/// Cluster per face after region growing from `seeds` (cluster k at seed k, [`NONE`] where no
/// seed reaches), each seed's band set by its part's mean edge (`part`, `part_edge`).
#[allow(clippy::too_many_arguments)]
fn grown_clusters(
    tris: &[[u32; 3]],
    adj: &TriAdjacency,
    sharp: &[bool],
    cdf: &[f64],
    centres: &[DVec3],
    predicted: &Predicted,
    seeds: &[u32],
    part: &[u32],
    part_edge: &[f64],
    options: &ClusterOptions,
) -> Vec<u32> {
    let mut cluster = vec![NONE; tris.len()];
    let mut seed_centre: Vec<[DVec3; 2]> = Vec::with_capacity(seeds.len());
    for (k, &s) in seeds.iter().enumerate() {
        cluster[s as usize] = k as u32;
        seed_centre.push(predicted.both(s as usize));
    }
    let wall: Vec<bool> = cdf.par_iter().map(|&v| v < options.threshold).collect();
    let seed_position: Vec<DVec3> = seeds.iter().map(|&s| centres[s as usize]).collect();
    let seed_part: Vec<u32> = seeds.iter().map(|&s| part[s as usize]).collect();
    let widths: Vec<f64> =
        seed_part.iter().map(|&p| GROWTH_BAND_EDGES * part_edge[p as usize]).collect();
    let band = growth_bands(&seed_centre, &seed_position, &seed_part, &widths);
    grow(tris, adj, sharp, &wall, predicted, &seed_centre, &band, &mut cluster);
    cluster
}

/// Gives the faces no seed reached (components without a seed) their own clusters, one per
/// edge-connected region, numbered from `first`; returns the number of clusters.
fn label_unseeded(adj: &TriAdjacency, cluster: &mut [u32], first: u32) -> u32 {
    // Faces in components without a seed stay unclustered; give them their own clusters.
    let mut extra = first;
    let mut stack = Vec::new();
    for f in 0..cluster.len() {
        if cluster[f] == NONE {
            cluster[f] = extra;
            stack.push(f as u32);
            while let Some(x) = stack.pop() {
                for i in 0..3 {
                    let t = adj.twin[(3 * x + i) as usize];
                    if t != NONE && cluster[(t / 3) as usize] == NONE {
                        cluster[(t / 3) as usize] = extra;
                        stack.push(t / 3);
                    }
                }
            }
            extra += 1;
        }
    }
    extra
}

/// Every edge between two clusters as (cluster pair key, smaller in the high half; whether
/// both its faces have CDF above `merge_cdf`), sorted.
fn shared_boundaries(
    adj: &TriAdjacency,
    cluster: &[u32],
    cdf: &[f64],
    merge_cdf: f64,
) -> Vec<(u64, bool)> {
    let mut shared: Vec<(u64, bool)> = (0..3 * cluster.len() as u32)
        .into_par_iter()
        .filter_map(|h| {
            let t = adj.twin[h as usize];
            if t == NONE || t < h {
                return None;
            }
            let (f, g) = ((h / 3) as usize, (t / 3) as usize);
            let (a, b) = (cluster[f], cluster[g]);
            (a != b).then(|| (packed_edge_key(a, b), cdf[f] > merge_cdf && cdf[g] > merge_cdf))
        })
        .collect();
    shared.par_sort_unstable();
    shared
}

/// The merge rule: unites (in `parent`) each adjacent cluster pair of `shared` when more than
/// half of their shared edges have both faces confused.
fn merge_confused(shared: &[(u64, bool)], parent: &mut [u32]) {
    let mut i = 0;
    while i < shared.len() {
        let key = shared[i].0;
        let (mut total, mut confused) = (0usize, 0usize);
        while i < shared.len() && shared[i].0 == key {
            total += 1;
            confused += shared[i].1 as usize;
            i += 1;
        }
        if 2 * confused > total {
            let (a, b) = ((key >> 32) as u32, key as u32);
            let (ra, rb) = (find_root(parent, a), find_root(parent, b));
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
}

/// Unites (in `parent`) adjacent clusters that predict the same chart centre.
fn merge_same_centre(
    shared: &[(u64, bool)],
    cluster: &[u32],
    faces: &FacePredictions,
    predicted: &Predicted,
    dual_priority: bool,
    parent: &mut [u32],
) {
    // Clusters that predict the same chart centre are one chart cut by a second seed (a small
    // chart's peak sampled twice): merge adjacent pairs whose mean predicted centres are closer
    // than a fraction of both the distance between the clusters' own centroids and the smaller
    // one's radius √(area/π). The radius alone exceeds the distance between neighbouring
    // centres on long thin charts; the distance alone merges small noisy fragments into
    // whichever neighbour lies beyond them.
    let extra = parent.len();
    let mut sum = vec![[DVec3::ZERO; 2]; extra];
    let mut area = vec![0.0f64; extra];
    let mut place = vec![DVec3::ZERO; extra];
    for (f, &w) in faces.areas.iter().enumerate() {
        let k = cluster[f] as usize;
        let [c, d] = predicted.both(f);
        sum[k][0] += c * w;
        sum[k][1] += d * w;
        place[k] += faces.centres[f] * w;
        area[k] += w;
    }
    let mut j = 0;
    while j < shared.len() {
        let key = shared[j].0;
        while j < shared.len() && shared[j].0 == key {
            j += 1;
        }
        let (a, b) = ((key >> 32) as usize, (key & 0xffff_ffff) as usize);
        if area[a] <= 0.0 || area[b] <= 0.0 {
            continue;
        }
        let mean = |k: usize, i: usize| sum[k][i] / area[k];
        let mut d = (mean(a, 0) - mean(b, 0)).length();
        if dual_priority {
            d += (mean(a, 1) - mean(b, 1)).length();
        }
        let apart = (place[a] / area[a] - place[b] / area[b]).length();
        let radius = (area[a].min(area[b]) / std::f64::consts::PI).sqrt();
        if d < SAME_CHART * apart.min(radius) {
            let (ra, rb) = (find_root(parent, a as u32), find_root(parent, b as u32));
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
}

/// Per element of the union-find forest `parent`, its set numbered densely in order of first
/// root, and the number of sets.
fn dense_roots(parent: &mut [u32]) -> (Vec<u32>, u32) {
    let extra = parent.len() as u32;
    let mut label = vec![NONE; extra as usize];
    let mut count = 0u32;
    for k in 0..extra {
        let r = find_root(parent, k) as usize;
        if label[r] == NONE {
            label[r] = count;
            count += 1;
        }
        label[k as usize] = label[r];
    }
    (label, count)
}

/// Growth band width of each seed: its `width`, or half the distance from its predicted chart
/// centre to the nearest one of another chart's seed when that is smaller. Charts whose centres
/// lie within one band would otherwise be told apart by growth level alone, and a neighbour
/// that reaches a small chart's faces without crossing a wall would take them. A second seed of
/// the same chart (predicted centres closer than [`SAME_CHART`] × the seeds' distance, a noisy
/// peak) does not count: it is merged later, and would shrink the band to nothing. Nor do seeds
/// on another connected part (`seed_part`).
fn growth_bands(
    seed_centre: &[[DVec3; 2]],
    seed_position: &[DVec3],
    seed_part: &[u32],
    width: &[f64],
) -> Vec<f64> {
    let widest = width.iter().copied().fold(0.0, f64::max);
    if !(widest > 0.0) || !widest.is_finite() {
        return width.to_vec();
    }
    // Only neighbours closer than 2 × band can narrow a band: a hash grid of that cell size.
    let cell = 2.0 * widest;
    let key = |p: DVec3| {
        let q = (p / cell).floor();
        (q.x as i64, q.y as i64, q.z as i64)
    };
    let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<u32>> =
        std::collections::HashMap::new();
    for (k, c) in seed_centre.iter().enumerate() {
        if c[0].is_finite() {
            grid.entry(key(c[0])).or_default().push(k as u32);
        }
    }
    seed_centre
        .par_iter()
        .enumerate()
        .map(|(k, c)| {
            let band = width[k];
            if !c[0].is_finite() {
                return band;
            }
            let (x, y, z) = key(c[0]);
            let mut nearest = f64::INFINITY;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for &j in grid.get(&(x + dx, y + dy, z + dz)).map_or(&[][..], Vec::as_slice)
                        {
                            let d = (seed_centre[j as usize][0] - c[0]).length();
                            let apart = (seed_position[j as usize] - seed_position[k]).length();
                            if j as usize != k
                                && seed_part[j as usize] == seed_part[k]
                                && d >= SAME_CHART * apart
                            {
                                nearest = nearest.min(d);
                            }
                        }
                    }
                }
            }
            band.min(0.5 * nearest)
        })
        .collect()
}

/// Mean edge length of each of the `parts` of `mesh` (`part` per face; each interior edge
/// counted from both sides).
fn mean_edge_lengths(mesh: &TriMesh, part: &[u32], parts: usize) -> Vec<f64> {
    let perimeter: Vec<f64> = (0..mesh.triangles.len())
        .into_par_iter()
        .map(|f| {
            let [a, b, c] = mesh.triangle_positions(f);
            (b - a).length() + (c - b).length() + (a - c).length()
        })
        .collect();
    let mut total = vec![0.0; parts];
    let mut count = vec![0usize; parts];
    for (&p, &l) in part.iter().zip(&perimeter) {
        total[p as usize] += l;
        count[p as usize] += 3;
    }
    total.iter().zip(&count).map(|(t, &n)| t / n.max(1) as f64).collect()
}

/// Region growing orders candidates first by their centre distance in bands of this many
/// mean edge lengths, and only within a band prefers plain growth over crossing features and
/// entering walls: a neighbour whose predicted centre is far away must not take a chart's
/// faces because it reaches them without crossing a feature line the chart's own seed must
/// cross (a chart that wraps a sharp edge at its end).
const GROWTH_BAND_EDGES: f64 = 8.0;

/// Two faces predicting chart centres closer than this fraction of their own distance lie on
/// one chart (the seed test's notion of "the same chart").
const SAME_CHART: f64 = 0.3;

/// Merges clusters no polygon can represent into a neighbour, until none is left: islands
/// (a cluster whose whole boundary borders one other cluster) join that cluster, and disks with
/// fewer than three corners join the neighbour they share most boundary with. Returns the new
/// cluster count; labels are renumbered densely.
fn repair_topology(
    mesh: &TriMesh,
    adj: &TriAdjacency,
    label: &mut [u32],
    mut count: usize,
) -> usize {
    let tris = &mesh.triangles;
    for _round in 0..16 {
        let b = Boundaries::new(tris, &mesh.positions, adj, label, count);
        if absorb_enclosed(adj, &b, label, count) {
            count = renumber(label);
            continue;
        }
        let mut into = vec![NONE; count];
        for k in 0..count {
            let loops = &b.cluster_loops[k];
            if loops.len() != 1 {
                continue;
            }
            // Boundary length per neighbouring cluster (NONE: the mesh boundary).
            let mut tally: Vec<(u32, u32)> = Vec::new();
            for h in b.loop_halfedges(loops[0]) {
                let t = adj.twin[h as usize];
                let n = if t == NONE { NONE } else { label[(t / 3) as usize] };
                match tally.iter_mut().find(|e| e.0 == n) {
                    Some(e) => e.1 += 1,
                    None => tally.push((n, 1)),
                }
            }
            let island = tally.len() == 1 && tally[0].0 != NONE;
            if island || b.loops[loops[0] as usize].corners < 3 {
                if let Some(&(n, _)) =
                    tally.iter().filter(|e| e.0 != NONE).max_by_key(|e| (e.1, Reverse(e.0)))
                {
                    into[k] = n;
                }
            }
        }
        if into.iter().all(|&n| n == NONE) {
            break;
        }
        // Resolve chains (a into b into c) and mutual pairs (keep the smaller id).
        let mut parent: Vec<u32> = (0..count as u32).collect();
        for k in 0..count as u32 {
            if into[k as usize] != NONE {
                let (a, c) = (find_root(&mut parent, k), find_root(&mut parent, into[k as usize]));
                if a != c {
                    parent[a.max(c) as usize] = a.min(c);
                }
            }
        }
        let mut relabel = vec![NONE; count];
        let mut n = 0u32;
        for k in 0..count as u32 {
            let r = find_root(&mut parent, k) as usize;
            if relabel[r] == NONE {
                relabel[r] = n;
                n += 1;
            }
            relabel[k as usize] = relabel[r];
        }
        label.par_iter_mut().for_each(|l| *l = relabel[*l as usize]);
        count = n as usize;
    }
    count
}

/// Clusters with several boundary loops (a cluster grown around others) take in the regions
/// they enclose: from across each loop, the faces of other clusters reachable without crossing
/// the cluster are one region of its complement; every such region that does not reach across
/// another of its loops and is no larger than the cluster joins it (the island rule for an
/// enclosed group of clusters). A band around a handle (its complement one region) is left to
/// the densified path. Returns whether any label changed.
fn absorb_enclosed(adj: &TriAdjacency, b: &Boundaries, label: &mut [u32], count: usize) -> bool {
    let mut size = vec![0usize; count];
    for &k in label.iter() {
        size[k as usize] += 1;
    }
    let mut changed = false;
    let mut stamp: Vec<u32> = Vec::new();
    let mut region = Vec::new();
    // Clusters changed this round; `b` no longer describes them.
    let mut dirty = vec![false; count];
    for k in 0..count as u32 {
        let loops = &b.cluster_loops[k as usize];
        if loops.len() < 2 || dirty[k as usize] {
            continue;
        }
        if stamp.is_empty() {
            stamp = vec![NONE; label.len()];
        }
        // Per loop, the faces across it (outside k).
        let across: Vec<Vec<u32>> = loops
            .iter()
            .map(|&l| {
                b.loop_halfedges(l)
                    .filter_map(|h| {
                        let t = adj.twin[h as usize];
                        (t != NONE && label[(t / 3) as usize] != k).then_some(t / 3)
                    })
                    .collect()
            })
            .collect();
        for (i, start) in across.iter().enumerate().take(64) {
            let id = (k as usize * 64 + i) as u32;
            if start.is_empty()
                || start.iter().any(|&f| stamp[f as usize] != NONE && stamp[f as usize] / 64 == k)
            {
                continue;
            }
            region.clear();
            let mut stack: Vec<u32> = Vec::new();
            for &f in start {
                if stamp[f as usize] != id {
                    stamp[f as usize] = id;
                    stack.push(f);
                }
            }
            let mut bounded = true;
            while let Some(f) = stack.pop() {
                region.push(f);
                if region.len() > size[k as usize] {
                    bounded = false;
                    break;
                }
                for j in 0..3 {
                    let t = adj.twin[(3 * f + j) as usize];
                    if t == NONE {
                        continue;
                    }
                    let g = t / 3;
                    if label[g as usize] != k && stamp[g as usize] != id {
                        stamp[g as usize] = id;
                        stack.push(g);
                    }
                }
            }
            let reaches_other = across
                .iter()
                .enumerate()
                .any(|(j, a)| j != i && a.iter().any(|&f| stamp[f as usize] == id));
            if bounded && !reaches_other {
                for &f in &region {
                    dirty[label[f as usize] as usize] = true;
                    label[f as usize] = k;
                }
                dirty[k as usize] = true;
                size[k as usize] += region.len();
                changed = true;
            }
        }
    }
    changed
}

/// Renumbers `label` densely in order of first use; returns the number of labels.
fn renumber(label: &mut [u32]) -> usize {
    let max = label.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut map = vec![NONE; max];
    let mut n = 0u32;
    for l in label.iter_mut() {
        if map[*l as usize] == NONE {
            map[*l as usize] = n;
            n += 1;
        }
        *l = map[*l as usize];
    }
    n as usize
}

/// Jitter that breaks CDF ties deterministically (QuadExtraction jitters by ±0.5e-8).
#[inline]
fn jitter(f: usize) -> f64 {
    ((f as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as f64 / (1u64 << 24) as f64 * 1e-8
}

/// Per face, the chart centre and dual-chart centre its fields predict (face centre + offset),
/// and whether distances between predictions add the dual part (the densified priority).
struct Predicted<'a> {
    centre: &'a [DVec3],
    /// Empty unless `use_dual`.
    dual: &'a [DVec3],
    use_dual: bool,
}

impl Predicted<'_> {
    /// Both predictions of face `f` (the dual one zero when distances leave it out).
    #[inline]
    fn both(&self, f: usize) -> [DVec3; 2] {
        [self.centre[f], if self.use_dual { self.dual[f] } else { DVec3::ZERO }]
    }

    /// Distance from face `f`'s prediction to the centres `to` (chart, then dual chart).
    #[inline]
    fn distance(&self, f: usize, to: [DVec3; 2]) -> f64 {
        let d = (self.centre[f] - to[0]).length();
        if self.use_dual {
            d + (self.dual[f] - to[1]).length()
        } else {
            d
        }
    }
}

/// Seeds: faces whose jittered CDF is the maximum over `ring_size` vertex rings among the faces
/// predicting the same chart centre, plus maxima of persistence ≥ `min_persistence`; all with
/// CDF at least the wall threshold. Sorted.
fn find_seeds(
    tris: &[[u32; 3]],
    adj: &TriAdjacency,
    cdf: &[f64],
    centres: &[DVec3],
    predicted: &Predicted,
    options: &ClusterOptions,
) -> Vec<u32> {
    let nf = tris.len();
    let nv = adj.star_start.len() - 1;
    let value: Vec<f64> = (0..nf).into_par_iter().map(|f| cdf[f] + jitter(f)).collect();
    // One face → vertex → face max filter gives the local maxima; an r-ring maximum is one of
    // them (the ring grows with r), so the r-ring test runs only on those, as a breadth-first
    // search over r vertex rings that stops at the first higher face. Many maxima (a noisy
    // field) fall back to r rounds of the filter over all faces.
    let rings = options.ring_size.max(1);
    let vmax: Vec<f64> = (0..nv as u32)
        .into_par_iter()
        .map(|v| {
            adj.out(v).iter().map(|&h| value[(h / 3) as usize]).fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let one_ring: Vec<f64> = (0..nf)
        .into_par_iter()
        .map(|f| tris[f].iter().map(|&v| vmax[v as usize]).fold(value[f], f64::max))
        .collect();
    let local: Vec<u32> = (0..nf as u32)
        .into_par_iter()
        .filter(|&f| {
            value[f as usize] >= one_ring[f as usize] && cdf[f as usize] >= options.threshold
        })
        .collect();
    let mut seed = if local.len() <= nf / 32 {
        ring_maxima_searched(tris, adj, &value, &local, centres, predicted, rings)
    } else {
        ring_maxima_filtered(tris, adj, &value, one_ring, vmax, rings)
    };
    if options.min_persistence < 1.0 {
        add_persistent_maxima(tris, adj, &value, &local, options.min_persistence, &mut seed);
    }
    (0..nf as u32).filter(|&f| seed[f as usize] && cdf[f as usize] >= options.threshold).collect()
}

/// Per face, whether it is one of the `local` maxima of `value` with no higher face predicting
/// the same chart centre within `rings` vertex rings (a breadth-first search per maximum).
fn ring_maxima_searched(
    tris: &[[u32; 3]],
    adj: &TriAdjacency,
    value: &[f64],
    local: &[u32],
    centres: &[DVec3],
    predicted: &Predicted,
    rings: usize,
) -> Vec<bool> {
    let nf = tris.len();
    // A higher face within the rings suppresses a maximum only when it predicts the same chart
    // centre (closer than SAME_CHART times their distance): a chart only a
    // few triangles wide keeps its peak next to a neighbour chart's higher one.
    let same_chart = |f: usize, g: usize| {
        let d = predicted.distance(f, predicted.both(g));
        d < SAME_CHART * (centres[f] - centres[g]).length() || d.is_nan()
    };
    let mut seed = vec![false; nf];
    let mut stamp = vec![NONE; nf];
    let (mut frontier, mut next) = (Vec::new(), Vec::new());
    for (c, &f) in local.iter().enumerate() {
        let v = value[f as usize];
        frontier.clear();
        frontier.push(f);
        stamp[f as usize] = c as u32;
        let mut higher = false;
        'rings: for _ in 0..rings {
            next.clear();
            for &x in &frontier {
                for g in adj.vertex_neighbours(tris, x) {
                    if stamp[g as usize] == c as u32 {
                        continue;
                    }
                    stamp[g as usize] = c as u32;
                    if value[g as usize] > v && same_chart(f as usize, g as usize) {
                        higher = true;
                        break 'rings;
                    }
                    next.push(g);
                }
            }
            std::mem::swap(&mut frontier, &mut next);
        }
        seed[f as usize] = !higher;
    }
    seed
}

/// Per face, whether its `value` is the maximum over `rings` vertex rings of faces, by
/// `rings` − 1 more rounds of the face → vertex → face max filter after the first
/// (`one_ring`, with its per-vertex maxima `vmax`).
fn ring_maxima_filtered(
    tris: &[[u32; 3]],
    adj: &TriAdjacency,
    value: &[f64],
    one_ring: Vec<f64>,
    vmax: Vec<f64>,
    rings: usize,
) -> Vec<bool> {
    let mut seed = vec![false; tris.len()];
    let mut ring_max = one_ring;
    let mut vmax = vmax;
    for _ in 1..rings {
        vmax.par_iter_mut().enumerate().for_each(|(v, m)| {
            *m = adj
                .out(v as u32)
                .iter()
                .map(|&h| ring_max[(h / 3) as usize])
                .fold(f64::NEG_INFINITY, f64::max);
        });
        ring_max.par_iter_mut().enumerate().for_each(|(f, m)| {
            *m = tris[f].iter().map(|&v| vmax[v as usize]).fold(*m, f64::max);
        });
    }
    seed.par_iter_mut().enumerate().for_each(|(f, s)| *s = value[f] >= ring_max[f]);
    seed
}

/// Marks as seeds the `local` maxima of `value` the r-ring suppressed whose persistence reaches
/// `min_persistence`.
fn add_persistent_maxima(
    tris: &[[u32; 3]],
    adj: &TriAdjacency,
    value: &[f64],
    local: &[u32],
    min_persistence: f64,
    seed: &mut [bool],
) {
    // Persistence: a local maximum the r-ring suppressed is still a seed when no higher face
    // can be reached without dropping `min_persistence` below it (its topographic prominence;
    // the valley between two charts is deep, a noise bump on one chart's slope is not).
    // Best-first search up the super-level set finds a higher face quickly when there is one.
    let mut stamp = vec![NONE; tris.len()];
    let mut heap: BinaryHeap<(u64, u32)> = BinaryHeap::new();
    for (c, &f) in local.iter().enumerate() {
        if seed[f as usize] {
            continue;
        }
        let (v, floor) = (value[f as usize], value[f as usize] - min_persistence);
        heap.clear();
        heap.push((v.max(0.0).to_bits(), f));
        stamp[f as usize] = c as u32;
        let mut higher = false;
        'search: while let Some((_, x)) = heap.pop() {
            for g in adj.vertex_neighbours(tris, x) {
                if stamp[g as usize] == c as u32 {
                    continue;
                }
                stamp[g as usize] = c as u32;
                let w = value[g as usize];
                if w > v {
                    higher = true;
                    break 'search;
                }
                if w >= floor {
                    heap.push((w.max(0.0).to_bits(), g));
                }
            }
        }
        if !higher {
            seed[f as usize] = true;
        }
    }
}

/// Priority-queue region growing from the seeded `cluster` labels; leaves unreachable faces
/// [`NONE`].
#[allow(clippy::too_many_arguments)]
fn grow(
    tris: &[[u32; 3]],
    adj: &TriAdjacency,
    sharp: &[bool],
    wall: &[bool],
    predicted: &Predicted,
    seed_centre: &[[DVec3; 2]],
    band: &[f64],
    cluster: &mut [u32],
) {
    // Key: the distance band (distance / `band`, saturated), then the growth level (0 plain,
    // 1 across a feature, 2 into a wall, 3 both), then the f32 distance bits: within a band,
    // every cheaper growth anywhere happens first.
    // Entries are (key, face, cluster) packed into one u128 in that order of significance, so
    // the queue order is the tuple order with one integer comparison.
    let key = |g: usize, k: u32, level: u64| -> u64 {
        let d = predicted.distance(g, seed_centre[k as usize]);
        let d = if d.is_finite() { d as f32 } else { f32::MAX };
        let band = band[k as usize];
        let b = if band > 0.0 { (d as f64 / band).min((1u64 << 29) as f64) as u64 } else { 0 };
        (b << 34) | (level << 32) | d.to_bits() as u64
    };
    let push = |heap: &mut MinQueue, cluster: &[u32], f: u32| {
        let k = cluster[f as usize];
        for i in 0..3 {
            let h = 3 * f + i;
            let t = adj.twin[h as usize];
            if t == NONE {
                continue;
            }
            let g = t / 3;
            if cluster[g as usize] != NONE {
                continue;
            }
            let level = sharp[h as usize] as u64 + 2 * wall[g as usize] as u64;
            heap.push(
                ((key(g as usize, k, level) as u128) << 64) | ((g as u128) << 32) | k as u128,
            );
        }
    };
    // Adding face g to cluster k keeps k manifold at g's vertices when, at every vertex of g that
    // k already touches, g shares an edge with a face of k (no pinch at a lone vertex).
    let manifold_ok = |cluster: &[u32], g: u32, k: u32| -> bool {
        let across = |e: u32| {
            let t = adj.twin[e as usize];
            t != NONE && cluster[(t / 3) as usize] == k
        };
        let shared = [across(3 * g), across(3 * g + 1), across(3 * g + 2)];
        for i in 0..3usize {
            // Corner i lies on sides i and i − 1; sharing either with k is fine.
            if shared[i] || shared[(i + 2) % 3] {
                continue;
            }
            let w = tris[g as usize][i];
            if adj.out(w).iter().any(|&o| cluster[(o / 3) as usize] == k) {
                return false;
            }
        }
        true
    };
    for manifold in [true, false] {
        let mut heap = MinQueue::new();
        for f in 0..cluster.len() as u32 {
            if cluster[f as usize] != NONE {
                push(&mut heap, cluster, f);
            }
        }
        while let Some(e) = heap.pop() {
            let (g, k) = ((e >> 32) as u32, e as u32);
            if cluster[g as usize] != NONE || (manifold && !manifold_ok(cluster, g, k)) {
                continue;
            }
            cluster[g as usize] = k;
            push(&mut heap, cluster, g);
        }
        if cluster.iter().all(|&c| c != NONE) {
            break;
        }
    }
}
