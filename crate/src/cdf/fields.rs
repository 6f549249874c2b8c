//! Field computation (paper section 5.2): CDF and DCDF from subchart coordinates, their unit
//! surface gradients, and the offset vectors of the published feature set.
//!
//! CDF(p) = 1 − max(p_x, p_y) and DCDF(p) = 1 − max(1 − p_x, 1 − p_y) (= min(p_x, p_y)).
//! Gradients are those of the coordinate that attains the max (CDF, negated) or the min
//! (DCDF), tangent to the surface triangle by construction ([`super::coords`]), then normalised
//! (ties pick p_x). Offsets are `target − p` for the [`LayoutPoints`] of the point's subchart, or,
//! when densified, of the densified chart it lies in.

use super::coords::SubchartCoords;
use super::densify::{densify, lattice_cell};
use super::split::{ChartSplit, LayoutPoints};
use glam::DVec3;

/// CDF from subchart coordinates (equation 1).
pub fn cdf(p: [f64; 2]) -> f64 {
    1.0 - p[0].max(p[1])
}

/// DCDF from subchart coordinates (equation 2).
pub fn dcdf(p: [f64; 2]) -> f64 {
    1.0 - (1.0 - p[0]).max(1.0 - p[1])
}

/// The two parametrisation branches of equation 3 recovered from (CDF, DCDF).
pub fn uv_branches(cdf: f64, dcdf: f64) -> [[f64; 2]; 2] {
    [[dcdf, 1.0 - cdf], [1.0 - cdf, dcdf]]
}

/// Every field at one surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointFields {
    /// Subchart coordinates (p_x, p_y) (undensified).
    pub coords: [f64; 2],
    /// CDF (densified if asked).
    pub cdf: f64,
    /// DCDF (densified if asked).
    pub dcdf: f64,
    /// Unit surface gradient of the CDF.
    pub gcdf: DVec3,
    /// Unit surface gradient of the DCDF.
    pub gdcdf: DVec3,
    /// The published offsets, in [`OFFSET_NAMES`] order.
    pub offsets: [DVec3; 7],
}

/// Offset feature names in the order of [`PointFields::offsets`]: `offset` to the own chart
/// corner (the dual-chart centre), `offset1..3` to the next, opposite and previous corner
/// (counter-clockwise), `offsetb` to the midpoint of the side towards the next corner, `offsetc`
/// to the chart centre, `offsetd` to the midpoint of the side from the previous corner.
pub const OFFSET_NAMES: [&str; 7] =
    ["offset", "offset1", "offset2", "offset3", "offsetb", "offsetc", "offsetd"];

/// Index of `offset` (to the dual-chart centre) in [`PointFields::offsets`].
pub const OFFSET_DUAL: usize = 0;
/// Index of `offsetc` (to the chart centre) in [`PointFields::offsets`].
pub const OFFSET_CENTRE: usize = 5;

fn offsets(lp: &LayoutPoints, p: DVec3) -> [DVec3; 7] {
    [
        lp.corners[0] - p,
        lp.corners[1] - p,
        lp.corners[2] - p,
        lp.corners[3] - p,
        lp.mid_next - p,
        lp.centre - p,
        lp.mid_prev - p,
    ]
}

impl ChartSplit {
    /// Subchart coordinates of point `p` on triangle `t` (appendix A.1).
    pub fn coords_on(&self, t: u32, p: DVec3) -> SubchartCoords {
        let tri = &self.triangles[t as usize];
        self.cells[tri.cell as usize].quad.coords(tri.half, p)
    }

    /// All fields at point `p` of triangle `t`; `densify` = N of appendix A.2 (0: none).
    pub fn evaluate(&self, t: u32, p: DVec3, densify_n: u32) -> PointFields {
        let tri = &self.triangles[t as usize];
        let cell = &self.cells[tri.cell as usize];
        let sc = cell.quad.coords(tri.half, p);
        let [px, py] = sc.p;
        // The coordinate attaining max (for the CDF) and min (for the DCDF); ties pick p_x.
        let (imax, imin) = if px >= py { (0, if px > py { 1 } else { 0 }) } else { (1, 0) };
        let c = cdf(sc.p);
        let d = dcdf(sc.p);
        let chart = cell.chart as usize;
        if densify_n == 0 {
            return PointFields {
                coords: sc.p,
                cdf: c,
                dcdf: d,
                gcdf: (-sc.grad[imax]).normalize_or_zero(),
                gdcdf: sc.grad[imin].normalize_or_zero(),
                offsets: offsets(&self.subcharts[chart][cell.corner as usize], p),
            };
        }
        // Appendix A.2 with (u, v) = (1 − CDF, DCDF).
        let ds = densify(1.0 - c, d, sc.grad[imax], sc.grad[imin], densify_n);
        // The densified chart holding p: the 1/N lattice cell of its subchart coordinates.
        let (cx, cy) = (lattice_cell(px, densify_n), lattice_cell(py, densify_n));
        let a = self.metric_of(chart, cell.corner, [cx[0], cy[0]]);
        let b = self.metric_of(chart, cell.corner, [cx[1], cy[1]]);
        let rect = [[a[0].min(b[0]), a[0].max(b[0])], [a[1].min(b[1]), a[1].max(b[1])]];
        let mp = self.metric_of(chart, cell.corner, sc.p);
        let hi = [mp[0] > 0.5 * (rect[0][0] + rect[0][1]), mp[1] > 0.5 * (rect[1][0] + rect[1][1])];
        let k = match hi {
            [false, false] => 0,
            [true, false] => 1,
            [true, true] => 2,
            [false, true] => 3,
        };
        let lp = self.layout_points(chart, rect, k);
        PointFields {
            coords: sc.p,
            cdf: ds.cdf,
            dcdf: ds.dcdf,
            gcdf: ds.gcdf,
            gdcdf: ds.gdcdf,
            offsets: offsets(&lp, p),
        }
    }

    /// CDF and DCDF at every mesh vertex (0 where no chart holds a vertex), densified if asked.
    pub fn vertex_fields(&self, densify_n: u32) -> (Vec<f64>, Vec<f64>) {
        self.vertex_coords
            .iter()
            .map(|pc| match pc {
                None => (0.0, 0.0),
                Some(p) => {
                    let (c, d) = (cdf(*p), dcdf(*p));
                    if densify_n == 0 {
                        (c, d)
                    } else {
                        let ds = densify(1.0 - c, d, DVec3::ZERO, DVec3::ZERO, densify_n);
                        (ds.cdf, ds.dcdf)
                    }
                }
            })
            .unzip()
    }
}
