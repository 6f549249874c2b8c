//! The base complex of a quad mesh (paper section 4.1): charts bounded by separatrices and
//! boundaries. The CDF stage (paper section 5) reads each chart as an m × n grid with four
//! sides; the metrics (section 8) count the charts.
//!
//! Two modes build the same type. [`ComplexMode::Evaluation`] is QuadQuality's NumOfComplex:
//! faces flood-filled across edges that are not separatrices, so N_c compares with Table 1; a
//! torus or a cylinder band without singularities stays one chart that is not a grid.
//! [`ComplexMode::Layout`] is what the CDF stage trains on: separatrices, plus edge loops whose
//! every edge is sharp (dihedral below 130°, section 8 data preparation), plus the fewest extra
//! edge loops that make every chart a disk with four sides.
//!
//! Why a few extra loops always suffice: inside a chart every vertex is regular and the chart
//! boundary only bends (by 90°) at corners where a single face meets it, so by Gauss–Bonnet a
//! chart is either a disk with exactly four corners (an m × n grid) or has Euler characteristic
//! 0 and no corners: a cornerless annulus (one transverse loop makes it a disk) or a torus (one
//! closed loop makes it an annulus).

use super::loops::LoopSet;
use crate::mesh::{polygon_vector_area, FaceId, HalfEdgeMesh, HalfedgeId, VertexId};
use glam::DVec3;

/// Dihedral angle (degrees, 180 = flat) below which an edge counts as sharp; the paper's value.
pub const SHARP_DIHEDRAL_DEG: f64 = 130.0;

/// How the charts of a [`BaseComplex`] are cut.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum ComplexMode {
    /// QuadQuality's NumOfComplex: separatrices and boundaries only.
    Evaluation,
    /// Separatrices, sharp-feature loops and extra loops until every chart is a 4-sided disk.
    Layout,
}

/// Why an edge separates charts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum CutKind {
    /// Not a chart boundary.
    None,
    /// A mesh boundary edge (not on a separatrix).
    Boundary,
    /// On a separatrix.
    Separatrix,
    /// On an edge loop whose every edge is sharp (layout mode).
    Feature,
    /// On an extra edge loop inserted to make charts 4-sided disks (layout mode).
    Extra,
}

/// One chart of a base complex, borrowed from it ([`BaseComplex::charts`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chart<'a> {
    /// The chart's faces, in ascending id order.
    pub faces: &'a [FaceId],
    /// Layout mode: the grid structure of the chart, a disk with four sides (always, unless
    /// the input defeats the construction). Evaluation mode builds none: it counts charts.
    pub grid: Option<&'a ChartGrid>,
}

/// A chart that is an m × n grid of quads with four sides.
#[derive(Clone, Debug, PartialEq)]
pub struct ChartGrid {
    /// The four corners, counter-clockwise (chart on the left of the sides).
    pub corners: [VertexId; 4],
    /// The four sides one after another, m + n + m + n half-edges inside the chart (one
    /// allocation rather than four: most charts of a split triangle mesh are single quads);
    /// [`ChartGrid::side`] cuts it up.
    boundary: Vec<HalfedgeId>,
    /// `[m, n]`: faces along sides 0 and 2, and along sides 1 and 3.
    pub size: [usize; 2],
    /// Faces row-major: `cells[j * m + i]` is column i (along side 0) of row j (row 0 on side 0).
    pub cells: Vec<FaceId>,
    /// Per cell, its half-edge parallel to side 0 on the side-0 side (same direction).
    pub cell_bottoms: Vec<HalfedgeId>,
}

impl ChartGrid {
    /// Side `i`: runs from `corners[i]` to `corners[(i + 1) % 4]`.
    pub fn side(&self, i: usize) -> &[HalfedgeId] {
        let [m, n] = self.size;
        let start = [0, m, m + n, 2 * m + n][i];
        &self.boundary[start..start + self.size[i % 2]]
    }

    /// The face at column `i`, row `j`.
    pub fn cell(&self, i: usize, j: usize) -> FaceId {
        self.cells[j * self.size[0] + i]
    }
}

/// The base complex of one connected pure-quad mesh.
#[derive(Clone, Debug)]
pub struct BaseComplex {
    /// How the charts were cut.
    pub mode: ComplexMode,
    /// Per face, its chart index.
    pub face_chart: Vec<u32>,
    /// Per edge, why it is a chart boundary ([`CutKind::None`] inside a chart).
    pub edge_cut: Vec<CutKind>,
    /// The faces of every chart, chart after chart, each chart's in ascending id order: chart
    /// `c` is `chart_faces[chart_start[c]..chart_start[c + 1]]`, the faces with
    /// `face_chart == c`. Flat rather than a list per chart: a triangle mesh split into quads
    /// has about one chart per quad, and a list each was a fifth of its metrics' memory.
    chart_faces: Vec<FaceId>,
    /// Where each chart's faces start in `chart_faces`, plus the end: one more than charts.
    chart_start: Vec<u32>,
    /// Layout mode: per chart, its grid when it is a 4-sided disk; evaluation mode: empty.
    grids: Vec<Option<ChartGrid>>,
}

impl BaseComplex {
    /// QuadQuality's base complex: flood fill across edges that are not separatrices.
    pub fn evaluation(mesh: &HalfEdgeMesh, loops: &LoopSet) -> Self {
        let edge_cut = initial_cuts(mesh, loops);
        Self::from_cuts(mesh, ComplexMode::Evaluation, edge_cut)
    }

    /// The layout base complex with the paper's sharp-feature threshold.
    pub fn layout(mesh: &HalfEdgeMesh, positions: &[DVec3], loops: &LoopSet) -> Self {
        Self::layout_with_sharp_angle(mesh, positions, loops, SHARP_DIHEDRAL_DEG)
    }

    /// The layout base complex: separatrices, edge loops sharp everywhere (dihedral below
    /// `sharp_dihedral_deg`) and extra loops until every chart is a 4-sided disk.
    pub fn layout_with_sharp_angle(
        mesh: &HalfEdgeMesh,
        positions: &[DVec3],
        loops: &LoopSet,
        sharp_dihedral_deg: f64,
    ) -> Self {
        let mut edge_cut = initial_cuts(mesh, loops);
        for l in loops.edge_loops.iter().filter(|l| !l.separatrix) {
            if is_sharp_loop(mesh, positions, &l.halfedges, sharp_dihedral_deg) {
                for &h in &l.halfedges {
                    edge_cut[mesh.edge(h).idx()] = CutKind::Feature;
                }
            }
        }
        insert_extra_loops(mesh, loops, &mut edge_cut);
        Self::from_cuts(mesh, ComplexMode::Layout, edge_cut)
    }

    /// Charts from a given per-edge cut (one entry per edge); boundary edges are always cut.
    pub fn from_cuts(mesh: &HalfEdgeMesh, mode: ComplexMode, mut edge_cut: Vec<CutKind>) -> Self {
        for e in mesh.edges() {
            if edge_cut[e.idx()] == CutKind::None && mesh.is_boundary_edge(e) {
                edge_cut[e.idx()] = CutKind::Boundary;
            }
        }
        let cut: Vec<bool> = edge_cut.iter().map(|&k| k != CutKind::None).collect();
        let (face_chart, n) = flood_fill(mesh, &cut);
        let (chart_faces, chart_start) = faces_by_chart(&face_chart, n);
        let mut complex =
            Self { mode, face_chart, edge_cut, chart_faces, chart_start, grids: Vec::new() };
        if mode == ComplexMode::Layout {
            let mut seen = vec![false; mesh.num_halfedges()];
            complex.grids = (0..n)
                .map(|c| {
                    let faces = complex.chart(c).faces;
                    chart_grid(mesh, &cut, &complex.face_chart, c as u32, faces, &mut seen)
                })
                .collect();
        }
        complex
    }

    /// Number of charts (N_c).
    pub fn num_charts(&self) -> usize {
        self.chart_start.len() - 1
    }

    /// Chart `c`: its faces and, in layout mode, its grid.
    pub fn chart(&self, c: usize) -> Chart<'_> {
        let range = self.chart_start[c] as usize..self.chart_start[c + 1] as usize;
        Chart { faces: &self.chart_faces[range], grid: self.grids.get(c).and_then(Option::as_ref) }
    }

    /// The charts in index order.
    pub fn charts(&self) -> impl ExactSizeIterator<Item = Chart<'_>> + '_ {
        (0..self.num_charts()).map(|c| self.chart(c))
    }

    /// True when every chart is a 4-sided grid (layout mode; evaluation mode builds no grids).
    pub fn is_quad_layout(&self) -> bool {
        self.charts().all(|c| c.grid.is_some())
    }
}

/// The faces grouped by chart (a counting sort, so each chart's stay in ascending order) and
/// where each chart's group starts, with the end appended.
fn faces_by_chart(face_chart: &[u32], n: usize) -> (Vec<FaceId>, Vec<u32>) {
    let mut start = vec![0u32; n + 1];
    for &c in face_chart {
        start[c as usize + 1] += 1;
    }
    for c in 0..n {
        start[c + 1] += start[c];
    }
    let mut next = start.clone();
    let mut faces = vec![FaceId(0); face_chart.len()];
    for (f, &c) in face_chart.iter().enumerate() {
        faces[next[c as usize] as usize] = FaceId(f as u32);
        next[c as usize] += 1;
    }
    (faces, start)
}

fn initial_cuts(mesh: &HalfEdgeMesh, loops: &LoopSet) -> Vec<CutKind> {
    mesh.edges()
        .map(|e| {
            if loops.separatrix_edge[e.idx()] {
                CutKind::Separatrix
            } else if mesh.is_boundary_edge(e) {
                CutKind::Boundary
            } else {
                CutKind::None
            }
        })
        .collect()
}

/// True when every edge of the loop is interior with a dihedral angle below the threshold.
fn is_sharp_loop(
    mesh: &HalfEdgeMesh,
    positions: &[DVec3],
    halfedges: &[HalfedgeId],
    sharp_deg: f64,
) -> bool {
    let normal = |f: FaceId| {
        let verts: Vec<u32> = mesh.face_vertices(f).map(|v| v.0).collect();
        polygon_vector_area(positions, &verts).normalize_or_zero()
    };
    // Dihedral = 180° − angle between normals; below the threshold ⇔ normals further apart.
    let max_cos = (std::f64::consts::PI - sharp_deg.to_radians()).cos();
    !halfedges.is_empty()
        && halfedges.iter().all(|&h| {
            let (Some(a), Some(b)) = (mesh.face(h), mesh.face(mesh.twin(h))) else { return false };
            normal(a).dot(normal(b)) < max_cos
        })
}

fn flood_fill(mesh: &HalfEdgeMesh, cut: &[bool]) -> (Vec<u32>, usize) {
    let mut chart = vec![u32::MAX; mesh.num_faces()];
    let mut n = 0u32;
    let mut stack = Vec::new();
    for f in mesh.faces() {
        if chart[f.idx()] != u32::MAX {
            continue;
        }
        chart[f.idx()] = n;
        stack.push(f);
        while let Some(g) = stack.pop() {
            for h in mesh.face_halfedges(g) {
                if cut[mesh.edge(h).idx()] {
                    continue;
                }
                if let Some(nb) = mesh.face(mesh.twin(h)) {
                    if chart[nb.idx()] == u32::MAX {
                        chart[nb.idx()] = n;
                        stack.push(nb);
                    }
                }
            }
        }
        n += 1;
    }
    (chart, n as usize)
}

/// From boundary half-edge `h` of a chart (chart on its left), the next one around the chart
/// boundary and the number of chart faces in the wedge at their shared vertex.
fn next_boundary(mesh: &HalfEdgeMesh, cut: &[bool], h: HalfedgeId) -> Option<(HalfedgeId, usize)> {
    let mut c = mesh.next(h);
    let mut wedge = 1;
    let limit = mesh.valence(mesh.head(h)) + 1;
    while !cut[mesh.edge(c).idx()] {
        // Uncut edges have faces on both sides, in the same chart.
        c = mesh.next(mesh.twin(c));
        wedge += 1;
        if wedge > limit {
            return None;
        }
    }
    Some((c, wedge))
}

/// The boundary of one chart: its boundary loops, each as (half-edge, wedge at its head).
fn chart_boundary_loops(
    mesh: &HalfEdgeMesh,
    cut: &[bool],
    faces: &[FaceId],
    seen: &mut [bool],
) -> Option<Vec<Vec<(HalfedgeId, usize)>>> {
    let mut loops = Vec::new();
    let mut touched = Vec::new();
    let mut ok = true;
    'outer: for &f in faces {
        for h in mesh.face_halfedges(f) {
            if !cut[mesh.edge(h).idx()] || seen[h.idx()] {
                continue;
            }
            let mut lp = Vec::new();
            let mut c = h;
            loop {
                seen[c.idx()] = true;
                touched.push(c);
                let Some((n, wedge)) = next_boundary(mesh, cut, c) else {
                    ok = false;
                    break 'outer;
                };
                lp.push((c, wedge));
                if n == h {
                    break;
                }
                if seen[n.idx()] {
                    ok = false;
                    break 'outer;
                }
                c = n;
            }
            loops.push(lp);
        }
    }
    for h in touched {
        seen[h.idx()] = false;
    }
    ok.then_some(loops)
}

/// The grid of a chart when it is a disk with four corners; `seen` is scratch (all false).
fn chart_grid(
    mesh: &HalfEdgeMesh,
    cut: &[bool],
    face_chart: &[u32],
    chart: u32,
    faces: &[FaceId],
    seen: &mut [bool],
) -> Option<ChartGrid> {
    let loops = chart_boundary_loops(mesh, cut, faces, seen)?;
    let [lp] = loops.as_slice() else { return None };
    if lp.iter().any(|&(_, w)| w > 2) || lp.iter().filter(|&&(_, w)| w == 1).count() != 4 {
        return None;
    }
    // Rotate so the loop starts at the corner with the smallest vertex id.
    let corner_positions: Vec<usize> = (0..lp.len()).filter(|&i| lp[i].1 == 1).collect();
    let start =
        corner_positions.iter().map(|&i| (i + 1) % lp.len()).min_by_key(|&i| mesh.tail(lp[i].0))?;
    let ordered: Vec<(HalfedgeId, usize)> =
        lp[start..].iter().chain(&lp[..start]).copied().collect();
    let mut sides: [Vec<HalfedgeId>; 4] = Default::default();
    let mut corners = [VertexId(0); 4];
    let mut s = 0;
    corners[0] = mesh.tail(ordered[0].0);
    for &(h, w) in &ordered {
        sides[s].push(h);
        if w == 1 && s < 3 {
            s += 1;
            corners[s] = mesh.head(h);
        }
    }
    let (m, n) = (sides[0].len(), sides[1].len());
    if sides[2].len() != m || sides[3].len() != n || m * n != faces.len() {
        return None;
    }
    let mut cells = Vec::with_capacity(m * n);
    let mut cell_bottoms = Vec::with_capacity(m * n);
    let mut row: Vec<HalfedgeId> = sides[0].clone();
    for j in 0..n {
        for &b in &row {
            let f = mesh.face(b)?;
            if face_chart[f.idx()] != chart || mesh.face_degree(f) != 4 {
                return None;
            }
            cells.push(f);
            cell_bottoms.push(b);
        }
        if j + 1 < n {
            for b in row.iter_mut() {
                let top = mesh.next(mesh.next(*b));
                if cut[mesh.edge(top).idx()] {
                    return None;
                }
                *b = mesh.twin(top);
            }
        }
    }
    // Every chart face exactly once: the walk is a bijection onto the chart.
    let mut sorted = cells.clone();
    sorted.sort_unstable();
    sorted.dedup();
    if sorted.len() != faces.len() {
        return None;
    }
    let boundary = sides.concat();
    Some(ChartGrid { corners, boundary, size: [m, n], cells, cell_bottoms })
}

/// Per chart: number of boundary loops and Euler characteristic of the chart cut open.
fn chart_topology(
    mesh: &HalfEdgeMesh,
    cut: &[bool],
    face_chart: &[u32],
    n: usize,
) -> Vec<(usize, i64)> {
    // χ = V − E + F of the chart cut open. Each boundary half-edge brings one edge copy and one
    // vertex copy (its head), which cancel; what is left are faces, uncut edges (counted at
    // their even half-edge) and vertices touching no cut.
    let mut chi = vec![0i64; n];
    for f in mesh.faces() {
        let c = face_chart[f.idx()] as usize;
        chi[c] += 1;
        for h in mesh.face_halfedges(f) {
            if !cut[mesh.edge(h).idx()] && h.0 & 1 == 0 {
                chi[c] -= 1;
            }
        }
    }
    for v in mesh.vertices() {
        let Some(_) = mesh.vertex_halfedge(v) else { continue };
        if mesh.outgoing(v).all(|h| !cut[mesh.edge(h).idx()]) {
            if let Some(f) = mesh.vertex_faces(v).next() {
                chi[face_chart[f.idx()] as usize] += 1;
            }
        }
    }
    // Boundary loops are counted by walking them.
    let mut loops = vec![0usize; n];
    let mut seen = vec![false; mesh.num_halfedges()];
    for h in mesh.halfedges() {
        let Some(f) = mesh.face(h) else { continue };
        if !cut[mesh.edge(h).idx()] || seen[h.idx()] {
            continue;
        }
        loops[face_chart[f.idx()] as usize] += 1;
        let mut c = h;
        while !seen[c.idx()] {
            seen[c.idx()] = true;
            match next_boundary(mesh, cut, c) {
                Some((next, _)) => c = next,
                None => break,
            }
        }
    }
    (0..n).map(|c| (loops[c], chi[c])).collect()
}

/// First Betti number of a chart: how many cuts it needs to become a disk.
fn cuts_needed(boundary_loops: usize, chi: i64) -> i64 {
    if boundary_loops == 0 {
        2 - chi
    } else {
        1 - chi
    }
}

/// Charts of a cut and how many more cuts each needs to become a disk.
struct CutState {
    cut: Vec<bool>,
    face_chart: Vec<u32>,
    topology: Vec<(usize, i64)>,
    need: Vec<i64>,
    total: i64,
}

impl CutState {
    fn new(mesh: &HalfEdgeMesh, edge_cut: &[CutKind]) -> Self {
        let cut: Vec<bool> = edge_cut.iter().map(|&k| k != CutKind::None).collect();
        let (face_chart, n) = flood_fill(mesh, &cut);
        let topology = chart_topology(mesh, &cut, &face_chart, n);
        let need: Vec<i64> = topology.iter().map(|&(b, chi)| cuts_needed(b, chi).max(0)).collect();
        let total = need.iter().sum();
        Self { cut, face_chart, topology, need, total }
    }
}

/// Adds non-separatrix edge loops as [`CutKind::Extra`] until every chart is a disk: per chart
/// that is not, the candidate loop crossing the fewest charts (fewest extra charts created).
/// A round that does not lower the number of cuts still needed is undone and its loops banned.
fn insert_extra_loops(mesh: &HalfEdgeMesh, loops: &LoopSet, edge_cut: &mut [CutKind]) {
    let mut banned = vec![false; loops.edge_loops.len()];
    let mut state = CutState::new(mesh, edge_cut);
    for _round in 0..32 {
        if state.total == 0 {
            return;
        }
        let n = state.need.len();
        let touches_cut: Vec<bool> = mesh
            .vertices()
            .map(|v| mesh.outgoing(v).any(|h| state.cut[mesh.edge(h).idx()]))
            .collect();
        // Per failing chart, its best candidate loop: (arcs, length, loop index).
        let mut best: Vec<Option<(usize, usize, usize)>> = vec![None; n];
        let mut candidate_for: Vec<usize> = Vec::new();
        for (li, l) in loops.edge_loops.iter().enumerate() {
            if l.separatrix || banned[li] || state.cut[mesh.edge(l.halfedges[0]).idx()] {
                continue;
            }
            let mut arcs = 0;
            candidate_for.clear();
            for (k, &h) in l.halfedges.iter().enumerate() {
                let Some(f) = mesh.face(h) else { continue };
                let c = state.face_chart[f.idx()] as usize;
                let (t, hd) = (touches_cut[mesh.tail(h).idx()], touches_cut[mesh.head(h).idx()]);
                if k == 0 || t {
                    arcs += 1;
                }
                // A chart with boundary is opened by a loop reaching its boundary; a closed one
                // by any loop inside it.
                if state.need[c] > 0
                    && (state.topology[c].0 == 0 || t || hd)
                    && !candidate_for.contains(&c)
                {
                    candidate_for.push(c);
                }
            }
            for &c in &candidate_for {
                let key = (arcs, l.halfedges.len(), li);
                if best[c].is_none_or(|b| key < b) {
                    best[c] = Some(key);
                }
            }
        }
        let mut added = Vec::new();
        let mut covered = vec![false; n];
        for c in 0..n {
            let Some((_, _, li)) = best[c] else { continue };
            if covered[c] {
                continue;
            }
            for &h in &loops.edge_loops[li].halfedges {
                if let Some(f) = mesh.face(h) {
                    covered[state.face_chart[f.idx()] as usize] = true;
                }
                edge_cut[mesh.edge(h).idx()] = CutKind::Extra;
            }
            added.push(li);
        }
        if added.is_empty() {
            return;
        }
        let after = CutState::new(mesh, edge_cut);
        if after.total < state.total {
            state = after;
        } else {
            for &li in &added {
                banned[li] = true;
                for &h in &loops.edge_loops[li].halfedges {
                    edge_cut[mesh.edge(h).idx()] = CutKind::None;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    fn complexes(m: &crate::mesh::PolyMesh) -> (BaseComplex, BaseComplex) {
        let he = HalfEdgeMesh::new(m).unwrap();
        let loops = LoopSet::trace(&he);
        (BaseComplex::evaluation(&he, &loops), BaseComplex::layout(&he, &m.positions, &loops))
    }

    #[test]
    fn grid_is_one_chart_with_its_size() {
        let (eval, layout) = complexes(&shapes::grid(5, 3));
        assert_eq!(eval.num_charts(), 1);
        assert_eq!(layout.num_charts(), 1);
        let g = layout.chart(0).grid.unwrap();
        let mut size = g.size;
        size.sort();
        assert_eq!(size, [3, 5]);
        assert_eq!(g.cells.len(), 15);
        assert_eq!(g.corners[0], VertexId(0));
    }

    #[test]
    fn cube_has_six_square_charts() {
        let (eval, layout) = complexes(&shapes::cube(3));
        assert_eq!(eval.num_charts(), 6);
        assert!(eval.charts().all(|c| c.grid.is_none()), "evaluation mode builds no grids");
        assert!(!eval.is_quad_layout());
        assert_eq!(layout.num_charts(), 6, "cube edges are separatrices, no extra cut");
        for c in layout.charts() {
            assert_eq!(c.grid.unwrap().size, [3, 3]);
        }
    }

    #[test]
    fn torus_and_band_get_cut_in_layout_mode() {
        // 12 faces around the tube: dihedral 150°, no sharp loop.
        let (eval, layout) = complexes(&shapes::torus(24, 12, 3.0, 1.0));
        assert_eq!(eval.num_charts(), 1);
        assert!(!eval.is_quad_layout());
        assert_eq!(layout.num_charts(), 1);
        let g = layout.chart(0).grid.expect("torus cut open into one grid");
        let mut size = g.size;
        size.sort();
        assert_eq!(size, [12, 24]);
        assert_eq!(layout.edge_cut.iter().filter(|&&k| k == CutKind::Extra).count(), 24 + 12);
        // 6 faces around the tube: dihedral 120°, every loop around the axis is a sharp feature,
        // giving 6 bands, each cut once.
        let (_, layout) = complexes(&shapes::torus(12, 6, 3.0, 1.0));
        assert_eq!(layout.edge_cut.iter().filter(|&&k| k == CutKind::Feature).count(), 6 * 12);
        assert_eq!(layout.num_charts(), 6);
        assert!(layout.is_quad_layout());

        let (eval, layout) = complexes(&shapes::cylinder(10, 4, 1.0, 2.0));
        assert_eq!(eval.num_charts(), 1);
        assert!(eval.chart(0).grid.is_none());
        assert_eq!(layout.num_charts(), 1);
        let g = layout.chart(0).grid.unwrap();
        let mut size = g.size;
        size.sort();
        assert_eq!(size, [4, 10]);
    }

    /// Corners, sides, cells and bottoms of every chart agree with each other and the mesh.
    fn assert_grids_consistent(he: &HalfEdgeMesh, bc: &BaseComplex) {
        let mut covered = vec![0u32; he.num_faces()];
        for (c, chart) in bc.charts().enumerate() {
            let g = chart.grid.expect("4-sided chart");
            let [m, n] = g.size;
            assert_eq!(
                [g.side(0).len(), g.side(1).len(), g.side(2).len(), g.side(3).len()],
                [m, n, m, n]
            );
            for i in 0..4 {
                assert_eq!(he.tail(g.side(i)[0]), g.corners[i]);
                assert_eq!(he.head(*g.side(i).last().unwrap()), g.corners[(i + 1) % 4]);
                for w in g.side(i).windows(2) {
                    assert_eq!(he.head(w[0]), he.tail(w[1]));
                }
                assert!(g.side(i).iter().all(|&h| bc.edge_cut[he.edge(h).idx()] != CutKind::None));
            }
            for j in 0..n {
                for i in 0..m {
                    let (f, b) = (g.cell(i, j), g.cell_bottoms[j * m + i]);
                    assert_eq!(he.face(b), Some(f));
                    assert_eq!(bc.face_chart[f.idx()], c as u32);
                    covered[f.idx()] += 1;
                    if j == 0 {
                        assert_eq!(b, g.side(0)[i]);
                    }
                    if i + 1 < m {
                        // The right neighbour shares this cell's right edge.
                        let right = he.next(b);
                        assert_eq!(he.face(he.twin(right)), Some(g.cell(i + 1, j)));
                    }
                }
            }
        }
        assert!(covered.iter().all(|&k| k == 1));
    }

    #[test]
    fn chart_grids_are_consistent() {
        let meshes = [
            shapes::grid(5, 3),
            shapes::cube(3),
            shapes::torus(24, 12, 3.0, 1.0),
            shapes::torus(12, 6, 3.0, 1.0),
            shapes::cylinder(10, 4, 1.0, 2.0),
            shapes::helix_strip(16, 3),
        ];
        for m in meshes {
            let he = HalfEdgeMesh::new(&m).unwrap();
            let loops = LoopSet::trace(&he);
            let layout = BaseComplex::layout(&he, &m.positions, &loops);
            assert!(layout.is_quad_layout());
            assert_grids_consistent(&he, &layout);
        }
    }

    #[test]
    fn sharp_loops_cut_a_folded_grid() {
        // A 4×2 grid folded by 90° along x = 2: the fold line is a sharp edge loop.
        let mut m = shapes::grid(4, 2);
        for p in &mut m.positions {
            if p.x > 2.0 {
                *p = DVec3::new(2.0, p.y, p.x - 2.0);
            }
        }
        let (eval, layout) = complexes(&m);
        assert_eq!(eval.num_charts(), 1);
        assert_eq!(layout.num_charts(), 2);
        assert_eq!(layout.edge_cut.iter().filter(|&&k| k == CutKind::Feature).count(), 2);
        assert!(layout.is_quad_layout());
    }
}
