//! Round-trip diagnostics of clustering and tracing on the shared B_quad meshes (ignored: heavy)
//! and on primitives: remesh finely, oracle fields at triangle centres, cluster, trace, compare
//! with the oracle's own charts (per-triangle ground truth) and with the input's evaluation-mode
//! chart and irregular-vertex counts, as `squadgen metrics` counts them.

use super::*;
use crate::metrics::{analyze, ComplexMode, ComponentMetrics};
use crate::mesh::bvh::Bvh;
use crate::mesh::{HalfEdgeMesh, PolyMesh, TriMesh};
use crate::discretize::{discretize, DiscretizeOptions};
use rand::SeedableRng;
use std::path::PathBuf;
use std::time::Instant;

#[path = "../../tests/common/shared.rs"]
mod shared_data;
use shared_data::shared_dir as shared;

/// Evaluation-mode (charts, irregular vertices), pooled over components.
pub(super) fn eval_counts(mesh: &PolyMesh) -> Option<(usize, usize)> {
    let a = analyze(mesh, ComplexMode::Evaluation).ok()?;
    let m = ComponentMetrics::pooled(&a.components.iter().map(|c| c.metrics()).collect::<Vec<_>>());
    Some((m.charts, m.irregular_vertices))
}

/// The mesh as the oracle needs it: pure quad (split as QuadQuality does otherwise).
fn pure_quad(mesh: PolyMesh) -> Result<PolyMesh, String> {
    if mesh.is_all_quad() {
        return Ok(mesh);
    }
    let he = HalfEdgeMesh::new(&mesh).map_err(|e| e.to_string())?;
    Ok(crate::metrics::quadify::split_into_quads(&mesh, &he))
}

fn centres(m: &TriMesh) -> Vec<glam::DVec3> {
    (0..m.num_triangles()).map(|t| m.triangle_positions(t).iter().sum::<glam::DVec3>() / 3.0).collect()
}

fn median_edge(m: &PolyMesh) -> f64 {
    let mut l: Vec<f64> = m
        .faces()
        .flat_map(|f| (0..f.len()).map(move |i| (f[i], f[(i + 1) % f.len()])))
        .map(|(a, b)| (m.positions[a as usize] - m.positions[b as usize]).length())
        .collect();
    l.sort_by(f64::total_cmp);
    l[l.len() / 2]
}

/// One round trip's figures.
#[derive(Debug)]
pub(super) struct Trip {
    pub input: (usize, usize),
    pub oracle_charts: usize,
    pub triangles: usize,
    pub seeds: usize,
    pub clusters: usize,
    /// Oracle charts whose triangles' majority cluster holds mostly that chart (1-1 matches).
    pub matched: usize,
    pub traced: Result<(usize, usize, usize, usize), String>,
    pub seconds: [f64; 3],
}

/// Oracle round trip of `quad` at remeshing edge `edge` (absolute), features at
/// `feature_deg` (normal deviation).
pub(super) fn round_trip(quad: &PolyMesh, edge: f64, feature_deg: f64, noise: f64) -> Result<Trip, String> {
    let input = eval_counts(quad).ok_or("input not analysable")?;
    let (tris, _) = quad.triangulated();
    let r = discretize(&tris, &DiscretizeOptions { target_edge: Some(edge), ..Default::default() }).map_err(|e| e.to_string())?;
    let oracle = OracleSource::new(quad, 130.0).map_err(|e| e.to_string())?;
    let c = centres(&r.mesh);
    let mut fields = oracle.fields(&c).map_err(|e| e.to_string())?;
    if noise > 0.0 {
        let mut rng = rand::rngs::StdRng::seed_from_u64(0x2545_f491_4f6c_dd1d);
        for f in &mut fields {
            let (a, b) = squadgen_sampling::standard_normal_pair(&mut rng);
            f.cdf = (f.cdf + noise * a).clamp(0.0, 1.0);
            f.dcdf = (f.dcdf + noise * b).clamp(0.0, 1.0);
        }
    }
    // Ground truth: the oracle chart of every triangle centre.
    let (qt, origin) = quad.triangulated();
    let bvh = Bvh::new((0..qt.num_triangles()).map(|t| qt.triangle_positions(t)).collect());
    let truth: Vec<u32> =
        c.iter().map(|&p| oracle.split().face_chart[origin[bvh.closest(p).unwrap().index as usize] as usize]).collect();
    let features = crate::discretize::feature_edges(&r.mesh, feature_deg);
    let t0 = Instant::now();
    let cl = cluster_faces(&r.mesh, &fields, &features, &ClusterOptions::default()).map_err(|e| e.to_string())?;
    let t1 = Instant::now();
    let traced = trace_layout(&r.mesh, &cl, &features);
    let t2 = Instant::now();
    let nc = oracle.split().charts.len();
    let mut count = vec![0usize; nc * cl.count];
    for (t, &k) in cl.face_cluster.iter().enumerate() {
        count[truth[t] as usize * cl.count + k as usize] += 1;
    }
    let best_of_chart: Vec<usize> = (0..nc).map(|ch| (0..cl.count).max_by_key(|&k| count[ch * cl.count + k]).unwrap()).collect();
    let best_of_cluster: Vec<usize> = (0..cl.count).map(|k| (0..nc).max_by_key(|&ch| count[ch * cl.count + k]).unwrap()).collect();
    let matched = (0..nc).filter(|&ch| best_of_cluster[best_of_chart[ch]] == ch).count();
    if std::env::var_os("SQUADGEN_DIAG_VERBOSE").is_some() {
        let mut size = vec![0usize; cl.count];
        let mut chart_size = vec![0usize; nc];
        for (t, &k) in cl.face_cluster.iter().enumerate() {
            size[k as usize] += 1;
            chart_size[truth[t] as usize] += 1;
        }
        for k in 0..cl.count {
            let ch = best_of_cluster[k];
            if best_of_chart[ch] != k {
                let sv: Vec<(u32, f64, f64)> = cl.seeds.iter().filter(|&&sd| truth[sd as usize] as usize == ch).map(|&sd| (sd, fields[sd as usize].cdf, (c[sd as usize] + fields[sd as usize].to_centre).x)).collect();
                let vals: Vec<f64> = (0..truth.len()).filter(|&t| truth[t] as usize == ch).map(|t| (fields[t].cdf * 100.0).round() / 100.0).collect();
                eprintln!("  seeds in chart: {sv:?} cdf values {vals:?}");
                eprintln!("  extra cluster {k}: {} tris, mostly chart {ch} ({} of its {} tris; that chart's cluster {})", size[k], count[ch * cl.count + k], chart_size[ch], best_of_chart[ch]);
            }
        }
        for ch in 0..nc {
            if best_of_cluster[best_of_chart[ch]] != ch {
                let mx = (0..truth.len()).filter(|&t| truth[t] as usize == ch).map(|t| fields[t].cdf).fold(0.0, f64::max);
                let nseeds = cl.seeds.iter().filter(|&&sd| truth[sd as usize] as usize == ch).count();
                eprintln!("  lost chart {ch}: {} tris, max cdf {mx:.3}, {nseeds} seeds, best cluster {} holds {}", chart_size[ch], best_of_chart[ch], count[ch * cl.count + best_of_chart[ch]]);
            }
        }
        if let Ok(l) = &traced {
            for (f, face) in l.mesh.faces().enumerate() {
                if face.len() != 4 {
                    let k = l.face_cluster[f] as usize;
                    let lens: Vec<usize> = l.sides[f].iter().map(|s| s.len()).collect();
                    eprintln!("  non-quad face {f}: {} corners, cluster {k} ({} tris, chart {}), side lengths {lens:?}", face.len(), size[k], best_of_cluster[k]);
                }
            }
        }
    }
    let traced = traced.map_err(|e| e.to_string()).and_then(|l| {
        let (ch, irr) = eval_counts(&l.mesh).ok_or_else(|| "layout not analysable".to_string())?;
        Ok((ch, irr, l.mesh.num_faces(), l.mesh.num_faces() - l.mesh.face_kind_counts().quads))
    });
    Ok(Trip {
        input,
        oracle_charts: nc,
        triangles: r.mesh.num_triangles(),
        seeds: cl.seeds.len(),
        clusters: cl.count,
        matched,
        traced,
        seconds: [0.0, (t1 - t0).as_secs_f64(), (t2 - t1).as_secs_f64()],
    })
}

/// Prints the per-mesh table; `SQUADGEN_DIAG_DIV` (default 4) triangles per median quad edge.
#[test]
#[ignore = "heavy: remeshes every B_quad mesh finely"]
fn b_quad_round_trip_diagnostic() {
    let dir = shared().join("meshes/B_quad");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("no {}", dir.display());
        return;
    };
    let div: f64 = std::env::var("SQUADGEN_DIAG_DIV").ok().and_then(|s| s.parse().ok()).unwrap_or(4.0);
    let feature: f64 = std::env::var("SQUADGEN_DIAG_FEATURE").ok().and_then(|s| s.parse().ok()).unwrap_or(50.0);
    let noise: f64 = std::env::var("SQUADGEN_DIAG_NOISE").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let only = std::env::var("SQUADGEN_DIAG_ONLY").ok();
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    let (mut same, mut total) = (0, 0);
    for p in &paths {
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
            continue;
        }
        total += 1;
        let quad = match crate::io::read_mesh_path(p).map_err(|e| e.to_string()).and_then(pure_quad) {
            Ok(q) => q,
            Err(e) => {
                eprintln!("{name:28} prepare: {e}");
                continue;
            }
        };
        let edge = median_edge(&quad) / div;
        match round_trip(&quad, edge, feature, noise) {
            Ok(t) => {
                let ok = matches!(t.traced, Ok((c, i, _, _)) if (c, i) == t.input);
                same += ok as usize;
                eprintln!(
                    "{name:28} in {:>4}/{:<4} oracle {:>4} tris {:>7} seeds {:>4} clusters {:>4} matched {:>4} | {} | {:.3}s {:.3}s",
                    t.input.0,
                    t.input.1,
                    t.oracle_charts,
                    t.triangles,
                    t.seeds,
                    t.clusters,
                    t.matched,
                    match &t.traced {
                        Ok((c, i, f, nq)) => format!("out {c:>4}/{i:<4} faces {f} non-quad {nq}{}", if ok { " SAME" } else { "" }),
                        Err(e) => format!("error {e}"),
                    },
                    t.seconds[1],
                    t.seconds[2],
                );
            }
            Err(e) => eprintln!("{name:28} error: {e}"),
        }
    }
    eprintln!("same charts and irregular vertices: {same} of {total}");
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
            assert_eq!((side[0], *side.last().unwrap()), (l.corner_vertex[a as usize], l.corner_vertex[b as usize]));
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
    let features = crate::discretize::feature_edges(&t, 30.0);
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
    let kept: Vec<glam::DVec3> = (0..l.mesh.num_vertices()).filter(|&v| l.feature_vertices[v]).map(|v| l.mesh.positions[v]).collect();
    assert_eq!(kept.len(), 4, "{kept:?}");
    assert!(kept.iter().all(|p| (p.x == 0.0 || p.x == 8.0) && (p.y == 0.0 || p.y == 8.0)));
}

#[test]
fn one_chart_grid_is_one_quad() {
    let g = crate::mesh::shapes::grid(6, 4);
    let (t, c) = clusters_per_quad(&g, |_| 0);
    let l = trace_layout(&t, &c, &crate::discretize::feature_edges(&t, 30.0)).unwrap();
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
        let c: glam::DVec3 = f.iter().map(|&v| band.positions[v as usize]).sum::<glam::DVec3>() / 4.0;
        (c.y.atan2(c.x) > 0.0) as u32
    };
    let (t, c) = clusters_per_quad(&band, side);
    let err = trace_layout(&t, &c, &[]).unwrap_err();
    assert!(matches!(err, ExtractError::Layout(ref m) if m.contains("two boundary arcs")), "{err}");
    // In four patches it is a ring of four quads.
    let quarter = |q: usize| {
        let f = band.face(q);
        let c: glam::DVec3 = f.iter().map(|&v| band.positions[v as usize]).sum::<glam::DVec3>() / 4.0;
        ((c.y.atan2(c.x) + std::f64::consts::PI) / std::f64::consts::FRAC_PI_2).floor().min(3.0) as u32
    };
    let (t, c) = clusters_per_quad(&band, quarter);
    let l = trace_layout(&t, &c, &crate::discretize::feature_edges(&t, 30.0)).unwrap();
    assert_eq!((l.mesh.num_faces(), l.mesh.num_vertices()), (4, 8));
    assert!(l.mesh.is_all_quad());
    assert_eq!(eval_counts(&l.mesh), Some((1, 0)));
    assert_sides_consistent(&l);
}

#[test]
fn densified_cube_fields_give_24_quads() {
    let quad = crate::mesh::shapes::cube(4);
    let (tris, _) = quad.triangulated();
    let r = discretize(&tris, &DiscretizeOptions { target_edge: Some(0.08), ..Default::default() }).unwrap();
    let oracle = OracleSource::new(&quad, 130.0).unwrap();
    let fields = densify::densify_fields(&oracle.fields(&centres(&r.mesh)).unwrap(), 1);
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
