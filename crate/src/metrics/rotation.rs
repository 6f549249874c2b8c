//! Rotation index of a loop polyline: project onto a best-fit plane, sum the signed turning
//! angles, divide by 2π (paper section 4.2, "Rotation index"; QuadQuality's
//! `compute_rotational_index`).
//!
//! QuadQuality's plane normal is Newell's sum Σ pᵢ × pᵢ₊₁ over absolute positions, with the
//! wrap-around term included for open loops and left out for closed ones (a quirk kept here).
//! Without the wrap term that sum depends on where the mesh sits in space, so we take the
//! positions relative to the loop's mean (QuadQuality's plane origin); this makes the index
//! invariant under rigid motion and scaling and equals QuadQuality's for every open loop.
//! QuadQuality's in-plane axes come from `rand()`; the absolute turning sum does not depend on
//! them, so a fixed orthonormal frame is used.

use glam::{DVec2, DVec3};
use std::f64::consts::TAU;

/// Rotation index (total signed turning / 2π, absolute) of `points` projected onto their
/// best-fit plane; `closed` loops also turn at the wrap-around.
pub fn rotation_index(points: &[DVec3], closed: bool) -> f64 {
    let n = points.len();
    if n < 3 {
        return 0.0;
    }
    let origin = points.iter().sum::<DVec3>() / n as f64;
    let Some(normal) = fitting_plane_normal(points, origin, closed) else { return 0.0 };
    let x = normal.any_orthonormal_vector();
    let y = normal.cross(x);
    let project = |p: DVec3| {
        let d = p - origin;
        DVec2::new(d.dot(x), d.dot(y))
    };
    // Each point is projected once; turning i is between segments i and i + 1 (mod n).
    let count = if closed { n } else { n - 2 };
    let mut current = project(points[1]);
    let mut incoming = current - project(points[0]);
    let mut total = 0.0;
    for i in 0..count {
        let next = project(points[(i + 2) % n]);
        let outgoing = next - current;
        total += turning_angle(incoming, outgoing);
        incoming = outgoing;
        current = next;
    }
    total.abs() / TAU
}

/// Signed angle from direction `a` to direction `b` (the sign of their 2-D cross product, an
/// exact reversal counting as +π); zero when either is degenerate, where QuadQuality would
/// normalise a zero vector.
fn turning_angle(a: DVec2, b: DVec2) -> f64 {
    if a == DVec2::ZERO || b == DVec2::ZERO {
        return 0.0;
    }
    let cross = a.perp_dot(b);
    let angle = cross.atan2(a.dot(b));
    if cross == 0.0 {
        angle.abs()
    } else {
        angle
    }
}

/// QuadQuality's `FittingPlane` normal, on positions relative to `origin`; the least-squares
/// plane where that normal cancels out, `None` when all points coincide.
fn fitting_plane_normal(points: &[DVec3], origin: DVec3, closed: bool) -> Option<DVec3> {
    let n = points.len();
    let spread = points.iter().map(|p| (*p - origin).length_squared()).fold(0.0, f64::max);
    if spread <= f64::MIN_POSITIVE || !spread.is_finite() {
        return None;
    }
    let normal = if n == 3 {
        (points[0] - points[1]).cross(points[1] - points[2])
    } else {
        let terms = if closed { n - 1 } else { n };
        (0..terms).map(|i| (points[i] - origin).cross(points[(i + 1) % n] - origin)).sum()
    };
    // A normal that (nearly) cancels, as for a figure eight or a straight line, has no
    // reliable direction; the least-squares plane takes over there.
    if normal.length() > 1e-9 * spread * n as f64 {
        return Some(normal.normalize());
    }
    Some(least_squares_normal(points, origin))
}

/// Normal of the least-squares plane through `points` (eigenvector of the smallest covariance
/// eigenvalue); for collinear points a direction perpendicular to their line.
fn least_squares_normal(points: &[DVec3], origin: DVec3) -> DVec3 {
    let mut c = [[0.0f64; 3]; 3];
    for p in points {
        let d = (*p - origin).to_array();
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] += d[i] * d[j];
            }
        }
    }
    let lambda = smallest_eigenvalue(&c);
    let rows = [0, 1, 2].map(|i| DVec3::new(c[i][0], c[i][1], c[i][2]) - DVec3::AXES[i] * lambda);
    // The eigenvector is orthogonal to every row of C − λI: take the best-conditioned cross.
    let candidates = [rows[0].cross(rows[1]), rows[1].cross(rows[2]), rows[2].cross(rows[0])];
    let best = candidates
        .into_iter()
        .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))
        .unwrap_or(DVec3::Z);
    let scale = rows.iter().map(|r| r.length_squared()).fold(0.0, f64::max);
    if best.length_squared() > 1e-20 * scale * scale {
        return best.normalize();
    }
    // Rank one (collinear): any normal of the line direction, the largest row.
    let line = rows
        .into_iter()
        .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))
        .unwrap_or(DVec3::X);
    line.normalize_or(DVec3::X).any_orthonormal_vector()
}

/// Smallest eigenvalue of a symmetric 3×3 matrix (closed form, Smith 1961).
fn smallest_eigenvalue(a: &[[f64; 3]; 3]) -> f64 {
    let p1 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    if p1 <= f64::MIN_POSITIVE {
        return a[0][0].min(a[1][1]).min(a[2][2]);
    }
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = |i: usize, j: usize| (a[i][j] - if i == j { q } else { 0.0 }) / p;
    let det = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1))
        - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
        + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
    let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(n: usize, turns: f64, lift: f64) -> Vec<DVec3> {
        (0..n)
            .map(|i| {
                let t = TAU * turns * i as f64 / n as f64;
                DVec3::new(t.cos(), t.sin(), lift * i as f64 / n as f64)
            })
            .collect()
    }

    #[test]
    fn closed_circle_turns_once() {
        let p = circle(32, 1.0, 0.0);
        assert!((rotation_index(&p, true) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn straight_and_short_lines_do_not_turn() {
        let line: Vec<DVec3> = (0..10).map(|i| DVec3::new(i as f64, 2.0 * i as f64, 0.5)).collect();
        assert!(rotation_index(&line, false).abs() < 1e-6);
        assert_eq!(rotation_index(&line[..2], false), 0.0);
        let same = vec![DVec3::ONE; 5];
        assert_eq!(rotation_index(&same, true), 0.0);
    }

    #[test]
    fn open_helix_counts_its_turns() {
        // An open loop skips the last two turning angles: n·turns − 2 steps of 2π/n.
        let p = circle(4 * 32, 4.0, 3.0);
        let expected = (4.0 * 32.0 - 2.0) / 32.0;
        assert!(
            (rotation_index(&p, false) - expected).abs() < 1e-2,
            "{}",
            rotation_index(&p, false)
        );
    }

    #[test]
    fn figure_eight_cancels() {
        let p: Vec<DVec3> = (0..64)
            .map(|i| {
                let t = TAU * i as f64 / 64.0;
                DVec3::new(t.sin(), (2.0 * t).sin() * 0.5, 0.0)
            })
            .collect();
        assert!(rotation_index(&p, true) < 1e-6);
    }

    #[test]
    fn invariant_under_similarity() {
        let p = circle(50, 2.5, 1.0);
        let q: Vec<DVec3> = p
            .iter()
            .map(|v| {
                glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0) * (*v * 7.5)
                    + DVec3::new(100.0, -3.0, 40.0)
            })
            .collect();
        for closed in [false, true] {
            assert!((rotation_index(&p, closed) - rotation_index(&q, closed)).abs() < 1e-9);
        }
    }
}
