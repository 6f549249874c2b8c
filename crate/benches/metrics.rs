//! Benchmark of the section 8 layout metrics (`squadgen metrics` without a reference) on
//! 200k-quad meshes: a 448 × 448 torus and a 183 × 183-per-side cube. Prints per-phase times
//! and the median of several full runs. Run with `cargo bench -p squadgen --bench metrics`.

use squadgen::mesh::{shapes, HalfEdgeMesh, PolyMesh};
use squadgen::metrics::{analyze, scores, BaseComplex, ComplexMode, LoopSet};
use std::time::Instant;

mod common;
use common::{cpu_seconds, median};

fn time<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let out = f();
    (out, t.elapsed().as_secs_f64())
}

fn bench(name: &str, mesh: &PolyMesh, mode: ComplexMode, reps: usize) {
    let (he, t_he) = time(|| HalfEdgeMesh::new(mesh).expect("manifold"));
    let (loops, t_loops) = time(|| LoopSet::trace(&he));
    let (complex, t_complex) = time(|| match mode {
        ComplexMode::Evaluation => BaseComplex::evaluation(&he, &loops),
        ComplexMode::Layout => BaseComplex::layout(&he, &mesh.positions, &loops),
    });
    let (_, t_scores) = time(|| {
        let areas = scores::face_areas(&he, &mesh.positions);
        let s = scores::loop_scores(&he, &mesh.positions, &loops, &areas);
        let sj = scores::scaled_jacobians(&he, &mesh.positions);
        (s.face.total, sj.len())
    });
    let mut runs = Vec::with_capacity(reps);
    let mut last = None;
    let cpu_start = cpu_seconds();
    for _ in 0..reps {
        let (m, t) =
            time(|| analyze(mesh, mode).expect("analysis").metrics(None, 0).expect("metrics"));
        runs.push(t);
        last = Some(m);
    }
    let cpu = match (cpu_start, cpu_seconds()) {
        (Some(a), Some(b)) => format!("{:.3}s", (b - a) / reps as f64),
        _ => "n/a".to_owned(),
    };
    let m = last.expect("at least one run").totals;
    println!(
        "{name} ({mode:?}): {} faces, {} charts, S_l {:.4} | halfedge {:.3}s loops {:.3}s complex {:.3}s scores {:.3}s | full metrics median {:.3}s (min {:.3}s, {} runs), CPU {} per run",
        m.faces,
        complex.num_charts(),
        m.s_l,
        t_he,
        t_loops,
        t_complex,
        t_scores,
        median(runs.clone()),
        runs.iter().copied().fold(f64::INFINITY, f64::min),
        reps,
        cpu
    );
}

fn main() {
    let reps = std::env::var("SQUADGEN_BENCH_REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(7);
    let torus = shapes::torus(448, 448, 3.0, 1.0);
    let cube = shapes::cube(183);
    for mode in [ComplexMode::Evaluation, ComplexMode::Layout] {
        bench("torus 448x448", &torus, mode, reps);
        bench("cube 6x183x183", &cube, mode, reps);
    }
}
