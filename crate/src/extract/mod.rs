//! Quad layout extraction from fields (paper section 6.4 and its implementation note; the
//! published QuadExtraction tool where the paper is vague): field sources ([`source`]: the
//! oracle of a known quad layout, and the published `extract_mesh.npz` or the same keys in
//! safetensors) and face clustering ([`cluster`]) on the remeshed triangle mesh
//! ([`crate::discretize`]), then tracing cluster boundaries into a polygon layout ([`trace`]) and
//! refining it into a dense quad mesh ([`crate::refine`]). [`pipeline`] runs all stages with the
//! published defaults (`squadgen extract`); [`roundtrip`](mod@roundtrip) is the oracle round
//! trip that checks them (`squadgen roundtrip`), with seeded noise on the fields
//! ([`NoisySource`]) and its discretisation graded by the input layout's chart sizes
//! ([`chart_size`]); [`report`] holds the figures both report.
//!
//! Layouts plain fields cannot hold (a one-chart band or torus, two patches sharing all four
//! corners) take the densified path of appendix A.2 ([`densify`]): the oracle round trip retries
//! with densified oracle fields, the factor chosen per part by trial extractions
//! (`densify_choice`), `squadgen extract` with the file's fields densified pointwise.

mod adjacency;
mod boundary;
pub mod chart_size;
mod cluster;
mod collapse;
pub mod densify;
mod densify_choice;
mod min_queue;
mod noise;
mod pipeline;
mod report;
mod roundtrip;
mod source;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_trace;
mod trace;

pub use cluster::{cluster_faces, ClusterOptions, Clustering};
pub use noise::NoisySource;
pub use pipeline::{
    extract_quad_mesh, extract_quad_mesh_reporting, sharp_edges, triangle_centres, ExtractOptions,
    Extraction, Stage, StageSeconds,
};
pub use report::{
    input_at_output_faces, ExtractReport, InputAtOutputFaces, InputSummary, OutputSummary,
    ReachedSummary,
};
pub use roundtrip::{
    roundtrip, roundtrip_reporting, DiscretizeTarget, RoundTrip, RoundTripOptions,
};
pub use source::{FileFields, OracleSource};
pub use trace::{trace_layout, TracedLayout};

use glam::DVec3;

/// The fields the extractor reads at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldValue {
    /// Chart distance field (1 at chart centres, 0 on chart boundaries).
    pub cdf: f64,
    /// Dual chart distance field.
    pub dcdf: f64,
    /// Offset from the point to its chart centre (published `offsetc`).
    pub to_centre: DVec3,
    /// Offset from the point to its dual-chart centre, the nearest chart corner (published
    /// `offset`, QuadExtraction's "offsetd").
    pub to_dual_centre: DVec3,
}

/// Anything that gives field values at query points (oracle, file, later the nets).
pub trait FieldSource {
    /// Field values at `points`, one per point, in order.
    fn fields(&self, points: &[DVec3]) -> Result<Vec<FieldValue>, ExtractError>;
}

/// Why extraction failed.
#[derive(Debug, thiserror::Error)]
pub enum ExtractError {
    /// The oracle's quad mesh has no chart structure.
    #[error("oracle fields: {0}")]
    Oracle(#[from] crate::cdf::CdfError),
    /// A field file could not be read.
    #[error("field file: {0}")]
    File(String),
    /// A `.npz` field file, or an array in it, could not be read.
    #[error("field file: {0}")]
    Npz(#[from] crate::io::npz::NpzError),
    /// A field file does not match the mesh.
    #[error("field file: `{key}` has {found} rows, the mesh needs {faces} (faces) or {faces} + {vertices} (faces then vertices)")]
    RowCount { key: &'static str, found: usize, faces: usize, vertices: usize },
    /// A field file lacks a key the extractor reads.
    #[error("field file lacks `{0}`")]
    MissingKey(&'static str),
    /// A round trip's input is not a quad layout: fewer than half of its faces are quads (a
    /// triangle mesh would be split into a chart per triangle corner and traced for minutes).
    #[error("not a quad layout: {quads} of {faces} faces are quads (the round trip needs a quad mesh; `squadgen recover` pairs triangles into quads)")]
    NotQuadLayout { quads: usize, faces: usize },
    /// The triangle mesh cannot be clustered.
    #[error("mesh: {0}")]
    Mesh(String),
    /// The number of field values differs from the number of faces.
    #[error("{values} field values for {faces} faces")]
    FieldCount { values: usize, faces: usize },
    /// The clusters do not form a polygon mesh (a non-disk cluster, fewer than three corners,
    /// two polygons on the same corner pair); densified fields split them.
    #[error("layout: {0}")]
    Layout(String),
    /// Remeshing (discretisation) failed.
    #[error("remeshing: {0}")]
    Discretize(#[from] crate::discretize::DiscretizeError),
    /// Refinement failed.
    #[error("refinement: {0}")]
    Refine(#[from] crate::refine::RefineError),
}
