//! Layout metrics (paper sections 4 and 8) on every ground-truth quad mesh in
//! shared/meshes/B_quad: each must be measured without error, in both base-complex modes, with
//! scores in range and, in layout mode, every chart a 4-sided grid. Prints the table that
//! docs/results/metrics.md records (`cargo test --test metrics_shared -- --nocapture`).

use squadgen::io::read_mesh_path;
use squadgen::metrics::{analyze, ComplexMode, MetricsOptions};
use std::path::PathBuf;

mod common;
use common::shared_dir;

#[test]
fn every_b_quad_mesh_gets_metrics() {
    let dir = shared_dir().join("meshes/B_quad");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("B_quad readable")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(files.len() >= 10, "expected the B_quad set, found {} files", files.len());
    println!("| mesh | faces | quads | non_quads | irregular | charts | layout charts | s_fl | s_el | s_l | s_l (paper) | sj_mean |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let mesh = read_mesh_path(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let eval =
            analyze(&mesh, ComplexMode::Evaluation).unwrap_or_else(|e| panic!("{name}: {e}"));
        let m = eval.metrics(None, MetricsOptions::default().hausdorff_samples).unwrap();
        let layout = analyze(&mesh, ComplexMode::Layout).unwrap_or_else(|e| panic!("{name}: {e}"));
        let lm = layout.metrics(None, 0).unwrap();
        let t = &m.totals;
        assert_eq!(t.faces, mesh.num_faces(), "{name}");
        assert_eq!(t.quads + t.non_quads, t.faces, "{name}");
        for (what, v) in [
            ("s_fl", t.s_fl),
            ("s_el", t.s_el),
            ("s_fl_si", t.s_fl_si),
            ("s_el_si", t.s_el_si),
            ("f_spiral", t.f_spiral),
            ("e_spiral", t.e_spiral),
            ("sj_mean", t.sj_mean),
        ] {
            assert!((0.0..=1.0).contains(&v), "{name}: {what} = {v}");
        }
        assert!(
            t.s_fl <= t.s_fl_si + 1e-12 && t.s_el <= t.s_el_si + 1e-12,
            "{name}: simple loops are a subset"
        );
        assert_eq!(t.s_l, t.s_fl.min(t.s_el));
        assert!(
            t.charts >= 1 && lm.totals.charts >= t.charts,
            "{name}: layout mode only adds cuts"
        );
        for c in &layout.components {
            assert!(
                c.complex.is_quad_layout(),
                "{name}: a layout-mode chart is not a 4-sided grid"
            );
            let cells: usize =
                c.complex.charts().map(|ch| ch.grid.map_or(0, |g| g.cells.len())).sum();
            assert_eq!(cells, c.mesh.num_faces(), "{name}: chart grids cover every face once");
        }
        println!(
            "| {name} | {} | {} | {} | {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
            t.faces,
            t.quads,
            t.non_quads,
            t.irregular_vertices,
            t.charts,
            lm.totals.charts,
            t.s_fl,
            t.s_el,
            t.s_l,
            t.paper.s_l,
            t.sj_mean
        );
    }
}
