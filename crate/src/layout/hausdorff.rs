//! Symmetric Hausdorff distance between a quad layout and its reference triangle mesh (the d_h
//! of the paper's section 8 evaluation), in units of the reference bounding-box diagonal.
//!
//! Both surfaces are sampled densely (vertices plus a regular pattern inside every triangle, the
//! same for any vertex or face numbering) and every sample's exact distance to the other surface
//! is found through a bounding-volume hierarchy over its triangles.

use glam::DVec3;

/// Triangles with a bounding-volume hierarchy for closest-point queries.
pub struct TriangleBvh {
    triangles: Vec<[DVec3; 3]>,
    nodes: Vec<Node>,
}

#[derive(Clone, Copy)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    /// Leaf: first triangle and count; inner: `start` is the right child (left is next).
    start: u32,
    count: u32,
}

const LEAF_SIZE: usize = 4;

impl TriangleBvh {
    /// Builds the hierarchy (median split along the widest centroid axis).
    pub fn new(mut triangles: Vec<[DVec3; 3]>) -> Self {
        let mut nodes = Vec::with_capacity(2 * triangles.len() / LEAF_SIZE + 1);
        if !triangles.is_empty() {
            let n = triangles.len();
            build(&mut triangles, 0, n, &mut nodes);
        }
        Self { triangles, nodes }
    }

    /// Distance from `p` to the nearest triangle, infinite without triangles.
    pub fn distance(&self, p: DVec3) -> f64 {
        let mut best = f64::INFINITY;
        if self.nodes.is_empty() {
            return best;
        }
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let node = self.nodes[i as usize];
            if box_distance_sq(p, node.lo, node.hi) >= best {
                continue;
            }
            if node.count > 0 {
                for t in &self.triangles[node.start as usize..(node.start + node.count) as usize] {
                    best = best.min((closest_point_on_triangle(p, t) - p).length_squared());
                }
            } else {
                let (l, r) = (i + 1, node.start);
                let dl = box_distance_sq(p, self.nodes[l as usize].lo, self.nodes[l as usize].hi);
                let dr = box_distance_sq(p, self.nodes[r as usize].lo, self.nodes[r as usize].hi);
                // Nearer child last, so it is searched first.
                if dl < dr {
                    stack.push(r);
                    stack.push(l);
                } else {
                    stack.push(l);
                    stack.push(r);
                }
            }
        }
        best.sqrt()
    }
}

fn build(tris: &mut [[DVec3; 3]], offset: usize, n: usize, nodes: &mut Vec<Node>) -> u32 {
    let slice = &mut tris[offset..offset + n];
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let (mut clo, mut chi) = (lo, hi);
    for t in slice.iter() {
        for v in t {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        let c = (t[0] + t[1] + t[2]) / 3.0;
        clo = clo.min(c);
        chi = chi.max(c);
    }
    let me = nodes.len() as u32;
    nodes.push(Node { lo, hi, start: offset as u32, count: n as u32 });
    if n <= LEAF_SIZE {
        return me;
    }
    let ext = chi - clo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z { 0 } else if ext.y >= ext.z { 1 } else { 2 };
    let mid = n / 2;
    slice.select_nth_unstable_by(mid, |a, b| {
        let ca = a[0][axis] + a[1][axis] + a[2][axis];
        let cb = b[0][axis] + b[1][axis] + b[2][axis];
        ca.total_cmp(&cb)
    });
    build(tris, offset, mid, nodes);
    let right = build(tris, offset + mid, n - mid, nodes);
    nodes[me as usize].start = right;
    nodes[me as usize].count = 0;
    me
}

fn box_distance_sq(p: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    let d = (lo - p).max(DVec3::ZERO).max(p - hi);
    d.length_squared()
}

/// Closest point to `p` on triangle `t` (Ericson, Real-Time Collision Detection 5.1.5).
fn closest_point_on_triangle(p: DVec3, t: &[DVec3; 3]) -> DVec3 {
    let [a, b, c] = *t;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom.abs() <= f64::MIN_POSITIVE {
        // Degenerate triangle: nearest of its corners is good enough.
        return [a, b, c].into_iter().min_by(|x, y| (*x - p).length_squared().total_cmp(&(*y - p).length_squared())).unwrap_or(a);
    }
    let (v, w) = (vb / denom, vc / denom);
    a + ab * v + ac * w
}

/// Sample points on triangles: their corners and, per triangle, the centroids of a regular
/// s × s subdivision with s chosen so the spacing is about `spacing`.
pub fn surface_samples(triangles: &[[DVec3; 3]], spacing: f64) -> Vec<DVec3> {
    let mut out = Vec::new();
    for t in triangles {
        out.extend_from_slice(t);
        let longest = (t[1] - t[0]).length().max((t[2] - t[1]).length()).max((t[0] - t[2]).length());
        let s = if spacing > 0.0 { ((longest / spacing).ceil() as usize).clamp(1, 256) } else { 1 };
        let (u, v) = ((t[1] - t[0]) / s as f64, (t[2] - t[0]) / s as f64);
        for i in 0..s {
            for j in 0..s - i {
                out.push(t[0] + u * (i as f64 + 1.0 / 3.0) + v * (j as f64 + 1.0 / 3.0));
                if i + j + 1 < s {
                    out.push(t[0] + u * (i as f64 + 2.0 / 3.0) + v * (j as f64 + 2.0 / 3.0));
                }
            }
        }
    }
    out
}

/// Symmetric Hausdorff distance between two triangle sets, divided by the bounding-box
/// diagonal of `reference`; `samples` sets the sampling density (about that many per surface).
/// `None` when either set is empty or the reference has zero extent.
pub fn hausdorff_distance(surface: &[[DVec3; 3]], reference: &[[DVec3; 3]], samples: usize) -> Option<f64> {
    if surface.is_empty() || reference.is_empty() {
        return None;
    }
    let (lo, hi) = reference.iter().flatten().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let diagonal = (hi - lo).length();
    if !(diagonal > 0.0 && diagonal.is_finite()) {
        return None;
    }
    let one_sided = |from: &[[DVec3; 3]], to: &[[DVec3; 3]]| {
        let area: f64 = from.iter().map(|t| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length()).sum();
        let spacing = (2.0 * area / samples.max(1) as f64).sqrt();
        let bvh = TriangleBvh::new(to.to_vec());
        surface_samples(from, spacing).into_iter().map(|p| bvh.distance(p)).fold(0.0, f64::max)
    };
    Some(one_sided(surface, reference).max(one_sided(reference, surface)) / diagonal)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(z: f64, size: f64) -> Vec<[DVec3; 3]> {
        let (a, b, c, d) = (DVec3::new(0.0, 0.0, z), DVec3::new(size, 0.0, z), DVec3::new(size, size, z), DVec3::new(0.0, size, z));
        vec![[a, b, c], [a, c, d]]
    }

    #[test]
    fn closest_point_regions() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        assert!((closest_point_on_triangle(DVec3::new(0.2, 0.2, 1.0), &t) - DVec3::new(0.2, 0.2, 0.0)).length() < 1e-12);
        assert_eq!(closest_point_on_triangle(DVec3::new(-1.0, -1.0, 0.0), &t), DVec3::ZERO);
        assert!((closest_point_on_triangle(DVec3::new(1.0, 1.0, 0.0), &t) - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-12);
    }

    #[test]
    fn bvh_matches_brute_force() {
        let mut tris = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                let o = DVec3::new(i as f64, j as f64, ((i * 7 + j * 3) % 5) as f64 * 0.1);
                tris.push([o, o + DVec3::X, o + DVec3::Y + DVec3::Z * 0.3]);
            }
        }
        let bvh = TriangleBvh::new(tris.clone());
        for k in 0..50 {
            let p = DVec3::new((k * 37 % 23) as f64 - 1.0, (k * 11 % 21) as f64, (k % 7) as f64 - 3.0);
            let brute = tris.iter().map(|t| (closest_point_on_triangle(p, t) - p).length()).fold(f64::INFINITY, f64::min);
            assert!((bvh.distance(p) - brute).abs() < 1e-12);
        }
    }

    #[test]
    fn offset_square_distance_is_the_offset() {
        let a = square(0.0, 1.0);
        let b = square(0.1, 1.0);
        let d = hausdorff_distance(&a, &b, 1000).unwrap();
        assert!((d - 0.1 / 2f64.sqrt()).abs() < 1e-9);
        // A larger square: the far corner is 1 away from the small one.
        let big = square(0.0, 2.0);
        let d = hausdorff_distance(&a, &big, 20000).unwrap();
        assert!((d * (8f64).sqrt() - 2f64.sqrt()).abs() < 1e-9, "{d}");
    }
}
