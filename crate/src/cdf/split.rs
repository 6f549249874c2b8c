//! Chart splitting and the dual complex (paper section 5.1).
//!
//! Under ring-based edge lengths ([`super::ring`]) chart c is the rectangle
//! [0, X_m] × [0, Y_n] of its metric coordinates (X, Y): X at grid column i is the sum of the
//! ring lengths of columns 0..i, Y likewise for rows. The midpoint of every edge loop crossing the
//! chart is at X_m / 2 (resp. Y_n / 2), the same for all loops of the chart, so the two flow
//! lines through the midpoints are straight in (X, Y); they may run inside faces, at fractional
//! grid positions, and are kept that way. They cross at the chart centre and cut the chart into
//! four subcharts, one per chart corner. Every face crossed by a flow line is cut into two or four
//! sub-quads (as CDFGen's subdivided mesh); a sub-quad lies in exactly one subchart and is
//! triangulated along the diagonal pointing at its chart corner (CDFGen's `split_flip`), which
//! is appendix A.1's q00–q11.
//!
//! Subchart coordinates: p_x = |X − X_m/2| / (X_m/2), p_y = |Y − Y_n/2| / (Y_n/2): 0 on the flow
//! lines, 1 on the chart sides, (0, 0) at the chart centre and (1, 1) at the chart corner.
//!
//! Dual complex: the four subcharts around a chart corner form its dual chart, whose centre is the
//! corner. [`LayoutPoints`] holds, per subchart, what the published offsets point at.

use super::coords::{SubQuad, TriangleHalf};
use super::ring::RingLengths;
use super::{CdfError, ChartDesc};
use crate::mesh::bvh::barycentric;
use crate::mesh::{FaceId, HalfEdgeMesh, VertexId};
use glam::DVec3;

/// Metric coordinates of one chart under ring-based edge lengths.
#[derive(Clone, Debug, PartialEq)]
pub struct ChartMetric {
    /// X at grid columns 0..=m.
    pub xs: Vec<f64>,
    /// Y at grid rows 0..=n.
    pub ys: Vec<f64>,
    /// The chart centre (X_m / 2, Y_n / 2).
    pub mid: [f64; 2],
    /// The flow lines at fractional grid positions (column, row).
    pub split_index: [f64; 2],
    /// Breakpoints of the sub-quad columns and rows (grid lines plus the flow line).
    breaks: [Vec<f64>; 2],
    /// Sub-quad ids, row-major over (piece column, piece row).
    cell_index: Vec<u32>,
}

impl ChartMetric {
    /// Subchart coordinates of metric position (X, Y).
    pub fn coords(&self, x: f64, y: f64) -> [f64; 2] {
        [
            ((x - self.mid[0]).abs() / self.mid[0]).min(1.0),
            ((y - self.mid[1]).abs() / self.mid[1]).min(1.0),
        ]
    }
}

/// A sub-quad: the part of one mesh face inside one subchart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubCell {
    /// Chart index.
    pub chart: u32,
    /// The mesh face it is part of.
    pub face: FaceId,
    /// The chart corner (0..4, counter-clockwise from grid (0, 0)) whose subchart holds it.
    pub corner: u8,
    /// Corners in appendix A.1's labelling with their subchart coordinate ranges.
    pub quad: SubQuad,
    /// Whether A.1's x (y) direction runs against metric X (Y): true in the subcharts at the low
    /// side, where p_x grows toward X = 0.
    pub flip: [bool; 2],
    /// Metric extent `[[X0, X1], [Y0, Y1]]`.
    pub metric: [[f64; 2]; 2],
}

/// One triangle of the split surface: half of a [`SubCell`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SplitTriangle {
    /// Index into [`ChartSplit::cells`].
    pub cell: u32,
    /// Which half of the sub-quad.
    pub half: TriangleHalf,
    /// Unit normal, oriented as the mesh faces.
    pub normal: DVec3,
    /// Area.
    pub area: f64,
}

/// What the published offsets of a point in one subchart point at (CDFGen's `offset_abcd_id`
/// and `offset_123_id`): the chart's corners starting at the subchart's own corner and going
/// counter-clockwise, the midpoints of the two sides through the own corner, and the centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayoutPoints {
    /// Own corner (the dual-chart centre), next, opposite and previous corner.
    pub corners: [DVec3; 4],
    /// Midpoint of the side from the own corner to the next corner.
    pub mid_next: DVec3,
    /// Midpoint of the side from the previous corner to the own corner.
    pub mid_prev: DVec3,
    /// The chart centre.
    pub centre: DVec3,
}

/// A dual chart (paper section 5.1): the subcharts around one chart corner, centred there.
#[derive(Clone, Debug, PartialEq)]
pub struct DualChart {
    /// The chart-corner vertex.
    pub vertex: VertexId,
    /// Its position, the dual-chart centre.
    pub centre: DVec3,
    /// The subcharts as (chart, corner index 0..4), in chart order.
    pub subcharts: Vec<(u32, u8)>,
}

/// An axis-aligned rectangle of chart metric coordinates `[[X0, X1], [Y0, Y1]]`: a chart, or one
/// chart of a densified field.
pub type MetricRect = [[f64; 2]; 2];

/// The split of every chart into subcharts, with the triangulated split surface.
#[derive(Clone, Debug)]
pub struct ChartSplit {
    /// The chart descriptions.
    pub charts: Vec<ChartDesc>,
    /// Per chart, its metric.
    pub metrics: Vec<ChartMetric>,
    /// All sub-quads; those of a face are contiguous.
    pub cells: Vec<SubCell>,
    /// Two per sub-quad: `2c` is the lower half of cell c, `2c + 1` the upper.
    pub triangles: Vec<SplitTriangle>,
    /// Per mesh face, `(first cell, number of cells)`.
    pub face_cells: Vec<(u32, u32)>,
    /// Per mesh face, its chart.
    pub face_chart: Vec<u32>,
    /// Per chart and chart corner, the layout points of that corner's subchart.
    pub subcharts: Vec<[LayoutPoints; 4]>,
    /// Per mesh vertex, its subchart coordinates (`None` if no chart holds it).
    pub vertex_coords: Vec<Option<[f64; 2]>>,
}

/// Grid lines plus the flow line, with the grid column of each piece between breakpoints.
fn pieces(xs: &[f64], mid: f64) -> (Vec<f64>, Vec<usize>) {
    let tol = 1e-12 * xs[xs.len() - 1];
    let mut breaks = vec![xs[0]];
    let mut col = Vec::new();
    for i in 0..xs.len() - 1 {
        let (a, b) = (xs[i], xs[i + 1]);
        if a + tol < mid && mid < b - tol {
            breaks.push(mid);
            col.push(i);
        }
        // A flow line within rounding of a grid line snaps onto it.
        breaks.push(if (b - mid).abs() <= tol { mid } else { b });
        col.push(i);
    }
    (breaks, col)
}

fn corner_of(hi: [bool; 2]) -> u8 {
    match hi {
        [false, false] => 0,
        [true, false] => 1,
        [true, true] => 2,
        [false, true] => 3,
    }
}

impl ChartSplit {
    /// Splits every chart of a pure-quad mesh. `positions` are the mesh's vertex positions.
    pub fn new(
        mesh: &HalfEdgeMesh,
        positions: &[DVec3],
        charts: Vec<ChartDesc>,
    ) -> Result<Self, CdfError> {
        let rings = RingLengths::compute(mesh, positions);
        let nf = mesh.num_faces();
        let mut s = ChartSplit {
            charts: Vec::new(),
            metrics: Vec::with_capacity(charts.len()),
            cells: Vec::new(),
            triangles: Vec::new(),
            face_cells: vec![(0, 0); nf],
            face_chart: vec![u32::MAX; nf],
            subcharts: Vec::with_capacity(charts.len()),
            vertex_coords: vec![None; mesh.num_vertices()],
        };
        for (c, chart) in charts.iter().enumerate() {
            s.split_chart(mesh, positions, &rings, c, chart)?;
        }
        if let Some(f) = s.face_chart.iter().position(|&c| c == u32::MAX) {
            return Err(CdfError::BadChart {
                chart: charts.len(),
                reason: format!("face {f} is in no chart"),
            });
        }
        s.charts = charts;
        for c in 0..s.charts.len() {
            let [m, n] = [s.metrics[c].xs.len() - 1, s.metrics[c].ys.len() - 1];
            let rect = [[0.0, s.metrics[c].xs[m]], [0.0, s.metrics[c].ys[n]]];
            let pts = [0, 1, 2, 3].map(|k| s.layout_points(c, rect, k));
            s.subcharts.push(pts);
        }
        Ok(s)
    }

    fn split_chart(
        &mut self,
        mesh: &HalfEdgeMesh,
        positions: &[DVec3],
        rings: &RingLengths,
        c: usize,
        chart: &ChartDesc,
    ) -> Result<(), CdfError> {
        let [m, n] = chart.size;
        let mut xs = vec![0.0; m + 1];
        for i in 0..m {
            xs[i + 1] = xs[i] + rings.length(mesh.edge(chart.bottoms[i]));
        }
        let mut ys = vec![0.0; n + 1];
        for j in 0..n {
            // The left side of face (0, j) runs from (0, j+1) to (0, j).
            ys[j + 1] = ys[j] + rings.length(mesh.edge(mesh.prev(chart.bottoms[j * m])));
        }
        let ok = |v: &[f64]| v.windows(2).all(|w| w[1] > w[0]) && v.iter().all(|x| x.is_finite());
        if !ok(&xs) || !ok(&ys) {
            return Err(CdfError::ZeroLengthRing { chart: c });
        }
        let mid = [xs[m] * 0.5, ys[n] * 0.5];
        let (bx, colx) = pieces(&xs, mid[0]);
        let (by, rowy) = pieces(&ys, mid[1]);
        let split_index = [fractional_index(&xs, mid[0]), fractional_index(&ys, mid[1])];
        let (npx, npy) = (colx.len(), rowy.len());
        let mut cell_index = vec![u32::MAX; npx * npy];
        let pos = |i: usize, j: usize| positions[chart.vertex(i, j).idx()];
        // Cells face by face so a face's cells are contiguous.
        for j in 0..n {
            for i in 0..m {
                let f = chart.face(i, j);
                if self.face_chart[f.idx()] != u32::MAX {
                    return Err(CdfError::BadChart {
                        chart: c,
                        reason: format!("face {} is in two charts", f.0),
                    });
                }
                self.face_chart[f.idx()] = c as u32;
                let first = self.cells.len() as u32;
                let corners = [pos(i, j), pos(i + 1, j), pos(i + 1, j + 1), pos(i, j + 1)];
                let bilinear = |u: f64, v: f64| {
                    let bottom = corners[0].lerp(corners[1], u);
                    let top = corners[3].lerp(corners[2], u);
                    bottom.lerp(top, v)
                };
                for py in (0..npy).filter(|&p| rowy[p] == j) {
                    for px in (0..npx).filter(|&p| colx[p] == i) {
                        let (x0, x1, y0, y1) = (bx[px], bx[px + 1], by[py], by[py + 1]);
                        let u =
                            [x0, x1].map(|x| ((x - xs[i]) / (xs[i + 1] - xs[i])).clamp(0.0, 1.0));
                        let v =
                            [y0, y1].map(|y| ((y - ys[j]) / (ys[j + 1] - ys[j])).clamp(0.0, 1.0));
                        let hi = [0.5 * (x0 + x1) > mid[0], 0.5 * (y0 + y1) > mid[1]];
                        let flip = [!hi[0], !hi[1]];
                        let g = |xhi: bool, yhi: bool| bilinear(u[xhi as usize], v[yhi as usize]);
                        let q = [
                            g(flip[0], flip[1]),
                            g(!flip[0], flip[1]),
                            g(!flip[0], !flip[1]),
                            g(flip[0], !flip[1]),
                        ];
                        let pxf = |x: f64| ((x - mid[0]).abs() / mid[0]).min(1.0);
                        let pyf = |y: f64| ((y - mid[1]).abs() / mid[1]).min(1.0);
                        let a = if flip[0] { [pxf(x1), pxf(x0)] } else { [pxf(x0), pxf(x1)] };
                        let b = if flip[1] { [pyf(y1), pyf(y0)] } else { [pyf(y0), pyf(y1)] };
                        let quad = SubQuad { q, a, b };
                        let id = self.cells.len() as u32;
                        cell_index[py * npx + px] = id;
                        self.cells.push(SubCell {
                            chart: c as u32,
                            face: f,
                            corner: corner_of(hi),
                            quad,
                            flip,
                            metric: [[x0, x1], [y0, y1]],
                        });
                        // A mirrored A.1 frame (one axis flipped) reverses the triangles' winding.
                        let sign = if flip[0] == flip[1] { 1.0 } else { -1.0 };
                        for half in [TriangleHalf::Lower, TriangleHalf::Upper] {
                            let [t0, t1, t2] = quad.triangle(half);
                            let cr = (t1 - t0).cross(t2 - t0) * sign;
                            self.triangles.push(SplitTriangle {
                                cell: id,
                                half,
                                normal: cr.normalize_or_zero(),
                                area: 0.5 * cr.length(),
                            });
                        }
                    }
                }
                self.face_cells[f.idx()] = (first, self.cells.len() as u32 - first);
            }
        }
        let metric = ChartMetric { xs, ys, mid, split_index, breaks: [bx, by], cell_index };
        for j in 0..=n {
            for i in 0..=m {
                let v = chart.vertex(i, j);
                if self.vertex_coords[v.idx()].is_none() {
                    self.vertex_coords[v.idx()] = Some(metric.coords(metric.xs[i], metric.ys[j]));
                }
            }
        }
        self.metrics.push(metric);
        Ok(())
    }

    /// The point of chart `c`'s split surface at metric position (X, Y) (clamped to the chart):
    /// the inverse of the subchart coordinates, through appendix A.1's affine triangles.
    pub fn point_at(&self, c: usize, x: f64, y: f64) -> DVec3 {
        let (cell, tx, ty) = self.cell_at(c, x, y);
        self.cells[cell as usize].quad.point_at(tx, ty)
    }

    /// The split triangle holding metric position (X, Y) of chart `c`.
    pub fn triangle_at(&self, c: usize, x: f64, y: f64) -> u32 {
        let (cell, tx, ty) = self.cell_at(c, x, y);
        2 * cell + (SubQuad::half_at(tx, ty) == TriangleHalf::Upper) as u32
    }

    /// The sub-quad at metric position (X, Y) and A.1's fractions (t_x, t_y) there.
    fn cell_at(&self, c: usize, x: f64, y: f64) -> (u32, f64, f64) {
        let m = &self.metrics[c];
        let piece =
            |b: &[f64], x: f64| b.partition_point(|&v| v <= x).saturating_sub(1).min(b.len() - 2);
        let (px, py) = (piece(&m.breaks[0], x), piece(&m.breaks[1], y));
        let npx = m.breaks[0].len() - 1;
        let id = m.cell_index[py * npx + px];
        let cell = &self.cells[id as usize];
        let [[x0, x1], [y0, y1]] = cell.metric;
        let mut tx = ((x - x0) / (x1 - x0)).clamp(0.0, 1.0);
        let mut ty = ((y - y0) / (y1 - y0)).clamp(0.0, 1.0);
        if cell.flip[0] {
            tx = 1.0 - tx;
        }
        if cell.flip[1] {
            ty = 1.0 - ty;
        }
        (id, tx, ty)
    }

    /// Layout points of the sub-rectangle of `rect` at corner `k` (0..4 counter-clockwise from
    /// (X0, Y0)): corners from k on, midpoints of the sides through corner k, centre.
    pub fn layout_points(&self, c: usize, rect: MetricRect, k: usize) -> LayoutPoints {
        let [[x0, x1], [y0, y1]] = rect;
        let cm = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
        let at = |(x, y): (f64, f64)| self.point_at(c, x, y);
        let mid = |a: (f64, f64), b: (f64, f64)| ((a.0 + b.0) * 0.5, (a.1 + b.1) * 0.5);
        LayoutPoints {
            corners: [0, 1, 2, 3].map(|d| at(cm[(k + d) % 4])),
            mid_next: at(mid(cm[k], cm[(k + 1) % 4])),
            mid_prev: at(mid(cm[(k + 3) % 4], cm[k])),
            centre: at(((x0 + x1) * 0.5, (y0 + y1) * 0.5)),
        }
    }

    /// Metric position of a point with subchart coordinates `p` in the subchart of corner `k`.
    pub fn metric_of(&self, c: usize, k: u8, p: [f64; 2]) -> [f64; 2] {
        let m = &self.metrics[c];
        let hi = [k == 1 || k == 2, k == 2 || k == 3];
        let sx = if hi[0] { 1.0 } else { -1.0 };
        let sy = if hi[1] { 1.0 } else { -1.0 };
        [m.mid[0] + sx * p[0] * m.mid[0], m.mid[1] + sy * p[1] * m.mid[1]]
    }

    /// The dual complex: one dual chart per chart-corner vertex, ordered by vertex id.
    pub fn dual_charts(&self) -> Vec<DualChart> {
        let mut by_vertex: std::collections::BTreeMap<VertexId, DualChart> = Default::default();
        for (c, chart) in self.charts.iter().enumerate() {
            for (k, v) in chart.corners().into_iter().enumerate() {
                let centre = self.subcharts[c][k].corners[0];
                by_vertex
                    .entry(v)
                    .or_insert_with(|| DualChart { vertex: v, centre, subcharts: Vec::new() })
                    .subcharts
                    .push((c as u32, k as u8));
            }
        }
        by_vertex.into_values().collect()
    }

    /// Chart centres (the point at subchart coordinates (0, 0) of every chart).
    pub fn chart_centres(&self) -> Vec<DVec3> {
        self.subcharts.iter().map(|s| s[0].centre).collect()
    }

    /// Corners of split triangle `t` ([`Self::triangles`]).
    pub fn triangle_corners(&self, t: u32) -> [DVec3; 3] {
        let tri = &self.triangles[t as usize];
        self.cells[tri.cell as usize].quad.triangle(tri.half)
    }

    /// Total area of the split surface.
    pub fn area(&self) -> f64 {
        self.triangles.iter().map(|t| t.area).sum()
    }

    /// The triangle of face `f` that holds `p` (the one whose barycentric coordinates of the
    /// projected point are least negative), so any point of a quad can be evaluated.
    pub fn locate(&self, f: FaceId, p: DVec3) -> Option<u32> {
        let (first, count) = *self.face_cells.get(f.idx())?;
        let mut best: Option<(f64, u32)> = None;
        for t in 2 * first..2 * (first + count) {
            let [a, b, c] = self.triangle_corners(t);
            let w = barycentric(a, b, c, p);
            let score = w[0].min(w[1]).min(w[2]);
            if best.is_none_or(|(s, _)| score > s) {
                best = Some((score, t));
            }
        }
        best.map(|(_, t)| t)
    }
}

impl ChartSplit {
    /// The triangle of the whole split surface nearest to holding `p` (brute force; for tests
    /// and tools on small meshes).
    pub fn locate_point(&self, p: DVec3) -> Option<u32> {
        let mut best: Option<(f64, u32)> = None;
        for (t, tri) in self.triangles.iter().enumerate() {
            let [a, b, c] = self.triangle_corners(t as u32);
            let w = barycentric(a, b, c, p);
            let off_plane = (p - a).dot(tri.normal).abs();
            let score = w[0].min(w[1]).min(w[2]).min(0.0) - off_plane;
            if best.is_none_or(|(s, _)| score > s) {
                best = Some((score, t as u32));
            }
        }
        best.map(|(_, t)| t)
    }
}

fn fractional_index(xs: &[f64], x: f64) -> f64 {
    let i = xs.partition_point(|&v| v <= x).saturating_sub(1).min(xs.len() - 2);
    i as f64 + (x - xs[i]) / (xs[i + 1] - xs[i])
}
