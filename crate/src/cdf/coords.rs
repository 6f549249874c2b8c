//! Subchart coordinates inside a quad by the ray construction of appendix A.1.
//!
//! A sub-quad q00 q10 q11 q01 of a subchart carries subchart coordinates (a0, b0), (a1, b0),
//! (a1, b1), (a0, b1) at its corners. It is split along q00–q11 into two triangles; the triangle
//! holding p is mapped rigidly to the plane, and rays from p parallel to the x- and y-direction
//! edges meet the opposite edges at fractions t_x, t_y (the appendix's perp-dot formulas). The
//! coordinates are p_x = a0 + t_x (a1 − a0), p_y = b0 + t_y (b1 − b0). Gradients of p_x, p_y
//! are the planar gradients of those formulas mapped back to 3-D, so they lie in the triangle's
//! tangent plane.

use glam::{DVec2, DVec3};

/// Which half of a sub-quad a triangle is (appendix A.1's two cases).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TriangleHalf {
    /// △ q00 q10 q11 (equation A.1 first case).
    Lower,
    /// △ q00 q11 q01 (equation A.1 second case).
    Upper,
}

/// Subchart coordinates of a point with their surface gradients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubchartCoords {
    /// (p_x, p_y), each in [0, 1].
    pub p: [f64; 2],
    /// Surface gradients of p_x and p_y (tangent to the triangle).
    pub grad: [DVec3; 2],
}

/// The sub-quad corners in the appendix's labelling and the coordinate ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubQuad {
    /// q00, q10, q11, q01.
    pub q: [DVec3; 4],
    /// (a0, a1): p_x at the q00/q01 side and at the q10/q11 side.
    pub a: [f64; 2],
    /// (b0, b1): p_y at the q00/q10 side and at the q01/q11 side.
    pub b: [f64; 2],
}

/// A rigid map of a triangle's plane to R²: origin and an orthonormal tangent frame.
#[derive(Clone, Copy, Debug)]
struct PlaneFrame {
    origin: DVec3,
    e1: DVec3,
    e2: DVec3,
}

impl PlaneFrame {
    fn new(a: DVec3, b: DVec3, c: DVec3) -> Self {
        let e1 = (b - a).normalize_or_zero();
        let n = (b - a).cross(c - a).normalize_or_zero();
        Self { origin: a, e1, e2: n.cross(e1) }
    }
    fn to_plane(self, p: DVec3) -> DVec2 {
        let d = p - self.origin;
        DVec2::new(d.dot(self.e1), d.dot(self.e2))
    }
    fn to_space(self, v: DVec2) -> DVec3 {
        self.e1 * v.x + self.e2 * v.y
    }
}

fn perp(v: DVec2) -> DVec2 {
    DVec2::new(-v.y, v.x)
}

/// Ratio num/den, 0 when the triangle is degenerate (den = 0).
fn ratio(num: f64, den: f64) -> f64 {
    if den != 0.0 {
        num / den
    } else {
        0.0
    }
}

impl SubQuad {
    /// The triangle corners of one half, in the appendix's order.
    pub fn triangle(&self, half: TriangleHalf) -> [DVec3; 3] {
        let [q00, q10, q11, q01] = self.q;
        match half {
            TriangleHalf::Lower => [q00, q10, q11],
            TriangleHalf::Upper => [q00, q11, q01],
        }
    }

    /// The fractions (t_x, t_y) of `p` in triangle `half`, with their planar gradients in 3-D.
    pub fn fractions(&self, half: TriangleHalf, p: DVec3) -> ([f64; 2], [DVec3; 2]) {
        let [q00, q10, q11, q01] = self.q;
        match half {
            TriangleHalf::Lower => {
                let f = PlaneFrame::new(q00, q10, q11);
                let (p, q00, q10, q11) =
                    (f.to_plane(p), f.to_plane(q00), f.to_plane(q10), f.to_plane(q11));
                // Ray from p parallel to the y-edge q10→q11 meets q00→q10 at t_x, and the ray
                // parallel to the x-edge q00→q10 meets q10→q11 at t_y.
                let wy = perp(q11 - q10);
                let wx = perp(q10 - q00);
                let (dx, dy) = ((q10 - q00).dot(wy), (q11 - q10).dot(wx));
                let t = [ratio((p - q00).dot(wy), dx), ratio((p - q10).dot(wx), dy)];
                let g = [f.to_space(wy * ratio(1.0, dx)), f.to_space(wx * ratio(1.0, dy))];
                (t, g)
            }
            TriangleHalf::Upper => {
                let f = PlaneFrame::new(q00, q11, q01);
                let (p, q00, q11, q01) =
                    (f.to_plane(p), f.to_plane(q00), f.to_plane(q11), f.to_plane(q01));
                let wy = perp(q01 - q00);
                let wx = perp(q11 - q01);
                let (dx, dy) = ((q11 - q01).dot(wy), (q01 - q00).dot(wx));
                let t = [ratio((p - q01).dot(wy), dx), ratio((p - q00).dot(wx), dy)];
                let g = [f.to_space(wy * ratio(1.0, dx)), f.to_space(wx * ratio(1.0, dy))];
                (t, g)
            }
        }
    }

    /// Subchart coordinates of `p` (a point of triangle `half`), by appendix A.1. Fractions are
    /// clamped to [0, 1] as the published loader clips them, so rounding never leaves the cell.
    pub fn coords(&self, half: TriangleHalf, p: DVec3) -> SubchartCoords {
        let (t, g) = self.fractions(half, p);
        let (tx, ty) = (t[0].clamp(0.0, 1.0), t[1].clamp(0.0, 1.0));
        let (da, db) = (self.a[1] - self.a[0], self.b[1] - self.b[0]);
        SubchartCoords {
            p: [self.a[0] + tx * da, self.b[0] + ty * db],
            grad: [g[0] * da, g[1] * db],
        }
    }

    /// The inverse map: the point of the sub-quad's triangulation at fractions (t_x, t_y).
    pub fn point_at(&self, tx: f64, ty: f64) -> DVec3 {
        let [q00, q10, q11, q01] = self.q;
        if ty <= tx {
            q00 + (q10 - q00) * tx + (q11 - q10) * ty
        } else {
            q00 + (q01 - q00) * ty + (q11 - q01) * tx
        }
    }

    /// The half whose triangle holds fractions (t_x, t_y).
    pub fn half_at(tx: f64, ty: f64) -> TriangleHalf {
        if ty <= tx {
            TriangleHalf::Lower
        } else {
            TriangleHalf::Upper
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn skew_quad() -> SubQuad {
        // A non-planar, non-parallelogram quad.
        SubQuad {
            q: [
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(2.0, 0.3, 0.1),
                DVec3::new(2.4, 1.9, -0.2),
                DVec3::new(-0.3, 1.5, 0.3),
            ],
            a: [0.2, 0.5],
            b: [0.9, 0.6],
        }
    }

    #[test]
    fn corners_get_their_coordinates() {
        let s = skew_quad();
        let want = [[0.2, 0.9], [0.5, 0.9], [0.5, 0.6], [0.2, 0.6]];
        for half in [TriangleHalf::Lower, TriangleHalf::Upper] {
            let tri = s.triangle(half);
            let idx: [usize; 3] = if half == TriangleHalf::Lower { [0, 1, 2] } else { [0, 2, 3] };
            for (k, &p) in tri.iter().enumerate() {
                let c = s.coords(half, p);
                assert!(
                    (c.p[0] - want[idx[k]][0]).abs() < 1e-12
                        && (c.p[1] - want[idx[k]][1]).abs() < 1e-12,
                    "{half:?} {k}: {:?}",
                    c.p
                );
            }
        }
    }

    #[test]
    fn point_at_inverts_coords_and_gradients_are_tangent_derivatives() {
        let s = skew_quad();
        for &(tx, ty) in &[(0.7, 0.2), (0.3, 0.8), (0.5, 0.5), (0.95, 0.05), (0.1, 0.9)] {
            let half = SubQuad::half_at(tx, ty);
            let p = s.point_at(tx, ty);
            let (t, g) = s.fractions(half, p);
            assert!((t[0] - tx).abs() < 1e-12 && (t[1] - ty).abs() < 1e-12, "{t:?} vs {tx} {ty}");
            // Finite differences along a tangent direction of the triangle.
            let [a, b, c] = s.triangle(half);
            let n = (b - a).cross(c - a);
            for dir in [b - a, c - a] {
                let h = 1e-6;
                let (t2, _) = s.fractions(half, p + dir * h);
                for k in 0..2 {
                    let fd = (t2[k] - t[k]) / h;
                    assert!((fd - g[k].dot(dir)).abs() < 1e-6, "fd {fd} vs {}", g[k].dot(dir));
                    assert!(g[k].dot(n).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn rays_follow_edge_directions_not_barycentric_blending() {
        // In the lower triangle, points on a line parallel to the y-edge q10→q11 share t_x.
        let s = skew_quad();
        let [q00, q10, q11, _] = s.q;
        let base = q00 + (q10 - q00) * 0.6;
        let (t1, _) = s.fractions(TriangleHalf::Lower, base);
        let (t2, _) = s.fractions(TriangleHalf::Lower, base + (q11 - q10) * 0.3);
        assert!((t1[0] - 0.6).abs() < 1e-12 && (t2[0] - 0.6).abs() < 1e-12);
        assert!((t2[1] - 0.3).abs() < 1e-12);
    }
}
