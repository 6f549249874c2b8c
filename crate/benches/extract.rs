//! Benchmark of quad layout extraction (paper section 6.4) at the paper's scale: a 500k-face
//! triangle mesh (the L-shaped polycube remeshed isotropically), oracle fields of its layout
//! densified once (56 charts), then face clustering + layout tracing timed over several runs
//! (the paper reports about 1 s for these; target here 0.25 s), with remeshing, the field
//! queries and refinement timed once each. Run with
//! `cargo bench -p squadgen --bench extract` (`SQUADGEN_BENCH_REPS`, default 7).

use squadgen::discretize::{discretize, DiscretizeOptions};
use squadgen::extract::triangle_centres;
use squadgen::extract::{extract_quad_mesh, ExtractOptions, FieldSource, FileFields, OracleSource};
use squadgen::mesh::shapes;
use squadgen::refine::RefineOptions;
use std::time::Instant;

mod common;
use common::{cpu_seconds, median};

fn main() {
    let reps = std::env::var("SQUADGEN_BENCH_REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(7);
    let target_faces: f64 = std::env::var("SQUADGEN_BENCH_FACES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(500_000.0);
    let quad = shapes::l_polycube(6);
    let (tris, _) = quad.triangulated();
    // Surface area 14: equilateral triangles of edge L cover it with 14 / (√3/4 · L²) faces.
    let edge = (14.0 / (0.25 * 3f64.sqrt() * target_faces)).sqrt();
    let t = Instant::now();
    let surface =
        discretize(&tris, &DiscretizeOptions { target_edge: Some(edge), ..Default::default() })
            .expect("remesh")
            .mesh;
    let t_remesh = t.elapsed().as_secs_f64();
    let oracle = OracleSource::new(&quad, 130.0).expect("oracle").with_densify(1);
    let t = Instant::now();
    let values = oracle.fields(&triangle_centres(&surface)).expect("fields");
    let t_fields = t.elapsed().as_secs_f64();
    let fields = FileFields { values, inv_t: None };
    println!(
        "l_polycube(6) remeshed at edge {edge:.5}: {} triangles, remesh {t_remesh:.2}s, oracle fields {t_fields:.2}s",
        surface.num_triangles()
    );
    let options = ExtractOptions { discretize: None, refine: None, ..Default::default() };
    let (mut cluster, mut layout, mut both) = (Vec::new(), Vec::new(), Vec::new());
    let cpu0 = cpu_seconds();
    let mut last = None;
    for _ in 0..reps {
        let x = extract_quad_mesh(&surface, &fields, &options).expect("extract");
        cluster.push(x.seconds.cluster);
        layout.push(x.seconds.layout);
        both.push(x.seconds.cluster + x.seconds.layout);
        last = Some(x);
    }
    let cpu = match (cpu0, cpu_seconds()) {
        (Some(a), Some(b)) => format!("{:.3}s", (b - a) / reps as f64),
        _ => "n/a".into(),
    };
    let x = last.expect("one run");
    // FNV-1a of the labels: a speed-up of clustering must leave this unchanged.
    let labels_hash = x.clustering.face_cluster.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &k| {
        k.to_le_bytes().iter().fold(h, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
    });
    println!(
        "clustering + layout: median {:.3}s (min {:.3}s, {reps} runs; cluster {:.3}s, layout {:.3}s), CPU {cpu} per run (includes the untimed copy of the surface); {} clusters (labels hash {labels_hash:016x}), {} layout faces, all quad: {}",
        median(both.clone()),
        both.iter().copied().fold(f64::INFINITY, f64::min),
        median(cluster),
        median(layout),
        x.clustering.count,
        x.layout.mesh.num_faces(),
        x.layout.mesh.is_all_quad()
    );
    let refined = ExtractOptions {
        discretize: None,
        refine: Some(RefineOptions::default()),
        ..Default::default()
    };
    let x = extract_quad_mesh(&surface, &fields, &refined).expect("extract + refine");
    println!(
        "refinement: {:.3}s, {} quads after {} levels",
        x.seconds.refine,
        x.mesh.num_faces(),
        x.levels
    );
}
