//! What a refinement aims for ([`RefineTarget`]) and how far the mesh being refined is from it:
//! its face count, its mean edge length, and its Hausdorff distance to the surface (measured by
//! the same code as the section 8 evaluation, [`crate::metrics::hausdorff`]).

use crate::mesh::bvh::Bvh;
use crate::mesh::{edge_key, polygon_sides, PolyMesh, TriMesh};
use crate::metrics::hausdorff::{poly_triangles, HausdorffReference};
use glam::DVec3;
use serde::Serialize;
use std::collections::HashSet;
use std::sync::Arc;

/// Surface samples per side of the Hausdorff distance a [`RefineTarget::MaxDeviation`] target
/// is checked with: the count the extraction reports measure with, so that the refinement stops
/// where the report agrees.
pub const DEVIATION_SAMPLES: usize = 100_000;

/// Share of a [`RefineTarget::Faces`] count the result may miss it by.
pub const FACES_TOLERANCE: f64 = 0.1;

/// The target when none is asked for: a Hausdorff distance of 0.5 % of the diagonal, so that
/// the default output is a faithful surface whatever the layout's chart count (three levels of
/// a six-chart layout are 384 quads, far from a curved input), under the 20k-face cap.
pub const DEFAULT_TARGET: RefineTarget = RefineTarget::MaxDeviation(0.005);

/// Most full midpoint levels a [`RefineTarget::Levels`] target may ask for (each multiplies the
/// faces by four; the face cap stops earlier).
pub const MAX_LEVELS: u32 = 16;

/// Largest face count a [`RefineTarget::Faces`] target or a face cap may ask for: a refined mesh
/// of this size takes a few gigabytes.
pub const MAX_FACES: usize = 10_000_000;

/// A length as a user gives it: in mesh units (`0.05`), or a percentage of the bounding-box
/// diagonal (`1%`, in (0, 100]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    /// In mesh units.
    Absolute(f64),
    /// Percent of the bounding-box diagonal.
    DiagonalPercent(f64),
}

impl Length {
    /// Parses `0.05` or `1%`: finite and positive, a percentage in (0, 100].
    pub fn parse(text: &str) -> Result<Self, String> {
        if let Some(p) = text.trim().strip_suffix('%') {
            let x: f64 = p.trim().parse().map_err(|_| format!("{p:?} is not a number"))?;
            if !(x.is_finite() && x > 0.0 && x <= 100.0) {
                return Err(format!("{p} is not in (0, 100]"));
            }
            return Ok(Self::DiagonalPercent(x));
        }
        let x: f64 = text.trim().parse().map_err(|_| {
            format!("{text:?} is not a length (a number in mesh units, or a percentage of the diagonal such as 1%)")
        })?;
        if !(x.is_finite() && x > 0.0) {
            return Err(format!("{text} is not a positive finite length"));
        }
        Ok(Self::Absolute(x))
    }

    /// The length in mesh units on a mesh whose bounding-box diagonal is `diagonal`.
    pub fn resolve(self, diagonal: f64) -> f64 {
        match self {
            Self::Absolute(x) => x,
            Self::DiagonalPercent(p) => p / 100.0 * diagonal,
        }
    }
}

/// What refinement aims for; every target stays under [`super::RefineOptions::max_faces`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", content = "value", rename_all = "snake_case")]
pub enum RefineTarget {
    /// This many full midpoint levels (the published `-s`), then sheet splits when the cap
    /// stopped a level.
    Levels(u32),
    /// About this many quads (within [`FACES_TOLERANCE`]): full levels while they stay at or
    /// under it, then sheet splits up to it.
    Faces(usize),
    /// Mean length of the mesh's edges (each edge once) at or below this, in mesh units.
    EdgeLength(f64),
    /// Symmetric Hausdorff distance to the surface at or below this, in units of the surface's
    /// bounding-box diagonal.
    MaxDeviation(f64),
}

impl RefineTarget {
    /// The target a user names as the CLI's flags do (`levels`, `faces`, `edge`,
    /// `max-deviation`) with its value as text: levels in 0..=[`MAX_LEVELS`], faces in
    /// 1..=[`MAX_FACES`], an edge [`Length`] (a percentage resolved on `diagonal`, the input's
    /// bounding-box diagonal), a deviation in (0, 1] diagonals. The error says which rule broke.
    pub fn parse(kind: &str, value: &str, diagonal: f64) -> Result<Self, String> {
        let count = |max: u64| -> Result<u64, String> {
            let n: u64 =
                value.trim().parse().map_err(|_| format!("{value:?} is not a whole number"))?;
            let min = u64::from(kind != "levels");
            if n < min || n > max {
                return Err(format!("{n} is not in {min}..={max}"));
            }
            Ok(n)
        };
        let target = match kind {
            "levels" => Self::Levels(count(u64::from(MAX_LEVELS))? as u32),
            "faces" => Self::Faces(count(MAX_FACES as u64)? as usize),
            "edge" => Self::EdgeLength(Length::parse(value)?.resolve(diagonal)),
            "max-deviation" => {
                let d: f64 =
                    value.trim().parse().map_err(|_| format!("{value:?} is not a number"))?;
                if !(d.is_finite() && d > 0.0 && d <= 1.0) {
                    return Err(format!("{value} is not in (0, 1]"));
                }
                Self::MaxDeviation(d)
            }
            _ => {
                return Err(format!(
                    "{kind:?} is not a refinement target (levels, faces, edge, max-deviation)"
                ))
            }
        };
        Ok(target)
    }

    /// Whether the target asks for fewer faces than `layout_faces` allows (a face target whose
    /// upper bound is below the layout's own face count).
    pub fn below_layout(&self, layout_faces: usize) -> bool {
        match *self {
            Self::Faces(n) => layout_faces as f64 > (1.0 + FACES_TOLERANCE) * n as f64,
            _ => false,
        }
    }

    /// Whether the measured `figures` meet this target (a `Levels` target is met by the level
    /// count, which [`super::refine`] checks itself).
    pub fn met(&self, figures: &Figures) -> bool {
        match *self {
            Self::Levels(_) => false,
            Self::Faces(n) => within_faces(figures.faces, n),
            Self::EdgeLength(l) => figures.edge_length <= l,
            Self::MaxDeviation(d) => figures.hausdorff.is_some_and(|h| h <= d),
        }
    }

    /// The faces a round of splits may grow the mesh to: the count itself for `Faces`, the
    /// count a mesh of even quads with the target edge would have for `EdgeLength` (quads of
    /// side `l` cover the area of `faces` quads of the current mean side `m` with
    /// `faces · (m / l)²`), the cap otherwise; never above `cap`.
    pub fn budget(&self, figures: &Figures, cap: usize) -> usize {
        let budget = match *self {
            Self::Faces(n) => n,
            Self::EdgeLength(l) => {
                let ratio = figures.edge_length / l;
                (figures.faces as f64 * ratio * ratio).ceil().min(cap as f64) as usize
            }
            Self::Levels(_) | Self::MaxDeviation(_) => cap,
        };
        budget.min(cap)
    }
}

/// Whether `faces` is within [`FACES_TOLERANCE`] of `target`.
pub fn within_faces(faces: usize, target: usize) -> bool {
    (faces as f64 - target as f64).abs() <= FACES_TOLERANCE * target as f64
}

/// The figures of a refined mesh a target is judged by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// Faces.
    pub faces: usize,
    /// Mean edge length (each edge once), in mesh units.
    pub edge_length: f64,
    /// Symmetric Hausdorff distance to the surface in its diagonals, when measured.
    pub hausdorff: Option<f64>,
}

/// What a refinement reached beside its target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Reached {
    /// The target asked for.
    pub target: RefineTarget,
    /// Faces of the result.
    pub faces: usize,
    /// Mean edge length of the result (each edge once), in mesh units.
    pub edge_length: f64,
    /// The last Hausdorff distance the refinement measured against its surface (diagonals);
    /// `None` when the target did not need it.
    pub hausdorff: Option<f64>,
    /// Whether the result meets the target (measured on the refinement's own surface).
    pub met: bool,
    /// Whether the face cap stopped the refinement before the target was met.
    pub capped: bool,
    /// Whether the layout alone has more faces than a face target allows (beyond its 10 %):
    /// refinement never merges charts, so no refinement reaches it.
    pub below_layout: bool,
}

/// Mean length of the edges of `mesh`, each undirected edge once; 0 without edges.
pub fn mean_edge_length(mesh: &PolyMesh) -> f64 {
    let mut seen: HashSet<[u32; 2]> = HashSet::with_capacity(2 * mesh.num_faces());
    let mut total = 0.0;
    for face in mesh.faces() {
        for (a, b) in polygon_sides(face) {
            if seen.insert(edge_key(a, b)) {
                total += (mesh.positions[a as usize] - mesh.positions[b as usize]).length();
            }
        }
    }
    if seen.is_empty() {
        0.0
    } else {
        total / seen.len() as f64
    }
}

/// Measures refined meshes for a target: the Hausdorff reference is prepared once, and only
/// for a target that needs it (a million-triangle surface takes a while to sample).
pub struct Meter {
    reference: Option<HausdorffReference>,
}

impl Meter {
    /// A meter for `target` on `surface`, whose triangles `tree` holds.
    pub fn new(target: &RefineTarget, surface: &TriMesh, tree: &Arc<Bvh<[DVec3; 3]>>) -> Self {
        let reference = matches!(target, RefineTarget::MaxDeviation(_))
            .then(|| HausdorffReference::on_mesh(surface, tree.clone(), DEVIATION_SAMPLES));
        Self { reference: reference.flatten() }
    }

    /// Whether the figures include the Hausdorff distance.
    pub fn measures_deviation(&self) -> bool {
        self.reference.is_some()
    }

    /// A lower bound of the Hausdorff distance of `mesh` to the surface, from its face centres
    /// and edge midpoints alone (where a coarse mesh is farthest); 0 when the meter does not
    /// measure the deviation. A fraction of the cost of [`Self::figures`] on a coarse mesh,
    /// whose samples lie far from a fine surface and search much of its tree.
    pub fn deviation_at_least(&self, mesh: &PolyMesh) -> f64 {
        let Some(reference) = &self.reference else { return 0.0 };
        let p = &mesh.positions;
        let mut points = Vec::with_capacity(3 * mesh.num_faces());
        for face in mesh.faces() {
            let n = face.len();
            points.push(face.iter().map(|&v| p[v as usize]).sum::<DVec3>() / n as f64);
            points.extend(polygon_sides(face).map(|(a, b)| 0.5 * (p[a as usize] + p[b as usize])));
        }
        reference.farthest_of(&points)
    }

    /// The figures of `mesh`.
    pub fn figures(&self, mesh: &PolyMesh) -> Figures {
        Figures {
            faces: mesh.num_faces(),
            edge_length: mean_edge_length(mesh),
            hausdorff: self.reference.as_ref().and_then(|r| r.distance(&poly_triangles(mesh))),
        }
    }
}
