//! Sizing fields for graded remeshing: a target edge length per input vertex, interpolated over
//! the input surface. The published discretisation (paper section 6.4) is uniform; a graded one
//! lets a round trip give narrow charts enough triangles without refining the whole surface.
//!
//! A field is limited in how fast it grows ([`graded`]) before the remesher uses it: isotropic
//! remeshing cannot follow a target that halves from one edge to the next.

use crate::mesh::TriMesh;
use glam::DVec3;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// `sizing` lowered where needed so that it grows by at most `rate` per unit of distance along
/// the edges of `mesh` (`s(u) ≤ s(v) + rate · |uv|`): a Dijkstra pass from the smallest targets.
pub fn graded(mesh: &TriMesh, sizing: &[f64], rate: f64) -> Vec<f64> {
    let n = mesh.num_vertices();
    let mut adjacency: Vec<Vec<u32>> = vec![Vec::new(); n];
    for tri in &mesh.triangles {
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            adjacency[a as usize].push(b);
            adjacency[b as usize].push(a);
        }
    }
    let mut size = sizing.to_vec();
    // Sizes are positive, so their bit patterns order like the values.
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> =
        size.iter().enumerate().map(|(v, s)| Reverse((s.to_bits(), v as u32))).collect();
    while let Some(Reverse((bits, v))) = heap.pop() {
        let s = f64::from_bits(bits);
        if s > size[v as usize] {
            continue;
        }
        let p = mesh.positions[v as usize];
        for &u in &adjacency[v as usize] {
            let limit = s + rate * (mesh.positions[u as usize] - p).length();
            if limit < size[u as usize] {
                size[u as usize] = limit;
                heap.push(Reverse((limit.to_bits(), u)));
            }
        }
    }
    size
}

/// Estimated triangle count of an isotropic remeshing of `mesh` at the per-vertex `sizing`
/// (equilateral triangles of each triangle's mean target).
pub fn estimated_triangles(mesh: &TriMesh, sizing: &[f64]) -> f64 {
    mesh.triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let [a, b, c] = mesh.triangle_positions(t);
            let s = tri.iter().map(|&v| sizing[v as usize]).sum::<f64>() / 3.0;
            0.5 * (b - a).cross(c - a).length() / (0.25 * 3f64.sqrt() * s * s)
        })
        .sum()
}

/// Estimated triangle count of an isotropic remeshing of `mesh` at one target per triangle.
pub fn estimated_triangles_piecewise(mesh: &TriMesh, triangle_sizing: &[f64]) -> f64 {
    (0..mesh.num_triangles())
        .map(|t| {
            let [a, b, c] = mesh.triangle_positions(t);
            let s = triangle_sizing[t];
            0.5 * (b - a).cross(c - a).length() / (0.25 * 3f64.sqrt() * s * s)
        })
        .sum()
}

/// Barycentric coordinates of `p` (on or near the triangle) in triangle (a, b, c), clamped to
/// the triangle; the centroid's when it is degenerate.
pub(super) fn clamped_barycentric(p: DVec3, [a, b, c]: [DVec3; 3]) -> [f64; 3] {
    let [_, v, w] = crate::mesh::bvh::barycentric(a, b, c, p);
    if !(v.is_finite() && w.is_finite()) {
        return [1.0 / 3.0; 3];
    }
    let v = v.clamp(0.0, 1.0);
    let w = w.clamp(0.0, 1.0 - v);
    [1.0 - v - w, v, w]
}

/// The parameter of `p`'s closest point on segment (a, b), in [0, 1].
pub(super) fn segment_parameter(p: DVec3, [a, b]: [DVec3; 2]) -> f64 {
    let d = b - a;
    let len2 = d.length_squared();
    if len2 <= 0.0 {
        return 0.0;
    }
    ((p - a).dot(d) / len2).clamp(0.0, 1.0)
}
