//! Preprocessing before triangle merging (paper section 7.1, "Data Processing"): drop faces that
//! cannot be meshed (bad indices, non-finite corners, repeated corners), weld seams (boundary
//! vertices within a tolerance become one, as glTF and Objaverse assets split vertices along UV
//! and normal seams), split into edge-connected components, and discard components that stay
//! non-manifold; each discarded submesh is reported.

use crate::mesh::{bounding_box, HalfEdgeMesh, PolyMesh, TopologyError, Validation};
use glam::DVec3;
use std::collections::HashMap;

/// One manifold, consistently oriented, edge-connected component with its own vertex numbering.
#[derive(Clone, Debug)]
pub struct Component {
    /// The component's faces (indices into `positions`).
    pub mesh: PolyMesh,
    /// Per face of `mesh`, the input face it came from.
    pub source_faces: Vec<u32>,
    /// Per vertex of `mesh`, the input vertex it stands for (the seam cluster's first vertex).
    pub vertex_map: Vec<u32>,
}

/// A submesh that was discarded, and why.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DroppedComponent {
    /// Input faces of the submesh.
    pub faces: usize,
    /// Why it was discarded (the half-edge construction's error).
    pub reason: String,
}

/// What preprocessing changed.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct PreprocessReport {
    /// Faces dropped for an out-of-range index, a non-finite corner or fewer than three distinct
    /// corners (also after welding).
    pub invalid_faces: usize,
    /// Boundary vertices merged into another boundary vertex.
    pub welded_vertices: usize,
    /// Faces flipped to agree with their component's orientation.
    pub reoriented_faces: usize,
    /// Submeshes discarded as non-manifold or non-orientable.
    pub dropped: Vec<DroppedComponent>,
}

/// Splits `mesh` into manifold components after welding boundary vertices closer than
/// `weld_tolerance` (absolute; negative disables welding). Also returns per input vertex its
/// weld representative.
pub fn preprocess(mesh: &PolyMesh, weld_tolerance: f64) -> (Vec<Component>, PreprocessReport, Vec<u32>) {
    let mut report = PreprocessReport::default();
    let nv = mesh.num_vertices();
    let finite: Vec<bool> = mesh.positions.iter().map(|p| p.is_finite()).collect();
    let mut faces: Vec<(u32, Vec<u32>)> = Vec::with_capacity(mesh.num_faces());
    for (f, face) in mesh.faces().enumerate() {
        match clean_face(face, |v| (v as usize) < nv && finite[v as usize]) {
            Some(vs) => faces.push((f as u32, vs)),
            None => report.invalid_faces += 1,
        }
    }
    let remap = if weld_tolerance >= 0.0 { weld_boundary(&mesh.positions, &faces, weld_tolerance) } else { (0..nv as u32).collect() };
    report.welded_vertices = remap.iter().enumerate().filter(|(v, r)| **r as usize != *v).count();
    let mut welded: Vec<(u32, Vec<u32>)> = Vec::with_capacity(faces.len());
    let mut raw: Vec<Vec<u32>> = Vec::with_capacity(faces.len());
    for (f, vs) in faces {
        match clean_face(&vs.iter().map(|&v| remap[v as usize]).collect::<Vec<_>>(), |_| true) {
            Some(w) => {
                welded.push((f, w));
                raw.push(vs);
            }
            None => report.invalid_faces += 1,
        }
    }
    let mut out = Vec::new();
    for group in edge_components(&welded.iter().map(|(_, f)| f.as_slice()).collect::<Vec<_>>()) {
        let faces: Vec<(u32, &[u32])> = group.iter().map(|&i| (welded[i].0, welded[i].1.as_slice())).collect();
        match build(mesh, &faces, &mut report) {
            Ok(c) => out.push(c),
            Err(e) => {
                // Welding may have made a manifold submesh non-manifold: retry its seams apart.
                let raw_faces: Vec<(u32, &[u32])> = group.iter().map(|&i| (welded[i].0, raw[i].as_slice())).collect();
                let changed = raw_faces.iter().zip(&faces).any(|(a, b)| a.1 != b.1);
                if !changed {
                    report.dropped.push(DroppedComponent { faces: faces.len(), reason: e.to_string() });
                    continue;
                }
                for sub in edge_components(&raw_faces.iter().map(|(_, f)| *f).collect::<Vec<_>>()) {
                    let sub_faces: Vec<(u32, &[u32])> = sub.iter().map(|&i| raw_faces[i]).collect();
                    match build(mesh, &sub_faces, &mut report) {
                        Ok(c) => out.push(c),
                        Err(e) => report.dropped.push(DroppedComponent { faces: sub_faces.len(), reason: e.to_string() }),
                    }
                }
            }
        }
    }
    (out, report, remap)
}

/// The face without consecutive repeats; `None` if a corner is rejected by `ok`, or fewer than
/// three distinct corners remain, or a corner repeats.
fn clean_face(face: &[u32], ok: impl Fn(u32) -> bool) -> Option<Vec<u32>> {
    if !face.iter().all(|&v| ok(v)) {
        return None;
    }
    let mut vs = face.to_vec();
    vs.dedup();
    while vs.len() > 1 && vs.first() == vs.last() {
        vs.pop();
    }
    let repeat = vs.iter().enumerate().any(|(i, v)| vs[..i].contains(v));
    (vs.len() >= 3 && !repeat).then_some(vs)
}

/// Per vertex its representative: boundary vertices within `tol` of each other are clustered
/// (union-find over a hash grid of cell size `tol`) and take the cluster's smallest index.
fn weld_boundary(positions: &[DVec3], faces: &[(u32, Vec<u32>)], tol: f64) -> Vec<u32> {
    let nv = positions.len();
    let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
    for (_, f) in faces {
        for i in 0..f.len() {
            let (a, b) = (f[i], f[(i + 1) % f.len()]);
            *uses.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut boundary = vec![false; nv];
    for (&(a, b), &n) in &uses {
        if n == 1 {
            boundary[a as usize] = true;
            boundary[b as usize] = true;
        }
    }
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let cell_size = if tol > 0.0 { tol } else { 1.0 };
    let key = |p: DVec3| -> [i64; 3] {
        if tol > 0.0 {
            (p / cell_size).floor().as_i64vec3().to_array()
        } else {
            // Exact welding: the bit pattern is the key (+0 and -0 agree after adding 0).
            (p + DVec3::ZERO).to_array().map(|x| x.to_bits() as i64)
        }
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for v in (0..nv).filter(|&v| boundary[v]) {
        grid.entry(key(positions[v])).or_default().push(v as u32);
    }
    let mut cells: Vec<(&[i64; 3], &Vec<u32>)> = grid.iter().collect();
    cells.sort();
    for (k, vs) in cells {
        let offsets: &[[i64; 3]] = if tol > 0.0 { &NEIGHBOUR_CELLS } else { &[[0, 0, 0]] };
        for o in offsets {
            let nk = [k[0] + o[0], k[1] + o[1], k[2] + o[2]];
            let Some(ws) = grid.get(&nk) else { continue };
            for &v in vs {
                for &w in ws {
                    if w > v && positions[v as usize].distance(positions[w as usize]) <= tol {
                        let (rv, rw) = (find(&mut parent, v), find(&mut parent, w));
                        if rv != rw {
                            parent[rv.max(rw) as usize] = rv.min(rw);
                        }
                    }
                }
            }
        }
    }
    (0..nv as u32).map(|v| find(&mut parent, v)).collect()
}

const NEIGHBOUR_CELLS: [[i64; 3]; 27] = {
    let mut out = [[0i64; 3]; 27];
    let mut i = 0;
    while i < 27 {
        out[i] = [(i / 9) as i64 - 1, ((i / 3) % 3) as i64 - 1, (i % 3) as i64 - 1];
        i += 1;
    }
    out
};

/// Groups of face indices connected through shared edges (any number of faces per edge), each
/// group in increasing order, groups ordered by their first face.
fn edge_components(faces: &[&[u32]]) -> Vec<Vec<usize>> {
    let mut parent: Vec<usize> = (0..faces.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut first: HashMap<(u32, u32), usize> = HashMap::new();
    for (i, f) in faces.iter().enumerate() {
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            match first.entry((a.min(b), a.max(b))) {
                std::collections::hash_map::Entry::Occupied(o) => {
                    let (ra, rb) = (find(&mut parent, *o.get()), find(&mut parent, i));
                    if ra != rb {
                        parent[ra.max(rb)] = ra.min(rb);
                    }
                }
                std::collections::hash_map::Entry::Vacant(v) => {
                    v.insert(i);
                }
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut slot: HashMap<usize, usize> = HashMap::new();
    for i in 0..faces.len() {
        let r = find(&mut parent, i);
        let s = *slot.entry(r).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[s].push(i);
    }
    groups
}

/// Builds a component with local vertex numbering; faces that disagree on orientation are
/// flipped by the mesh module's repair, anything non-manifold is an error.
fn build(input: &PolyMesh, faces: &[(u32, &[u32])], report: &mut PreprocessReport) -> Result<Component, TopologyError> {
    let mut local: HashMap<u32, u32> = HashMap::new();
    let mut vertex_map = Vec::new();
    let mut positions = Vec::new();
    let mut local_faces: Vec<Vec<u32>> = Vec::with_capacity(faces.len());
    for (_, f) in faces {
        local_faces.push(
            f.iter()
                .map(|&v| {
                    *local.entry(v).or_insert_with(|| {
                        vertex_map.push(v);
                        positions.push(input.positions[v as usize]);
                        (positions.len() - 1) as u32
                    })
                })
                .collect(),
        );
    }
    let mesh = PolyMesh::from_faces(positions, &local_faces);
    let source_faces: Vec<u32> = faces.iter().map(|(f, _)| *f).collect();
    match HalfEdgeMesh::new(&mesh) {
        Ok(_) => Ok(Component { mesh, source_faces, vertex_map }),
        Err(TopologyError::InconsistentOrientation { a, b }) => {
            // Only orientation is wrong: let validation flip faces, but keep every face and vertex.
            let repair = Validation { zero_area_ratio: -1.0, ..Validation::repair().with_weld_tolerance(None) };
            let fixed = repair
                .check(&mesh)
                .map_err(|_| TopologyError::InconsistentOrientation { a, b })?;
            let r = &fixed.report;
            if r.non_orientable_components > 0
                || !r.non_manifold_edges.is_empty()
                || !r.non_manifold_vertices.is_empty()
                || fixed.mesh.num_faces() != mesh.num_faces()
                || fixed.vertex_map.iter().enumerate().any(|(i, &m)| m as usize != i)
            {
                return Err(TopologyError::InconsistentOrientation { a, b });
            }
            report.reoriented_faces += r.reoriented_faces.len();
            Ok(Component { mesh: fixed.mesh, source_faces, vertex_map })
        }
        Err(e) => Err(e),
    }
}

/// Bounding-box diagonal of the referenced, finite vertices (0 when there are none).
pub fn diagonal(mesh: &PolyMesh) -> f64 {
    let pts: Vec<DVec3> = mesh.positions.iter().copied().filter(|p| p.is_finite()).collect();
    bounding_box(&pts).map_or(0.0, |(lo, hi)| (hi - lo).length())
}
