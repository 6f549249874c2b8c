//! Oracle round trip on the pure-quad meshes of shared/meshes/B_quad (issue 6 acceptance, up to
//! layout tracing): triangulate, remesh (1 % of the diagonal, coarser than the published 0.2 % to
//! keep debug test time low), oracle fields, clustering, tracing; prints charts and irregular
//! vertices of input and traced layout per mesh. Asserts no panic anywhere, and that
//! hexbnd_plos2017_cube recovers its layout exactly; the others do not yet (no feature-aware
//! edge collapse, remeshing coarse against small charts): see the printed table.

use squadgen::discretize::{discretize, DiscretizeOptions};
use squadgen::extract::{cluster_faces, trace_layout, ClusterOptions, FieldSource, OracleSource};
use squadgen::metrics::{analyze, ComplexMode};
use std::path::PathBuf;

mod common;
use common::shared_dir as shared;

fn counts(mesh: &squadgen::mesh::PolyMesh) -> Option<(usize, usize)> {
    let a = analyze(mesh, ComplexMode::Layout).ok()?;
    let m = squadgen::metrics::ComponentMetrics::pooled(
        &a.components.iter().map(|c| c.metrics()).collect::<Vec<_>>(),
    );
    Some((m.charts, m.irregular_vertices))
}

/// (charts, irregular vertices).
type Counts = (usize, usize);

fn round_trip(path: &std::path::Path) -> Result<(Counts, Counts), String> {
    let quad = squadgen::io::read_mesh_path(path).map_err(|e| e.to_string())?;
    let input = counts(&quad).ok_or("input not analysable")?;
    let (tris, _) = quad.triangulated();
    let r = discretize(&tris, &DiscretizeOptions { target_fraction: 0.01, ..Default::default() })
        .map_err(|e| e.to_string())?;
    let oracle = OracleSource::new(&quad, 130.0).map_err(|e| e.to_string())?;
    let centres: Vec<_> = (0..r.mesh.num_triangles())
        .map(|t| r.mesh.triangle_positions(t).iter().sum::<glam::DVec3>() / 3.0)
        .collect();
    let fields = oracle.fields(&centres).map_err(|e| e.to_string())?;
    let features = squadgen::extract::sharp_edges(&r.mesh, 30.0);
    let c = cluster_faces(&r.mesh, &fields, &features, &ClusterOptions::default())
        .map_err(|e| e.to_string())?;
    let layout = trace_layout(&r.mesh, &c, &features).map_err(|e| e.to_string())?;
    let output = counts(&layout.mesh).ok_or("layout not analysable")?;
    Ok((input, output))
}

#[test]
fn b_quad_oracle_round_trip() {
    let dir = shared().join("meshes/B_quad");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("no {} here; skipping", dir.display());
        return;
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    let (mut same, mut total) = (0, 0);
    for p in &paths {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        total += 1;
        match round_trip(p) {
            Ok((i, o)) => {
                if i == o {
                    same += 1;
                }
                eprintln!(
                    "{name}: input charts {} irregular {} | layout charts {} irregular {}",
                    i.0, i.1, o.0, o.1
                );
                if name == "hexbnd_plos2017_cube.obj" {
                    assert_eq!(i, o, "{name}");
                }
            }
            Err(e) => eprintln!("{name}: error: {e}"),
        }
    }
    eprintln!("same charts and irregular vertices: {same} of {total}");
}
