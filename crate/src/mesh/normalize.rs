//! Normalisation into the networks' frame, as the published pipeline does it
//! (reference/official-architecture.md §5): centre at the mean, divide by 0.999 × the largest
//! distance from it, then rotate by the PCA basis so the largest-variance axis is z.
//!
//! The published code takes the mean and the PCA over 50 000 uniform surface samples; here the
//! statistics are the exact surface integrals they estimate (area-weighted over the triangles), so
//! the frame is deterministic and independent of sampling. The transform is kept so results go
//! back to the input frame: `original = scale · R · v' + centre` (the published `invT`).

use super::{PolyMesh, TriMesh};
use glam::{DMat3, DVec3};

/// A similarity transform into the unit-ball PCA frame and back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalization {
    /// Centre subtracted first.
    pub center: DVec3,
    /// Divisor applied after centring (0.999 × max radius).
    pub scale: f64,
    /// Columns: least, middle and most variance directions; normalised v' = Rᵀ (v − c) / s.
    pub rotation: DMat3,
}

/// The published radius factor: points land at most 0.999 from the origin.
pub const RADIUS_FACTOR: f64 = 0.999;

impl Normalization {
    /// The identity transform.
    pub const IDENTITY: Self = Self { center: DVec3::ZERO, scale: 1.0, rotation: DMat3::IDENTITY };

    /// Fits the frame to a point set with equal weights (the published sampling-based rule).
    pub fn fit_points(points: &[DVec3]) -> Self {
        let n = points.len().max(1) as f64;
        let center = points.iter().copied().sum::<DVec3>() / n;
        let scale = scale_for(points.iter().copied(), center);
        let mut cov = DMat3::ZERO;
        for p in points {
            let d = (*p - center) / scale;
            cov += outer(d, d);
        }
        Self { center, scale, rotation: pca_basis(cov * (1.0 / n)) }
    }

    /// Fits the frame to the surface of a mesh (area-weighted mean and covariance, exact per
    /// triangle), the limit of the published uniform-sampling rule.
    pub fn fit_surface(mesh: &TriMesh) -> Self {
        let mut area = 0.0;
        let mut first = DVec3::ZERO;
        for t in 0..mesh.num_triangles() {
            let [a, b, c] = mesh.triangle_positions(t);
            let w = 0.5 * (b - a).cross(c - a).length();
            area += w;
            first += w * (a + b + c) / 3.0;
        }
        if area <= 0.0 || !area.is_finite() {
            return Self::fit_points(&mesh.positions);
        }
        let center = first / area;
        let scale = scale_for(mesh.positions.iter().copied(), center);
        // E[x xᵀ] over a triangle = (Σ vᵢvᵢᵀ + (Σvᵢ)(Σvᵢ)ᵀ) / 12.
        let mut cov = DMat3::ZERO;
        for t in 0..mesh.num_triangles() {
            let [a, b, c] = mesh.triangle_positions(t).map(|p| (p - center) / scale);
            let w = 0.5 * (b - a).cross(c - a).length() * scale * scale;
            let s = a + b + c;
            cov += (outer(a, a) + outer(b, b) + outer(c, c) + outer(s, s)) * (w / 12.0);
        }
        Self { center, scale, rotation: pca_basis(cov * (1.0 / area)) }
    }

    /// Fits the frame to a polygon mesh's surface (polygons fan-triangulated).
    pub fn fit_poly_surface(mesh: &PolyMesh) -> Self {
        Self::fit_surface(&mesh.triangulated().0)
    }

    /// Maps an input-frame point into the normalised frame.
    pub fn apply_point(&self, p: DVec3) -> DVec3 {
        self.rotation.transpose() * ((p - self.center) / self.scale)
    }
    /// Maps an input-frame direction (normal, offset) into the normalised frame, without scaling.
    pub fn apply_direction(&self, d: DVec3) -> DVec3 {
        self.rotation.transpose() * d
    }
    /// Maps a normalised point back to the input frame.
    pub fn invert_point(&self, p: DVec3) -> DVec3 {
        self.scale * (self.rotation * p) + self.center
    }
    /// Maps a normalised offset vector back (rotation and scale, no translation), as the
    /// published `de_norm_pca` does for offsets.
    pub fn invert_offset(&self, d: DVec3) -> DVec3 {
        self.scale * (self.rotation * d)
    }
    /// The published 3×4 `invT` = [R·s | c], row-major.
    pub fn inv_t(&self) -> [[f64; 4]; 3] {
        let m = self.rotation * self.scale;
        std::array::from_fn(|r| [m.col(0)[r], m.col(1)[r], m.col(2)[r], self.center[r]])
    }
    /// A copy of `mesh` in the normalised frame.
    pub fn apply_mesh(&self, mesh: &PolyMesh) -> PolyMesh {
        let mut out = mesh.clone();
        for p in &mut out.positions {
            *p = self.apply_point(*p);
        }
        out
    }
}

fn scale_for(points: impl Iterator<Item = DVec3>, center: DVec3) -> f64 {
    let r = points.map(|p| p.distance(center)).fold(0.0, f64::max);
    if r > 0.0 && r.is_finite() {
        r * RADIUS_FACTOR
    } else {
        1.0
    }
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Eigenvectors of a symmetric 3×3 matrix as columns ordered by increasing eigenvalue, each with
/// its largest-magnitude entry positive (scikit-learn's PCA sign rule), completed to a rotation.
fn pca_basis(m: DMat3) -> DMat3 {
    let (vals, vecs) = symmetric_eigen(m);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| vals[i].total_cmp(&vals[j]));
    let mut cols = order.map(|i| vecs.col(i));
    for c in &mut cols {
        let a = c.abs();
        let big = if a.x >= a.y && a.x >= a.z {
            c.x
        } else if a.y >= a.z {
            c.y
        } else {
            c.z
        };
        if big < 0.0 {
            *c = -*c;
        }
    }
    let mut r = DMat3::from_cols(cols[0], cols[1], cols[2]);
    // A reflection would mirror the shape; flip the least-variance axis to keep a rotation.
    if r.determinant() < 0.0 {
        r.x_axis = -r.x_axis;
    }
    r
}

/// Cyclic Jacobi eigen-decomposition of a symmetric 3×3 matrix: (eigenvalues, eigenvectors as
/// columns, unit length, in no particular order). Shared by the mesh frame here and the
/// published inference's PCA frame ([`crate::remesh`]).
pub(crate) fn symmetric_eigen(m: DMat3) -> ([f64; 3], DMat3) {
    let mut a = m.to_cols_array_2d(); // a[col][row], symmetric so the same
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..64 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        // Relative to the diagonal, so covariances of many points (large entries) and of tiny
        // meshes (small entries) stop at the same precision.
        let diag = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2);
        if off <= 1e-30 * diag.max(1e-300) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    // v[row][col] holds eigenvector col.
    let col = |j: usize| DVec3::new(v[0][j], v[1][j], v[2][j]);
    ([a[0][0], a[1][1], a[2][2]], DMat3::from_cols(col(0), col(1), col(2)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_matches_definition() {
        let m = DMat3::from_cols_array(&[4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 1.0]);
        let (vals, vecs) = symmetric_eigen(m);
        for j in 0..3 {
            let v = vecs.col(j);
            assert!((m * v - vals[j] * v).length() < 1e-10);
            assert!((v.length() - 1.0).abs() < 1e-10);
        }
    }

    #[test]
    fn elongated_box_gets_long_axis_on_z_and_round_trips() {
        // Points of an axis-aligned box, long along x, moved and rotated.
        let rot = DMat3::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        let mut pts = Vec::new();
        for i in 0..10 {
            for j in 0..4 {
                for k in 0..2 {
                    pts.push(
                        rot * DVec3::new(i as f64 * 1.0, j as f64 * 0.5, k as f64 * 0.3)
                            + DVec3::new(5.0, -2.0, 7.0),
                    );
                }
            }
        }
        let n = Normalization::fit_points(&pts);
        assert!(n.rotation.determinant() > 0.0);
        let long = rot * DVec3::X;
        assert!(n.rotation.z_axis.dot(long).abs() > 0.999, "largest variance on z");
        let q: Vec<DVec3> = pts.iter().map(|p| n.apply_point(*p)).collect();
        let rmax = q.iter().map(|p| p.length()).fold(0.0, f64::max);
        assert!((rmax - 1.0 / RADIUS_FACTOR).abs() < 1e-9);
        let mean = q.iter().copied().sum::<DVec3>() / q.len() as f64;
        assert!(mean.length() < 1e-12);
        for (p, v) in pts.iter().zip(&q) {
            assert!((n.invert_point(*v) - *p).length() < 1e-9);
            let t = n.inv_t();
            let back = DVec3::new(
                t[0][0] * v.x + t[0][1] * v.y + t[0][2] * v.z + t[0][3],
                t[1][0] * v.x + t[1][1] * v.y + t[1][2] * v.z + t[1][3],
                t[2][0] * v.x + t[2][1] * v.y + t[2][2] * v.z + t[2][3],
            );
            assert!((back - *p).length() < 1e-9);
        }
    }

    #[test]
    fn surface_fit_of_a_square_is_its_centre() {
        let p = vec![
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(3.0, 1.0, 0.0),
            DVec3::new(3.0, 2.0, 0.0),
            DVec3::new(1.0, 2.0, 0.0),
        ];
        let m = PolyMesh::from_faces(p, [[0, 1, 2, 3]]);
        let n = Normalization::fit_poly_surface(&m);
        assert!((n.center - DVec3::new(2.0, 1.5, 0.0)).length() < 1e-12);
        // long side (x) → z, normal (z) → least variance (x column)
        assert!(n.rotation.z_axis.dot(DVec3::X).abs() > 1.0 - 1e-9);
        assert!(n.rotation.x_axis.dot(DVec3::Z).abs() > 1.0 - 1e-9);
    }
}
