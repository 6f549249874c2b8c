//! Sheet splits: how refinement spends the face budget that the 20k cap leaves after the last
//! full level. A full level quadruples every face, also on tiny charts, so on a layout with a
//! few large charts the cap stops it while those charts are still too coarse for the surface
//! (their edges cut across bumps). A sheet (the quads met by walking across opposite edges) can
//! be split on its own: every edge it crosses gets its midpoint and every quad of it becomes two,
//! so the mesh stays all-quad and conforming and no irregular vertex appears. Sheets are chosen
//! by how far their edges' midpoints lie from the surface, largest first, while the faces fit.

use super::input::Checked;
use super::project::Projector;
use super::subdivide::{Owner, RefiningMesh, Role};
use crate::mesh::edge_key;
use crate::mesh::find_root;
use crate::mesh::PolyMesh;
use glam::DVec3;
use std::collections::HashMap;

/// In a [`Phase::Rounds`] round, sheets whose deviation is below this share of the largest are
/// left for a later round, so that the budget goes where the splits of earlier rounds did not help.
const ROUND_SHARE: f64 = 0.5;

/// What ranks the sheets of a round.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Priority {
    /// The distance of their edges' midpoints from the surface, largest first (where the mesh
    /// cuts across the surface).
    Deviation,
    /// The length of their edges, longest first (for an edge-length target, and for a face
    /// target on a surface where every sheet lies flat).
    Length,
}

/// Why [`split`] split nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Stop {
    /// No sheet that scores fits under the face budget.
    Full,
    /// Every sheet scores zero or below the minimum (lies flat), or the mesh is not all-quad.
    Flat,
}

/// What one round of [`split`] may do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Budget {
    /// Faces the split mesh may have.
    pub max_faces: usize,
    /// How the round picks its sheets.
    pub phase: Phase,
    /// What ranks them.
    pub priority: Priority,
    /// Sheets scoring below this are left alone (noise on a flat surface is no deviation).
    pub min_score: f64,
}

/// How a round picks its sheets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Phase {
    /// Largest deviation first, down to [`ROUND_SHARE`] of the largest.
    Rounds,
    /// Largest deviation first among all sheets that still fit: what the rounds leave when the
    /// sheets they would split next are too big for the budget (a sheet round a whole closed
    /// surface), spent on the smaller ones (a small part cut across its creases; on the car
    /// of the round trip the rounds stop at 16.5k of 20k faces).
    Leftover,
}

/// Splits the sheets of the all-quad `work` with the largest edge deviation from the surface
/// whose faces fit under `budget.max_faces`, as its phase picks them and its priority ranks
/// them; else why none was split.
pub(super) fn split(
    work: &RefiningMesh,
    checked: &Checked,
    projector: &Projector,
    budget: Budget,
) -> Result<RefiningMesh, Stop> {
    let Budget { max_faces, phase, priority, min_score } = budget;
    let mesh = &work.mesh;
    let nf = mesh.num_faces();
    if !mesh.is_all_quad() {
        return Err(Stop::Flat);
    }
    if nf >= max_faces {
        return Err(Stop::Full);
    }
    let sheets = Sheets::new(work);
    let edge_score = match priority {
        Priority::Deviation => sheets.deviations(work, checked, projector),
        Priority::Length => sheets.lengths(work),
    };
    let mut score: HashMap<u32, f64> = HashMap::new();
    for (e, &s) in sheets.sheet_of.iter().enumerate() {
        let v = score.entry(s).or_insert(0.0);
        *v = v.max(edge_score[e]);
    }
    let mut order: Vec<(f64, u32)> = score.into_iter().map(|(s, d)| (d, s)).collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let top = order.first().ok_or(Stop::Flat)?.0;
    if top.is_nan() || top <= 0.0 || top < min_score {
        return Err(Stop::Flat);
    }
    order.retain(|&(d, _)| d >= min_score);
    let cuts = sheets.cuts(&order, top, nf, max_faces, phase);
    if cuts.picked.is_empty() {
        return Err(Stop::Full);
    }
    Ok(sheets.split(work, checked, projector, &cuts))
}

/// The edges of an all-quad mesh and the sheets they form.
struct Sheets {
    /// Undirected edges (sorted vertex pairs) in order of first use.
    edges: Vec<[u32; 2]>,
    /// Per quad, its four edge ids (side i from corner i to i + 1).
    quad_edges: Vec<[u32; 4]>,
    /// Per edge, its sheet (the union-find root of the edges opposite across quads).
    sheet_of: Vec<u32>,
    /// Per edge, the layout face of the last quad using it.
    edge_face: Vec<u32>,
}

/// Which sheets a split takes and what that does to each quad.
struct Cuts {
    /// Per quad, whether its 0–2 and its 1–3 edges are split.
    cut: Vec<[bool; 2]>,
    /// The sheets split.
    picked: std::collections::HashSet<u32>,
    /// Faces after the split.
    faces: usize,
}

impl Sheets {
    /// The edges and sheets of the all-quad `work`.
    fn new(work: &RefiningMesh) -> Self {
        let mesh = &work.mesh;
        let nf = mesh.num_faces();
        // Edges, and per quad its four edge ids (side i from corner i to i + 1).
        let mut edge_id: HashMap<[u32; 2], u32> = HashMap::with_capacity(2 * nf);
        let mut edges: Vec<[u32; 2]> = Vec::new();
        let quad_edges: Vec<[u32; 4]> = mesh
            .faces()
            .map(|f| {
                let mut e = [0u32; 4];
                for i in 0..4 {
                    let k = edge_key(f[i], f[(i + 1) % 4]);
                    e[i] = *edge_id.entry(k).or_insert_with(|| {
                        edges.push(k);
                        (edges.len() - 1) as u32
                    });
                }
                e
            })
            .collect();
        let mut parent: Vec<u32> = (0..edges.len() as u32).collect();
        for e in &quad_edges {
            for (a, b) in [(e[0], e[2]), (e[1], e[3])] {
                let (ra, rb) = (find_root(&mut parent, a), find_root(&mut parent, b));
                if ra != rb {
                    parent[ra as usize] = rb;
                }
            }
        }
        let sheet_of: Vec<u32> =
            (0..edges.len() as u32).map(|e| find_root(&mut parent, e)).collect();
        let mut edge_face = vec![0u32; edges.len()];
        for (f, e) in quad_edges.iter().enumerate() {
            for &x in e {
                edge_face[x as usize] = work.face_root[f];
            }
        }
        Self { edges, quad_edges, sheet_of, edge_face }
    }

    /// How a vertex on edge `e` moves: along its layout edge's line, on the surface near its
    /// layout edge, or on the surface of its layout face.
    fn role(&self, work: &RefiningMesh, checked: &Checked, e: usize) -> Role {
        match work.edge_root.get(&self.edges[e]) {
            Some(&r) if checked.roots[r as usize].is_line() => Role::Line(r),
            Some(&r) => Role::Surface(Owner::Edge(r)),
            None => Role::Surface(Owner::Face(self.edge_face[e])),
        }
    }

    /// Deviation of each edge: distance of its midpoint from the surface of its layout faces.
    fn deviations(
        &self,
        work: &RefiningMesh,
        checked: &Checked,
        projector: &Projector,
    ) -> Vec<f64> {
        use rayon::prelude::*;
        let p = &work.mesh.positions;
        (0..self.edges.len())
            .into_par_iter()
            .map(|e| {
                let [a, b] = self.edges[e];
                let m = 0.5 * (p[a as usize] + p[b as usize]);
                (projector.closest(m, self.role(work, checked, e)) - m).length()
            })
            .collect()
    }

    /// Length of each edge.
    fn lengths(&self, work: &RefiningMesh) -> Vec<f64> {
        let p = &work.mesh.positions;
        self.edges.iter().map(|&[a, b]| (p[a as usize] - p[b as usize]).length()).collect()
    }

    /// Greedy: sheets in `order` (largest deviation first, `top` the largest) while the faces
    /// stay under `max_faces`, from `nf`; a quad becomes (1 + a)(1 + b) quads.
    fn cuts(
        &self,
        order: &[(f64, u32)],
        top: f64,
        nf: usize,
        max_faces: usize,
        phase: Phase,
    ) -> Cuts {
        // Quads of each sheet.
        let mut sheet_quads: HashMap<u32, Vec<u32>> = HashMap::new();
        for (f, e) in self.quad_edges.iter().enumerate() {
            sheet_quads.entry(self.sheet_of[e[0] as usize]).or_default().push(f as u32);
            if self.sheet_of[e[1] as usize] != self.sheet_of[e[0] as usize] {
                sheet_quads.entry(self.sheet_of[e[1] as usize]).or_default().push(f as u32);
            }
        }
        let sheet_of = &self.sheet_of;
        let mut cut = vec![[false; 2]; nf];
        let mut picked = std::collections::HashSet::new();
        let mut faces = nf;
        for &(d, s) in order {
            if phase == Phase::Rounds && d < ROUND_SHARE * top {
                break;
            }
            let quads = &sheet_quads[&s];
            let added: usize = quads
                .iter()
                .map(|&f| {
                    let e = self.quad_edges[f as usize];
                    let c = cut[f as usize];
                    let n = [
                        c[0] || sheet_of[e[0] as usize] == s,
                        c[1] || sheet_of[e[1] as usize] == s,
                    ];
                    (1 + n[0] as usize) * (1 + n[1] as usize)
                        - (1 + c[0] as usize) * (1 + c[1] as usize)
                })
                .sum();
            if faces + added > max_faces {
                continue;
            }
            faces += added;
            picked.insert(s);
            for &f in quads {
                let e = self.quad_edges[f as usize];
                let c = &mut cut[f as usize];
                c[0] |= sheet_of[e[0] as usize] == s;
                c[1] |= sheet_of[e[1] as usize] == s;
            }
        }
        Cuts { cut, picked, faces }
    }

    /// `work` with the sheets of `cuts` split: split edges get their midpoint (arc-length
    /// midpoint on a side path), quads cut both ways their centroid, with the roles subdivision
    /// gives them.
    fn split(
        &self,
        work: &RefiningMesh,
        checked: &Checked,
        projector: &Projector,
        cuts: &Cuts,
    ) -> RefiningMesh {
        let mesh = &work.mesh;
        let p = &mesh.positions;
        let mut positions = p.clone();
        let mut role = work.role.clone();
        let mut param = work.param.clone();
        let mut edge_root = work.edge_root.clone();
        let mut mid = vec![u32::MAX; self.edges.len()];
        for (e, &[a, b]) in self.edges.iter().enumerate() {
            if !cuts.picked.contains(&self.sheet_of[e]) {
                continue;
            }
            let k = [a, b];
            mid[e] = positions.len() as u32;
            positions.push(0.5 * (p[a as usize] + p[b as usize]));
            let root = work.edge_root.get(&k).copied();
            role.push(self.role(work, checked, e));
            param.push(root.map_or(f64::NAN, |r| {
                work.midpoint_param(checked, r, a, b, &|r| projector.path_length(r))
            }));
            if let Some(r) = root {
                edge_root.remove(&k);
                edge_root.insert(edge_key(a, mid[e]), r);
                edge_root.insert(edge_key(mid[e], b), r);
            }
        }
        let mut out_faces: Vec<[u32; 4]> = Vec::with_capacity(cuts.faces);
        let mut face_root = Vec::with_capacity(cuts.faces);
        for (f, q) in mesh.faces().enumerate() {
            let e = self.quad_edges[f];
            let froot = work.face_root[f];
            let m = |i: usize| mid[e[i] as usize];
            match cuts.cut[f] {
                [false, false] => out_faces.push([q[0], q[1], q[2], q[3]]),
                [true, false] => {
                    out_faces.push([q[0], m(0), m(2), q[3]]);
                    out_faces.push([m(0), q[1], q[2], m(2)]);
                }
                [false, true] => {
                    out_faces.push([q[0], q[1], m(1), m(3)]);
                    out_faces.push([m(3), m(1), q[2], q[3]]);
                }
                [true, true] => {
                    let c = positions.len() as u32;
                    positions.push(q.iter().map(|&v| p[v as usize]).sum::<DVec3>() / 4.0);
                    role.push(Role::Surface(Owner::Face(froot)));
                    param.push(f64::NAN);
                    out_faces.push([q[0], m(0), c, m(3)]);
                    out_faces.push([m(0), q[1], m(1), c]);
                    out_faces.push([c, m(1), q[2], m(2)]);
                    out_faces.push([m(3), c, m(2), q[3]]);
                }
            }
            let n = (1 + cuts.cut[f][0] as usize) * (1 + cuts.cut[f][1] as usize);
            face_root.extend(std::iter::repeat_n(froot, n));
        }
        RefiningMesh {
            mesh: PolyMesh::from_faces(positions, out_faces),
            role,
            face_root,
            edge_root,
            param,
        }
    }
}
