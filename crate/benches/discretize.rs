//! Benchmark of the discretisation every extraction path runs first (paper section 6.4,
//! "Discretization"; issue 27): the L-shaped polycube `l_polycube(6)` remeshed isotropically to
//! about 524k triangles, the mesh of the extraction benchmark, timed alone over several runs with
//! wall and CPU seconds (the build machine is shared, so wall time alone misleads). Run with
//! `cargo bench -p squadgen --no-default-features --bench discretize` (`SQUADGEN_BENCH_REPS`,
//! default 5; `SQUADGEN_BENCH_THREADS` sets rayon's pool size). With
//! `SQUADGEN_BENCH_MESH=quads.obj` it remeshes that quad mesh instead, as `squadgen roundtrip`
//! does by default (0.2 % of the diagonal, graded by the charts).

use squadgen::discretize::{discretize, discretize_piecewise, DiscretizeOptions, Discretized};
use squadgen::extract::chart_size::{chart_triangle_sizing, ChartGrading};
use squadgen::io::read_mesh_path;
use squadgen::mesh::shapes;
use std::time::Instant;

mod common;
use common::{cpu_seconds, median};

fn main() {
    let reps = std::env::var("SQUADGEN_BENCH_REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(5);
    if let Some(n) = std::env::var("SQUADGEN_BENCH_THREADS").ok().and_then(|s| s.parse().ok()) {
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global().expect("rayon pool");
    }
    let file = std::env::var("SQUADGEN_BENCH_MESH").ok();
    let quad = match &file {
        Some(path) => read_mesh_path(path).expect("read the mesh"),
        None => shapes::l_polycube(6),
    };
    let (tris, origin) = quad.triangulated();
    let edge = match &file {
        Some(_) => {
            let (lo, hi) = tris.bounding_box().expect("vertices");
            0.002 * (hi - lo).length()
        }
        // The extraction benchmark's edge: 500k equilateral triangles over the surface area 14.
        None => (14.0 / (0.25 * 3f64.sqrt() * 500_000.0)).sqrt(),
    };
    let options = DiscretizeOptions { target_edge: Some(edge), ..Default::default() };
    let sizing = file
        .as_ref()
        .map(|_| chart_triangle_sizing(&quad, &origin, edge, &ChartGrading::default()));
    let remesh = || -> Discretized {
        match &sizing {
            Some(s) => discretize_piecewise(&tris, &options, s),
            None => discretize(&tris, &options),
        }
        .expect("remesh")
    };
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..reps {
        let (t, c0) = (Instant::now(), cpu_seconds());
        let r = remesh();
        wall.push(t.elapsed().as_secs_f64());
        if let (Some(a), Some(b)) = (c0, cpu_seconds()) {
            cpu.push(b - a);
        }
        last = Some(r);
    }
    let r = last.expect("one run");
    // FNV-1a of the positions' bits and the triangles: a speed-up must leave this unchanged.
    let hash = r
        .mesh
        .positions
        .iter()
        .flat_map(|p| p.to_array().map(f64::to_bits))
        .chain(r.mesh.triangles.iter().flat_map(|t| t.map(u64::from)))
        .fold(0xcbf2_9ce4_8422_2325u64, |h, x| {
            x.to_le_bytes().iter().fold(h, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
        });
    // Where the seconds of the last run went.
    for (k, round) in r.rounds.iter().enumerate() {
        let [s, c, f, p] = round.seconds;
        println!(
            "  round {k}: {} splits {s:.3}s, {} collapses {c:.3}s, {} flips {f:.3}s, relax + project {p:.3}s",
            round.splits, round.collapses, round.flips
        );
    }
    let cpu = if cpu.is_empty() { "n/a".into() } else { format!("{:.2}s", median(cpu)) };
    println!(
        "{} remeshed at edge {edge:.5}: {} triangles (mesh hash {hash:016x}); remesh median {:.2}s wall (min {:.2}s, {reps} runs), CPU {cpu}, {} rayon threads",
        file.as_deref().unwrap_or("l_polycube(6)"),
        r.mesh.num_triangles(),
        median(wall.clone()),
        wall.iter().copied().fold(f64::INFINITY, f64::min),
        rayon::current_num_threads()
    );
}
