//! Repair by default (issue 25, group 1): the commands that need a manifold surface (metrics,
//! recover, cdf, roundtrip) repair a mesh with a fin (a third face on an edge) and a flipped face,
//! measure the repaired mesh and list the repairs on stderr and under `repairs` in `--json`;
//! `--strict` refuses it as before; a Möbius strip is refused as non-orientable either way.

use squadgen::mesh::{shapes, PolyMesh};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

fn squadgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_squadgen")).args(args).output().expect("run squadgen")
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("squadgen-cli-repair-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(path: &Path, mesh: &PolyMesh) {
    std::fs::write(path, squadgen::io::write_obj("test.obj", mesh).unwrap()).unwrap();
}

fn json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn repairs(j: &serde_json::Value) -> String {
    j["repairs"]
        .as_array()
        .expect("a repairs list")
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn quad_commands_repair_a_fin_and_a_flipped_face_and_strict_refuses() {
    let dir = temp("quad");
    let file = dir.join("cube_fin.obj");
    write(&file, &shapes::with_fin_and_flipped_face(&shapes::cube(3)));
    let f = file.to_str().unwrap();

    let m = squadgen(&["metrics", f, "--json"]);
    let j = json(&m);
    let text = repairs(&j);
    assert!(
        text.contains("non-manifold edges") && text.contains("inconsistent orientation"),
        "{text}"
    );
    assert!(String::from_utf8_lossy(&m.stderr).contains("repaired: "), "a line on stderr too");
    // The metrics of the repaired mesh: the 3 × 3 cube.
    assert_eq!((j["faces"].as_u64(), j["charts"].as_u64()), (Some(54), Some(6)));
    assert_eq!(j["irregular_vertices"], 8);

    let strict = squadgen(&["metrics", f, "--strict"]);
    assert_eq!(strict.status.code(), Some(2), "{}", String::from_utf8_lossy(&strict.stderr));
    assert!(String::from_utf8_lossy(&strict.stderr).contains("cube_fin.obj"));

    let rt = squadgen(&["roundtrip", f, "-o", dir.join("rt.obj").to_str().unwrap(), "--json"]);
    let j = json(&rt);
    assert!(repairs(&j).contains("non-manifold edges"));
    assert_eq!((j["input"]["charts"].as_u64(), j["output"]["charts"].as_u64()), (Some(6), Some(6)));

    let cdf = squadgen(&["cdf", f, "-o", dir.join("cdf.ply").to_str().unwrap()]);
    assert!(cdf.status.success(), "{}", String::from_utf8_lossy(&cdf.stderr));
    assert!(String::from_utf8_lossy(&cdf.stderr).contains("repaired: "));
    let cdf_strict =
        squadgen(&["cdf", f, "--strict", "-o", dir.join("cdf2.ply").to_str().unwrap()]);
    assert_eq!(cdf_strict.status.code(), Some(2));
}

#[test]
fn recover_repairs_a_triangle_soup_with_a_fin() {
    let dir = temp("tri");
    let (tri, _) = shapes::cube(3).triangulated();
    let file = dir.join("cube_tri_fin.obj");
    write(&file, &shapes::with_fin_and_flipped_face(&PolyMesh::from(tri)));
    let out = dir.join("quads.obj");
    let j = json(&squadgen(&[
        "recover",
        file.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]));
    assert!(repairs(&j).contains("non-manifold edges"), "{j}");
    assert_eq!(j["quads_out"], 54);
    assert_eq!(j["triangles_left"], 0);
}

#[test]
fn a_moebius_strip_is_refused_as_non_orientable() {
    let dir = temp("moebius");
    let file = dir.join("moebius.obj");
    write(&file, &shapes::moebius_strip(8));
    // Repaired by default or refused with --strict: either way it is said to be non-orientable.
    for strict in [false, true] {
        let mut args = vec!["metrics", file.to_str().unwrap()];
        if strict {
            args.push("--strict");
        }
        let out = squadgen(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("moebius.obj") && err.contains("cannot be oriented"), "{err}");
    }
    // One flipped face is another matter: repairable, and under --strict named as an orientation
    // mismatch at an edge, not as a non-orientable surface.
    let mut faces: Vec<Vec<u32>> = shapes::cube(1).faces().map(|f| f.to_vec()).collect();
    faces[0].reverse();
    let flipped = dir.join("flipped.obj");
    write(&flipped, &PolyMesh::from_faces(shapes::cube(1).positions.clone(), faces));
    let out = squadgen(&["metrics", flipped.to_str().unwrap(), "--strict"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("inconsistently oriented") && !err.contains("cannot be oriented"),
        "{err}"
    );
    let out = squadgen(&["metrics", flipped.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("repaired: ") && err.contains("inconsistent orientation"), "{err}");
}

/// Every shared real mesh (`MANIFEST.tsv`) is measured and recovered with repair by default, one
/// stderr line per repair and the same lines under `repairs`; a mesh the manifest lists with
/// non-manifold edges is repaired and said so, and `--strict` refuses it naming the file.
#[test]
fn every_shared_mesh_is_measured_with_its_repairs_reported() {
    let meshes_dir = common::shared_dir().join("meshes");
    let manifest = std::fs::read_to_string(meshes_dir.join("MANIFEST.tsv")).expect("MANIFEST.tsv");
    let dir = temp("shared");
    let (mut meshes, mut non_manifold) = (0, 0);
    for row in manifest.lines().skip(1) {
        let cols: Vec<&str> = row.split('\t').collect();
        let (file, notes) = (cols[1], cols[7]);
        let path = meshes_dir.join(file);
        let path = path.to_str().unwrap();
        let out = squadgen(&["metrics", path, "--json"]);
        let j = json(&out);
        let lines = String::from_utf8_lossy(&out.stderr).matches("repaired: ").count();
        assert_eq!(lines, j["repairs"].as_array().expect("repairs").len(), "{file}");
        let recovered = dir.join("recovered.obj");
        let out = squadgen(&["recover", path, "-o", recovered.to_str().unwrap(), "--json"]);
        let r = json(&out);
        assert_eq!(r["repairs"], j["repairs"], "{file}: recover and metrics repair alike");
        meshes += 1;
        if notes.contains("nonmanifold_edges=") && !notes.contains("nonmanifold_edges=0;") {
            non_manifold += 1;
            assert!(repairs(&j).contains("non-manifold edges"), "{file}: {}", repairs(&j));
            let strict = squadgen(&["metrics", path, "--strict"]);
            let err = String::from_utf8_lossy(&strict.stderr);
            assert_eq!(strict.status.code(), Some(2), "{file}: {err}");
            assert!(err.contains(file) && err.contains("non-manifold"), "{err}");
        }
    }
    assert!(meshes >= 30 && non_manifold >= 1, "{meshes} meshes, {non_manifold} non-manifold");
    std::fs::remove_dir_all(&dir).ok();
}
