//! Errors of the layout analysis: input that cannot be analysed as a quad layout (paper
//! sections 4 and 8) is reported, never panicked on.

use crate::mesh::TopologyError;
use thiserror::Error;

/// Why a mesh cannot be analysed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LayoutError {
    /// The faces do not form a manifold, consistently oriented surface.
    #[error("mesh is not a manifold surface: {0}")]
    Topology(#[from] TopologyError),
    /// The mesh has no faces.
    #[error("mesh has no faces")]
    Empty,
    /// A vertex used by a face has a NaN or infinite coordinate.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinitePosition {
        /// The vertex index.
        vertex: usize,
    },
    /// The reference mesh for the Hausdorff distance has no triangles or no extent.
    #[error("reference mesh is empty or has zero extent")]
    DegenerateReference,
}
