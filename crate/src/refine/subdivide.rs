//! Midpoint subdivision with Catmull–Clark topology (an n-gon becomes n quads around its
//! centroid) that keeps, for every new vertex and edge, which layout edge or face it came from:
//! that is how feature tags are inherited and how projection knows where a vertex may go.

use super::input::Checked;
use super::LayoutInput;
use crate::mesh::edge_key;
use crate::mesh::PolyMesh;
use glam::DVec3;
use std::collections::HashMap;

/// Which layout faces a surface vertex may project onto.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Owner {
    /// Inside this layout face.
    Face(u32),
    /// On this (interior, untagged) layout edge: either of its faces.
    Edge(u32),
    /// At this free layout corner: any of the faces around it.
    Corner(u32),
}

/// How a refined vertex moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Role {
    /// Keeps its position.
    Fixed,
    /// Moves on the surface.
    Surface(Owner),
    /// Slides along the curve of this layout edge.
    Line(u32),
}

/// The mesh being refined with its provenance.
#[derive(Clone, Debug)]
pub(super) struct RefiningMesh {
    /// Current mesh.
    pub mesh: PolyMesh,
    /// Per vertex: how it moves.
    pub role: Vec<Role>,
    /// Per face: the layout face it lies in.
    pub face_root: Vec<u32>,
    /// Edges lying on a layout edge (sorted pair → layout edge).
    pub edge_root: HashMap<[u32; 2], u32>,
    /// Per vertex: its arc-length parameter along the side path of its layout edge (`Role::Line`
    /// vertices of edges with a path), NaN elsewhere. Subdivision halves it, so line vertices
    /// are spaced evenly by arc length, the fixed point of the published along-the-line smoothing.
    pub param: Vec<f64>,
}

impl RefiningMesh {
    /// The unrefined layout.
    pub fn from_layout(layout: &LayoutInput, checked: &Checked) -> Self {
        let role = (0..checked.pinned.len() as u32)
            .map(|v| {
                if checked.pinned[v as usize] {
                    Role::Fixed
                } else {
                    Role::Surface(Owner::Corner(v))
                }
            })
            .collect();
        Self {
            mesh: layout.mesh.clone(),
            role,
            face_root: (0..layout.mesh.num_faces() as u32).collect(),
            edge_root: checked.root_of.clone(),
            param: vec![f64::NAN; layout.mesh.num_vertices()],
        }
    }

    /// Arc-length parameter of vertex `v` on layout edge `r` whose path is `length` long.
    fn param_on(&self, checked: &Checked, r: u32, v: u32, length: f64) -> Option<f64> {
        match self.role[v as usize] {
            Role::Line(s) if s == r && self.param[v as usize].is_finite() => {
                Some(self.param[v as usize])
            }
            _ => checked.end_param(r, v, length),
        }
    }

    /// Arc-length parameter of the midpoint of edge `a`–`b` on layout edge `r`: the mean of its
    /// ends' parameters when `r` is a line with a side path, else NaN.
    pub fn midpoint_param(
        &self,
        checked: &Checked,
        r: u32,
        a: u32,
        b: u32,
        path_length: &dyn Fn(u32) -> Option<f64>,
    ) -> f64 {
        let t = (|| {
            let len = path_length(r).filter(|_| checked.roots[r as usize].is_line())?;
            Some(0.5 * (self.param_on(checked, r, a, len)? + self.param_on(checked, r, b, len)?))
        })();
        t.unwrap_or(f64::NAN)
    }

    /// One level of midpoint subdivision; old vertices keep their indices. `path_length` gives
    /// the side path length of a layout edge that has one.
    pub fn subdivide(&self, checked: &Checked, path_length: &dyn Fn(u32) -> Option<f64>) -> Self {
        let mesh = &self.mesh;
        let mut positions = mesh.positions.clone();
        let mut role = self.role.clone();
        let mut param = self.param.clone();
        let mut edge_point: HashMap<[u32; 2], u32> = HashMap::with_capacity(mesh.num_corners());
        let mut edge_root = HashMap::with_capacity(2 * self.edge_root.len());
        let mut faces: Vec<[u32; 4]> = Vec::with_capacity(mesh.num_corners());
        let mut face_root = Vec::with_capacity(mesh.num_corners());
        let mut mids: Vec<u32> = Vec::new();
        for (f, face) in mesh.faces().enumerate() {
            let froot = self.face_root[f];
            let n = face.len();
            let centroid =
                face.iter().map(|&v| mesh.positions[v as usize]).sum::<DVec3>() / n as f64;
            let c = positions.len() as u32;
            positions.push(centroid);
            role.push(Role::Surface(Owner::Face(froot)));
            param.push(f64::NAN);
            mids.clear();
            for i in 0..n {
                let (a, b) = (face[i], face[(i + 1) % n]);
                let k = edge_key(a, b);
                let m = *edge_point.entry(k).or_insert_with(|| {
                    let m = positions.len() as u32;
                    positions.push(0.5 * (mesh.positions[a as usize] + mesh.positions[b as usize]));
                    role.push(match self.edge_root.get(&k) {
                        Some(&r) if checked.roots[r as usize].is_line() => Role::Line(r),
                        Some(&r) => Role::Surface(Owner::Edge(r)),
                        None => Role::Surface(Owner::Face(froot)),
                    });
                    param.push(
                        self.edge_root.get(&k).map_or(f64::NAN, |&r| {
                            self.midpoint_param(checked, r, a, b, path_length)
                        }),
                    );
                    if let Some(&r) = self.edge_root.get(&k) {
                        edge_root.insert(edge_key(a, m), r);
                        edge_root.insert(edge_key(m, b), r);
                    }
                    m
                });
                mids.push(m);
            }
            for i in 0..n {
                faces.push([face[i], mids[i], c, mids[(i + n - 1) % n]]);
                face_root.push(froot);
            }
        }
        Self { mesh: PolyMesh::from_faces(positions, faces), role, face_root, edge_root, param }
    }

    /// Edges on layout feature edges, smaller index first, sorted.
    pub fn feature_edges(&self, checked: &Checked) -> Vec<[u32; 2]> {
        let mut out: Vec<[u32; 2]> = self
            .edge_root
            .iter()
            .filter(|(_, &r)| checked.roots[r as usize].feature)
            .map(|(k, _)| *k)
            .collect();
        out.sort_unstable();
        out
    }
}
