//! Benchmark of triangle-to-quad recovery (paper section 7.1; issue 27) on the mesh: a
//! 400 × 250 quad torus (100k quads) with every quad split along a seeded random diagonal (200k
//! triangles). Prints the median of several runs and the time per phase. Run with
//! `cargo bench -p squadgen --no-default-features --bench recover` (`SQUADGEN_BENCH_REPS`,
//! default 7); with `SQUADGEN_BENCH_OBJ=torus.obj` it also writes the mesh, for
//! `squadgen recover torus.obj -o out.obj --json`.

use rand::{rngs::StdRng, SeedableRng};
use squadgen::io::{write_mesh_path, MeshAttributes};
use squadgen::mesh::{shapes, PolyMesh};
use squadgen::recover::{recover, PhaseSeconds, RecoverOptions};
use std::time::Instant;

mod common;
use common::{cpu_seconds, median};

/// The torus of issue 27, each quad split along a random diagonal (seed 27).
fn split_torus() -> PolyMesh {
    shapes::split_quads(&shapes::torus(400, 250, 3.0, 1.0), &mut StdRng::seed_from_u64(27))
}

fn main() {
    let reps = std::env::var("SQUADGEN_BENCH_REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(7);
    let mesh = split_torus();
    if let Ok(path) = std::env::var("SQUADGEN_BENCH_OBJ") {
        write_mesh_path(&path, &mesh, &MeshAttributes::default()).expect("write the torus");
        println!("wrote {path}");
    }
    let opts = RecoverOptions::default();
    let mut runs = Vec::with_capacity(reps);
    let mut phases = Vec::with_capacity(reps);
    let mut last = None;
    let cpu0 = cpu_seconds();
    for _ in 0..reps {
        let t = Instant::now();
        let r = recover(&mesh, &opts).expect("recoverable");
        runs.push(t.elapsed().as_secs_f64());
        phases.push(r.seconds);
        last = Some(r);
    }
    let cpu = match (cpu0, cpu_seconds()) {
        (Some(a), Some(b)) => format!("{:.3}s", (b - a) / reps as f64),
        _ => "n/a".into(),
    };
    let r = last.expect("one run");
    println!(
        "torus 400x250 split: {} triangles -> {} quads, {} left | recover median {:.3}s (min {:.3}s, {reps} runs), CPU {cpu} per run",
        r.triangles_in,
        r.quads_out(),
        r.triangles_left(),
        median(runs.clone()),
        runs.iter().copied().fold(f64::INFINITY, f64::min),
    );
    // Median and least of each phase: on a shared machine the least is the closest to idle.
    let phase = |f: fn(&PhaseSeconds) -> f64| {
        let v: Vec<f64> = phases.iter().map(f).collect();
        format!(
            "{:.3}s ({:.3}s)",
            median(v.clone()),
            v.iter().copied().fold(f64::INFINITY, f64::min)
        )
    };
    println!(
        "phases, median (least): preprocess {} connectivity {} candidates {} grow {} shift {} fallback {} output {}",
        phase(|p| p.preprocess),
        phase(|p| p.connectivity),
        phase(|p| p.candidates),
        phase(|p| p.grow),
        phase(|p| p.shift),
        phase(|p| p.fallback),
        phase(|p| p.output),
    );
}
