//! Layout tracing (paper section 6.4, "Layout Extraction"), the step after face clustering
//! ([`super::cluster`]) and before refinement (`crate::refine`): cluster boundaries become the
//! edges of a polygon mesh whose vertices are the patch corners ([`super::boundary`]: mesh
//! vertices where three or more clusters meet, where two meet on the mesh boundary, or where the
//! mesh boundary turns sharply). Each polygon keeps, per side, the traced vertex path of the
//! triangle mesh so refinement can follow it; edges whose paths follow sharp feature edges and
//! feature-line corners are tagged; then the feature-aware edge collapse ([`super::collapse`])
//! turns non-quad polygons into quads where it can.
//!
//! What a polygon mesh cannot hold is an error ([`ExtractError::Layout`]), not a guess: a
//! cluster that is not a disk (a one-chart torus or cylinder band), fewer than three corners, or
//! two different boundary arcs joining the same two corners (an open cylinder in two patches:
//! both quads on the same four corners). The paper's answer, densified fields (appendix A.2),
//! splits every chart in four; the caller retries with them.

use super::adjacency::TriAdjacency;
use super::boundary::Boundaries;
use super::collapse::CollapsingLayout;
use super::{Clustering, ExtractError};
use crate::mesh::{edge_key, head, packed_edge_key, tail, NONE};
use crate::mesh::{HalfEdgeMesh, PolyMesh, TriMesh};
use rayon::prelude::*;

/// A traced layout.
#[derive(Clone, Debug)]
pub struct TracedLayout {
    /// The polygon mesh: one face per cluster, corners as vertices.
    pub mesh: PolyMesh,
    /// Triangle-mesh vertex of every layout vertex.
    pub corner_vertex: Vec<u32>,
    /// Per layout face, per side (from its i-th to its (i+1)-th corner), the triangle-mesh vertex
    /// path, both corners included.
    pub sides: Vec<Vec<Vec<u32>>>,
    /// Per layout face, its cluster id in the [`Clustering`].
    pub face_cluster: Vec<u32>,
    /// Layout edges (vertex pairs, smaller first, sorted) whose traced path follows sharp
    /// feature edges.
    pub feature_edges: Vec<[u32; 2]>,
    /// Per layout vertex: a corner of the feature lines (its position must be kept).
    pub feature_vertices: Vec<bool>,
}

/// Feature lines turning by more than this (degrees) at a vertex make it a feature corner.
const FEATURE_CORNER_DEG: f64 = 45.0;

/// Traces the clusters of `mesh` into a polygon layout and collapses it towards quads;
/// `features` are the sharp edges (vertex pairs) of `mesh`.
pub fn trace_layout(
    mesh: &TriMesh,
    clustering: &Clustering,
    features: &[[u32; 2]],
) -> Result<TracedLayout, ExtractError> {
    trace_layout_with(mesh, &TriAdjacency::checked(mesh)?, clustering, features)
}

/// [`trace_layout`] on the adjacency `adj` of `mesh`, built once by a caller that also clusters.
pub fn trace_layout_with(
    mesh: &TriMesh,
    adj: &TriAdjacency,
    clustering: &Clustering,
    features: &[[u32; 2]],
) -> Result<TracedLayout, ExtractError> {
    let nf = mesh.triangles.len();
    let label = &clustering.face_cluster;
    if label.len() != nf {
        return Err(ExtractError::FieldCount { values: label.len(), faces: nf });
    }
    if nf == 0 || !adj.fits(mesh) {
        return Err(ExtractError::Mesh("the adjacency does not belong to this mesh".into()));
    }
    if let Some(f) = label.iter().position(|&k| k as usize >= clustering.count) {
        return Err(ExtractError::Mesh(format!(
            "face {f} has cluster {} of {}",
            label[f], clustering.count
        )));
    }
    let b = Boundaries::new(&mesh.triangles, &mesh.positions, adj, label, clustering.count);
    let faces_of = disk_cluster_faces(adj, &b, label, clustering.count)?;
    let mut polygons = Polygons::traced(mesh, &b, &faces_of)?;
    check_arcs(adj, &mut polygons.arcs)?;
    let positions: Vec<_> =
        polygons.corner_vertex.iter().map(|&v| mesh.positions[v as usize]).collect();
    if let Err(e) = HalfEdgeMesh::new(&PolyMesh::from_faces(positions, polygons.faces.iter())) {
        return Err(ExtractError::Layout(format!("traced polygons are not a manifold mesh: {e}")));
    }
    let lines = FeatureLines::new(mesh, features);
    let is_feature_edge = |a: u32, c: u32| lines.is_edge(a, c);
    let Polygons { corner_vertex, faces, sides, face_cluster, .. } = polygons;
    let mut work = CollapsingLayout {
        positions: &mesh.positions,
        faces,
        sides,
        on_feature: corner_vertex.iter().map(|&v| lines.degree[v as usize] > 0).collect(),
        feature_corner: corner_vertex.iter().map(|&v| lines.is_corner(mesh, v)).collect(),
        corner_vertex,
        is_feature_edge: &is_feature_edge,
    };
    work.run();
    Ok(compacted(mesh, &work, &face_cluster, &lines))
}

/// Faces per cluster, once every cluster with faces is checked to be a disk (Euler
/// characteristic 1, one boundary loop) with at least three corners.
fn disk_cluster_faces(
    adj: &TriAdjacency,
    b: &Boundaries,
    label: &[u32],
    count: usize,
) -> Result<Vec<i64>, ExtractError> {
    // Euler characteristic per cluster: a disk has χ = 1 (and one boundary loop).
    let mut faces_of = vec![0i64; count];
    let mut half_of = vec![0i64; count]; // interior half-edges count 1/2 each, boundary 1
    let mut bnd_of = vec![0i64; count];
    for (f, &k) in label.iter().enumerate() {
        faces_of[k as usize] += 1;
        for i in 0..3 {
            let h = 3 * f + i;
            if b.succ[h] == NONE {
                half_of[k as usize] += 1;
            } else {
                bnd_of[k as usize] += 1;
            }
        }
    }
    let verts_of = vertices_per_cluster(adj, label, count);
    for k in 0..count {
        if faces_of[k] == 0 {
            continue;
        }
        let loops = &b.cluster_loops[k];
        if loops.len() != 1 {
            return Err(ExtractError::Layout(format!(
                "cluster {k} has {} boundary loops, a polygon needs one (densify the fields)",
                loops.len()
            )));
        }
        let edges = half_of[k] / 2 + bnd_of[k];
        let chi = verts_of[k] - edges + faces_of[k];
        if chi != 1 {
            return Err(ExtractError::Layout(format!(
                "cluster {k} is not a disk (Euler characteristic {chi})"
            )));
        }
        let corners = b.loops[loops[0] as usize].corners;
        if corners < 3 {
            return Err(ExtractError::Layout(format!(
                "cluster {k} has {corners} corners; a polygon needs 3"
            )));
        }
    }
    Ok(faces_of)
}

/// The clusters' boundary loops cut at their corners: one polygon per cluster, before the
/// collapse.
struct Polygons {
    /// Triangle-mesh vertex of every layout vertex, in order of first use.
    corner_vertex: Vec<u32>,
    /// Per polygon, its corners (layout vertex ids).
    faces: Vec<Vec<u32>>,
    /// Per polygon and side, the triangle-mesh vertex path, both corners included.
    sides: Vec<Vec<Vec<u32>>>,
    /// Per polygon, its cluster.
    face_cluster: Vec<u32>,
    /// (first half-edge, last half-edge, start corner, end corner) per directed arc.
    arcs: Vec<(u32, u32, u32, u32)>,
}

impl Polygons {
    /// Traces the loop of every cluster with faces (`faces_of`) into a polygon; a cluster whose
    /// loop meets a corner twice is an error.
    fn traced(mesh: &TriMesh, b: &Boundaries, faces_of: &[i64]) -> Result<Self, ExtractError> {
        let tris = &mesh.triangles;
        // Arcs: each loop cut at its corners. Layout vertices in order of first use.
        let mut index = vec![NONE; mesh.positions.len()];
        let mut out = Self {
            corner_vertex: Vec::new(),
            faces: Vec::new(),
            sides: Vec::new(),
            face_cluster: Vec::new(),
            arcs: Vec::new(),
        };
        for k in 0..faces_of.len() {
            if faces_of[k] == 0 {
                continue;
            }
            let l = b.cluster_loops[k][0];
            let mut face = Vec::new();
            let mut face_sides: Vec<Vec<u32>> = Vec::new();
            let mut path: Vec<u32> = Vec::new();
            let mut first_he = NONE;
            for h in b.loop_halfedges(l) {
                let v = tail(tris, h);
                if b.is_corner[v as usize] {
                    if !path.is_empty() {
                        path.push(v);
                        face_sides.push(std::mem::take(&mut path));
                    }
                    if index[v as usize] == NONE {
                        index[v as usize] = out.corner_vertex.len() as u32;
                        out.corner_vertex.push(v);
                    }
                    face.push(index[v as usize]);
                    first_he = h;
                }
                path.push(v);
                let w = head(tris, h);
                if b.is_corner[w as usize] {
                    out.arcs.push((first_he, h, tail(tris, first_he), w));
                }
            }
            path.push(tail(tris, b.loops[l as usize].first));
            face_sides.push(path);
            if (0..face.len()).any(|i| face[i + 1..].contains(&face[i])) {
                return Err(ExtractError::Layout(format!("cluster {k} meets a corner twice")));
            }
            out.faces.push(face);
            out.sides.push(face_sides);
            out.face_cluster.push(k as u32);
        }
        Ok(out)
    }
}

/// Checks that two arcs on the same corner pair are one arc seen from its two sides and that no
/// arc closes on one corner; sorts `arcs` by first half-edge.
fn check_arcs(adj: &TriAdjacency, arcs: &mut [(u32, u32, u32, u32)]) -> Result<(), ExtractError> {
    // Two arcs on the same corner pair must be one arc seen from its two sides.
    arcs.par_sort_unstable_by_key(|a| a.0);
    let arc_at = |h: u32| arcs.binary_search_by_key(&h, |a| a.0).ok();
    let mut by_pair: Vec<(u64, usize)> = (0..arcs.len())
        .map(|i| {
            let (_, last, a, z) = arcs[i];
            let t = adj.twin[last as usize];
            let id = if t == NONE { i } else { arc_at(t).map_or(i, |j| j.min(i)) };
            (packed_edge_key(a, z), id)
        })
        .collect();
    by_pair.sort_unstable();
    by_pair.dedup();
    if let Some(w) = by_pair.windows(2).find(|w| w[0].0 == w[1].0) {
        let (a, z) = ((w[0].0 >> 32) as u32, w[0].0 as u32);
        return Err(ExtractError::Layout(format!(
            "two boundary arcs join corners {a} and {z}: the polygons would share both (densify the fields)"
        )));
    }
    if arcs.iter().any(|a| a.2 == a.3) {
        return Err(ExtractError::Layout(
            "a boundary arc closes on one corner (densify the fields)".into(),
        ));
    }
    Ok(())
}

/// Feature lines on the triangle mesh: degree and turn per vertex.
struct FeatureLines {
    /// Per vertex, the number of feature edges at it (saturating).
    degree: Vec<u8>,
    /// Per vertex, its first two feature-edge neighbours.
    neighbours: Vec<[u32; 2]>,
    /// Feature edges as sorted keys (smaller vertex in the high half).
    edges: Vec<u64>,
}

impl FeatureLines {
    /// The feature lines of `features` on `mesh` (out-of-range and degenerate pairs ignored).
    fn new(mesh: &TriMesh, features: &[[u32; 2]]) -> Self {
        let nv = mesh.positions.len();
        let mut fdeg = vec![0u8; nv];
        let mut fnb = vec![[NONE; 2]; nv];
        let mut fset: Vec<u64> = Vec::with_capacity(features.len());
        for &[a, c] in features {
            if a as usize >= nv || c as usize >= nv || a == c {
                continue;
            }
            fset.push(packed_edge_key(a, c));
        }
        fset.sort_unstable();
        fset.dedup();
        for &e in &fset {
            let (a, c) = ((e >> 32) as u32, e as u32);
            for (x, y) in [(a, c), (c, a)] {
                let d = &mut fdeg[x as usize];
                if (*d as usize) < 2 {
                    fnb[x as usize][*d as usize] = y;
                }
                *d = d.saturating_add(1);
            }
        }
        Self { degree: fdeg, neighbours: fnb, edges: fset }
    }

    /// Whether the feature lines turn at `v` by more than [`FEATURE_CORNER_DEG`], end there or
    /// branch.
    fn is_corner(&self, mesh: &TriMesh, v: u32) -> bool {
        let cos_corner = FEATURE_CORNER_DEG.to_radians().cos();
        match self.degree[v as usize] {
            0 => false,
            2 => {
                let [p, q] = self.neighbours[v as usize];
                let x = mesh.positions[v as usize];
                let d0 = (x - mesh.positions[p as usize]).normalize_or_zero();
                let d1 = (mesh.positions[q as usize] - x).normalize_or_zero();
                d0.dot(d1) < cos_corner
            }
            _ => true,
        }
    }

    /// Whether the triangle-mesh edge `a`–`c` is a feature edge.
    fn is_edge(&self, a: u32, c: u32) -> bool {
        self.edges.binary_search(&packed_edge_key(a, c)).is_ok()
    }
}

/// The collapsed layout `work` compacted (dissolved faces and unused vertices dropped), with its
/// feature edges and the vertices whose positions must be kept.
fn compacted(
    mesh: &TriMesh,
    work: &CollapsingLayout,
    face_cluster: &[u32],
    lines: &FeatureLines,
) -> TracedLayout {
    // Compact: drop dissolved faces and unused vertices.
    let mut used = vec![NONE; work.corner_vertex.len()];
    let mut out = PolyMesh::new();
    let mut corner_vertex = Vec::new();
    let mut out_sides = Vec::new();
    let mut out_cluster = Vec::new();
    let mut feature_edges = Vec::new();
    for (f, face) in work.faces.iter().enumerate() {
        if face.is_empty() {
            continue;
        }
        let ids: Vec<u32> = face
            .iter()
            .map(|&v| {
                if used[v as usize] == NONE {
                    used[v as usize] = corner_vertex.len() as u32;
                    corner_vertex.push(work.corner_vertex[v as usize]);
                    out.positions.push(mesh.positions[work.corner_vertex[v as usize] as usize]);
                }
                used[v as usize]
            })
            .collect();
        for (i, side) in work.sides[f].iter().enumerate() {
            if work.follows_features(side) {
                let (a, c) = (ids[i], ids[(i + 1) % ids.len()]);
                feature_edges.push(edge_key(a, c));
            }
        }
        out.push_face(&ids);
        out_sides.push(work.sides[f].clone());
        out_cluster.push(face_cluster[f]);
    }
    feature_edges.sort_unstable();
    feature_edges.dedup();
    let mut line_degree = vec![0usize; corner_vertex.len()];
    for e in &feature_edges {
        line_degree[e[0] as usize] += 1;
        line_degree[e[1] as usize] += 1;
    }
    let feature_vertices = (0..corner_vertex.len())
        .map(|i| {
            lines.is_corner(mesh, corner_vertex[i]) || (line_degree[i] > 0 && line_degree[i] != 2)
        })
        .collect();
    TracedLayout {
        mesh: out,
        corner_vertex,
        sides: out_sides,
        face_cluster: out_cluster,
        feature_edges,
        feature_vertices,
    }
}

/// Number of distinct vertices each cluster touches.
fn vertices_per_cluster(adj: &TriAdjacency, label: &[u32], count: usize) -> Vec<i64> {
    let nv = adj.star_start.len() - 1;
    let mut out = vec![0i64; count];
    for v in 0..nv as u32 {
        let star = adj.out(v);
        for (i, &h) in star.iter().enumerate() {
            let k = label[(h / 3) as usize];
            if !star[..i].iter().any(|&g| label[(g / 3) as usize] == k) {
                out[k as usize] += 1;
            }
        }
    }
    out
}
