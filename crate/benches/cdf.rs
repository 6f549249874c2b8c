//! Benchmark of the chart-distance-field stage (issue 4): 100k samples with every feature on a
//! ~50k-quad mesh (target under 0.5 s), plus the split itself, densified sampling and
//! farthest-point sampling. Run `cargo bench -p squadgen --bench cdf`; figures go to
//! docs/results/cdf.md by hand.

use squadgen::cdf::{
    farthest_point_sampling, farthest_point_sampling_reference, ChartSplit, DEFAULT_SHARP_ANGLE_DEG,
};
use squadgen::mesh::shapes;
use std::time::Instant;

fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("runs >= 1"))
}

fn main() {
    // A cube with 92 × 92 quads per side: 50,784 quads, 6 charts of 92 × 92 (the flow lines run
    // along grid lines) — and 91 × 91 (49,686 quads), where they run through the middle of faces.
    for k in [92u32, 91] {
        let mesh = shapes::cube(k);
        let (t_split, split) = best_of(3, || {
            ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).expect("cube splits")
        });
        let (t_sample, s) = best_of(5, || split.sample(100_000, 0, 0).expect("samples"));
        let (t_dense, _) = best_of(5, || split.sample(100_000, 0, 2).expect("samples"));
        let (t_fps, idx) = best_of(3, || farthest_point_sampling(&s.position, 4096).expect("fps"));
        let (t_ref, idx_ref) =
            best_of(1, || farthest_point_sampling_reference(&s.position, 4096).expect("fps"));
        assert_eq!(idx, idx_ref, "grid FPS must equal the plain loop");
        println!(
            "cube({k}): {} quads, {} charts, {} sub-quads | layout + split {:.3} s | 100k samples, all features {:.3} s | densify N=2 {:.3} s | FPS 4096 of 100k {:.3} s (plain loop {:.3} s, same indices)",
            mesh.num_faces(),
            split.charts.len(),
            split.cells.len(),
            t_split,
            t_sample,
            t_dense,
            t_fps,
            t_ref
        );
    }
}
