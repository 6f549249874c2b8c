//! The chart description the field computation reads (paper section 5.1): one chart of the
//! layout base complex as an m × n grid of quads with (i, j) indices, its vertex grid, and the
//! adapter from [`crate::metrics::BaseComplex`] (layout mode: separatrices, sharp-feature loops
//! and extra loops until every chart is a four-sided disk).

use super::CdfError;
use crate::mesh::{FaceId, HalfEdgeMesh, HalfedgeId, VertexId};
use crate::metrics::{BaseComplex, ChartGrid, LoopSet};
use glam::DVec3;

/// One chart as an m × n grid: column i runs along side 0, row j away from it.
///
/// Faces and vertices are row-major. Face (i, j) has corners (i, j), (i+1, j), (i+1, j+1),
/// (i, j+1) in the mesh's counter-clockwise order, so corners 0..3 of the chart are (0, 0),
/// (m, 0), (m, n), (0, n), counter-clockwise too. A vertex may appear at two grid positions when
/// the chart's boundary touches itself (a band cut open by one loop).
#[derive(Clone, Debug, PartialEq)]
pub struct ChartDesc {
    /// `[m, n]`: faces per row and per column.
    pub size: [usize; 2],
    /// `faces[j * m + i]` is face (i, j).
    pub faces: Vec<FaceId>,
    /// `vertices[j * (m + 1) + i]` is grid vertex (i, j).
    pub vertices: Vec<VertexId>,
    /// Per face, its half-edge from (i, j) to (i+1, j).
    pub bottoms: Vec<HalfedgeId>,
}

impl ChartDesc {
    /// Builds the description from row-major cells and their bottom half-edges (the half-edge
    /// from grid vertex (i, j) to (i+1, j), with the cell on its left).
    pub fn from_cells(
        mesh: &HalfEdgeMesh,
        chart: usize,
        size: [usize; 2],
        cells: &[FaceId],
        bottoms: &[HalfedgeId],
    ) -> Result<Self, CdfError> {
        let [m, n] = size;
        let bad = |reason: String| CdfError::BadChart { chart, reason };
        if m == 0 || n == 0 || cells.len() != m * n || bottoms.len() != m * n {
            return Err(bad(format!(
                "{} cells and {} bottoms for a {m} × {n} grid",
                cells.len(),
                bottoms.len()
            )));
        }
        let mut vertices = vec![VertexId(u32::MAX); (m + 1) * (n + 1)];
        for j in 0..n {
            for i in 0..m {
                let (f, h) = (cells[j * m + i], bottoms[j * m + i]);
                if h.idx() >= mesh.num_halfedges()
                    || mesh.face(h) != Some(f)
                    || mesh.face_degree(f) != 4
                {
                    return Err(bad(format!(
                        "cell ({i}, {j}) is not a quad left of its bottom half-edge"
                    )));
                }
                let h1 = mesh.next(h);
                let h2 = mesh.next(h1);
                let corners = [
                    (i, j, mesh.tail(h)),
                    (i + 1, j, mesh.tail(h1)),
                    (i + 1, j + 1, mesh.tail(h2)),
                    (i, j + 1, mesh.head(h2)),
                ];
                for (a, b, v) in corners {
                    let slot = &mut vertices[b * (m + 1) + a];
                    if slot.0 != u32::MAX && *slot != v {
                        return Err(bad(format!("cells disagree on grid vertex ({a}, {b})")));
                    }
                    *slot = v;
                }
            }
        }
        Ok(Self { size, faces: cells.to_vec(), vertices, bottoms: bottoms.to_vec() })
    }

    /// The description of a base-complex chart grid.
    pub fn from_chart_grid(
        mesh: &HalfEdgeMesh,
        chart: usize,
        grid: &ChartGrid,
    ) -> Result<Self, CdfError> {
        Self::from_cells(mesh, chart, grid.size, &grid.cells, &grid.cell_bottoms)
    }

    /// Face (i, j).
    pub fn face(&self, i: usize, j: usize) -> FaceId {
        self.faces[j * self.size[0] + i]
    }

    /// Grid vertex (i, j).
    pub fn vertex(&self, i: usize, j: usize) -> VertexId {
        self.vertices[j * (self.size[0] + 1) + i]
    }

    /// The four chart corners, counter-clockwise from (0, 0).
    pub fn corners(&self) -> [VertexId; 4] {
        let [m, n] = self.size;
        [self.vertex(0, 0), self.vertex(m, 0), self.vertex(m, n), self.vertex(0, n)]
    }
}

/// Per chart, true when a layout extracted from the plain fields could not hold it as one quad
/// (paper section 6.4, implementation note): its four corners are not distinct (a one-chart
/// cylinder band or torus), or another chart has the same four corners (an open cylinder in two
/// patches). These are the charts the densified fields of appendix A.2 exist for.
pub fn charts_sharing_corners(charts: &[ChartDesc]) -> Vec<bool> {
    let key = |c: &ChartDesc| {
        let mut k = c.corners().map(|v| v.0);
        k.sort_unstable();
        k
    };
    let mut count: std::collections::HashMap<[u32; 4], u32> = std::collections::HashMap::new();
    for c in charts {
        *count.entry(key(c)).or_default() += 1;
    }
    charts
        .iter()
        .map(|c| {
            let k = key(c);
            k.windows(2).any(|w| w[0] == w[1]) || count[&k] > 1
        })
        .collect()
}

/// Descriptions of every chart of a base complex; fails on a chart that is not a grid.
pub fn charts_from_complex(
    mesh: &HalfEdgeMesh,
    complex: &BaseComplex,
) -> Result<Vec<ChartDesc>, CdfError> {
    complex
        .charts()
        .enumerate()
        .map(|(c, chart)| match chart.grid {
            Some(g) => ChartDesc::from_chart_grid(mesh, c, g),
            None => Err(CdfError::ChartNotGrid { chart: c, faces: chart.faces.len() }),
        })
        .collect()
}

/// The layout-mode base complex of a pure-quad mesh (sharp edges below `sharp_angle_deg`
/// dihedral cut charts, as CDFGen's `-a`) as chart descriptions.
pub fn layout_charts(
    mesh: &HalfEdgeMesh,
    positions: &[DVec3],
    sharp_angle_deg: f64,
) -> Result<Vec<ChartDesc>, CdfError> {
    let loops = LoopSet::trace(mesh);
    let complex = BaseComplex::layout_with_sharp_angle(mesh, positions, &loops, sharp_angle_deg);
    charts_from_complex(mesh, &complex)
}
