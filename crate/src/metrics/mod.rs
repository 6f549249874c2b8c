//! Quad layout analysis (paper section 4) and the evaluation metrics of section 8: irregular
//! vertices, edge loops, separatrices and face loops, the base complex in QuadQuality's
//! evaluation mode and in the layout mode the CDF stage uses, per-loop self-intersection and
//! rotation index, and the loop-simplicity scores S_fl, S_el, S_l with QuadQuality's
//! conventions (../shared/reference/official-quadtools.md).
//!
//! Pipeline: [`analyze::layout_metrics`] splits the input into connected components, turns a
//! component that is not pure quad into quads ([`quadify`]), traces its loops ([`loops`]), builds
//! its [`BaseComplex`] and scores it ([`scores`], [`rotation`]); later stages call
//! [`analyze_component`] or [`BaseComplex::layout`] directly.

mod analyze;
mod complex;
mod error;
pub mod hausdorff;
mod loops;
pub mod quadify;
pub mod rotation;
pub mod scores;
mod singularity;

pub use analyze::{
    analyze, analyze_component, layout_metrics, AnalyzedComponent, ComponentMetrics,
    LayoutAnalysis, LayoutMetrics, MetricsOptions, PaperScores,
};
pub use complex::{BaseComplex, Chart, ChartGrid, ComplexMode, CutKind, SHARP_DIHEDRAL_DEG};
pub use error::LayoutError;
pub use loops::{EdgeLoop, FaceLoop, LoopSet};
pub use singularity::{irregular_vertices, is_irregular};
