//! Shape measures of the quad two triangles would form (paper section 7.1, "Edge Sorting" and
//! "Direction-Aligned Loop Growing"): rectangularity Σ|∠ᵢ − 90°| after projecting the quad to
//! its normal plane, convexity in that plane, the dihedral angle across the shared edge, and the
//! angle between two edge directions used by the misalignment score.

use glam::DVec3;

/// Angle between two directions in degrees (0 when parallel); 180 when either is zero, so a
/// degenerate edge never looks well aligned.
pub fn angle_deg(a: DVec3, b: DVec3) -> f64 {
    let c = a.cross(b).length();
    let d = a.dot(b);
    if !(c.is_finite() && d.is_finite()) || (c == 0.0 && d == 0.0) {
        return 180.0;
    }
    c.atan2(d).to_degrees()
}

/// Dihedral angle in degrees between two faces with normals `n1`, `n2` (180 = flat); `None`
/// when a normal is degenerate.
pub fn dihedral_deg(n1: DVec3, n2: DVec3) -> Option<f64> {
    let (a, b) = (n1.try_normalize()?, n2.try_normalize()?);
    Some(180.0 - angle_deg(a, b))
}

/// The test `dihedral_deg(n1, n2) < min_deg` (or a degenerate normal), decided by the tangent
/// where the angle is clearly away from the limit: the arctangent is the costly part of scoring
/// candidates, and where its rounding could matter the exact test runs.
pub struct SharpTest {
    min_deg: f64,
    /// tan(180° − min_deg), when that angle is strictly between 0° and 90°.
    tan_limit: Option<f64>,
}

impl SharpTest {
    /// The test for dihedral angles below `min_deg`.
    pub fn new(min_deg: f64) -> Self {
        let limit = 180.0 - min_deg;
        let tan_limit = (limit > 0.0 && limit < 90.0).then(|| limit.to_radians().tan());
        Self { min_deg, tan_limit }
    }

    /// True when the faces with normals `n1`, `n2` meet at a dihedral angle below the limit, or
    /// a normal is degenerate: `dihedral_deg(n1, n2).is_none_or(|d| d < min_deg)`.
    pub fn is_sharp(&self, n1: DVec3, n2: DVec3) -> bool {
        let (Some(a), Some(b)) = (n1.try_normalize(), n2.try_normalize()) else { return true };
        if let Some(t) = self.tan_limit {
            let (c, d) = (a.cross(b).length(), a.dot(b));
            // The angle between the normals is atan2(c, d); a relative margin of 1e-9 on its
            // tangent is far beyond the rounding of atan2 and the conversion to degrees.
            if d > 0.0 && c < d * t * (1.0 - 1e-9) {
                return false;
            }
            if d > 0.0 && c > d * t * (1.0 + 1e-9) {
                return true;
            }
        }
        180.0 - angle_deg(a, b) < self.min_deg
    }
}

/// Rectangularity Σ|∠ᵢ − 90°| (degrees) of the quad `p` projected to the plane of its Newell
/// normal, or `None` if the projected quad is not strictly convex (or degenerate).
pub fn convex_rectangularity(p: [DVec3; 4]) -> Option<f64> {
    let mut n = DVec3::ZERO;
    for i in 0..4 {
        n += p[i].cross(p[(i + 1) % 4]);
    }
    let n = n.try_normalize()?;
    let c = (p[0] + p[1] + p[2] + p[3]) * 0.25;
    let q = p.map(|x| {
        let d = x - c;
        d - n * d.dot(n)
    });
    let scale = q.iter().map(|x| x.length_squared()).fold(0.0, f64::max);
    let mut sum = 0.0;
    for i in 0..4 {
        let (prev, cur, next) = (q[(i + 3) % 4], q[i], q[(i + 1) % 4]);
        let (e0, e1) = (cur - prev, next - cur);
        // Strict convexity: every corner turns the same way as the normal, by more than rounding.
        if e0.cross(e1).dot(n) <= 1e-12 * scale {
            return None;
        }
        sum += (angle_deg(prev - cur, next - cur) - 90.0).abs();
    }
    sum.is_finite().then_some(sum)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_is_rectangular_and_parallelogram_is_not() {
        let sq = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        assert!(convex_rectangularity(sq).unwrap() < 1e-9);
        let par = [DVec3::ZERO, DVec3::X, DVec3::new(1.5, 1.0, 0.0), DVec3::new(0.5, 1.0, 0.0)];
        let r = convex_rectangularity(par).unwrap();
        // Angles 56.3° and 123.7°: four deviations of 33.7°.
        assert!((r - 4.0 * (90.0 - 1f64.atan2(0.5).to_degrees())).abs() < 1e-9, "{r}");
        // A dart is not convex.
        let dart = [
            DVec3::ZERO,
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(0.5, 1.0, 0.0),
        ];
        assert!(convex_rectangularity(dart).is_none());
        // Clockwise is fine too: the Newell normal flips with it.
        let mut cw = sq;
        cw.reverse();
        assert!(convex_rectangularity(cw).unwrap() < 1e-9);
        assert!(convex_rectangularity([DVec3::ZERO; 4]).is_none());
    }

    #[test]
    fn sharp_test_agrees_with_the_dihedral_angle_near_and_far_from_the_limit() {
        use rand::{rngs::StdRng, Rng, SeedableRng};
        let mut rng = StdRng::seed_from_u64(11);
        for min_deg in [120.0, 150.0, 170.0, 90.0, 60.0, 180.0] {
            let test = SharpTest::new(min_deg);
            for i in 0..20_000 {
                // Angles spread over the whole range, and (odd cases) within 1e-9° of the limit.
                let theta: f64 = if i % 2 == 0 {
                    rng.gen_range(0.0..180.0)
                } else {
                    180.0 - min_deg + rng.gen_range(-1e-9..1e-9)
                };
                let random = |rng: &mut StdRng| {
                    DVec3::new(
                        rng.gen_range(-1.0..1.0),
                        rng.gen_range(-1.0..1.0),
                        rng.gen_range(-1.0..1.0),
                    )
                };
                let n1 = random(&mut rng) * 10f64.powf(rng.gen_range(-3.0..3.0));
                // Rotating about an axis perpendicular to n1 turns it by exactly theta.
                let axis = n1.cross(random(&mut rng)).try_normalize().unwrap_or(DVec3::Z);
                let n2 = glam::DQuat::from_axis_angle(axis, theta.to_radians())
                    * n1
                    * rng.gen_range(0.5..2.0);
                let want = dihedral_deg(n1, n2).is_none_or(|d| d < min_deg);
                assert_eq!(test.is_sharp(n1, n2), want, "min {min_deg}, theta {theta}");
            }
            assert!(test.is_sharp(DVec3::ZERO, DVec3::X));
        }
    }

    #[test]
    fn dihedral_and_angle() {
        assert!((dihedral_deg(DVec3::Z, DVec3::Z).unwrap() - 180.0).abs() < 1e-12);
        assert!((dihedral_deg(DVec3::Z, DVec3::X).unwrap() - 90.0).abs() < 1e-12);
        assert!(dihedral_deg(DVec3::ZERO, DVec3::X).is_none());
        assert!((angle_deg(DVec3::X, DVec3::Y) - 90.0).abs() < 1e-12);
        assert_eq!(angle_deg(DVec3::ZERO, DVec3::Y), 180.0);
    }
}
