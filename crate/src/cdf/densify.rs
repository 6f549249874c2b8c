//! CDF/DCDF densification (appendix A.2). With (u, v) = (1 − CDF, DCDF) (equation 3's second
//! branch; the formulas are symmetric in u and v, so either branch gives the same values):
//!
//! CDF*  = 1 − 2N · max(|u − (⌊Nu⌋ + 0.5)/N|, |v − (⌊Nv⌋ + 0.5)/N|)
//! DCDF* = 1 − 2 · max(|Nu − ⌊Nu + 0.5⌋|, |Nv − ⌊Nv + 0.5⌋|)
//!
//! Each subchart becomes an N × N grid of charts, so a chart (four subcharts) becomes (2N)²
//! charts: ×4 for N = 1 and ×16 for N = 2, the appendix's 4^N; for N ≥ 3 the formula gives 4N²
//! (36 at N = 3), not 4^N. N = 0 here means no densification (the plain fields). Gradients
//! follow by the chain rule from the surface gradients of u and v.

use glam::DVec3;

/// The largest accepted densification factor.
pub const MAX_DENSIFY: u32 = 64;

/// Densified values and (unit) gradients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Densified {
    /// CDF*.
    pub cdf: f64,
    /// DCDF*.
    pub dcdf: f64,
    /// Unit surface gradient of CDF*.
    pub gcdf: DVec3,
    /// Unit surface gradient of DCDF*.
    pub gdcdf: DVec3,
}

/// Appendix A.2 at (u, v) with surface gradients `gu`, `gv`, for factor `n` ≥ 1.
pub fn densify(u: f64, v: f64, gu: DVec3, gv: DVec3, n: u32) -> Densified {
    let nf = n as f64;
    // CDF*: distance to the centre of the 1/N cell, scaled so a cell spans [0, 1].
    let du = u - ((nf * u).floor() + 0.5) / nf;
    let dv = v - ((nf * v).floor() + 0.5) / nf;
    let (cdf, gcdf) = if du.abs() >= dv.abs() {
        (1.0 - 2.0 * nf * du.abs(), gu * (-2.0 * nf * du.signum()))
    } else {
        (1.0 - 2.0 * nf * dv.abs(), gv * (-2.0 * nf * dv.signum()))
    };
    // DCDF*: distance to the nearest cell corner (multiples of 1/N).
    let eu = nf * u - (nf * u + 0.5).floor();
    let ev = nf * v - (nf * v + 0.5).floor();
    let (dcdf, gdcdf) = if eu.abs() >= ev.abs() {
        (1.0 - 2.0 * eu.abs(), gu * (-2.0 * nf * eu.signum()))
    } else {
        (1.0 - 2.0 * ev.abs(), gv * (-2.0 * nf * ev.signum()))
    };
    Densified {
        cdf: cdf.clamp(0.0, 1.0),
        dcdf: dcdf.clamp(0.0, 1.0),
        gcdf: gcdf.normalize_or_zero(),
        gdcdf: gdcdf.normalize_or_zero(),
    }
}

/// The 1/N lattice cell `[k/N, (k+1)/N]` of a subchart coordinate (the densified chart it is in).
pub fn lattice_cell(p: f64, n: u32) -> [f64; 2] {
    let nf = n as f64;
    let k = (p * nf).floor().clamp(0.0, nf - 1.0);
    [k / nf, (k + 1.0) / nf]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn n1_maps_subchart_centres_to_one_and_old_centres_to_dual_maxima() {
        let g = DVec3::X;
        // (u, v) = (0.5, 0.5): the centre of the subchart, a new chart centre.
        let d = densify(0.5, 0.5, g, g, 1);
        assert!((d.cdf - 1.0).abs() < 1e-12 && d.dcdf.abs() < 1e-12);
        // The old chart centre (0, 0), old corners (1, 1) and side midpoints (1, 0): dual centres.
        for (u, v) in [(0.0, 0.0), (1.0, 1.0), (1.0, 0.0)] {
            let d = densify(u, v, g, g, 1);
            assert!(d.cdf.abs() < 1e-12 && (d.dcdf - 1.0).abs() < 1e-12, "{u} {v}: {d:?}");
        }
    }

    #[test]
    fn symmetric_in_u_and_v() {
        for n in 1..4 {
            for &(u, v) in &[(0.13, 0.71), (0.9, 0.2), (0.45, 0.05)] {
                let a = densify(u, v, DVec3::X, DVec3::Y, n);
                let b = densify(v, u, DVec3::Y, DVec3::X, n);
                assert!((a.cdf - b.cdf).abs() < 1e-12 && (a.dcdf - b.dcdf).abs() < 1e-12);
            }
        }
    }
}
