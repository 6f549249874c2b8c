//! Continuity check of the fields (paper section 5.2: CDF and DCDF are C0 across quad edges, the
//! triangle diagonals of A.1 and the flow lines): every edge of every split triangle is
//! evaluated from each triangle that holds it, in the same face and in the faces across the mesh
//! edges, and the largest difference is reported. Used by the tests and on real meshes.

use super::split::ChartSplit;
use crate::mesh::bvh::barycentric;
use crate::mesh::{FaceId, HalfEdgeMesh};

/// Outcome of [`continuity_defect`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuityReport {
    /// Shared points evaluated from two triangles.
    pub checked: usize,
    /// Largest |ΔCDF| between the two sides.
    pub max_cdf_jump: f64,
    /// Largest |ΔDCDF| between the two sides.
    pub max_dcdf_jump: f64,
}

/// Compares the fields on both sides of every split-triangle edge (at 37 % along it).
pub fn continuity_defect(
    mesh: &HalfEdgeMesh,
    split: &ChartSplit,
    densify_n: u32,
) -> ContinuityReport {
    let mut r = ContinuityReport { checked: 0, max_cdf_jump: 0.0, max_dcdf_jump: 0.0 };
    let tris_of = |g: FaceId| {
        let (a, n) = split.face_cells[g.idx()];
        2 * a..2 * (a + n)
    };
    for f in mesh.faces() {
        let near: Vec<u32> =
            std::iter::once(f).chain(mesh.face_neighbors(f)).flat_map(tris_of).collect();
        for t in tris_of(f) {
            let pts = split.triangle_corners(t);
            for e in 0..3 {
                let p = pts[e].lerp(pts[(e + 1) % 3], 0.37);
                let here = split.evaluate(t, p, densify_n);
                for &u in near.iter().filter(|&&u| u != t) {
                    let tu = &split.triangles[u as usize];
                    let [x, y, z] = split.triangle_corners(u);
                    let scale = (y - x).length().max((z - x).length());
                    let on_plane = (p - x).dot(tu.normal).abs() <= 1e-9 * scale;
                    if on_plane && barycentric(x, y, z, p).iter().all(|&v| v > -1e-9) {
                        let there = split.evaluate(u, p, densify_n);
                        r.checked += 1;
                        r.max_cdf_jump = r.max_cdf_jump.max((here.cdf - there.cdf).abs());
                        r.max_dcdf_jump = r.max_dcdf_jump.max((here.dcdf - there.dcdf).abs());
                    }
                }
            }
        }
    }
    r
}
