use super::*;
use crate::mesh::shapes;

fn box_mesh(size: DVec3) -> TriMesh {
    let (mut tri, _) = shapes::cube(3).triangulated();
    for p in &mut tri.positions {
        *p *= size;
    }
    tri
}

fn coarse() -> PrepareOptions {
    PrepareOptions {
        samples: 3000,
        pca_points: 3000,
        discretize: DiscretizeOptions {
            target_fraction: 0.08,
            iterations: 3,
            ..DiscretizeOptions::default()
        },
        ..PrepareOptions::default()
    }
}

fn d(p: &[f32; 3]) -> DVec3 {
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

#[test]
fn samples_lie_on_the_surface_with_face_normals() {
    let tri = box_mesh(DVec3::new(1.0, 2.0, 4.0));
    let (lo, hi) =
        tri.positions.iter().fold((DVec3::MAX, DVec3::MIN), |(a, b), &p| (a.min(p), b.max(p)));
    let (pts, nrm) = sample_surface(&tri, 2000, 0).unwrap();
    for (p, n) in pts.iter().zip(&nrm) {
        // On a box every point is on a face: one coordinate at its bound, the normal along it.
        let on = (0..3).find(|&k| (p[k] - lo[k]).abs() < 1e-9 || (p[k] - hi[k]).abs() < 1e-9);
        let k = on.expect("sample off the box surface");
        assert!((n.length() - 1.0).abs() < 1e-9 && (n[k].abs() - 1.0).abs() < 1e-9, "{p} {n}");
    }
    // Area weighting: the 2 × 4 faces hold 16 of the 28 area units.
    let big = pts.iter().filter(|p| (p.x.abs() - (hi.x - lo.x) / 2.0).abs() < 1e-9).count();
    assert!((big as f64 / 2000.0 - 16.0 / 28.0).abs() < 0.04, "{big}");
    assert_eq!(sample_surface(&tri, 50, 0).unwrap().0, sample_surface(&tri, 50, 0).unwrap().0);
    assert!(matches!(sample_surface(&TriMesh::default(), 5, 0), Err(RemeshError::NoArea)));
}

#[test]
fn frame_normalises_and_orders_axes_by_variance() {
    let tri = box_mesh(DVec3::new(1.0, 2.0, 4.0));
    let mut moved = tri.clone();
    for p in &mut moved.positions {
        *p = *p * 3.0 + DVec3::new(5.0, -2.0, 7.0);
    }
    let inp = prepare(&moved, &coarse()).unwrap();
    let pts: Vec<DVec3> = inp.points.iter().map(d).collect();
    let n = pts.len() as f64;
    let mean = pts.iter().copied().sum::<DVec3>() / n;
    assert!(mean.length() < 1e-6, "{mean}");
    let r = pts.iter().map(|p| p.length()).fold(0.0, f64::max);
    assert!((r - 1.0 / 0.999).abs() < 1e-5, "{r}");
    let var: Vec<f64> = (0..3).map(|k| pts.iter().map(|p| p[k] * p[k]).sum::<f64>() / n).collect();
    assert!(var[0] < var[1] && var[1] < var[2], "{var:?}");
    // The PCA matrix is orthonormal and each column's largest entry is positive.
    let m = inp.frame.pca;
    assert!((m.transpose() * m - DMat3::IDENTITY).to_cols_array().iter().all(|v| v.abs() < 1e-9));
    for c in 0..3 {
        let col = m.col(c);
        let big = (0..3).max_by(|&a, &b| col[a].abs().total_cmp(&col[b].abs())).unwrap();
        assert!(col[big] > 0.0);
    }
    // invT maps the network frame back: original = invT[:, :3] · v + invT[:, 3].
    let inv = inp.frame.inv_t();
    let back = |v: DVec3| {
        DVec3::from_array(std::array::from_fn(|r| {
            inv[r][0] * v.x + inv[r][1] * v.y + inv[r][2] * v.z + inv[r][3]
        }))
    };
    let (raw, _) = sample_surface(&moved, 5, 0).unwrap();
    for (q, p) in inp.points.iter().zip(&raw) {
        assert!((back(d(q)) - *p).length() < 1e-5, "{q:?} {p}");
    }
    // Queries are the remesh's triangle centres, inside the unit ball.
    assert_eq!(inp.queries.len(), inp.surface.num_triangles());
    assert!(inp.queries.iter().all(|q| d(q).length() <= 1.0 / 0.999 + 1e-6));
}

#[test]
fn inputs_do_not_change_under_rigid_motion_up_to_axis_signs() {
    let tri = box_mesh(DVec3::new(1.0, 2.0, 4.0));
    let rot = DMat3::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 0.7);
    let mut moved = tri.clone();
    for p in &mut moved.positions {
        *p = rot * *p + DVec3::new(-3.0, 1.0, 2.0);
    }
    let opt = PrepareOptions {
        discretize: DiscretizeOptions {
            target_fraction: 0.2,
            iterations: 1,
            ..DiscretizeOptions::default()
        },
        ..coarse()
    };
    let a = prepare(&tri, &opt).unwrap();
    let b = prepare(&moved, &opt).unwrap();
    // Same triangles, same seeds: the same surface points, so the network frame differs at most
    // by the sign of each principal axis (sklearn's sign rule looks at world coordinates).
    let signs: Vec<f64> =
        (0..3).map(|k| (a.points[0][k] * b.points[0][k]).signum() as f64).collect();
    for (set_a, set_b) in [(&a.points, &b.points), (&a.normals, &b.normals)] {
        for (p, q) in set_a.iter().zip(set_b.iter()) {
            for k in 0..3 {
                assert!((p[k] as f64 - signs[k] * q[k] as f64).abs() < 1e-4, "{p:?} {q:?}");
            }
        }
    }
}

#[test]
fn fields_map_back_and_round_trip_through_safetensors() {
    let tri = box_mesh(DVec3::new(1.0, 2.0, 4.0));
    let inp = prepare(&tri, &coarse()).unwrap();
    let rows = inp.surface.num_triangles();
    let mut fields = NetFields::new();
    fields.insert("cdf".into(), (1, (0..rows).map(|i| (i % 10) as f32 / 10.0).collect()));
    fields.insert("dcdf".into(), (1, vec![0.25; rows]));
    fields.insert("offset".into(), (3, (0..3 * rows).map(|i| (i % 3) as f32 * 0.01).collect()));
    fields.insert("offsetc".into(), (3, vec![0.02; 3 * rows]));
    let arrays = field_arrays(&inp.frame, &fields, rows).unwrap();
    let want = inp.frame.pca * DVec3::new(0.0, 0.01, 0.02) * inp.frame.scale;
    let got =
        DVec3::new(arrays["offset"].data[0], arrays["offset"].data[1], arrays["offset"].data[2]);
    assert!((got - want).length() < 1e-7, "{got} {want}");
    // Offsets scale with the mesh: |offset| in mesh units = scale · |offset| in net units.
    assert!((got.length() - inp.frame.scale * DVec3::new(0.0, 0.01, 0.02).length()).abs() < 1e-7);
    let bytes = field_safetensors(&inp.frame, &fields, rows).unwrap();
    let file = FileFields::from_safetensors(&bytes, rows, inp.surface.num_vertices()).unwrap();
    let src = field_source(&inp.frame, &fields, &inp.surface).unwrap();
    assert_eq!(file.values.len(), rows);
    for (a, b) in file.values.iter().zip(&src.values) {
        assert!(
            (a.cdf - b.cdf).abs() < 1e-6 && (a.to_dual_centre - b.to_dual_centre).length() < 1e-6
        );
    }
    let inv = file.inv_t.unwrap();
    assert!((inv[0][3] - inp.frame.centre.x).abs() < 1e-6);
    // A missing or mis-sized output is a typed error, not a panic.
    let mut short = fields.clone();
    short.get_mut("offsetc").unwrap().1.pop();
    assert!(matches!(field_arrays(&inp.frame, &short, rows), Err(RemeshError::Fields(_))));
    short.remove("cdf");
    assert!(field_arrays(&inp.frame, &short, rows).unwrap_err().to_string().contains("cdf"));
    let s = summarize_fields(&fields);
    assert_eq!(s["cdf"].count, rows);
    assert!((s["dcdf"].mean - 0.25).abs() < 1e-9);
}

#[test]
fn pca_of_a_known_ellipsoid() {
    // Points along the axes with variances 1 (x), 9 (y), 4 (z): least → most = x, z, y.
    let mut pts = Vec::new();
    for s in [-1.0, 1.0] {
        pts.push(DVec3::new(s, 0.0, 0.0));
        pts.push(DVec3::new(0.0, 3.0 * s, 0.0));
        pts.push(DVec3::new(0.0, 0.0, 2.0 * s));
    }
    let m = pca_matrix(&pts);
    assert!((m.col(0) - DVec3::X).length() < 1e-9, "{m}");
    assert!((m.col(1) - DVec3::Z).length() < 1e-9, "{m}");
    assert!((m.col(2) - DVec3::Y).length() < 1e-9, "{m}");
}

#[cfg(feature = "nets")]
mod with_nets {
    use super::*;
    use crate::remesh::generate::{generate, Models};
    use squadgen_nets::pipeline::GenerateOptions;
    use squadgen_nets::sampler::Sampler;
    use std::path::PathBuf;

    fn parity() -> PathBuf {
        crate::shared_data::shared_dir().join("parity")
    }

    #[test]
    fn reduced_fixture_weights_generate_fields_of_the_right_shape() {
        let dir = parity();
        assert!(
            dir.join("sqvae_weights.safetensors").is_file(),
            "no parity fixtures at {} (set SQUADGEN_SHARED)",
            dir.display()
        );
        let cfg = squadgen_nets::NetsConfig::resolve(dir.to_str().unwrap()).unwrap();
        let ctx = squadgen_nets::Ctx::new(
            squadgen_nets::device(squadgen_nets::BackendKind::Ndarray).unwrap(),
        );
        let models = Models::load(
            &cfg,
            &dir.join("sqvae_weights.safetensors"),
            &dir.join("sqdiffuse_weights.safetensors"),
            &ctx,
        )
        .unwrap();
        // The Geom-AE-only checkpoint is not the joint one: a typed key mismatch, no panic.
        let wrong = Models::load(
            &cfg,
            &dir.join("geom_ae_weights.safetensors"),
            &dir.join("sqdiffuse_weights.safetensors"),
            &ctx,
        );
        assert!(wrong.err().unwrap().to_string().contains("geom_ae_weights"));
        let tri = box_mesh(DVec3::new(1.0, 2.0, 4.0));
        let inp = prepare(&tri, &coarse()).unwrap();
        let opt = GenerateOptions {
            num_latents: 64,
            sampler: Sampler::Euler { steps: 2 },
            ..GenerateOptions::default()
        };
        let (fields, stats) = generate(&ctx, &models, &inp, &opt).unwrap();
        assert_eq!(stats.evaluations, 2);
        let rows = inp.queries.len();
        for (k, w) in [("cdf", 1), ("dcdf", 1), ("offset", 3), ("offsetc", 3)] {
            assert_eq!(fields[k].0, w, "{k}");
            assert_eq!(fields[k].1.len(), rows * w, "{k}");
        }
        let src = field_source(&inp.frame, &fields, &inp.surface).unwrap();
        // Random-ish weights give fields with no meaning; extraction may refuse them, but only
        // with a typed error.
        let options = crate::extract::ExtractOptions { discretize: None, ..Default::default() };
        match crate::extract::extract_quad_mesh(&inp.surface, &src, &options) {
            Ok(x) => assert!(x.mesh.num_faces() > 0),
            Err(e) => assert!(!e.to_string().is_empty()),
        }
        let again = generate(&ctx, &models, &inp, &opt).unwrap().0;
        assert_eq!(summarize_fields(&fields), summarize_fields(&again));
    }
}
