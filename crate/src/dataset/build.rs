//! The per-item work of both commands: a real pure-quad mesh file (`dataset build`) or a
//! synthetic shape (`dataset synth`) to a manifest row and, when accepted, a sample.

use super::manifest::ManifestRow;
use super::sample::{build_sample, Sample};
use super::synth::{synth_shape, Family};
use super::{derive_seed, DatasetError};
use crate::cdf::prepare_quad_mesh;
use crate::io::read_mesh_path;
use crate::mesh::{check_has_area, PolyMesh};
use crate::metrics::{layout_metrics, ComplexMode, MetricsOptions};
use std::path::Path;

/// What one item gave: its row, and its sample when accepted.
#[derive(Debug)]
pub struct Item {
    /// The manifest row (`shard` filled in by the writer).
    pub row: ManifestRow,
    /// The sample, when accepted.
    pub sample: Option<Sample>,
    /// The synthetic mesh, to keep as OBJ.
    pub mesh: Option<PolyMesh>,
}

fn rejected(source: String, family: &str, e: &DatasetError, faces: Option<usize>) -> Item {
    let row = ManifestRow {
        source,
        family: family.into(),
        accepted: false,
        reason: e.to_string(),
        faces,
        charts: None,
        s_l: None,
        shard: None,
    };
    Item { row, sample: None, mesh: None }
}

/// Input file `path`, index `index` of the sorted input list, into a sample of `points` with
/// seed `derive_seed(seed, index)`; a failure becomes a rejected row with its reason. `repair`
/// as [`prepare_quad_mesh`]'s (weld, drop bad faces, reorient, split non-quads).
pub fn file_item(path: &Path, index: usize, points: usize, seed: u64, repair: bool) -> Item {
    let source = path.display().to_string();
    let mesh =
        match read_mesh_path(path).map_err(|e| DatasetError::Read(e.to_string())).and_then(|m| {
            check_has_area(&m).map_err(|e| DatasetError::Read(e.to_string()))?;
            Ok(prepare_quad_mesh(&m, repair)?.mesh)
        }) {
            Ok(m) => m,
            Err(e) => return rejected(source, "file", &e, None),
        };
    let faces = Some(mesh.num_faces());
    let options = MetricsOptions { mode: ComplexMode::Evaluation, hausdorff_samples: 0 };
    let s_l = match layout_metrics(&mesh, None, &options) {
        Ok(m) => m.totals.s_l,
        Err(e) => return rejected(source, "file", &e.into(), faces),
    };
    match build_sample(&mesh, source.clone(), points, derive_seed(seed, index as u64)) {
        Ok(sample) => Item {
            row: ManifestRow {
                source,
                family: "file".into(),
                accepted: true,
                reason: "ok".into(),
                faces,
                charts: Some(sample.charts as usize),
                s_l: Some(s_l),
                shard: None,
            },
            sample: Some(sample),
            mesh: None,
        },
        Err(e) => rejected(source, "file", &e, faces),
    }
}

/// Synthetic shape `index` of a run: family `families[index % len]`, shape and sample seed
/// `derive_seed(seed, index)`, source `family:seed`.
pub fn synth_item(families: &[Family], index: usize, points: usize, seed: u64) -> Item {
    let family = families[index % families.len()];
    let shape_seed = derive_seed(seed, index as u64);
    let source = format!("{}:{shape_seed}", family.name());
    let shape = match synth_shape(family, shape_seed) {
        Ok(s) => s,
        Err(e) => return rejected(source, family.name(), &e, None),
    };
    match build_sample(&shape.mesh, source.clone(), points, shape_seed) {
        Ok(sample) => Item {
            row: ManifestRow {
                source,
                family: family.name().into(),
                accepted: true,
                reason: "ok".into(),
                faces: Some(shape.mesh.num_faces()),
                charts: Some(sample.charts as usize),
                s_l: Some(shape.metrics.s_l),
                shard: None,
            },
            sample: Some(sample),
            mesh: Some(shape.mesh),
        },
        Err(e) => rejected(source, family.name(), &e, Some(shape.mesh.num_faces())),
    }
}
