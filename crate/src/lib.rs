//! SQuadGen: simple quad layouts from triangle meshes (the paper: `../shared/paper/squadgen.tex`).
//!
//! A layout is encoded as chart distance fields on the surface; networks synthesise those fields
//! for a new shape and an extractor turns them into a quad mesh. This crate is everything around
//! the networks (which live in `squadgen-nets`): reading meshes, measuring layouts, computing the
//! fields of a known layout, recovering quads from triangles, and extracting quads from fields.
//! The same code runs natively (the `squadgen` CLI) and in the browser ([`wasm`], wasm32 only).
//!
//! # Data flow, one module per stage
//!
//! ```text
//! file ─► io ─► mesh ─► metrics                    layout analysis and scores (§4, §8)
//!                 ├───► recover                    quads back from triangles, curation (§7)
//!                 ├───► cdf                        fields of a known layout: training data (§5)
//!                 │      └──► dataset              training shards, synthetic shapes (§7, §8)
//!                 └───► remesh ─► nets ─► fields   the published inference (§6)
//!                                           │
//!       discretize ─► extract (cluster, trace) ─► refine ─► io ─► quad mesh file (§6.4)
//! ```
//!
//! - [`io`]: OBJ, PLY, OFF, STL, glTF/GLB readers and writers with typed, located errors.
//! - [`mesh`]: polygon and triangle meshes, half-edge connectivity, validation and repair,
//!   normalisation, summaries, and procedural [`mesh::shapes`] with known layouts.
//! - [`metrics`]: the layout analysis: loops, base complex, loop-simplicity scores.
//! - [`recover`]: loop-aware triangle-to-quad recovery and dataset curation.
//! - [`cdf`]: chart distance fields of a quad layout and their samples.
//! - [`dataset`]: training shards (network-frame features, FPS order, UDF queries) from curated
//!   and procedural quad meshes.
//! - [`remesh`]: the networks' inputs from a triangle mesh and their outputs back on it.
//! - [`discretize`]: isotropic remeshing with sharp features, the surface fields are queried on.
//! - [`extract`]: face clustering on the fields, layout tracing, and the round trip that checks
//!   extraction against a known layout.
//! - [`refine`]: subdivision, smoothing and projection of the traced layout into a dense quad mesh.
//!
//! # Example: measure a layout, then extract it back from its own fields
//!
//! ```
//! use squadgen::extract::{roundtrip, DiscretizeTarget, RoundTripOptions};
//! use squadgen::mesh::shapes;
//! use squadgen::metrics::{analyze, ComplexMode};
//!
//! let cube = shapes::cube(2);
//! let layout = analyze(&cube, ComplexMode::Evaluation).unwrap().metrics(None, 0).unwrap();
//! assert_eq!((layout.totals.charts, layout.totals.irregular_vertices), (6, 8));
//!
//! // Discretise the cube (here coarser than the published 0.2 % of the diagonal), query its exact
//! // fields, cluster, trace and refine: the quad mesh keeps the charts and irregular vertices.
//! let coarse = DiscretizeTarget::ChartSide(1.0 / 40.0);
//! let options = RoundTripOptions { target: coarse, hausdorff_samples: 20_000, ..Default::default() };
//! let trip = roundtrip(&cube, &options).unwrap();
//! assert_eq!((trip.output.charts, trip.output.irregular_vertices), (6, 8));
//! assert_eq!(trip.output.non_quads, 0);
//! ```

pub mod cdf;
mod clock;
// Native only: it reads and writes files (the browser has no use for training shards).
#[cfg(not(target_arch = "wasm32"))]
pub mod dataset;
pub mod discretize;
pub mod extract;
pub mod io;
pub mod mesh;
pub mod metrics;
pub mod recover;
pub mod refine;
pub mod remesh;
#[cfg(target_arch = "wasm32")]
pub mod wasm;

// The shared test data lookup, one module for every unit test that reads ../shared.
#[cfg(test)]
#[path = "../tests/common/shared.rs"]
mod shared_data;
