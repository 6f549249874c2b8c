//! The whole extraction pipeline of paper section 6.4 ("Quad Layout Extraction") in one call,
//! with the published QuadExtraction defaults (`--ringsize=8 -a 150 -t 0.1 -s 3 -r 15`):
//! discretisation ([`crate::discretize`], 0.2 % of the bounding-box diagonal, 10° features), fields
//! at triangle centres from any [`FieldSource`], face clustering ([`super::cluster_faces`]),
//! layout tracing ([`super::trace_layout`]) and refinement ([`crate::refine`], at most 20k faces).
//!
//! The oracle round trip that checks these stages is
//! [`super::roundtrip`](mod@super::roundtrip); what an extraction reports is in
//! [`super::report`]. Everything here also runs in the browser: no file system, and the clock is
//! `Date.now()` on wasm32.

use super::adjacency::TriAdjacency;
use super::cluster::cluster_faces_with;
use super::trace::trace_layout_with;
use super::{ClusterOptions, Clustering, ExtractError, FieldSource, TracedLayout};
use crate::discretize::{discretize, DiscretizeOptions};
use crate::mesh::{edge_key, NONE};
use crate::mesh::{PolyMesh, TriMesh};
use crate::refine::{refine, LayoutInput, RefineOptions, Target};
use glam::DVec3;
use serde::Serialize;
use std::collections::VecDeque;

/// Settings of [`extract_quad_mesh`] (published defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct ExtractOptions {
    /// Discretisation; `None` when the input already is the dense mesh the fields belong to
    /// (a field file has one row per face of it).
    pub discretize: Option<DiscretizeOptions>,
    /// Face clustering (ring size 8, threshold 0.1).
    pub cluster: ClusterOptions,
    /// QuadExtraction's sharp angle in degrees (dihedral, 180 = flat; published 150): edges at
    /// or below it are features that clustering avoids crossing and refinement follows.
    pub sharp_angle_deg: f64,
    /// Refinement (its default target, 15 smoothing rounds, at most 20k faces); `None` returns the layout.
    pub refine: Option<RefineOptions>,
}

impl Default for ExtractOptions {
    fn default() -> Self {
        Self {
            discretize: Some(DiscretizeOptions::default()),
            cluster: ClusterOptions::default(),
            sharp_angle_deg: 150.0,
            refine: Some(RefineOptions::default()),
        }
    }
}

/// Wall-clock seconds per stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StageSeconds {
    /// Isotropic remeshing (0 when skipped).
    pub remesh: f64,
    /// Field queries at the triangle centres (oracle or file).
    pub fields: f64,
    /// Face clustering, including the sharp-edge detection it uses.
    pub cluster: f64,
    /// Layout tracing.
    pub layout: f64,
    /// Refinement (0 when skipped).
    pub refine: f64,
}

/// A pipeline stage as it starts, for progress display ([`extract_quad_mesh_reporting`],
/// [`super::roundtrip_reporting`]): remeshing a large mesh takes a minute, and a silent CLI looks hung.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// Isotropic remeshing of `triangles` input triangles towards `target_edge`.
    Remesh { triangles: usize, target_edge: f64 },
    /// Round trip: trial extractions (no refinement) that pick the densification factor.
    DensifyTrials,
    /// Field queries at `points` triangle centres; `densify` is the round trip's factor (0
    /// outside it, or for plain fields).
    Fields { points: usize, densify: u32 },
    /// Face clustering of `triangles` triangles.
    Cluster { triangles: usize },
    /// Layout tracing of `clusters` clusters.
    Layout { clusters: usize },
    /// Refinement of a layout of `faces` faces.
    Refine { faces: usize },
    /// Round trip: charts, irregular vertices, S_l and the Hausdorff distance of the output.
    Measure,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Stage::Remesh { triangles, target_edge } => {
                write!(f, "remeshing {triangles} triangles at edge {target_edge:.3e}")
            }
            Stage::DensifyTrials => write!(f, "tracing trial layouts to choose the densification"),
            Stage::Fields { points, densify: 0 } => {
                write!(f, "fields at {points} triangle centres")
            }
            Stage::Fields { points, densify } => {
                write!(f, "fields at {points} triangle centres, densified by {densify}")
            }
            Stage::Cluster { triangles } => write!(f, "clustering {triangles} triangles"),
            Stage::Layout { clusters } => write!(f, "tracing the layout of {clusters} clusters"),
            Stage::Refine { faces } => write!(f, "refining a layout of {faces} faces"),
            Stage::Measure => write!(f, "measuring the output (charts, S_l, Hausdorff distance)"),
        }
    }
}

/// Everything [`extract_quad_mesh`] produced.
#[derive(Clone, Debug)]
pub struct Extraction {
    /// The result: the refined all-quad mesh, or the layout itself without refinement.
    pub mesh: PolyMesh,
    /// Edges of `mesh` on sharp features (vertex pairs, smaller first).
    pub mesh_features: Vec<[u32; 2]>,
    /// Subdivision levels refinement performed.
    pub levels: u32,
    /// Charts whose interior refinement re-placed because projection had folded them.
    pub unfolded_charts: usize,
    /// The refinement's target and what it reached (`None` without refinement).
    pub reached: Option<crate::refine::Reached>,
    /// The traced layout (one polygon per cluster).
    pub layout: TracedLayout,
    /// The discretised surface the fields were queried on.
    pub surface: TriMesh,
    /// Its sharp edges at `sharp_angle_deg` (vertex pairs, smaller first, sorted).
    pub surface_features: Vec<[u32; 2]>,
    /// The face clustering of `surface`.
    pub clustering: Clustering,
    /// Time per stage.
    pub seconds: StageSeconds,
}

pub(super) use crate::clock::timed;

/// Centres of the triangles of `mesh`, where the fields are queried.
pub fn triangle_centres(mesh: &TriMesh) -> Vec<DVec3> {
    (0..mesh.num_triangles())
        .map(|t| mesh.triangle_positions(t).iter().sum::<DVec3>() / 3.0)
        .collect()
}

/// Extracts a quad mesh from `tri` and the fields `source` gives at its (remeshed) triangle
/// centres.
pub fn extract_quad_mesh(
    tri: &TriMesh,
    source: &dyn FieldSource,
    options: &ExtractOptions,
) -> Result<Extraction, ExtractError> {
    extract_quad_mesh_reporting(tri, source, options, &|_| {})
}

/// [`extract_quad_mesh`], telling `report` each stage as it starts.
pub fn extract_quad_mesh_reporting(
    tri: &TriMesh,
    source: &dyn FieldSource,
    options: &ExtractOptions,
    report: &dyn Fn(Stage),
) -> Result<Extraction, ExtractError> {
    extract_stages(tri, source, options, 0, report)
}

/// The stages of [`extract_quad_mesh`]; `densify` only labels the fields stage.
pub(super) fn extract_stages(
    tri: &TriMesh,
    source: &dyn FieldSource,
    options: &ExtractOptions,
    densify: u32,
    report: &dyn Fn(Stage),
) -> Result<Extraction, ExtractError> {
    if !(options.sharp_angle_deg > 0.0 && options.sharp_angle_deg <= 180.0) {
        return Err(ExtractError::Mesh(format!(
            "sharp angle {} must be in (0, 180]",
            options.sharp_angle_deg
        )));
    }
    let mut seconds = StageSeconds::default();
    let surface = match &options.discretize {
        Some(o) => {
            report(Stage::Remesh {
                triangles: tri.num_triangles(),
                target_edge: o.target_edge_on(tri).unwrap_or(f64::NAN),
            });
            timed(&mut seconds.remesh, || discretize(tri, o))?.mesh
        }
        None => {
            check_triangles(tri)?;
            tri.clone()
        }
    };
    report(Stage::Fields { points: surface.num_triangles(), densify });
    let fields = timed(&mut seconds.fields, || source.fields(&triangle_centres(&surface)))?;
    report(Stage::Cluster { triangles: surface.num_triangles() });
    let clustering = timed(&mut seconds.cluster, || {
        let adj = TriAdjacency::checked(&surface)?;
        // QuadExtraction's dihedral angle ≤ sharp angle is a normal deviation ≥ 180 − sharp.
        let features = adj.sharp_edges(&surface, 180.0 - options.sharp_angle_deg);
        let c = cluster_faces_with(&surface, &adj, &fields, &features, &options.cluster)?;
        Ok::<_, ExtractError>((features, c, adj))
    });
    let (surface_features, clustering, adjacency) = clustering?;
    report(Stage::Layout { clusters: clustering.count });
    let layout = timed(&mut seconds.layout, || {
        trace_layout_with(&surface, &adjacency, &clustering, &surface_features)
    })?;
    drop(adjacency);
    let (mesh, mesh_features, levels, unfolded_charts, reached) = match &options.refine {
        None => (layout.mesh.clone(), layout.feature_edges.clone(), 0, 0, None),
        Some(o) => {
            report(Stage::Refine { faces: layout.mesh.num_faces() });
            let r = timed(&mut seconds.refine, || {
                refine_layout(&layout, &surface, &surface_features, &clustering, o)
            })?;
            (r.mesh, r.feature_edges, r.levels, r.unfolded_charts, Some(r.reached))
        }
    };
    Ok(Extraction {
        mesh,
        mesh_features,
        levels,
        unfolded_charts,
        reached,
        layout,
        surface,
        surface_features,
        clustering,
        seconds,
    })
}

/// Sharp edges of `mesh`: interior edges whose face normals differ by more than
/// `deviation_deg`, boundary and non-manifold edges (smaller vertex first, sorted), read from the twins of
/// [`TriAdjacency`] (no hashing or sorting of every edge, which matters at half a million
/// triangles). Empty when the mesh has no faces or an index out of range.
pub fn sharp_edges(mesh: &TriMesh, deviation_deg: f64) -> Vec<[u32; 2]> {
    TriAdjacency::checked(mesh)
        .map_or_else(|_| Vec::new(), |adj| adj.sharp_edges(mesh, deviation_deg))
}

fn check_triangles(tri: &TriMesh) -> Result<(), ExtractError> {
    if tri.triangles.is_empty() {
        return Err(ExtractError::Mesh("the mesh has no triangles".into()));
    }
    let n = tri.positions.len();
    if let Some(t) = tri.triangles.iter().position(|t| t.iter().any(|&v| v as usize >= n)) {
        return Err(ExtractError::Mesh(format!(
            "triangle {t} refers to a vertex that does not exist"
        )));
    }
    if let Some(v) = tri.positions.iter().position(|p| !p.is_finite()) {
        return Err(ExtractError::Mesh(format!("vertex {v} has a non-finite position")));
    }
    Ok(())
}

fn refine_layout(
    layout: &TracedLayout,
    surface: &TriMesh,
    features: &[[u32; 2]],
    clustering: &Clustering,
    options: &RefineOptions,
) -> Result<crate::refine::Refined, ExtractError> {
    let side_paths: Vec<Vec<Vec<DVec3>>> = layout
        .sides
        .iter()
        .map(|face| {
            face.iter()
                .map(|side| side.iter().map(|&v| surface.positions[v as usize]).collect())
                .collect()
        })
        .collect();
    let side_paths = (side_paths.len() == layout.mesh.num_faces()).then_some(side_paths);
    let triangle_face = triangle_layout_faces(surface, clustering, &layout.face_cluster);
    let input = LayoutInput {
        mesh: &layout.mesh,
        feature_edges: &layout.feature_edges,
        fixed: &layout.feature_vertices,
        side_paths: side_paths.as_deref(),
    };
    let target =
        Target { surface, surface_features: features, triangle_face: Some(&triangle_face) };
    Ok(refine(&input, &target, options)?)
}

/// Per surface triangle, the layout face of its cluster; triangles whose cluster has no layout
/// face (dropped while tracing) take the face of the nearest triangle across edges, so that
/// refinement projects them somewhere sensible rather than nowhere.
pub fn triangle_layout_faces(
    surface: &TriMesh,
    clustering: &Clustering,
    face_cluster: &[u32],
) -> Vec<u32> {
    let mut of_cluster = vec![NONE; clustering.count];
    for (f, &k) in face_cluster.iter().enumerate() {
        if let Some(slot) = of_cluster.get_mut(k as usize) {
            *slot = f as u32;
        }
    }
    let mut out: Vec<u32> = clustering
        .face_cluster
        .iter()
        .map(|&k| of_cluster.get(k as usize).copied().unwrap_or(NONE))
        .collect();
    if out.iter().all(|&f| f != NONE) {
        return out;
    }
    // Breadth-first from every assigned triangle across shared edges.
    let mut edge_owner: std::collections::HashMap<[u32; 2], u32> = std::collections::HashMap::new();
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); surface.triangles.len()];
    for (t, tri) in surface.triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            match edge_owner.entry(edge_key(a, b)) {
                std::collections::hash_map::Entry::Occupied(e) => {
                    adj[t].push(*e.get());
                    adj[*e.get() as usize].push(t as u32);
                }
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(t as u32);
                }
            }
        }
    }
    let mut queue: VecDeque<u32> =
        (0..out.len() as u32).filter(|&t| out[t as usize] != NONE).collect();
    while let Some(t) = queue.pop_front() {
        for &u in &adj[t as usize] {
            if out[u as usize] == NONE {
                out[u as usize] = out[t as usize];
                queue.push_back(u);
            }
        }
    }
    out
}
