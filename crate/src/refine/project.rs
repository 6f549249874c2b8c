//! Nearest-point projection of refined vertices (the published `quad_projection`): surface
//! vertices onto the surface triangles, restricted to their own layout face when the
//! triangle → face map is known (so a vertex cannot jump across a thin part); line vertices onto
//! their curve: the traced side path when given, else the surface boundary for layout boundary
//! edges, else the surface feature lines; a curve that is missing falls back to the surface.

use super::input::Checked;
use super::subdivide::{Owner, Role, Work};
use super::Target;
use crate::mesh::bvh::Bvh;
use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;

#[derive(Clone, Debug)]
enum Curve {
    Path(u32),
    Boundary,
    Feature,
    /// No curve: the surface, within these layout faces.
    Surface,
}

/// Closest-point structures for one refinement run.
pub(super) struct Projector<'a> {
    triangles: Bvh<[DVec3; 3]>,
    triangle_face: Option<&'a [u32]>,
    features: Bvh<[DVec3; 2]>,
    boundary: Bvh<[DVec3; 2]>,
    paths: Vec<Bvh<[DVec3; 2]>>,
    /// Per layout edge: its faces and the curve its vertices follow.
    roots: Vec<(Vec<u32>, Curve)>,
}

impl<'a> Projector<'a> {
    /// Builds the trees for `target` and the layout edges of `checked`.
    pub fn new(target: &Target<'a>, checked: &Checked) -> Self {
        let s = target.surface;
        let p = |v: u32| s.positions[v as usize];
        let triangles = Bvh::new(s.triangles.iter().map(|t| t.map(p)).collect());
        let features = Bvh::new(target.surface_features.iter().map(|e| [p(e[0]), p(e[1])]).collect());
        let mut count: HashMap<[u32; 2], u32> = HashMap::with_capacity(3 * s.triangles.len());
        for t in &s.triangles {
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                *count.entry([a.min(b), a.max(b)]).or_insert(0) += 1;
            }
        }
        let mut bnd: Vec<[u32; 2]> = count.into_iter().filter(|&(_, c)| c == 1).map(|(e, _)| e).collect();
        // Sorted so the tree (and so any tie between equidistant segments) does not depend on hashing.
        bnd.sort_unstable();
        let boundary = Bvh::new(bnd.iter().map(|e| [p(e[0]), p(e[1])]).collect());
        let paths = checked.paths.iter().map(|segs| Bvh::new(segs.clone())).collect();
        let roots = checked
            .roots
            .iter()
            .map(|r| {
                let curve = if let Some(i) = r.path {
                    Curve::Path(i)
                } else if r.faces.len() == 1 && !boundary.is_empty() {
                    Curve::Boundary
                } else if r.feature && !features.is_empty() {
                    Curve::Feature
                } else {
                    Curve::Surface
                };
                (r.faces.clone(), curve)
            })
            .collect();
        Self { triangles, triangle_face: target.triangle_face, features, boundary, paths, roots }
    }

    fn on_surface(&self, q: DVec3, faces: &[u32]) -> DVec3 {
        if let (Some(tf), false) = (self.triangle_face, faces.is_empty()) {
            if let Some(hit) = self.triangles.closest_filtered(q, |t| faces.contains(&tf[t as usize])) {
                return hit.point;
            }
        }
        self.triangles.closest(q).map_or(q, |h| h.point)
    }

    fn project(&self, q: DVec3, role: Role) -> DVec3 {
        match role {
            Role::Fixed => q,
            Role::Surface(Owner::Any) => self.on_surface(q, &[]),
            Role::Surface(Owner::Face(f)) => self.on_surface(q, &[f]),
            Role::Surface(Owner::Edge(r)) => self.on_surface(q, &self.roots[r as usize].0),
            Role::Line(r) => {
                let (faces, curve) = &self.roots[r as usize];
                let tree = match curve {
                    Curve::Path(i) => &self.paths[*i as usize],
                    Curve::Boundary => &self.boundary,
                    Curve::Feature => &self.features,
                    Curve::Surface => return self.on_surface(q, faces),
                };
                tree.closest(q).map_or(q, |h| h.point)
            }
        }
    }

    /// Projects every vertex of `work` according to its role.
    pub fn project_all(&self, work: &mut Work) {
        let role = &work.role;
        work.mesh.positions.par_iter_mut().enumerate().for_each(|(v, q)| *q = self.project(*q, role[v]));
    }
}
