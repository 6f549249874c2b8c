//! Clustering and tracing on known layouts: oracle fields at triangle centres, cluster, trace,
//! and compare with the input's evaluation-mode chart and irregular-vertex counts, as `squadgen
//! metrics` counts them. (The per-mesh diagnostic over a folder is `extract_diagnose trace-dir`
//! in `crate/examples`.)

use super::*;
use crate::discretize::{discretize, DiscretizeOptions};
use crate::mesh::{PolyMesh, TriMesh};
use crate::metrics::{analyze, ComplexMode, ComponentMetrics};

/// Evaluation-mode (charts, irregular vertices), pooled over components.
pub(super) fn eval_counts(mesh: &PolyMesh) -> Option<(usize, usize)> {
    let a = analyze(mesh, ComplexMode::Evaluation).ok()?;
    let m = ComponentMetrics::pooled(&a.components.iter().map(|c| c.metrics()).collect::<Vec<_>>());
    Some((m.charts, m.irregular_vertices))
}

/// Clusters of a triangulated quad mesh given per quad.
fn clusters_per_quad(quad: &PolyMesh, of_quad: impl Fn(usize) -> u32) -> (TriMesh, Clustering) {
    let (t, origin) = quad.triangulated();
    let face_cluster: Vec<u32> = origin.iter().map(|&q| of_quad(q as usize)).collect();
    let count = face_cluster.iter().max().map_or(0, |&m| m as usize + 1);
    (t, Clustering { face_cluster, count, seeds: Vec::new() })
}

/// Every side path starts and ends at its corners, and the two faces of an edge trace it the
/// same way (mirrored).
fn assert_sides_consistent(l: &TracedLayout) {
    let mut seen = std::collections::HashMap::new();
    for (f, face) in l.mesh.faces().enumerate() {
        assert_eq!(l.sides[f].len(), face.len());
        for (i, side) in l.sides[f].iter().enumerate() {
            let (a, b) = (face[i], face[(i + 1) % face.len()]);
            assert_eq!(
                (side[0], *side.last().unwrap()),
                (l.corner_vertex[a as usize], l.corner_vertex[b as usize])
            );
            if let Some(other) = seen.insert((b, a), side.clone()) {
                panic!("edge {a}-{b} traced twice the same way: {other:?}");
            }
        }
    }
    for ((a, b), side) in &seen {
        if let Some(mirror) = seen.get(&(*b, *a)) {
            let rev: Vec<u32> = mirror.iter().rev().copied().collect();
            assert_eq!(&rev, side, "edge {a}-{b}");
        }
    }
}

#[test]
fn split_junction_collapses_to_quads() {
    // Four quadrant clusters of an 8 × 8 grid; the cell below-left of the centre joins the
    // top-left cluster, so the 4-way junction splits into two 3-way ones a cell apart: two
    // pentagons whose shared short edge the collapse removes.
    let g = crate::mesh::shapes::grid(8, 8);
    let (t, c) = clusters_per_quad(&g, |q| {
        let (i, j) = (q % 8, q / 8);
        if (i, j) == (3, 3) {
            2
        } else {
            (i >= 4) as u32 + 2 * (j >= 4) as u32
        }
    });
    let features = crate::extract::sharp_edges(&t, 30.0);
    let l = trace_layout(&t, &c, &features).unwrap();
    assert_eq!(l.mesh.num_faces(), 4);
    assert!(l.mesh.is_all_quad(), "{:?}", l.mesh.faces().collect::<Vec<_>>());
    assert_eq!(l.mesh.num_vertices(), 9);
    assert_eq!(eval_counts(&l.mesh), Some((1, 4)));
    assert_sides_consistent(&l);
    let mut clusters = l.face_cluster.clone();
    clusters.sort_unstable();
    assert_eq!(clusters, vec![0, 1, 2, 3]);
    // The open boundary is a feature line: its 8 layout edges, corners kept at the 4 turns.
    assert_eq!(l.feature_edges.len(), 8);
    let kept: Vec<glam::DVec3> = (0..l.mesh.num_vertices())
        .filter(|&v| l.feature_vertices[v])
        .map(|v| l.mesh.positions[v])
        .collect();
    assert_eq!(kept.len(), 4, "{kept:?}");
    assert!(kept.iter().all(|p| (p.x == 0.0 || p.x == 8.0) && (p.y == 0.0 || p.y == 8.0)));
}

#[test]
fn one_chart_grid_is_one_quad() {
    let g = crate::mesh::shapes::grid(6, 4);
    let (t, c) = clusters_per_quad(&g, |_| 0);
    let l = trace_layout(&t, &c, &crate::extract::sharp_edges(&t, 30.0)).unwrap();
    assert_eq!((l.mesh.num_faces(), l.mesh.num_vertices()), (1, 4));
    assert_sides_consistent(&l);
    assert_eq!(l.sides[0].iter().map(|s| s.len() - 1).sum::<usize>(), 20);
}

#[test]
fn bands_and_tori_are_not_polygons() {
    use crate::mesh::shapes::{cylinder, torus};
    // One chart around a cylinder band, one chart on a torus: no disk.
    for quad in [cylinder(16, 4, 1.0, 2.0), torus(16, 8, 3.0, 1.0)] {
        let (t, c) = clusters_per_quad(&quad, |_| 0);
        assert!(matches!(trace_layout(&t, &c, &[]), Err(ExtractError::Layout(_))));
    }
    // An open cylinder in two patches: both quads would have the same four corners.
    let band = cylinder(16, 4, 1.0, 2.0);
    let side = |q: usize| {
        let f = band.face(q);
        let c: glam::DVec3 =
            f.iter().map(|&v| band.positions[v as usize]).sum::<glam::DVec3>() / 4.0;
        (c.y.atan2(c.x) > 0.0) as u32
    };
    let (t, c) = clusters_per_quad(&band, side);
    let err = trace_layout(&t, &c, &[]).unwrap_err();
    assert!(matches!(err, ExtractError::Layout(ref m) if m.contains("two boundary arcs")), "{err}");
    // In four patches it is a ring of four quads.
    let quarter = |q: usize| {
        let f = band.face(q);
        let c: glam::DVec3 =
            f.iter().map(|&v| band.positions[v as usize]).sum::<glam::DVec3>() / 4.0;
        ((c.y.atan2(c.x) + std::f64::consts::PI) / std::f64::consts::FRAC_PI_2).floor().min(3.0)
            as u32
    };
    let (t, c) = clusters_per_quad(&band, quarter);
    let l = trace_layout(&t, &c, &crate::extract::sharp_edges(&t, 30.0)).unwrap();
    assert_eq!((l.mesh.num_faces(), l.mesh.num_vertices()), (4, 8));
    assert!(l.mesh.is_all_quad());
    assert_eq!(eval_counts(&l.mesh), Some((1, 0)));
    assert_sides_consistent(&l);
}

#[test]
fn densified_cube_fields_give_24_quads() {
    let quad = crate::mesh::shapes::cube(4);
    let (tris, _) = quad.triangulated();
    let r = discretize(&tris, &DiscretizeOptions { target_edge: Some(0.08), ..Default::default() })
        .unwrap();
    let oracle = OracleSource::new(&quad, 130.0).unwrap();
    let fields =
        densify::densify_fields(&oracle.fields(&pipeline::triangle_centres(&r.mesh)).unwrap(), 1);
    let options = densify::densified_options(&ClusterOptions::default());
    let c = cluster_faces(&r.mesh, &fields, &r.feature_edges, &options).unwrap();
    assert_eq!(c.count, 24);
    let l = trace_layout(&r.mesh, &c, &r.feature_edges).unwrap();
    assert_eq!(l.mesh.num_faces(), 24);
    assert!(l.mesh.is_all_quad());
    assert_eq!(eval_counts(&l.mesh), Some((6, 8)));
    // The cube's 12 edges, each split in two, are feature edges; its 8 corners are kept.
    assert_eq!(l.feature_edges.len(), 24);
    assert_eq!(l.feature_vertices.iter().filter(|&&k| k).count(), 8);
    assert_sides_consistent(&l);
}
