//! Tests of the dataset stage: the synthetic families' known layouts, the shard round trip
//! through the safetensors reader, and determinism.

use super::build::{file_item, synth_item};
use super::sample::{build_sample, net_surface, udf};
use super::*;
use crate::cdf::OFFSET_NAMES;
use crate::mesh::{shapes, HalfEdgeMesh};
use crate::metrics::{layout_metrics, MetricsOptions};
use glam::DVec3;
use safetensors::{Dtype, SafeTensors};

fn f32s(st: &SafeTensors, name: &str) -> Vec<f32> {
    let t = st.tensor(name).unwrap();
    assert_eq!(t.dtype(), Dtype::F32, "{name}");
    t.data().chunks(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect()
}

fn i32s(st: &SafeTensors, name: &str) -> Vec<i32> {
    let t = st.tensor(name).unwrap();
    assert_eq!(t.dtype(), Dtype::I32, "{name}");
    t.data().chunks(4).map(|b| i32::from_le_bytes(b.try_into().unwrap())).collect()
}

#[test]
fn every_family_gives_a_simple_manifold_quad_layout() {
    for family in Family::ALL {
        for seed in [1u64, 2, 3] {
            let s = synth_shape(family, seed).unwrap_or_else(|e| panic!("{family:?} {seed}: {e}"));
            let he = HalfEdgeMesh::new(&s.mesh).unwrap();
            assert_eq!(he.euler_characteristic(), s.expected.euler, "{family:?} {seed}");
            assert_eq!(he.boundary_loops().len(), s.expected.boundaries, "{family:?} {seed}");
            assert!(s.mesh.faces().all(|f| f.len() == 4));
            let m = layout_metrics(&s.mesh, None, &MetricsOptions::default()).unwrap().totals;
            assert_eq!((m.non_quads, m.s_l), (0, 1.0), "{family:?} {seed}");
            if let Some(c) = s.expected.charts {
                assert_eq!(m.charts, c, "{family:?} {seed}");
            }
            if let Some(i) = s.expected.irregular {
                assert_eq!(m.irregular_vertices, i, "{family:?} {seed}");
            }
            let faces = s.mesh.num_faces();
            assert!((100..=6000).contains(&faces), "{family:?} {seed}: {faces} faces");
        }
    }
}

#[test]
fn known_layouts_by_construction() {
    // A 2 × 1 × 1 box of cells is a box: six charts, eight corners of valence 3.
    let b = shapes::polycube(&[[0, 0, 0], [1, 0, 0]], 3);
    let m = layout_metrics(&b, None, &MetricsOptions::default()).unwrap().totals;
    assert_eq!((b.num_faces(), m.charts, m.irregular_vertices, m.s_l), (90, 6, 8, 1.0));
    // A capped tube is a topological cube with caps that are single charts.
    let t = shapes::capped_tube(3, 5, |t, phi, rho| {
        DVec3::new(rho * phi.cos(), rho * phi.sin(), 2.0 * t)
    });
    let he = HalfEdgeMesh::new(&t).unwrap();
    assert_eq!((t.num_faces(), he.euler_characteristic()), (2 * 9 + 12 * 5, 2));
    let m = layout_metrics(&t, None, &MetricsOptions::default()).unwrap().totals;
    assert_eq!((m.charts, m.irregular_vertices, m.s_l), (6, 8, 1.0));
    let volume: f64 = t
        .faces()
        .map(|f| {
            let p = |i: usize| t.positions[f[i] as usize];
            (p(0).dot(p(1).cross(p(2))) + p(0).dot(p(2).cross(p(3)))) / 6.0
        })
        .sum();
    // Outward, and close to the cylinder's π r² h (the polygonal section is a bit smaller).
    assert!(
        volume > 0.9 * std::f64::consts::PI * 2.0 && volume < std::f64::consts::PI * 2.0,
        "{volume}"
    );
    // Cells meeting along an edge only are not a manifold.
    assert!(HalfEdgeMesh::new(&shapes::polycube(&[[0, 0, 0], [1, 1, 0]], 2)).is_err());
    // A ring of eight cells has genus 1.
    let ring: Vec<[i32; 3]> =
        (0..3).flat_map(|x| (0..3).map(move |y| [x, y, 0])).filter(|c| *c != [1, 1, 0]).collect();
    let he = HalfEdgeMesh::new(&shapes::polycube(&ring, 2)).unwrap();
    assert_eq!(he.euler_characteristic(), 0);
}

#[test]
fn same_seed_same_shape_other_seed_other_shape() {
    for family in Family::ALL {
        let a = synth_shape(family, 7).unwrap();
        let b = synth_shape(family, 7).unwrap();
        let c = synth_shape(family, 8).unwrap();
        let obj = |m: &crate::mesh::PolyMesh| crate::io::write_obj("x.obj", m).unwrap();
        assert_eq!(obj(&a.mesh), obj(&b.mesh), "{family:?}");
        assert_ne!(obj(&a.mesh), obj(&c.mesh), "{family:?}");
    }
}

#[test]
fn shard_round_trip_through_the_safetensors_reader() {
    let p = 256;
    let cube = shapes::cube(3);
    let a = build_sample(&cube, "cube".into(), p, 11).unwrap();
    let b = synth_item(&[Family::Revolved], 0, p, 5).sample.unwrap();
    let bytes = shard_bytes(&[a.clone(), b.clone()], p, 5).unwrap();
    let dir = std::env::temp_dir().join(format!("squadgen-dataset-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("shard-00000.safetensors");
    std::fs::write(&path, &bytes).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let st = SafeTensors::deserialize(&bytes).unwrap();
    let (q, f) = (p / 2, p.min(MAX_FPS));
    let mut names: Vec<String> = st.names().into_iter().cloned().collect();
    names.sort();
    assert_eq!(names, TENSOR_NAMES.to_vec());
    for name in TENSOR_NAMES {
        let want: Vec<usize> = match name {
            "cdf" | "dcdf" => vec![2, p, 1],
            "udf_near" => vec![2, q, 1],
            "udf_box" => vec![2, q / 2, 1],
            "xyz_near" => vec![2, q, 3],
            "xyz_box" => vec![2, q / 2, 3],
            "fps" => vec![2, f],
            "inv_t" => vec![2, 3, 4],
            "charts" | "faces" => vec![2],
            _ => vec![2, p, 3],
        };
        assert_eq!(st.tensor(name).unwrap().shape(), want.as_slice(), "{name}");
    }
    let (_, meta) = SafeTensors::read_metadata(&bytes).unwrap();
    let meta = meta.metadata().clone().unwrap();
    assert_eq!(meta["format"], FORMAT);
    assert_eq!(meta["points"], "256");
    assert_eq!(meta["seed"], "5");
    let sources: Vec<String> = serde_json::from_str(&meta["sources"]).unwrap();
    assert_eq!(sources, vec!["cube".to_owned(), b.source.clone()]);
    assert!(b.source.starts_with("revolved:"));

    // fps: a farthest-point order from index 0, distinct, and its prefixes greedy: each next
    // point is the farthest from those before it.
    let fps = i32s(&st, "fps");
    let xyz = f32s(&st, "xyz");
    for s in 0..2 {
        let order = &fps[s * f..(s + 1) * f];
        assert_eq!(order[0], 0);
        let mut seen = std::collections::HashSet::new();
        assert!(order.iter().all(|&i| (0..p as i32).contains(&i) && seen.insert(i)));
        let pt = |i: i32| {
            let k = (s * p + i as usize) * 3;
            DVec3::new(xyz[k] as f64, xyz[k + 1] as f64, xyz[k + 2] as f64)
        };
        for k in [1usize, 2, 10, 100] {
            let d =
                |i: i32| order[..k].iter().map(|&j| pt(i).distance(pt(j))).fold(f64::MAX, f64::min);
            let best = (0..p as i32).map(d).fold(0.0, f64::max);
            assert!((d(order[k]) - best).abs() < 1e-5, "sample {s}, step {k}");
        }
    }
    // Fields in range, offsets finite, counts as built.
    assert!(f32s(&st, "cdf").iter().chain(&f32s(&st, "dcdf")).all(|&c| (0.0..=1.0).contains(&c)));
    for name in OFFSET_NAMES {
        assert!(f32s(&st, name).iter().all(|x| x.is_finite()), "{name}");
    }
    assert_eq!(i32s(&st, "charts"), vec![6, b.charts]);
    assert_eq!(i32s(&st, "faces")[0], 54);
    // Network frame: inside the unit ball.
    assert!(xyz.chunks(3).all(|c| c.iter().map(|x| x * x).sum::<f32>().sqrt() <= 1.0011));
    // UDF: non-negative; the σ = 0.01 half stays close; box values match a direct query.
    let udf_near = f32s(&st, "udf_near");
    assert!(udf_near.iter().all(|&u| u >= 0.0));
    assert!(udf_near[..q / 2].iter().all(|&u| u < 0.06), "{:?}", &udf_near[..8]);
    assert!(udf_near[q / 2..q].iter().any(|&u| u > 0.06));
    // inv_t maps the cube sample back onto the cube [-1, 1]³'s surface.
    let inv = f32s(&st, "inv_t");
    for c in xyz[..p * 3].chunks(3) {
        let m: [f64; 3] = std::array::from_fn(|r| {
            (0..3).map(|j| inv[r * 4 + j] as f64 * c[j] as f64).sum::<f64>() + inv[r * 4 + 3] as f64
        });
        let linf = m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert!((linf - 1.0).abs() < 1e-4, "{m:?}");
    }
    // Offsets are in the network frame too: xyz + offset is the own chart corner, which inv_t
    // maps to a corner (±1, ±1, ±1) of the cube.
    let corner = f32s(&st, "offset");
    for (c, o) in xyz[..p * 3].chunks(3).zip(corner.chunks(3)) {
        let m: [f64; 3] = std::array::from_fn(|r| {
            (0..3).map(|j| inv[r * 4 + j] as f64 * (c[j] + o[j]) as f64).sum::<f64>()
                + inv[r * 4 + 3] as f64
        });
        assert!(m.iter().all(|x| (x.abs() - 1.0).abs() < 1e-4), "{m:?}");
    }
    // An on-surface point has distance ~0; a box query's stored distance is its distance.
    let frame =
        crate::remesh::Frame::fit(&build_sample_positions(&cube, p, 11), sample::PCA_POINTS, 0)
            .unwrap();
    let surface = net_surface(&cube, &frame);
    let on = DVec3::new(xyz[0] as f64, xyz[1] as f64, xyz[2] as f64);
    assert!(udf(&surface, on) < 1e-5);
    let xb = f32s(&st, "xyz_box");
    let ub = f32s(&st, "udf_box");
    let qb = DVec3::new(xb[0] as f64, xb[1] as f64, xb[2] as f64);
    assert!((udf(&surface, qb) - ub[0] as f64).abs() < 1e-5);
    assert!(xb.iter().all(|x| (-1.0..=1.0).contains(x)));
}

/// The cube sample's mesh-frame positions, as `build_sample` fits its frame to them.
fn build_sample_positions(mesh: &crate::mesh::PolyMesh, p: usize, seed: u64) -> Vec<DVec3> {
    let split =
        crate::cdf::ChartSplit::from_quad_mesh(mesh, crate::cdf::DEFAULT_SHARP_ANGLE_DEG).unwrap();
    let s = split.sample(p, derive_seed(seed, 0), 0).unwrap();
    s.position.iter().map(|q| DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64)).collect()
}

#[test]
fn runs_are_byte_identical_for_a_seed() {
    let run = |seed: u64| {
        let families = Family::ALL;
        let items: Vec<Item> = (0..3).map(|i| synth_item(&families, i, 128, seed)).collect();
        let samples: Vec<Sample> = items.into_iter().map(|i| i.sample.unwrap()).collect();
        shard_bytes(&samples, 128, seed).unwrap()
    };
    let a = run(3);
    assert_eq!(a, run(3));
    assert_ne!(a, run(4));
}

use super::build::Item;

#[test]
fn writer_shards_records_failures_and_splits_work() {
    let dir = std::env::temp_dir().join(format!("squadgen-dataset-writer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("cube.obj");
    std::fs::write(&good, crate::io::write_obj("cube.obj", &shapes::cube(2)).unwrap()).unwrap();
    let tri = dir.join("tri.obj");
    std::fs::write(&tri, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let missing = dir.join("missing.obj");
    let inputs = vec![tri.clone(), good.clone(), missing.clone(), good.clone()];
    let out = dir.join("out");
    let shard = ShardSpec::parse("1/2").unwrap();
    let chosen = inputs::select(inputs.clone(), shard);
    // Sorted, de-duplicated: cube, missing, tri; worker 1 of 2 takes index 1.
    assert_eq!(chosen, vec![(1, missing.clone())]);
    let all = inputs::select(inputs, ShardSpec::default());
    let options = WriterOptions { points: 64, seed: 0, per_shard: 1, shard: ShardSpec::default() };
    let mut w = DatasetWriter::new(&out, options).unwrap();
    w.run(&all, |(i, p)| file_item(p, *i, 64, 0, false), |_, _| String::new()).unwrap();
    let summary = w.finish().unwrap();
    assert_eq!(summary.accepted(), 1);
    let reasons: Vec<(&str, bool)> =
        summary.rows.iter().map(|r| (r.reason.as_str(), r.accepted)).collect();
    assert_eq!(reasons[0], ("ok", true));
    assert!(reasons[1].0.starts_with("read:") && !reasons[1].1, "{reasons:?}");
    assert!(reasons[2].0.starts_with("cdf:") && !reasons[2].1, "{reasons:?}");
    let tsv = std::fs::read_to_string(out.join("manifest.tsv")).unwrap();
    assert_eq!(tsv.lines().count(), 4);
    assert!(tsv.lines().nth(1).unwrap().ends_with("\t0"), "{tsv}");
    assert!(out.join("shard-00000.safetensors").exists());
    assert_eq!(shard.shard_number(2), 5);
    assert_eq!(shard.manifest_name(), "manifest-00001-of-00002.tsv");
    for bad in ["2/2", "1", "a/b", "0/0"] {
        assert!(ShardSpec::parse(bad).is_err(), "{bad}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
