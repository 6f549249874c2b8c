//! Chart distance fields (paper section 5, appendices A.1 and A.2): the training targets of the
//! nets, the input of layout extraction, and what the browser shows.
//!
//! Pipeline, one file per step: input checks and optional repair ([`input`]); the layout-mode base complex of a pure-quad mesh as chart grids
//! ([`chart`]); ring-based edge lengths ([`ring`]); chart splitting into four subcharts at the
//! loop midpoints, possibly inside faces, with chart centres and the dual complex ([`split`]);
//! subchart coordinates by appendix A.1's ray construction ([`coords`]); CDF, DCDF, unit
//! surface gradients and offsets ([`fields`]); densification ([`densify`]); area-weighted and
//! farthest-point sampling into [`FieldSamples`] ([`sampling`], [`farthest_point_sampling`] from `squadgen-sampling`); writers ([`write`])
//! and pictures ([`render`], [`colormap`]); a continuity check ([`check`]).
//!
//! # Features (the published SQ-VAE reads all twelve)
//!
//! Learned from CDFGen (xueyuhanlang/QuadTools4SquadGen `src/quadlib/cdfgen/patchsample.cpp`:
//! `compute_patch_distance` builds the subdivided mesh, its vertex colours and the "dual quad"
//! mesh whose faces are the subcharts with vertices corner → side midpoint → chart centre →
//! side midpoint; `save_samples_to_npz` exports `offset_abcd_id` and `offset_123_id` per
//! subchart; `get_grading_color_all` the colours and gradients) and from the published loader
//! (microsoft/SQuadGen `data_tools/test_load_new_format.py`: `load_patch_data_reformat`,
//! `get_patch_grading_colors`, `convert_offset_to_oldformat`; the training dataset
//! `squadgen/network/data_loader.py` calls it):
//!
//! | name      | what it is, for a point p in the subchart of chart corner K |
//! |-----------|--------------------------------------------------------------|
//! | `cdf`     | 1 − max(p_x, p_y) ("color_cdf")                              |
//! | `dcdf`    | min(p_x, p_y) ("color_dcdf")                                 |
//! | `gcdf`    | unit surface gradient of `cdf` (−∇ of the larger coordinate) |
//! | `gdcdf`   | unit surface gradient of `dcdf` (∇ of the smaller coordinate)|
//! | `normal`  | unit normal of the sampled triangle                          |
//! | `offset`  | K − p: to the own chart corner = the dual-chart centre (`offset_abcd[0]`) |
//! | `offsetb` | M_b − p: to the midpoint of the chart side from K to the next corner counter-clockwise (`offset_abcd[1]`) |
//! | `offsetc` | C − p: to the chart centre (`offset_abcd[2]`)                 |
//! | `offsetd` | M_d − p: to the midpoint of the side from the previous corner to K (`offset_abcd[3]`) |
//! | `offset1` | K1 − p: to the next chart corner counter-clockwise (`offset_123[0]`: corner of the subchart across the flow line C–M_b) |
//! | `offset2` | K2 − p: to the diagonally opposite chart corner (`offset_123[1]`) |
//! | `offset3` | K3 − p: to the previous chart corner (`offset_123[2]`: corner of the subchart across C–M_d) |
//!
//! So `offset`, `offset1..3` point at the four chart corners (own first, counter-clockwise),
//! `offsetb`, `offsetd` at the two side midpoints through the own corner, `offsetc` at the
//! centre. The extractor reads `cdf`, `dcdf`, `offset` and `offsetc`. Offsets are raw vectors in
//! mesh units: the published decoder divides its `offset` output by 7 and `offset1`/`offset2`
//! by 3.5 (official-architecture.md) — those are the network's output scalings, not the data's;
//! CDFGen and the loader normalise the mesh (PCA, unit sphere) before sampling, which callers do
//! with [`crate::mesh::Normalization`] here.
//!
//! # Where this follows the paper rather than CDFGen
//!
//! - Loop midpoints use ring-averaged lengths (section 5.1) and may sit exactly on a vertex.
//!   CDFGen places the split by arc lengths averaged over an arc group and clamps the split
//!   fraction to [0.01, 0.99] of an edge, which moves a midpoint that falls on a vertex by 1 % of
//!   an edge; here it stays on the vertex, so the planar grid gives 1 − max(|x|, |y|) exactly.
//! - Subchart coordinates along the chart sides use the same ring lengths in both.
//! - Sampling is area-weighted uniform on the split surface (CDFGen: its Poisson sampler with
//!   radius −1); gradient ties pick p_x.

mod chart;
pub mod check;
pub mod colormap;
pub mod coords;
pub mod densify;
mod error;
mod fields;
mod input;
pub mod render;
pub mod ring;
mod sampling;
mod split;
#[cfg(test)]
mod tests;
pub mod write;

pub use chart::{charts_from_complex, charts_sharing_corners, layout_charts, ChartDesc};
pub use error::CdfError;
pub use fields::{uv_branches, PointFields, OFFSET_CENTRE, OFFSET_DUAL, OFFSET_NAMES};
pub use input::{prepare_quad_mesh, PreparedMesh};
pub use sampling::FieldSamples;
pub use split::{ChartSplit, LayoutPoints};
pub use squadgen_sampling::{farthest_point_sampling, farthest_point_sampling_reference};

use crate::mesh::{HalfEdgeMesh, PolyMesh};

/// CDFGen's sharp angle (`-a 130`): edges with a dihedral angle below it bound charts.
pub const DEFAULT_SHARP_ANGLE_DEG: f64 = 130.0;

/// CDFGen's sample count (`-n 50000`).
pub const DEFAULT_SAMPLES: usize = 50_000;

impl ChartSplit {
    /// The whole stage up to sampling for a pure-quad manifold mesh: half-edges, the layout base
    /// complex, chart grids and their split.
    pub fn from_quad_mesh(mesh: &PolyMesh, sharp_angle_deg: f64) -> Result<Self, CdfError> {
        if mesh.num_faces() == 0 {
            return Err(CdfError::Empty);
        }
        if let Some((f, face)) = mesh.faces().enumerate().find(|(_, f)| f.len() != 4) {
            return Err(CdfError::NotQuad { face: f as u32, degree: face.len() });
        }
        let he = HalfEdgeMesh::new(mesh)?;
        let charts = layout_charts(&he, &mesh.positions, sharp_angle_deg)?;
        Self::new(&he, &mesh.positions, charts)
    }
}
