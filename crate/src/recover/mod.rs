//! Loop-aware triangle-to-quad recovery (paper section 7.1, "Data from Triangle Merging", and the
//! published LoopQuad tool): artist assets are modelled in quads and stored as triangles; this
//! stage pairs the triangles back into quads so the layout analysis (section 4) and curation
//! (section 7.3, [`curate`]) can use them.
//!
//! Per component: [`preprocess`] (seam welding, non-manifold submeshes dropped), candidate
//! edges scored by rectangularity ([`candidates`]), direction-aligned loop growing ([`grow`]),
//! loop shifting ([`shift`]), and, when triangles are left, a maximum-weight maximum-cardinality
//! matching ([`blossom`], [`fallback`]) whose result is kept if it leaves fewer triangles.
//! Everything is deterministic: ties are broken by element ids, and components, which run in
//! parallel on rayon, come back in input order.

pub mod blossom;
mod candidates;
pub mod curate;
mod face_list;
mod fallback;
pub mod geometry;
mod grow;
pub mod preprocess;
mod shift;
#[cfg(test)]
mod tests;

pub use preprocess::{Component, DroppedComponent, PreprocessReport};

use crate::clock::timed;
use crate::mesh::{HalfEdgeMesh, PolyMesh};
use candidates::{Candidates, Pairing};
use rayon::prelude::*;
use thiserror::Error;

/// Settings of [`recover`]; the defaults follow the paper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecoverOptions {
    /// Candidate edges with a smaller dihedral angle (degrees, 180 = flat) are never merged.
    pub min_dihedral_deg: f64,
    /// Loop growing only follows merges whose misalignment (degrees, both ends summed) is at
    /// most this; the rest wait for their own seed.
    pub max_misalignment_deg: f64,
    /// Boundary vertices closer than this fraction of the bounding-box diagonal are welded;
    /// negative disables welding.
    pub weld_tolerance: f64,
    /// Apply loop shifting after growing.
    pub loop_shifting: bool,
    /// Fall back to Blossom matching when triangles are left.
    pub blossom_fallback: bool,
    /// Let the fallback also merge pairs that loop growing skips (sharp dihedral, non-convex),
    /// at the lowest weight, so that it finds a perfect matching wherever one exists.
    pub fallback_any_pair: bool,
    /// Components with at most this many triangles are re-matched whole by the fallback; larger
    /// ones around their leftover triangles only.
    pub full_blossom_limit: usize,
    /// Largest neighbourhood (triangles) re-matched around leftovers in large components.
    pub local_blossom_limit: usize,
}

impl Default for RecoverOptions {
    fn default() -> Self {
        Self {
            min_dihedral_deg: 120.0,
            max_misalignment_deg: 90.0,
            weld_tolerance: 1e-6,
            loop_shifting: true,
            blossom_fallback: true,
            fallback_any_pair: true,
            full_blossom_limit: 3000,
            local_blossom_limit: 3000,
        }
    }
}

/// Why recovery could not run.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum RecoverError {
    /// The input has no faces.
    #[error("mesh has no faces")]
    Empty,
    /// Preprocessing dropped every component.
    #[error("no manifold component left to recover ({dropped} submeshes dropped, {invalid_faces} invalid faces)")]
    NothingToRecover {
        /// Submeshes dropped as non-manifold.
        dropped: usize,
        /// Faces dropped as invalid.
        invalid_faces: usize,
    },
}

/// What recovery did: the report of `squadgen recover --json` and of the browser's
/// `recoverQuads()` (timing is the caller's).
#[derive(Clone, Debug, serde::Serialize)]
pub struct RecoverySummary {
    /// Triangles in the input.
    pub triangles_in: usize,
    /// Quads in the output.
    pub quads_out: usize,
    /// Triangles left over all components.
    pub triangles_left: usize,
    /// Components kept.
    pub components: usize,
    /// Components with no triangle left.
    pub components_all_quad: usize,
    /// True when no triangle is left.
    pub all_quad: bool,
    /// Submeshes dropped by preprocessing.
    pub dropped_components: usize,
    /// Faces dropped as invalid.
    pub invalid_faces: usize,
    /// Vertices welded at seams.
    pub welded_vertices: usize,
    /// The dropped submeshes and why.
    pub dropped: Vec<DroppedComponent>,
}

/// Which step produced a component's final pairing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Loop growing and loop shifting.
    LoopGrowing,
    /// Loop growing with leftover neighbourhoods re-matched by Blossom.
    LocalBlossom,
    /// Blossom matching of the whole component.
    Blossom,
}

/// Wall-clock seconds per phase of [`recover`]. In [`Recovery::seconds`] the per-component
/// phases are summed over components, which run in parallel, so their sum may exceed the wall
/// time.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PhaseSeconds {
    /// Cleaning, seam welding, component split and the manifold check ([`preprocess`]), whose
    /// half-edge connectivity [`recover`] keeps.
    pub preprocess: f64,
    /// Half-edge connectivity, where [`recover_component`] builds it (0 in [`recover`]).
    pub connectivity: f64,
    /// Candidate scoring and sorting ([`candidates`]).
    pub candidates: f64,
    /// Loop growing ([`grow`]).
    pub grow: f64,
    /// Loop shifting ([`shift`]).
    pub shift: f64,
    /// The Blossom fallback ([`fallback`]).
    pub fallback: f64,
    /// Building the merged meshes.
    pub output: f64,
}

impl PhaseSeconds {
    /// The sum of all phases.
    pub fn total(&self) -> f64 {
        self.preprocess
            + self.connectivity
            + self.candidates
            + self.grow
            + self.shift
            + self.fallback
            + self.output
    }
    fn add(&mut self, o: &PhaseSeconds) {
        self.preprocess += o.preprocess;
        self.connectivity += o.connectivity;
        self.candidates += o.candidates;
        self.grow += o.grow;
        self.shift += o.shift;
        self.fallback += o.fallback;
        self.output += o.output;
    }
}

/// One component after merging.
#[derive(Clone, Debug)]
pub struct RecoveredComponent {
    /// The merged mesh, on the component's own vertices.
    pub mesh: PolyMesh,
    /// Per vertex of `mesh`, the input vertex it stands for.
    pub vertex_map: Vec<u32>,
    /// Triangles of the component before merging.
    pub triangles_in: usize,
    /// Triangles left unmerged.
    pub triangles_left: usize,
    /// Loop shifts applied.
    pub shifts: usize,
    /// Which step's pairing was kept.
    pub method: Method,
    /// Time per phase (`preprocess` is 0: it runs on the whole mesh).
    pub seconds: PhaseSeconds,
}

impl RecoveredComponent {
    /// True when no triangle is left (the component may still hold other polygons).
    pub fn all_quad(&self) -> bool {
        self.mesh.is_all_quad()
    }
}

/// The whole recovered mesh, per component.
#[derive(Clone, Debug)]
pub struct Recovery {
    /// Triangles in the input.
    pub triangles_in: usize,
    /// The merged components, in order of their first input face.
    pub components: Vec<RecoveredComponent>,
    /// What preprocessing changed and dropped.
    pub preprocess: PreprocessReport,
    /// Per input vertex, the vertex it was welded to (itself when not welded); the components'
    /// `vertex_map` entries are these representatives, except where a weld had to be undone.
    pub vertex_representative: Vec<u32>,
    /// Time per phase, the components' phases summed.
    pub seconds: PhaseSeconds,
}

impl Recovery {
    /// Triangles left over all components.
    pub fn triangles_left(&self) -> usize {
        self.components.iter().map(|c| c.triangles_left).sum()
    }
    /// Quads in the output.
    pub fn quads_out(&self) -> usize {
        self.components.iter().map(|c| c.mesh.face_kind_counts().quads).sum()
    }
    /// True when every kept component is all-quad (and at least one is kept).
    pub fn all_quad(&self) -> bool {
        !self.components.is_empty() && self.components.iter().all(|c| c.all_quad())
    }
    /// Fails when preprocessing left no component to recover.
    pub fn ensure_recovered(&self) -> Result<(), RecoverError> {
        if self.components.is_empty() {
            return Err(RecoverError::NothingToRecover {
                dropped: self.preprocess.dropped.len(),
                invalid_faces: self.preprocess.invalid_faces,
            });
        }
        Ok(())
    }
    /// The counts a caller reports.
    pub fn summary(&self) -> RecoverySummary {
        RecoverySummary {
            triangles_in: self.triangles_in,
            quads_out: self.quads_out(),
            triangles_left: self.triangles_left(),
            components: self.components.len(),
            components_all_quad: self.components.iter().filter(|c| c.all_quad()).count(),
            all_quad: self.triangles_left() == 0,
            dropped_components: self.preprocess.dropped.len(),
            invalid_faces: self.preprocess.invalid_faces,
            welded_vertices: self.preprocess.welded_vertices,
            dropped: self.preprocess.dropped.clone(),
        }
    }
    /// All components in one mesh (each keeps its own vertices).
    pub fn mesh(&self) -> PolyMesh {
        let mut out = PolyMesh::new();
        for c in &self.components {
            let base = out.positions.len() as u32;
            out.positions.extend_from_slice(&c.mesh.positions);
            for f in c.mesh.faces() {
                out.push_face(&f.iter().map(|&v| v + base).collect::<Vec<_>>());
            }
        }
        out
    }
}

/// Merges the triangles of `mesh` into quads, component by component.
pub fn recover(mesh: &PolyMesh, opts: &RecoverOptions) -> Result<Recovery, RecoverError> {
    if mesh.num_faces() == 0 {
        return Err(RecoverError::Empty);
    }
    let triangles_in = mesh.faces().filter(|f| f.len() == 3).count();
    let tol = if opts.weld_tolerance < 0.0 {
        -1.0
    } else {
        opts.weld_tolerance * preprocess::diagonal(mesh)
    };
    let mut seconds = PhaseSeconds::default();
    let (components, report, vertex_representative) =
        timed(&mut seconds.preprocess, || preprocess::split_components(mesh, tol));
    // Components are independent: rayon spreads them over the threads (native, or the browser's
    // threaded build), and the indexed collect keeps them in input order, so the output does not
    // depend on the thread count.
    let components: Vec<RecoveredComponent> = components
        .into_par_iter()
        .map(|b| recover_built(b.component, b.halfedges, 0.0, opts))
        .collect();
    for c in &components {
        seconds.add(&c.seconds);
    }
    Ok(Recovery { triangles_in, components, preprocess: report, vertex_representative, seconds })
}

/// Merges one preprocessed (manifold) component.
pub fn recover_component(comp: Component, opts: &RecoverOptions) -> RecoveredComponent {
    let start = crate::clock::now();
    let he = HalfEdgeMesh::new(&comp.mesh).ok();
    recover_built(comp, he, crate::clock::now() - start, opts)
}

/// [`recover_component`] with the connectivity already built (in `connectivity` seconds).
fn recover_built(
    comp: Component,
    he: Option<HalfEdgeMesh>,
    connectivity: f64,
    opts: &RecoverOptions,
) -> RecoveredComponent {
    let mut seconds = PhaseSeconds { connectivity, ..Default::default() };
    let Some(he) = he else {
        // Preprocessing only hands on meshes the half-edge structure accepts; keep it unmerged.
        let triangles_in = comp.mesh.face_kind_counts().triangles;
        return RecoveredComponent {
            mesh: comp.mesh,
            vertex_map: comp.vertex_map,
            triangles_in,
            triangles_left: triangles_in,
            shifts: 0,
            method: Method::LoopGrowing,
            seconds,
        };
    };
    let c = timed(&mut seconds.candidates, || {
        Candidates::new(&he, &comp.mesh.positions, opts.min_dihedral_deg, opts.fallback_any_pair)
    });
    let triangles_in = c.is_triangle.iter().filter(|&&t| t).count();
    let mut p = Pairing::new(he.num_faces());
    timed(&mut seconds.grow, || grow::grow_loops(&c, &mut p, opts.max_misalignment_deg));
    let shifts = if opts.loop_shifting {
        timed(&mut seconds.shift, || shift::shift_loops(&c, &mut p, he.num_faces()))
    } else {
        0
    };
    let mut left = p.free_triangles(&c);
    let mut method = Method::LoopGrowing;
    if left > 0 && opts.blossom_fallback {
        timed(&mut seconds.fallback, || {
            if triangles_in <= opts.full_blossom_limit {
                let q = fallback::full_matching(&c);
                let q_left = q.free_triangles(&c);
                if q_left < left {
                    p = q;
                    left = q_left;
                    method = Method::Blossom;
                }
            } else {
                fallback::local_rematch(&c, &mut p, opts.local_blossom_limit);
                let after = p.free_triangles(&c);
                if after < left {
                    left = after;
                    method = Method::LocalBlossom;
                }
            }
        });
    }
    let mesh = timed(&mut seconds.output, || p.to_mesh(&c));
    RecoveredComponent {
        mesh,
        vertex_map: comp.vertex_map,
        triangles_in,
        triangles_left: left,
        shifts,
        method,
        seconds,
    }
}
