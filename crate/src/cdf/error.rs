//! Typed failures of the chart-distance-field stage (paper section 5): inputs that are not a
//! pure-quad manifold, layouts whose charts are not four-sided grids, degenerate metrics, and bad
//! sampling requests. Every user-reachable failure is one of these, never a panic.

use crate::mesh::TopologyError;
use thiserror::Error;

/// Why chart distance fields cannot be computed or sampled.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CdfError {
    /// The mesh has no faces.
    #[error("the mesh has no faces")]
    Empty,
    /// A face is not a quad.
    #[error("face {face} has {degree} sides; chart distance fields need a pure-quad mesh (try --repair)")]
    NotQuad { face: u32, degree: usize },
    /// Mesh validation failed (strict) or could not repair the mesh.
    #[error("{0}")]
    InvalidMesh(#[from] crate::mesh::MeshError),
    /// Half-edge connectivity could not be built (non-manifold or inconsistently oriented).
    #[error("not a manifold quad mesh: {0}")]
    Topology(#[from] TopologyError),
    /// A chart of the layout is not a disk with four sides.
    #[error("chart {chart} ({faces} faces) is not a four-sided grid of quads, so it has no chart centre")]
    ChartNotGrid { chart: usize, faces: usize },
    /// A chart description is inconsistent with the mesh.
    #[error("chart {chart}: {reason}")]
    BadChart { chart: usize, reason: String },
    /// An edge ring crossing a chart has zero average length, or one too large for f64
    /// (coordinates near 1e300 overflow once squared).
    #[error("chart {chart}: an edge ring has zero or overflowing length, so subchart coordinates are undefined")]
    ZeroLengthRing { chart: usize },
    /// The surface has zero area, so nothing can be sampled.
    #[error("the surface has zero area; nothing to sample")]
    ZeroArea,
    /// More farthest points were asked for than there are samples.
    #[error("asked for {requested} farthest-point samples out of {available} samples")]
    TooFewSamples { requested: usize, available: usize },
    /// The densification factor is out of range.
    #[error("densification factor {0} is out of range (0 to {max})", max = super::densify::MAX_DENSIFY)]
    DensifyOutOfRange(u32),
    /// A writer failed.
    #[error("{0}")]
    Write(String),
}

impl From<squadgen_sampling::TooFewPoints> for CdfError {
    fn from(e: squadgen_sampling::TooFewPoints) -> Self {
        CdfError::TooFewSamples { requested: e.requested, available: e.available }
    }
}
