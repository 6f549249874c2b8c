//! Extraction tests: oracle fields, file formats, clustering recovers the charts, and the
//! pipeline's round trip on small primitives.

use super::*;
use crate::discretize::{discretize, DiscretizeOptions};
use crate::io::npz::test_files::{npy, npy_raw, zip_stored};
use crate::mesh::shapes::cube;

fn centres(m: &crate::mesh::TriMesh) -> Vec<DVec3> {
    (0..m.num_triangles()).map(|t| m.triangle_positions(t).iter().sum::<DVec3>() / 3.0).collect()
}

#[test]
fn oracle_matches_the_cube_charts() {
    let quad = cube(4);
    let oracle = OracleSource::new(&quad, 130.0).unwrap();
    // Centre of the +z side: CDF 1, chart centre right there.
    let f = oracle.field_at(DVec3::new(0.0, 0.0, 1.0)).unwrap();
    assert!((f.cdf - 1.0).abs() < 1e-9 && f.to_centre.length() < 1e-9, "{f:?}");
    // Near a cube corner: CDF near 0, dual-chart centre is the corner.
    let p = DVec3::new(0.95, 0.95, 1.0);
    let f = oracle.field_at(p).unwrap();
    assert!(f.cdf < 0.06, "{f:?}");
    assert!((p + f.to_dual_centre - DVec3::ONE).length() < 1e-9, "{f:?}");
    // A query off the surface gets offsets anchored at the query.
    let q = DVec3::new(0.3, -0.2, 1.5);
    let f = oracle.field_at(q).unwrap();
    assert!((q + f.to_centre - DVec3::new(0.0, 0.0, 1.0)).length() < 1e-9);
}

#[test]
fn cube_round_trip_clusters_six_charts() {
    let quad = cube(4);
    let (tris, _) = quad.triangulated();
    let r = discretize(&tris, &DiscretizeOptions { target_edge: Some(0.08), ..Default::default() })
        .unwrap();
    let oracle = OracleSource::new(&quad, 130.0).unwrap();
    let fields = oracle.fields(&centres(&r.mesh)).unwrap();
    let c = cluster_faces(&r.mesh, &fields, &r.feature_edges, &ClusterOptions::default()).unwrap();
    assert_eq!(c.count, 6, "seeds {}", c.seeds.len());
    // Every cluster is one cube side: all its faces share the dominant normal axis and sign.
    let side = |t: usize| {
        let [a, b, cc] = r.mesh.triangle_positions(t);
        let n = (b - a).cross(cc - a).normalize();
        let i = n.abs().max_position();
        (i, n[i] > 0.0)
    };
    let mut of_cluster = vec![None; c.count];
    for (t, &k) in c.face_cluster.iter().enumerate() {
        let s = side(t);
        assert_eq!(*of_cluster[k as usize].get_or_insert(s), s, "cluster {k} spans sides");
    }
    // The traced layout is the cube's: six quads on the eight corners, 6 charts, 8 irregular.
    let layout = trace_layout(&r.mesh, &c, &r.feature_edges).unwrap();
    assert_eq!(layout.mesh.num_faces(), 6);
    assert!(layout.mesh.is_all_quad());
    assert_eq!(layout.mesh.num_vertices(), 8);
    for p in &layout.mesh.positions {
        assert!((p.abs() - DVec3::ONE).length() < 1e-9, "corner {p}");
    }
    let analysis =
        crate::metrics::analyze(&layout.mesh, crate::metrics::ComplexMode::Layout).unwrap();
    let m = analysis.components[0].metrics();
    assert_eq!((m.charts, m.irregular_vertices), (6, 8));
    // Sides follow the cube edges: every traced vertex has two coordinates at ±1.
    for side in layout.sides.iter().flatten() {
        for &v in side {
            let p = r.mesh.positions[v as usize];
            assert!(
                p.to_array().iter().filter(|x| (x.abs() - 1.0).abs() < 1e-9).count() >= 2,
                "{p}"
            );
        }
    }
}

#[test]
fn trace_rejects_a_closed_single_cluster() {
    let (tris, _) = cube(2).triangulated();
    let one = Clustering { face_cluster: vec![0; tris.triangles.len()], count: 1, seeds: vec![0] };
    assert!(matches!(trace_layout(&tris, &one, &[]), Err(ExtractError::Layout(_))));
}

#[test]
fn noisy_threshold_still_clusters_without_features() {
    // No feature edges passed: growth must stop at the CDF walls and predicted centres alone.
    let quad = cube(4);
    let (tris, _) = quad.triangulated();
    let r = discretize(&tris, &DiscretizeOptions { target_edge: Some(0.1), ..Default::default() })
        .unwrap();
    let oracle = OracleSource::new(&quad, 130.0).unwrap();
    let fields = oracle.fields(&centres(&r.mesh)).unwrap();
    let c = cluster_faces(&r.mesh, &fields, &[], &ClusterOptions::default()).unwrap();
    assert_eq!(c.count, 6);
    let err = cluster_faces(&r.mesh, &fields[1..], &[], &ClusterOptions::default()).unwrap_err();
    assert!(matches!(err, ExtractError::FieldCount { .. }));
}

#[test]
fn npz_faces_then_vertices() {
    // Two faces, one vertex row appended (dropped), cdf clamped to [0, 1].
    let cdf = npy(&[3, 1], &[0.25, 1.5, 0.0]);
    let dcdf = npy(&[3, 1], &[0.5, 0.1, 0.0]);
    let off = npy(&[3, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0, 0.0, 0.0]);
    let offc = npy(&[3, 3], &[-1.0, -2.0, -3.0, -4.0, -5.0, -6.0, 0.0, 0.0, 0.0]);
    let inv = npy(&[3, 4], &[1.0, 0.0, 0.0, 9.0, 0.0, 1.0, 0.0, 8.0, 0.0, 0.0, 1.0, 7.0]);
    let zip = zip_stored(&[
        ("cdf.npy", cdf),
        ("dcdf.npy", dcdf),
        ("offset.npy", off),
        ("offsetc.npy", offc),
        ("invT.npy", inv),
    ]);
    let f = FileFields::from_npz(&zip, 2, 1).unwrap();
    assert_eq!(f.values.len(), 2);
    assert_eq!(f.values[1].cdf, 1.0);
    assert_eq!(f.values[0].dcdf, 0.5);
    assert_eq!(f.values[1].to_dual_centre, DVec3::new(4.0, 5.0, 6.0));
    assert_eq!(f.values[0].to_centre, DVec3::new(-1.0, -2.0, -3.0));
    assert_eq!(f.inv_t.unwrap()[1][3], 8.0);
    // Wrong mesh size and missing keys are errors, not panics.
    assert!(matches!(FileFields::from_npz(&zip, 5, 1), Err(ExtractError::RowCount { .. })));
    let partial = zip_stored(&[("cdf.npy", npy(&[2], &[0.1, 0.2]))]);
    assert!(matches!(FileFields::from_npz(&partial, 2, 0), Err(ExtractError::MissingKey("dcdf"))));
    assert!(FileFields::from_npz(b"not a zip at all, clearly", 2, 0).is_err());
}

#[test]
fn safetensors_same_keys() {
    use safetensors::tensor::TensorView;
    use safetensors::Dtype;
    let bytes = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let (c, d, o, oc) =
        (bytes(&[0.7, 0.2]), bytes(&[0.1, 0.3]), bytes(&[1.0; 6]), bytes(&[2.0; 6]));
    let views = vec![
        ("cdf", TensorView::new(Dtype::F32, vec![2], &c).unwrap()),
        ("dcdf", TensorView::new(Dtype::F32, vec![2], &d).unwrap()),
        ("offset", TensorView::new(Dtype::F32, vec![2, 3], &o).unwrap()),
        ("offsetc", TensorView::new(Dtype::F32, vec![2, 3], &oc).unwrap()),
    ];
    let file = safetensors::serialize(views, &None).unwrap();
    let f = FileFields::from_safetensors(&file, 2, 4).unwrap();
    assert!((f.values[0].cdf - 0.7).abs() < 1e-6);
    assert_eq!(f.values[1].to_centre, DVec3::splat(2.0));
    assert!(f.inv_t.is_none());
    let pts = vec![DVec3::ZERO; 3];
    assert!(f.fields(&pts).is_err());
}

/// Field files written by Python's `zipfile` (stored, and deflated as `numpy.savez_compressed`
/// writes) and a hand-built safetensors file, all in `tests/data/fields`: the same two faces.
#[test]
fn field_files_written_by_python_read_back() {
    for bytes in [
        &include_bytes!("../../../tests/data/fields/two_faces_stored.npz")[..],
        &include_bytes!("../../../tests/data/fields/two_faces_deflated.npz")[..],
    ] {
        let f = FileFields::from_named_bytes("fields.NPZ", bytes, 2, 1).unwrap();
        let cdf: Vec<f64> = f.values.iter().map(|v| v.cdf).collect();
        assert_eq!(cdf, vec![0.25, 1.0]);
        assert_eq!(f.values[1].dcdf, 0.125);
        assert_eq!(f.values[1].to_dual_centre, DVec3::new(4.0, 5.0, 6.0));
        assert_eq!(f.values[0].to_centre, DVec3::new(-1.0, -2.0, -3.0));
        assert_eq!(f.inv_t.unwrap()[2][3], 7.0);
    }
    let st = include_bytes!("../../../tests/data/fields/two_faces.safetensors");
    let f = FileFields::from_named_bytes("f.safetensors", st, 2, 0).unwrap();
    assert_eq!(f.values.iter().map(|v| v.cdf).collect::<Vec<_>>(), vec![0.75, 0.25]);
    assert_eq!(f.values[0].to_centre, DVec3::splat(2.0));
    assert!(FileFields::from_named_bytes("f.npy", st, 2, 0).is_err());
}

#[test]
fn field_file_errors_name_the_array_and_the_problem() {
    // A float64 cdf of the wrong length, and an integer dcdf: each error names its key.
    let cdf_i8 = npy_raw("{'descr': '<i8', 'fortran_order': False, 'shape': (2,), }", &[0; 16]);
    let zip = zip_stored(&[("cdf.npy", npy(&[2], &[0.5, 0.5])), ("dcdf.npy", cdf_i8)]);
    let err = FileFields::from_npz(&zip, 2, 0).unwrap_err().to_string();
    assert!(err.contains("dcdf.npy") && err.contains("<i8"), "{err}");
    let zip = zip_stored(&[("cdf.npy", npy(&[3], &[0.5; 3]))]);
    let err = FileFields::from_npz(&zip, 2, 0).unwrap_err();
    assert!(
        matches!(err, ExtractError::RowCount { key: "cdf", found: 3, faces: 2, vertices: 0 }),
        "{err}"
    );
    assert!(err.to_string().contains("`cdf` has 3 rows"), "{err}");

    use safetensors::tensor::TensorView;
    use safetensors::Dtype;
    let ints = [0u8; 16];
    let views = vec![("cdf", TensorView::new(Dtype::I64, vec![2], &ints).unwrap())];
    let file = safetensors::serialize(views, &None).unwrap();
    let err = FileFields::from_safetensors(&file, 2, 0).unwrap_err().to_string();
    assert!(err.contains("`cdf`") && err.contains("I64"), "{err}");

    // NaN and ±∞ are errors naming key and row, before the clamp could make ±∞ a plausible
    // 0 or 1; offsets are checked too. Vertex rows past the faces are not read.
    let fields = |cdf: [f32; 3], offsetc: [f32; 9]| {
        zip_stored(&[
            ("cdf.npy", npy(&[3, 1], &cdf)),
            ("dcdf.npy", npy(&[3, 1], &[0.5; 3])),
            ("offset.npy", npy(&[3, 3], &[0.0; 9])),
            ("offsetc.npy", npy(&[3, 3], &offsetc)),
        ])
    };
    for (bad, why) in [
        (f32::INFINITY, "`cdf` row 1 is not finite (inf)"),
        (f32::NEG_INFINITY, "`cdf` row 1 is not finite (-inf)"),
        (f32::NAN, "`cdf` row 1 is not finite (NaN)"),
    ] {
        let err =
            FileFields::from_npz(&fields([0.5, bad, 0.5], [0.0; 9]), 3, 0).unwrap_err().to_string();
        assert!(err.contains(why), "{err}");
    }
    let mut offsetc = [0.0; 9];
    offsetc[7] = f32::NAN;
    let err = FileFields::from_npz(&fields([0.5; 3], offsetc), 3, 0).unwrap_err().to_string();
    assert!(err.contains("`offsetc` row 2 is not finite"), "{err}");
    // Two faces and one vertex: the vertex row may hold anything.
    assert!(FileFields::from_npz(&fields([0.5, 0.5, f32::NAN], [0.0; 9]), 2, 1).is_ok());
}

/// The pipeline and its round trip ([`super::pipeline`],
/// [`super::roundtrip`](mod@super::roundtrip), with its reports, noise and densify choice) on
/// small primitives.
mod pipeline_tests {
    use super::super::chart_size::{median_chart_side, ChartGrading};
    use super::super::densify_choice::quad_layout_defects;
    use super::super::noise::NoisySource;
    use super::super::pipeline::*;
    use super::super::report::*;
    use super::super::roundtrip::*;
    use super::super::{ExtractError, FieldSource, FieldValue, OracleSource};
    use crate::mesh::shapes::*;
    use crate::mesh::{PolyMesh, TriMesh};
    use glam::DVec3;

    /// Coarse discretisation (1/40 of the median chart extent) so debug tests stay quick.
    fn quick(noise: f64) -> RoundTripOptions {
        RoundTripOptions {
            target: DiscretizeTarget::ChartSide(1.0 / 40.0),
            noise,
            hausdorff_samples: 20_000,
            ..Default::default()
        }
    }

    #[test]
    fn cube_round_trip_is_exact() {
        let stages = std::cell::RefCell::new(Vec::new());
        // The published three levels (the default deviation target keeps the exact six quads).
        let mut options = quick(0.0);
        if let Some(r) = options.extract.refine.as_mut() {
            r.target = crate::refine::RefineTarget::Levels(3);
        }
        let r = roundtrip_reporting(&cube(4), &options, &|s| stages.borrow_mut().push(s)).unwrap();
        // Every stage once, in order: one part, so one round of trials, and the plain fields trace.
        let n = r.extraction.surface.num_triangles();
        assert_eq!(
            stages.into_inner(),
            vec![
                Stage::Remesh { triangles: 192, target_edge: r.target_edge },
                Stage::DensifyTrials,
                Stage::Fields { points: n, densify: 0 },
                Stage::Cluster { triangles: n },
                Stage::Layout { clusters: 6 },
                Stage::Refine { faces: 6 },
                Stage::Measure,
            ]
        );
        assert_eq!((r.input.charts, r.input.irregular_vertices), (6, 8));
        assert_eq!((r.output.charts, r.output.irregular_vertices), (6, 8));
        assert_eq!(r.densify, 0, "the cube's six charts need no densification");
        assert_eq!(r.extraction.layout.mesh.num_faces(), 6);
        // Three midpoint levels of six quads: 6 · 4³, all quads.
        assert_eq!((r.output.quads, r.output.non_quads), (384, 0));
        assert_eq!(r.extraction.levels, 3);
        assert!(r.output.s_l >= r.input.s_l - 0.02);
        // Planar sides and exact corners: the refined cube lies on the input surface.
        assert!(r.output.hausdorff < 1e-6, "{}", r.output.hausdorff);
        assert!(r.accepted());
        // Published target 0.2 % of the diagonal is finer than 1/40 of a side; the coarser wins.
        assert!((r.target_edge - 2.0 / 40.0).abs() < 1e-12);
        let s = r.extraction.seconds;
        assert!(s.remesh > 0.0 && s.cluster > 0.0 && s.refine > 0.0, "{s:?}");
    }

    #[test]
    fn thin_torus_round_trip_prefers_the_clean_layout() {
        // A one-chart torus: the plain fields trace a defective layout (faces that are no quads,
        // corners joining two faces) that refines into an all-quad mesh whose loops spiral (S_l 0
        // with `densify: vec![0]` at this resolution); the densified fields trace a clean quad
        // layout, and the round trip takes them although the plain ones trace first.
        let options =
            RoundTripOptions { target: DiscretizeTarget::BboxFraction(0.005), ..quick(0.0) };
        let r = roundtrip(&torus(12, 5, 1.0, 0.2), &options).unwrap();
        assert!(r.densify >= 1, "densify {}", r.densify);
        assert_eq!((r.output.charts, r.output.irregular_vertices), (1, 0));
        assert_eq!(quad_layout_defects(&r.extraction.layout.mesh), 0);
        assert!(r.output.s_l >= r.input.s_l - 0.02, "S_l {} → {}", r.input.s_l, r.output.s_l);
    }

    #[test]
    fn cylinder_round_trip_needs_densified_fields() {
        // One annular chart: plain fields give one cluster that is no disk; densified fields
        // split it into patches that form a proper layout.
        let r = roundtrip(&cylinder(32, 8, 1.0, 2.0), &quick(0.0)).unwrap();
        assert!(r.densify >= 1, "densify {}", r.densify);
        assert_eq!((r.input.charts, r.input.irregular_vertices), (1, 0));
        assert_eq!((r.output.charts, r.output.irregular_vertices), (1, 0));
        assert_eq!(r.output.non_quads, 0);
        assert!(r.output.hausdorff < 0.01, "{}", r.output.hausdorff);
        assert!(r.accepted());
    }

    #[test]
    fn densification_is_chosen_per_part() {
        // A cube (six charts, plain fields) beside a one-chart torus (densified fields only):
        // each part gets its own factor, and the cube's charts stay plain.
        let (c, t) = (cube(4), torus(32, 16, 3.0, 1.0));
        let shift = DVec3::new(10.0, 0.0, 0.0);
        let positions: Vec<DVec3> =
            c.positions.iter().copied().chain(t.positions.iter().map(|&p| p + shift)).collect();
        let base = c.num_vertices() as u32;
        let faces: Vec<Vec<u32>> = c
            .faces()
            .map(<[u32]>::to_vec)
            .chain(t.faces().map(|f| f.iter().map(|&v| v + base).collect()))
            .collect();
        let both = PolyMesh::from_faces(positions, faces);
        let r = roundtrip(&both, &quick(0.0)).unwrap();
        assert_eq!(r.component_densify.len(), 2, "{:?}", r.component_densify);
        assert_eq!(r.component_densify[0], 0, "the cube needs no densification");
        assert!(
            r.component_densify[1] >= 1,
            "the torus needs densification: {:?}",
            r.component_densify
        );
        assert_eq!(
            (r.input.charts, r.input.irregular_vertices),
            (r.output.charts, r.output.irregular_vertices)
        );
        assert_eq!(r.output.non_quads, 0);
    }

    #[test]
    fn grid_round_trip_keeps_the_corners() {
        let r = roundtrip(&grid(6, 4), &quick(0.0)).unwrap();
        assert_eq!((r.input.charts, r.input.irregular_vertices), (1, 4));
        assert_eq!((r.output.charts, r.output.irregular_vertices), (1, 4));
        assert_eq!(r.output.non_quads, 0);
        // The four grid corners are layout corners and stay exactly where they were.
        for c in [
            DVec3::ZERO,
            DVec3::new(6.0, 0.0, 0.0),
            DVec3::new(6.0, 4.0, 0.0),
            DVec3::new(0.0, 4.0, 0.0),
        ] {
            assert!(
                r.extraction.mesh.positions.iter().any(|p| (*p - c).length() < 1e-9),
                "corner {c}"
            );
        }
        assert!(r.accepted());
    }

    #[test]
    fn round_trip_is_invariant_under_rigid_motion_and_scale() {
        // Remeshing orders vertices along a space-filling curve and the sharp-edge test, the
        // seeds and the growth all read coordinates, so a rotated copy is discretised
        // differently; the layout it recovers must not be. Scaled by 3 with an angle that is no
        // symmetry of the L, moved off the origin.
        let m = l_polycube(2);
        let axis = DVec3::new(1.0, 2.0, -0.5).normalize();
        let rotation = glam::DQuat::from_axis_angle(axis, 0.7);
        let mut moved = m.clone();
        for p in &mut moved.positions {
            *p = rotation * (*p * 3.0) + DVec3::new(10.0, -4.0, 2.5);
        }
        let a = roundtrip(&m, &quick(0.0)).unwrap();
        let b = roundtrip(&moved, &quick(0.0)).unwrap();
        assert_eq!((a.input.charts, a.input.irregular_vertices), (14, 12));
        assert_eq!((b.input.charts, b.input.irregular_vertices), (14, 12));
        for r in [&a, &b] {
            assert_eq!((r.output.charts, r.output.irregular_vertices), (14, 12));
            assert_eq!(r.extraction.layout.mesh.num_faces(), 14, "one layout quad per chart");
            assert!(r.accepted(), "{:?}", r.output);
        }
        // Same refinement levels and faces, and the same shape up to the motion: every refined
        // vertex of the moved copy, moved back, lies on the original L (Hausdorff is already in
        // bounding-box diagonals, which the rotation changes, so compare positions instead).
        assert_eq!(a.output.quads, b.output.quads);
        let inverse = rotation.inverse();
        let back: Vec<DVec3> = b
            .extraction
            .mesh
            .positions
            .iter()
            .map(|p| inverse * (*p - DVec3::new(10.0, -4.0, 2.5)) / 3.0)
            .collect();
        let on_l = |p: &DVec3| {
            // The L's surface: within the union of its cells' boxes and on one of its lattice planes.
            let inside = p.z > -1e-6
                && p.z < 1.0 + 1e-6
                && p.x > -1e-6
                && p.y > -1e-6
                && p.x < 2.0 + 1e-6
                && p.y < 2.0 + 1e-6
                && !(p.x > 1.0 + 1e-6 && p.y > 1.0 + 1e-6);
            let plane = [p.x, p.y, p.z].iter().any(|c| (c - c.round()).abs() < 1e-6);
            inside && plane
        };
        let off = back.iter().filter(|p| !on_l(p)).count();
        assert_eq!(off, 0, "{off} of {} refined vertices leave the surface", back.len());
    }

    #[test]
    fn noisy_round_trip_does_not_panic_and_is_seeded() {
        let m = cube(4);
        let a = roundtrip(&m, &RoundTripOptions { seed: 7, ..quick(0.1) });
        let b = roundtrip(&m, &RoundTripOptions { seed: 7, ..quick(0.1) });
        match (&a, &b) {
            (Ok(a), Ok(b)) => {
                assert_eq!(a.output, b.output, "same seed, same result");
                assert_eq!(a.output.non_quads, 0);
            }
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
            _ => panic!("same seed gave different outcomes"),
        }
    }

    /// A source with the same value everywhere, to look at the noise alone.
    struct Constant(f64);

    impl FieldSource for Constant {
        fn fields(&self, points: &[DVec3]) -> Result<Vec<FieldValue>, ExtractError> {
            Ok(vec![
                FieldValue {
                    cdf: self.0,
                    dcdf: self.0,
                    to_centre: DVec3::X,
                    to_dual_centre: DVec3::Y
                };
                points.len()
            ])
        }
    }

    #[test]
    fn noise_is_gaussian_seeded_and_clamped() {
        let pts = vec![DVec3::ZERO; 20_000];
        let mid = Constant(0.5);
        let v = NoisySource { inner: &mid, sigma: 0.1, seed: 3 }.fields(&pts).unwrap();
        let (mean, var) = {
            let xs: Vec<f64> = v.iter().map(|f| f.cdf).collect();
            let m = xs.iter().sum::<f64>() / xs.len() as f64;
            (m, xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / xs.len() as f64)
        };
        assert!((mean - 0.5).abs() < 0.003, "{mean}");
        assert!((var.sqrt() - 0.1).abs() < 0.003, "{}", var.sqrt());
        // CDF and DCDF get independent noise; offsets pass through.
        assert!(v.iter().filter(|f| f.cdf != f.dcdf).count() > 19_000);
        assert!(v.iter().all(|f| f.to_centre == DVec3::X && f.to_dual_centre == DVec3::Y));
        let again = NoisySource { inner: &mid, sigma: 0.1, seed: 3 }.fields(&pts).unwrap();
        assert_eq!(v, again);
        let other = NoisySource { inner: &mid, sigma: 0.1, seed: 4 }.fields(&pts).unwrap();
        assert_ne!(v, other);
        // Near 1, about half the values clamp to exactly 1; nothing leaves [0, 1].
        let top = NoisySource { inner: &Constant(1.0), sigma: 0.1, seed: 3 }.fields(&pts).unwrap();
        let at_one = top.iter().filter(|f| f.cdf == 1.0).count();
        assert!((9_500..10_500).contains(&at_one), "{at_one}");
        assert!(top.iter().all(|f| (0.0..=1.0).contains(&f.cdf) && (0.0..=1.0).contains(&f.dcdf)));
        let zero = NoisySource { inner: &mid, sigma: 0.0, seed: 3 }.fields(&pts).unwrap();
        assert!(zero.iter().all(|f| f.cdf == 0.5));
    }

    #[test]
    fn dropped_clusters_take_the_nearest_layout_face() {
        // A strip of four triangles in clusters 0, 0, 1, 2; cluster 1 has no layout face.
        let mesh = TriMesh {
            positions: (0..6).map(|i| DVec3::new((i / 2) as f64, (i % 2) as f64, 0.0)).collect(),
            triangles: vec![[0, 2, 1], [1, 2, 3], [2, 4, 3], [3, 4, 5]],
        };
        let c = super::super::Clustering {
            face_cluster: vec![0, 0, 1, 2],
            count: 3,
            seeds: vec![0, 2, 3],
        };
        // Layout face 0 is cluster 2, face 1 is cluster 0.
        let tf = triangle_layout_faces(&mesh, &c, &[2, 0]);
        assert_eq!(tf[0], 1);
        assert_eq!(tf[1], 1);
        assert_eq!(tf[3], 0);
        // Triangle 2 touches triangles 1 (face 1) and 3 (face 0) across edges: either is nearest.
        assert!(tf[2] == 0 || tf[2] == 1);
    }

    #[test]
    fn extraction_without_refinement_returns_the_layout() {
        let quad = cube(4);
        let (tris, _) = quad.triangulated();
        let oracle = OracleSource::new(&quad, 130.0).unwrap();
        let mut o = ExtractOptions { refine: None, ..Default::default() };
        o.discretize.as_mut().unwrap().target_edge = Some(0.08);
        let x = extract_quad_mesh(&tris, &oracle, &o).unwrap();
        assert_eq!(x.mesh, x.layout.mesh);
        assert_eq!((x.mesh.num_faces(), x.levels), (6, 0));
        assert_eq!(x.seconds.refine, 0.0);
        // The cube's 12 edges are sharp at 150°: the layout tags all of them.
        assert_eq!(x.mesh_features.len(), 12);
        // Without remeshing the input is used as is, and must be a real mesh.
        let none = ExtractOptions { discretize: None, ..o.clone() };
        let empty = TriMesh { positions: vec![], triangles: vec![] };
        assert!(matches!(extract_quad_mesh(&empty, &oracle, &none), Err(ExtractError::Mesh(_))));
        let bad = ExtractOptions { sharp_angle_deg: 0.0, ..o };
        assert!(extract_quad_mesh(&tris, &oracle, &bad).is_err());
    }

    /// The plain definition the flat-array [`sharp_edges`] must agree with: every edge whose
    /// face normals differ by more than `deviation_deg`, and every edge without exactly two faces.
    fn sharp_edges_by_definition(mesh: &TriMesh, deviation_deg: f64) -> Vec<[u32; 2]> {
        let cos_max = deviation_deg.to_radians().cos();
        let normal = |t: usize| {
            let [a, b, c] = mesh.triangle_positions(t);
            (b - a).cross(c - a).normalize_or_zero()
        };
        let mut faces_of: std::collections::HashMap<[u32; 2], Vec<usize>> = Default::default();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for i in 0..3 {
                faces_of
                    .entry(crate::mesh::edge_key(tri[i], tri[(i + 1) % 3]))
                    .or_default()
                    .push(t);
            }
        }
        let mut out: Vec<[u32; 2]> = faces_of
            .into_iter()
            .filter(|(_, ts)| ts.len() != 2 || normal(ts[0]).dot(normal(ts[1])) < cos_max)
            .map(|(e, _)| e)
            .collect();
        out.sort_unstable();
        out
    }

    #[test]
    fn sharp_edges_match_their_definition() {
        for (m, angle) in [
            (cube(3), 30.0),
            (l_polycube(2), 30.0),
            (cylinder(12, 3, 1.0, 1.0), 20.0),
            (grid(3, 2), 10.0),
            (torus(8, 6, 2.0, 0.5), 50.0),
        ] {
            let (tris, _) = m.triangulated();
            assert_eq!(sharp_edges(&tris, angle), sharp_edges_by_definition(&tris, angle));
        }
        // The cube's 12 edges of 3 segments each, and nothing on the sides.
        assert_eq!(sharp_edges(&cube(3).triangulated().0, 30.0).len(), 36);
        // Three triangles on one edge (non-manifold): that edge once, and every boundary edge.
        let fan = TriMesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, DVec3::new(0.5, -1.0, 0.0)],
            triangles: vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        };
        assert_eq!(sharp_edges(&fan, 10.0), sharp_edges_by_definition(&fan, 10.0));
        assert_eq!(sharp_edges(&fan, 10.0).iter().filter(|e| **e == [0, 1]).count(), 1);
        assert!(sharp_edges(&TriMesh::default(), 10.0).is_empty());
    }

    /// A 2 × 2 × 0.1 slab: two square charts and four narrow side charts.
    fn slab() -> PolyMesh {
        let mut m = cube(4);
        for p in &mut m.positions {
            p.z *= 0.05;
        }
        m
    }

    #[test]
    fn chart_sizing_refines_only_narrow_charts() {
        use super::super::chart_size::chart_face_sizing;
        let m = slab();
        let grading = ChartGrading { edges_across: 8.0, finest: 0.125 };
        let size = chart_face_sizing(&m, 0.5, &grading);
        for (f, s) in m.faces().zip(&size) {
            // Rim faces belong to a side chart 0.1 wide: 0.1 / 8 is below the floor 0.5 / 8.
            // The square faces' charts are 2 wide: 2 / 8.
            let rim = f.iter().any(|&v| m.positions[v as usize].z.abs() < 0.05 - 1e-12);
            let expected = if rim { 0.0625 } else { 0.25 };
            assert!((s - expected).abs() < 1e-12, "face {f:?}: {s}, expected {expected}");
        }
        // Charts wider than eight targets keep the uniform target.
        assert!(chart_face_sizing(&m, 0.01, &grading).iter().all(|&s| s == 0.01));
    }

    #[test]
    fn chart_sizing_follows_a_tapering_chart() {
        use super::super::chart_size::chart_face_sizing;
        use glam::DVec3;
        // One planar strip of four quads, 0.1 wide at x = 0 and doubling at every column.
        let widths = [0.1, 0.2, 0.4, 0.8, 1.6];
        let mut positions = Vec::new();
        for (i, w) in widths.iter().enumerate() {
            positions.push(DVec3::new(i as f64, 0.0, 0.0));
            positions.push(DVec3::new(i as f64, *w, 0.0));
        }
        let faces: Vec<Vec<u32>> =
            (0..4u32).map(|i| vec![2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1]).collect();
        let m = PolyMesh::from_faces(positions, faces.iter());
        let grading = ChartGrading { edges_across: 8.0, finest: 0.125 };
        let size = chart_face_sizing(&m, 0.1, &grading);
        // Each face's width is its mean column height, (w_i + w_i+1) / 2: 0.15, 0.3, 0.6, 1.2,
        // over eight, between the floor 0.0125 and the uniform 0.1.
        let expected = [0.15 / 8.0, 0.3 / 8.0, 0.6 / 8.0, 0.1];
        for (f, (s, e)) in size.iter().zip(expected).enumerate() {
            assert!((s - e).abs() < 1e-12, "face {f}: {s}, expected {e}");
        }
    }

    #[test]
    fn graded_round_trip_keeps_narrow_charts() {
        // At 2 % of the diagonal the slab's sides are under two triangles wide; graded, they get
        // at least 8 target edges (down to 1/8 of the target) and all six charts come back.
        let coarse = RoundTripOptions {
            target: DiscretizeTarget::BboxFraction(0.02),
            hausdorff_samples: 20_000,
            ..Default::default()
        };
        let graded = roundtrip(&slab(), &coarse).unwrap();
        assert_eq!((graded.output.charts, graded.output.irregular_vertices), (6, 8));
        assert_eq!(graded.output.non_quads, 0);
        let uniform =
            roundtrip(&slab(), &RoundTripOptions { grading: None, densify: vec![0], ..coarse });
        let n = |r: &RoundTrip| r.extraction.surface.num_triangles();
        if let Ok(u) = &uniform {
            assert!(n(&graded) > 2 * n(u), "graded {} vs uniform {} triangles", n(&graded), n(u));
        }
    }

    #[test]
    fn clean_quad_layouts() {
        assert_eq!(quad_layout_defects(&cube(2)), 0);
        // Two quads folded onto each other share two edges; each of the four vertices joins
        // those two faces and nothing else.
        let doublet = PolyMesh::from_faces(vec![DVec3::ZERO; 4], [[0u32, 1, 2, 3], [0, 3, 2, 1]]);
        assert_eq!(quad_layout_defects(&doublet), 4);
        // An open grid's corners join one face: legitimate.
        assert_eq!(quad_layout_defects(&grid(3, 2)), 0);
        let mut tri = grid(2, 2);
        tri.push_face(&[0, 1, 4]);
        assert_eq!(quad_layout_defects(&tri), 1);
        assert_eq!(quad_layout_defects(&cube(3)), 0);
    }

    #[test]
    fn input_is_measured_at_the_subdivision_level_nearest_the_output() {
        let c = cube(2); // 24 quads
        let at = |faces| input_at_output_faces(&c, faces).unwrap();
        assert_eq!((at(24).levels, at(24).faces), (0, 24));
        // 400 / 24 = 4^2.03: two levels, 384 faces; 4^2.5 is the boundary between 2 and 3.
        assert_eq!((at(400).levels, at(400).faces), (2, 384));
        assert_eq!(at(24 * 32 - 1).levels, 2);
        assert_eq!(at(24 * 32 + 1).levels, 3);
        assert_eq!(at(usize::MAX).levels, 6);
        assert_eq!(at(0).levels, 0);
        assert_eq!(at(400).s_l, 1.0);
    }

    #[test]
    fn median_chart_extent_of_primitives() {
        assert_eq!(median_chart_side(&cube(4)), Some(2.0));
        // One 6 × 4 chart: the shorter extent.
        assert_eq!(median_chart_side(&grid(6, 4)), Some(4.0));
        assert_eq!(median_chart_side(&PolyMesh::new()), None);
    }
}
