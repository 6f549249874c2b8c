//! Round-trip diagnostics of clustering and tracing on the shared B_quad meshes (ignored: heavy)
//! and on primitives: remesh finely, oracle fields at triangle centres, cluster, trace, compare
//! with the oracle's own charts (per-triangle ground truth) and with the input's evaluation-mode
//! chart and irregular-vertex counts, as `squadgen metrics` counts them.

use super::*;
use crate::layout::{analyze, ComplexMode, ComponentMetrics};
use crate::mesh::bvh::Bvh;
use crate::mesh::{HalfEdgeMesh, PolyMesh, TriMesh};
use crate::remesh::{remesh, RemeshOptions};
use std::path::PathBuf;
use std::time::Instant;

fn shared() -> PathBuf {
    std::env::var_os("SQUADGEN_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"))
}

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
    Ok(crate::layout::quadify::split_into_quads(&mesh, &he))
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
    let r = remesh(&tris, &RemeshOptions { target_edge: Some(edge), ..Default::default() }).map_err(|e| e.to_string())?;
    let oracle = OracleSource::new(quad, 130.0).map_err(|e| e.to_string())?;
    let c = centres(&r.mesh);
    let mut fields = oracle.fields(&c).map_err(|e| e.to_string())?;
    if noise > 0.0 {
        let mut s = 0x2545_f491_4f6c_dd1du64;
        let mut gauss = || {
            let mut u = || {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64
            };
            let (a, b) = (u().max(1e-300), u());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        };
        for f in &mut fields {
            f.cdf = (f.cdf + noise * gauss()).clamp(0.0, 1.0);
            f.dcdf = (f.dcdf + noise * gauss()).clamp(0.0, 1.0);
        }
    }
    // Ground truth: the oracle chart of every triangle centre.
    let (qt, origin) = quad.triangulated();
    let bvh = Bvh::new((0..qt.num_triangles()).map(|t| qt.triangle_positions(t)).collect());
    let truth: Vec<u32> =
        c.iter().map(|&p| oracle.split().face_chart[origin[bvh.closest(p).unwrap().index as usize] as usize]).collect();
    let features = crate::remesh::feature_edges(&r.mesh, feature_deg);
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
