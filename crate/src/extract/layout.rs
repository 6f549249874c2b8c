//! Layout tracing (paper section 6.4, "Layout Extraction"): cluster boundaries become the
//! edges of a polygon mesh whose vertices are the patch corners (mesh vertices where three or
//! more clusters meet, or two clusters meet on the mesh boundary). Each cluster must be a disk
//! (one boundary loop) with at least three corners; each polygon keeps, per side, the traced
//! vertex path of the triangle mesh so refinement can follow it.
//!
//! Not done yet: the feature-aware edge collapse that turns non-quad polygons into quads, and
//! tagging of feature edges and vertices on the layout.

use super::{Clustering, ExtractError};
use crate::mesh::{PolyMesh, TriMesh};
use std::collections::HashMap;

/// A traced layout.
#[derive(Clone, Debug)]
pub struct Layout {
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

/// Traces the clusters of `mesh` into a polygon layout.
pub fn trace_layout(mesh: &TriMesh, clustering: &Clustering, features: &[[u32; 2]]) -> Result<Layout, ExtractError> {
    let nf = mesh.triangles.len();
    if clustering.face_cluster.len() != nf {
        return Err(ExtractError::FieldCount { values: clustering.face_cluster.len(), faces: nf });
    }
    let owner: HashMap<(u32, u32), u32> = mesh
        .triangles
        .iter()
        .enumerate()
        .flat_map(|(f, t)| (0..3).map(move |i| ((t[i], t[(i + 1) % 3]), f as u32)))
        .collect();
    let k_of = |f: u32| clustering.face_cluster[f as usize];
    // Boundary half-edges of each cluster: (cluster, tail) → head; the twin is outside it.
    let mut succ: HashMap<(u32, u32), u32> = HashMap::new();
    let mut clusters_at: Vec<Vec<u32>> = vec![Vec::new(); mesh.positions.len()];
    let mut on_mesh_boundary = vec![false; mesh.positions.len()];
    for (f, t) in mesh.triangles.iter().enumerate() {
        let k = k_of(f as u32);
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            let twin = owner.get(&(b, a)).copied();
            if twin.is_none() {
                on_mesh_boundary[a as usize] = true;
                on_mesh_boundary[b as usize] = true;
            }
            if twin.map_or(true, |g| k_of(g) != k) && succ.insert((k, a), b).is_some() {
                return Err(ExtractError::Mesh(format!("cluster {k} touches vertex {a} twice (non-manifold)")));
            }
            if !clusters_at[a as usize].contains(&k) {
                clusters_at[a as usize].push(k);
            }
        }
    }
    let is_corner =
        |v: u32| clusters_at[v as usize].len() >= 3 || (on_mesh_boundary[v as usize] && clusters_at[v as usize].len() >= 2);
    // One boundary loop per cluster.
    let mut start_of: Vec<Option<u32>> = vec![None; clustering.count];
    let mut edges_of = vec![0usize; clustering.count];
    for &(k, a) in succ.keys() {
        edges_of[k as usize] += 1;
        if start_of[k as usize].map_or(true, |s| is_corner(a) && !is_corner(s) || (is_corner(a) == is_corner(s) && a < s)) {
            start_of[k as usize] = Some(a);
        }
    }
    let mut layout = PolyMesh::new();
    let mut index: HashMap<u32, u32> = HashMap::new();
    let mut corner_vertex = Vec::new();
    let mut sides = Vec::with_capacity(clustering.count);
    for k in 0..clustering.count as u32 {
        let start = start_of[k as usize].ok_or_else(|| ExtractError::Mesh(format!("cluster {k} has no boundary (closed surface in one chart)")))?;
        let mut path = vec![start];
        let mut v = start;
        loop {
            v = *succ.get(&(k, v)).ok_or_else(|| ExtractError::Mesh(format!("cluster {k}: open boundary at vertex {v}")))?;
            if v == start {
                break;
            }
            path.push(v);
            if path.len() > edges_of[k as usize] {
                return Err(ExtractError::Mesh(format!("cluster {k}: boundary does not close")));
            }
        }
        if path.len() != edges_of[k as usize] {
            return Err(ExtractError::Mesh(format!("cluster {k} is not a disk ({} boundary edges, loop of {})", edges_of[k as usize], path.len())));
        }
        let corners: Vec<usize> = (0..path.len()).filter(|&i| is_corner(path[i])).collect();
        if corners.len() < 3 {
            return Err(ExtractError::Mesh(format!("cluster {k} has {} corners; at least 3 are needed", corners.len())));
        }
        let mut face = Vec::with_capacity(corners.len());
        let mut face_sides: Vec<Vec<u32>> = Vec::with_capacity(corners.len());
        for (j, &ci) in corners.iter().enumerate() {
            let v = path[ci];
            let id = *index.entry(v).or_insert_with(|| {
                corner_vertex.push(v);
                layout.positions.push(mesh.positions[v as usize]);
                (corner_vertex.len() - 1) as u32
            });
            face.push(id);
            let cj = corners[(j + 1) % corners.len()];
            let end = if cj > ci { cj } else { cj + path.len() };
            face_sides.push((ci..=end).map(|i| path[i % path.len()]).collect());
        }
        layout.push_face(&face);
        sides.push(face_sides);
    }
    let face_cluster = (0..clustering.count as u32).collect();
    let feature: std::collections::HashSet<[u32; 2]> = features.iter().map(|e| [e[0].min(e[1]), e[0].max(e[1])]).collect();
    let mut feature_edges = Vec::new();
    for (f, face_sides) in sides.iter().enumerate() {
        let face = layout.face(f);
        for (i, side) in face_sides.iter().enumerate() {
            if side.windows(2).all(|w: &[u32]| feature.contains(&[w[0].min(w[1]), w[0].max(w[1])])) {
                let (a, b) = (face[i], face[(i + 1) % face.len()]);
                feature_edges.push([a.min(b), a.max(b)]);
            }
        }
    }
    feature_edges.sort_unstable();
    feature_edges.dedup();
    let mut feature_degree = vec![0usize; mesh.positions.len()];
    for e in &feature {
        feature_degree[e[0] as usize] += 1;
        feature_degree[e[1] as usize] += 1;
    }
    let feature_vertices = corner_vertex.iter().map(|&v| feature_degree[v as usize] > 0 && feature_degree[v as usize] != 2).collect();
    Ok(Layout { mesh: layout, corner_vertex, sides, face_cluster, feature_edges, feature_vertices })
}
