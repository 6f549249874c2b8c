//! Loop-simplicity scores and quad quality (paper sections 4.2 and 8): S_fl, S_el (area-weighted
//! shares of simple loops), their self-intersection-only and spiral variants, and the scaled
//! Jacobian, with QuadQuality's weights and thresholds.
//!
//! A face loop weighs the area of its distinct faces, an edge loop the area of the one or two
//! faces beside each of its edges. QuadQuality calls a loop simple when it has no
//! self-intersection and rotation index ≤ 1.1, and spiral when the index is ≥ 1.1; the paper
//! writes ≤ 1, kept here as the `paper` variant.

use super::loops::{edge_loop_self_intersections, face_loop_self_intersections, LoopSet};
use super::rotation::rotation_index;
use crate::mesh::{polygon_vector_area, FaceId, HalfEdgeMesh};
use glam::DVec3;

/// QuadQuality's rotation-index bound for simple loops (and lower bound for spirals).
pub const SIMPLE_ROTATION_INDEX: f64 = 1.1;
/// The paper's rotation-index bound for simple loops (section 4.2).
pub const PAPER_SIMPLE_ROTATION_INDEX: f64 = 1.0;
/// Rounding allowance for the paper's bound: a closed loop's index is an integer up to float
/// error, and a simple ring (index 1 ± 1e-15) must not fail `≤ 1`.
const PAPER_TOLERANCE: f64 = 1e-6;

/// Self-intersections and rotation index of one loop, with its weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopStats {
    /// Repeated faces (face loop) or repeated vertices (edge loop).
    pub self_intersections: usize,
    /// Total turning of the projected polyline over 2π.
    pub rotation_index: f64,
    /// Area weight of the loop.
    pub weight: f64,
}

/// Weight sums over a family of loops, from which the ratios follow; sums add across components.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RatioSums {
    /// All loops.
    pub total: f64,
    /// Loops without self-intersection (FratioN / EratioN numerator).
    pub no_self_intersection: f64,
    /// No self-intersection and rotation index ≤ 1.1 (Fratio / Eratio numerator).
    pub simple: f64,
    /// No self-intersection and rotation index ≤ 1 (the paper's definition).
    pub simple_paper: f64,
    /// Rotation index ≥ 1.1 (Fspiral / Espiral numerator).
    pub spiral: f64,
}

impl RatioSums {
    fn add(&mut self, s: &LoopStats) {
        self.total += s.weight;
        if s.self_intersections == 0 {
            self.no_self_intersection += s.weight;
            if s.rotation_index <= SIMPLE_ROTATION_INDEX {
                self.simple += s.weight;
            }
            if s.rotation_index <= PAPER_SIMPLE_ROTATION_INDEX + PAPER_TOLERANCE {
                self.simple_paper += s.weight;
            }
        }
        if s.rotation_index >= SIMPLE_ROTATION_INDEX {
            self.spiral += s.weight;
        }
    }

    /// Sum of two families (pooling components).
    pub fn merged(self, o: Self) -> Self {
        Self {
            total: self.total + o.total,
            no_self_intersection: self.no_self_intersection + o.no_self_intersection,
            simple: self.simple + o.simple,
            simple_paper: self.simple_paper + o.simple_paper,
            spiral: self.spiral + o.spiral,
        }
    }

    /// `part / total`, 1 without loops (QuadQuality's convention).
    pub fn ratio(&self, part: f64) -> f64 {
        if self.total > 0.0 {
            part / self.total
        } else {
            1.0
        }
    }
}

/// Loop statistics of a mesh: per face loop and per edge loop, and their sums.
#[derive(Clone, Debug)]
pub struct LoopScores {
    /// Per face loop of the [`LoopSet`].
    pub face_loops: Vec<LoopStats>,
    /// Per edge loop of the [`LoopSet`].
    pub edge_loops: Vec<LoopStats>,
    /// Face-loop weight sums.
    pub face: RatioSums,
    /// Edge-loop weight sums.
    pub edge: RatioSums,
}

/// Area of every face (length of its vector area).
pub fn face_areas(mesh: &HalfEdgeMesh, positions: &[DVec3]) -> Vec<f64> {
    let mut verts = Vec::with_capacity(8);
    mesh.faces()
        .map(|f| {
            verts.clear();
            verts.extend(mesh.face_vertices(f).map(|v| v.0));
            polygon_vector_area(positions, &verts).length()
        })
        .collect()
}

fn face_centroid(mesh: &HalfEdgeMesh, positions: &[DVec3], f: FaceId) -> DVec3 {
    let (sum, n) = mesh
        .face_vertices(f)
        .fold((DVec3::ZERO, 0usize), |(s, n), v| (s + positions[v.idx()], n + 1));
    sum / n.max(1) as f64
}

/// Self-intersections, rotation indices and weights of every loop in `loops`.
pub fn loop_scores(
    mesh: &HalfEdgeMesh,
    positions: &[DVec3],
    loops: &LoopSet,
    areas: &[f64],
) -> LoopScores {
    let ((face_loops, face), (edge_loops, edge)) = rayon::join(
        || face_loop_stats(mesh, positions, loops, areas),
        || edge_loop_stats(mesh, positions, loops, areas),
    );
    LoopScores { face_loops, edge_loops, face, edge }
}

fn face_loop_stats(
    mesh: &HalfEdgeMesh,
    positions: &[DVec3],
    loops: &LoopSet,
    areas: &[f64],
) -> (Vec<LoopStats>, RatioSums) {
    let centroids: Vec<DVec3> = mesh.faces().map(|f| face_centroid(mesh, positions, f)).collect();
    let mut face_scratch = vec![0u32; mesh.num_faces()];
    let mut points = Vec::new();
    let mut sums = RatioSums::default();
    let stats = loops
        .face_loops
        .iter()
        .map(|l| {
            let self_intersections = face_loop_self_intersections(l, &mut face_scratch);
            // Distinct faces weigh once: mark them in the scratch array while summing.
            let mut weight = 0.0;
            for f in &l.faces {
                if face_scratch[f.idx()] == 0 {
                    face_scratch[f.idx()] = 1;
                    weight += areas[f.idx()];
                }
            }
            for f in &l.faces {
                face_scratch[f.idx()] = 0;
            }
            let rotation_index = if l.faces.len() >= 3 {
                points.clear();
                points.extend(l.faces.iter().map(|f| centroids[f.idx()]));
                rotation_index(&points, l.closed)
            } else {
                0.0
            };
            let s = LoopStats { self_intersections, rotation_index, weight };
            sums.add(&s);
            s
        })
        .collect();
    (stats, sums)
}

fn edge_loop_stats(
    mesh: &HalfEdgeMesh,
    positions: &[DVec3],
    loops: &LoopSet,
    areas: &[f64],
) -> (Vec<LoopStats>, RatioSums) {
    let mut vertex_scratch = vec![0u32; mesh.num_vertices()];
    let mut points = Vec::new();
    let mut sums = RatioSums::default();
    let stats = loops
        .edge_loops
        .iter()
        .map(|l| {
            let self_intersections = edge_loop_self_intersections(mesh, l, &mut vertex_scratch);
            let side = |h| mesh.face(h).map_or(0.0, |f: FaceId| areas[f.idx()]);
            let weight: f64 = l.halfedges.iter().map(|&h| side(h) + side(mesh.twin(h))).sum();
            let rotation_index = if l.halfedges.len() >= 2 {
                l.points_into(mesh, positions, &mut points);
                rotation_index(&points, l.closed)
            } else {
                0.0
            };
            let s = LoopStats { self_intersections, rotation_index, weight };
            sums.add(&s);
            s
        })
        .collect();
    (stats, sums)
}

/// Per face, QuadQuality's scaled Jacobian: the minimum over corners of
/// |e₁ × e₂| / (|e₁| |e₂| + 10⁻¹²), the sine of the corner angle (unsigned).
pub fn scaled_jacobians(mesh: &HalfEdgeMesh, positions: &[DVec3]) -> Vec<f64> {
    mesh.faces()
        .map(|f| {
            mesh.face_halfedges(f)
                .map(|h| {
                    let v = positions[mesh.tail(h).idx()];
                    let e1 = positions[mesh.tail(mesh.prev(h)).idx()] - v;
                    let e2 = positions[mesh.head(h).idx()] - v;
                    e1.cross(e2).length() / (e1.length() * e2.length() + 1e-12)
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    fn scores(m: &crate::mesh::PolyMesh) -> LoopScores {
        let he = HalfEdgeMesh::new(m).unwrap();
        let loops = LoopSet::trace(&he);
        let areas = face_areas(&he, &m.positions);
        loop_scores(&he, &m.positions, &loops, &areas)
    }

    #[test]
    fn grid_and_cube_loops_are_all_simple() {
        for m in [shapes::grid(6, 4), shapes::cube(4), shapes::torus(16, 8, 3.0, 1.0)] {
            let s = scores(&m);
            assert_eq!(s.face.ratio(s.face.simple), 1.0);
            assert_eq!(s.edge.ratio(s.edge.simple), 1.0);
            assert_eq!(s.face.spiral, 0.0);
        }
    }

    #[test]
    fn helix_face_loop_spirals() {
        let s = scores(&shapes::helix_strip(32, 4));
        let max = s.face_loops.iter().map(|l| l.rotation_index).fold(0.0, f64::max);
        assert!((max - 4.0).abs() < 0.1, "rotation index {max}");
        let s_fl = s.face.ratio(s.face.simple);
        assert!((s_fl - 0.5).abs() < 1e-9, "S_fl {s_fl}");
        assert!((s.face.ratio(s.face.spiral) - 0.5).abs() < 1e-9);
        assert_eq!(s.face.ratio(s.face.no_self_intersection), 1.0);
    }

    #[test]
    fn ribbon_self_intersection_counts_against_si_score() {
        let s = scores(&shapes::figure_eight_ribbon(8));
        assert_eq!(s.face.ratio(s.face.no_self_intersection), 0.0);
        assert!(s.face_loops[0].rotation_index < 0.2, "a figure eight does not turn");
    }

    #[test]
    fn scaled_jacobian_of_square_and_rhombus() {
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(1.5, 0.866, 0.0),
            DVec3::new(0.5, 0.866, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
        ];
        let m = crate::mesh::PolyMesh::from_faces(p, [[0, 1, 2, 3]]);
        let he = HalfEdgeMesh::new(&m).unwrap();
        let sj = scaled_jacobians(&he, &m.positions);
        assert!((sj[0] - 0.866).abs() < 1e-3);
        let g = shapes::grid(2, 2);
        let he = HalfEdgeMesh::new(&g).unwrap();
        assert!(scaled_jacobians(&he, &g.positions).iter().all(|&s| (s - 1.0).abs() < 1e-9));
    }
}
