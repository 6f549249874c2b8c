//! Refinement towards the targets other than a level count (face count, edge length,
//! deviation bound) on layouts whose surfaces are known: the result meets the target or says
//! that the cap stopped it, stays all-quad, and keeps the layout's charts and irregular
//! vertices.

use super::target::{mean_edge_length, within_faces};
use super::*;
use crate::extract::OutputSummary;
use crate::mesh::shapes;

/// Charts and irregular vertices of `mesh` (section 8's base complex, as the reports count
/// them).
fn structure(mesh: &PolyMesh, surface: &TriMesh) -> (usize, usize) {
    let o = OutputSummary::measure(mesh, surface, 1_000).unwrap();
    (o.charts, o.irregular_vertices)
}

/// A coarse layout on a fine surface of the same shape.
struct Case {
    name: &'static str,
    layout: PolyMesh,
    fixed: Vec<bool>,
    surface: TriMesh,
}

impl Case {
    fn torus() -> Self {
        let layout = shapes::torus(6, 4, 2.0, 0.7);
        let fixed = vec![false; layout.num_vertices()];
        Self {
            name: "torus",
            layout,
            fixed,
            surface: shapes::torus(96, 48, 2.0, 0.7).triangulated().0,
        }
    }

    fn cylinder() -> Self {
        // Long (height 8, radius 1) so that the directions need very different edge lengths.
        let layout = shapes::cylinder(4, 1, 1.0, 8.0);
        let fixed = vec![false; layout.num_vertices()];
        Self {
            name: "cylinder",
            layout,
            fixed,
            surface: shapes::cylinder(128, 64, 1.0, 8.0).triangulated().0,
        }
    }

    fn cube() -> Self {
        let layout = shapes::cube(1);
        Self {
            name: "cube",
            layout,
            fixed: vec![true; 8],
            surface: shapes::cube(8).triangulated().0,
        }
    }

    fn run(&self, target: RefineTarget, max_faces: usize) -> Refined {
        let input = LayoutInput {
            mesh: &self.layout,
            feature_edges: &[],
            fixed: &self.fixed,
            side_paths: None,
        };
        let t = Target { surface: &self.surface, surface_features: &[], triangle_face: None };
        let options = RefineOptions { target, max_faces, ..RefineOptions::default() };
        refine(&input, &t, &options).unwrap()
    }

    /// Runs `target` and checks what every target keeps: all quads, the layout's charts and
    /// irregular vertices, the face cap, and a report that matches the mesh.
    fn check(&self, target: RefineTarget, max_faces: usize) -> Refined {
        let r = self.run(target, max_faces);
        let name = self.name;
        assert!(r.mesh.is_all_quad(), "{name} {target:?}");
        assert!(r.mesh.num_faces() <= max_faces, "{name} {target:?}: {}", r.mesh.num_faces());
        assert_eq!(
            structure(&r.mesh, &self.surface),
            structure(&self.layout, &self.surface),
            "{name} {target:?}: charts and irregular vertices"
        );
        assert_eq!(r.reached.target, target);
        assert_eq!(r.reached.faces, r.mesh.num_faces());
        assert!((r.reached.edge_length - mean_edge_length(&r.mesh)).abs() < 1e-12);
        r
    }
}

#[test]
fn a_face_target_is_met_within_ten_percent() {
    for case in [Case::torus(), Case::cylinder(), Case::cube()] {
        for n in [300, 1000, 2500] {
            let r = case.check(RefineTarget::Faces(n), 20_000);
            let faces = r.mesh.num_faces();
            assert!(within_faces(faces, n), "{} {n}: {faces} faces", case.name);
            assert!(r.reached.met && !r.reached.capped, "{} {n}: {:?}", case.name, r.reached);
        }
    }
}

#[test]
fn a_deviation_bound_is_met_or_the_cap_is_reported() {
    for case in [Case::torus(), Case::cylinder()] {
        let surface_tris: Vec<_> =
            (0..case.surface.num_triangles()).map(|t| case.surface.triangle_positions(t)).collect();
        for d in [0.005, 0.002] {
            let r = case.check(RefineTarget::MaxDeviation(d), 20_000);
            let h = r.reached.hausdorff.unwrap();
            assert!(r.reached.met && h <= d, "{} {d}: {:?}", case.name, r.reached);
            // The refinement's measure agrees with the evaluation's.
            let tris = crate::metrics::hausdorff::poly_triangles(&r.mesh);
            let e = crate::metrics::hausdorff::hausdorff_distance(&tris, &surface_tris, 100_000)
                .unwrap();
            assert!((e - h).abs() < 1e-12, "{} {d}: {e} vs {h}", case.name);
        }
        // Far below what the cap allows: the cap stops it and the report says so.
        let r = case.check(RefineTarget::MaxDeviation(1e-6), 800);
        assert!(r.reached.capped && !r.reached.met, "{}: {:?}", case.name, r.reached);
        assert!(r.mesh.num_faces() > 400, "{}: the cap's budget is used", case.name);
    }
}

#[test]
fn a_flat_layout_needs_no_refinement_for_a_deviation_bound() {
    // The cube's six quads lie on its faces: the bound holds before any step.
    let r = Case::cube().check(RefineTarget::MaxDeviation(0.002), 20_000);
    assert_eq!((r.levels, r.sheet_rounds, r.mesh.num_faces()), (0, 0, 6));
    assert!(r.reached.met && !r.reached.capped);
}

#[test]
fn an_edge_length_target_is_met() {
    for case in [Case::torus(), Case::cylinder(), Case::cube()] {
        for l in [0.2, 0.07] {
            let r = case.check(RefineTarget::EdgeLength(l), 20_000);
            assert!(r.reached.edge_length <= l, "{} {l}: {:?}", case.name, r.reached);
            assert!(r.reached.met, "{} {l}", case.name);
            // Not far past it either: the last step at most halves the longest edges.
            assert!(r.reached.edge_length > 0.4 * l, "{} {l}: {:?}", case.name, r.reached);
        }
    }
}

#[test]
fn deviation_splits_go_where_the_surface_bends() {
    // A cylinder side: curved around, straight along the axis. The deviation target splits the
    // sheets that cut across the curve, so the edges along the axis stay long.
    let case = Case::cylinder();
    let r = case.check(RefineTarget::MaxDeviation(0.002), 20_000);
    let (mut along, mut around) = (Vec::new(), Vec::new());
    for f in r.mesh.faces() {
        for i in 0..4 {
            let (a, b) =
                (r.mesh.positions[f[i] as usize], r.mesh.positions[f[(i + 1) % 4] as usize]);
            let d = b - a;
            if d.z.abs() > 0.9 * d.length() {
                along.push(d.length());
            } else if d.z.abs() < 0.1 * d.length() && a.x.hypot(a.y) > 0.999 {
                around.push(d.length());
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(!along.is_empty() && !around.is_empty());
    assert!(
        mean(&along) > 3.0 * mean(&around),
        "along the axis {} vs around {}",
        mean(&along),
        mean(&around)
    );
}

#[test]
fn a_face_target_below_the_layout_keeps_the_layout() {
    let r = Case::cube().check(RefineTarget::Faces(3), 20_000);
    assert_eq!(r.mesh.num_faces(), 6);
    assert!(!r.reached.met && !r.reached.capped && r.reached.below_layout, "{:?}", r.reached);
    // Within the target's 10 % the layout is not below it: 6 faces meet a target of 6, and a
    // larger target is reached by refinement.
    assert!(!RefineTarget::Faces(6).below_layout(6) && RefineTarget::Faces(5).below_layout(6));
    let r = Case::cube().check(RefineTarget::Faces(24), 20_000);
    assert!(r.reached.met && !r.reached.below_layout, "{:?}", r.reached);
    assert!(!RefineTarget::MaxDeviation(1e-9).below_layout(1_000_000));
}

#[test]
fn the_default_target_is_the_deviation_bound() {
    assert_eq!(RefineOptions::default().target, RefineTarget::MaxDeviation(0.005));
    let r = Case::torus().check(RefineOptions::default().target, 20_000);
    assert!(r.reached.met && r.reached.hausdorff.unwrap() <= 0.005, "{:?}", r.reached);
}

#[test]
fn targets_parse_as_the_cli_names_them_with_their_ranges() {
    let parse = |k: &str, v: &str| RefineTarget::parse(k, v, 2.0);
    assert_eq!(parse("levels", "0"), Ok(RefineTarget::Levels(0)));
    assert_eq!(parse("levels", "16"), Ok(RefineTarget::Levels(16)));
    assert_eq!(parse("faces", " 5000 "), Ok(RefineTarget::Faces(5000)));
    assert_eq!(parse("edge", "0.05"), Ok(RefineTarget::EdgeLength(0.05)));
    assert_eq!(parse("edge", "1%"), Ok(RefineTarget::EdgeLength(0.02)));
    assert_eq!(parse("max-deviation", "0.002"), Ok(RefineTarget::MaxDeviation(0.002)));
    assert_eq!(parse("levels", "17"), Err("17 is not in 0..=16".to_owned()));
    assert_eq!(parse("faces", "0"), Err("0 is not in 1..=10000000".to_owned()));
    assert_eq!(parse("faces", "1.5"), Err("\"1.5\" is not a whole number".to_owned()));
    assert_eq!(parse("edge", "101%"), Err("101 is not in (0, 100]".to_owned()));
    assert_eq!(parse("edge", "-1"), Err("-1 is not a positive finite length".to_owned()));
    assert_eq!(parse("max-deviation", "0"), Err("0 is not in (0, 1]".to_owned()));
    assert_eq!(parse("max-deviation", "NaN"), Err("NaN is not in (0, 1]".to_owned()));
    assert!(parse("hausdorff", "0.1").unwrap_err().contains("not a refinement target"));
}
