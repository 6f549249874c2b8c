//! `squadgen info` end to end: every shared mesh agrees with MANIFEST.tsv, and bad input gives
//! exit code 2 with the file named, never a panic.

use std::process::Command;

mod common;
use common::shared_dir;

fn squadgen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_squadgen")).args(args).output().expect("run squadgen")
}

/// `key=value` pairs of the manifest's notes column.
fn note_value(notes: &str, key: &str) -> Option<i64> {
    notes.split(['|', ';']).find_map(|part| {
        let (k, v) = part.trim().split_once('=')?;
        (k.trim() == key).then(|| v.trim().parse().ok()).flatten()
    })
}

#[test]
fn info_json_matches_manifest_for_every_shared_mesh() {
    let shared = shared_dir();
    let manifest = std::fs::read_to_string(shared.join("meshes/MANIFEST.tsv")).unwrap();
    let mut checked = 0;
    for line in manifest.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        let (file, faces, notes) = (cols[1], cols[5], cols[7]);
        let path = shared.join("meshes").join(file);
        let out = squadgen(&["info", "--json", path.to_str().unwrap()]);
        assert!(out.status.success(), "{file}: {}", String::from_utf8_lossy(&out.stderr));
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let get = |k: &str| j[k].as_i64().unwrap_or_else(|| panic!("{file}: key {k} missing"));
        if file.ends_with(".glb") || file.ends_with(".gltf") {
            // The manifest counts each glTF mesh once; the scene may instance a mesh at several
            // nodes, and squadgen reads the scene as drawn.
            assert!(get("faces") >= faces.parse::<i64>().unwrap(), "{file}: faces");
            assert_eq!(get("triangles"), get("faces"), "{file}: glTF gives triangles");
            checked += 1;
            continue;
        }
        assert_eq!(get("faces"), faces.parse::<i64>().unwrap(), "{file}: faces");
        for (key, note) in
            [("vertices", "V"), ("triangles", "tri"), ("quads", "quad"), ("polygons", "ngon")]
        {
            if let Some(want) = note_value(notes, note) {
                assert_eq!(get(key), want, "{file}: {key}");
            }
        }
        if let Some(want) = note_value(notes, "nonmanifold_edges") {
            assert_eq!(get("non_manifold_edges"), want, "{file}: non_manifold_edges");
        }
        if let Some(want) = note_value(notes, "boundary_edges") {
            assert_eq!(get("boundary_edges"), want, "{file}: boundary_edges");
        }
        if let Some(want) = note_value(notes, "V-E+F") {
            assert_eq!(
                get("vertices") - get("unreferenced_vertices") - get("edges") + get("faces"),
                want,
                "{file}: Euler characteristic"
            );
        }
        for key in ["boundary_loops", "components", "bbox", "genus"] {
            assert!(j.get(key).is_some(), "{file}: key {key}");
        }
        checked += 1;
    }
    assert!(checked >= 30, "only {checked} meshes in the manifest");
}

#[test]
fn known_topology_of_shared_meshes() {
    let shared = shared_dir().join("meshes");
    let info = |f: &str| -> serde_json::Value {
        let out = squadgen(&["info", "--json", shared.join(f).to_str().unwrap()]);
        serde_json::from_slice(&out.stdout).unwrap()
    };
    assert_eq!(info("A_tri/fertility.off")["genus"], 4);
    assert_eq!(info("B_quad/hexbnd_smf2019_torus.obj")["genus"], 1);
    let spot = info("A_tri/spot.obj");
    assert_eq!(
        (spot["genus"].as_i64(), spot["components"].as_i64(), spot["boundary_loops"].as_i64()),
        (Some(0), Some(1), Some(0))
    );
}

#[test]
fn bad_input_exits_2_and_names_the_file() {
    let dir = std::env::temp_dir().join(format!("squadgen-info-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A binary STL that declares 5 triangles and holds one.
    let mut short_stl = vec![0u8; 80];
    short_stl.extend(5u32.to_le_bytes());
    short_stl.extend([0u8; 50]);
    let cases: &[(&str, &[u8])] = &[
        ("garbage.obj", b"v 1 2\nf 1 2 x\n"),
        ("range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
        ("empty.ply", b""),
        ("bad.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\nend_header\n"),
        ("short.stl", &short_stl),
        ("nofaces.obj", b"v 0 0 0\nv 1 0 0\n"),
        ("bad.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n"),
        ("bad.glb", b"glTF\x02\x00\x00\x00\xff\xff\xff\xff"),
        ("unknown.xyz", b"hello"),
    ];
    for (name, bytes) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let out = squadgen(&["info", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(name), "{name}: error does not name the file: {err}");
    }
    let out = squadgen(&["info", dir.join("missing.obj").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn non_finite_degenerate_and_unsupported_input_is_named() {
    let dir = std::env::temp_dir().join(format!("squadgen-degenerate-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, bytes: &[u8]| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path.to_str().unwrap().to_owned()
    };
    let nan = write("nan.obj", b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
    let out = squadgen(&["info", &nan]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nan.obj:2: vertex 1: coordinate nan is not a finite number"), "{err}");
    let short = write("short.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
    let out = squadgen(&["info", &short]);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("short.off:6: face 0 has 2 vertices"),
        "{out:?}"
    );

    // Collinear and single-point meshes: info describes them and says why, the others refuse.
    let line = write("line.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    let point = write("point.obj", b"v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n");
    let out = squadgen(&["info", "--json", &line]);
    assert!(out.status.success(), "{out:?}");
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["degenerate"], "all 1 faces have zero area: the mesh has no surface");
    assert_eq!(j["faces"], 1);
    let out = squadgen(&["info", &point]);
    assert!(
        String::from_utf8_lossy(&out.stdout)
            .contains("degenerate          all 3 vertices of the faces are at one point"),
        "{out:?}"
    );
    let cube =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/io/cube_quads.obj");
    let cube = cube.to_str().unwrap();
    let out_obj = dir.join("out.obj");
    let out_obj = out_obj.to_str().unwrap();
    let curated = dir.join("curated");
    let curated = curated.to_str().unwrap();
    for args in [
        vec!["recover", &line, "-o", out_obj],
        vec!["recover", &point, "-o", out_obj],
        vec!["metrics", cube, "--reference", &line],
        vec!["curate", &point, "-o", curated],
    ] {
        let out = squadgen(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        // curate records an unusable input in its manifest, goes on, and exits 1 at the end.
        let code = if args[0] == "curate" { 1 } else { 2 };
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(
            err.contains("the mesh has no surface")
                && (err.contains("line.obj") || err.contains("point.obj")),
            "{args:?}: {err}"
        );
    }

    // A glTF that needs Draco is refused by name, curate included.
    let draco = write(
        "draco.gltf",
        br#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],
            "extensionsRequired":["KHR_draco_mesh_compression"],"meshes":[],"nodes":[]}"#,
    );
    let needs_draco = "draco.gltf: the asset (extensionsRequired) needs glTF extension \
                       KHR_draco_mesh_compression";
    for args in [vec!["info", &draco], vec!["curate", &draco, "-o", curated]] {
        let out = squadgen(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        let code = if args[0] == "curate" { 1 } else { 2 };
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(needs_draco), "{err}");
    }
    // Together with a good input: the cube is curated, the glTF gets a row with its error.
    let out = squadgen(&["curate", &draco, cube, "-o", curated]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let tsv = std::fs::read_to_string(dir.join("curated/manifest.tsv")).unwrap();
    let rows: Vec<Vec<&str>> = tsv.lines().map(|l| l.split('\t').collect()).collect();
    assert_eq!(
        rows[0],
        ["source", "component", "accepted", "reason", "faces", "charts", "s_l", "detail"]
    );
    assert_eq!(rows.len(), 3, "{tsv}");
    assert_eq!(&rows[1][..5], [draco.as_str(), "0", "false", "unreadable", "0"], "{tsv}");
    assert!(rows[1][7].contains(needs_draco), "{tsv}");
    assert_eq!(rows[2][0], cube, "{tsv}");
    assert!(rows.iter().all(|r| r.len() == 8), "{tsv}");

    // Numeric options are refused when parsed, before any file is read.
    for (args, wrong) in [
        (
            vec!["cdf", cube, "-o", "x.ply", "--sharp-angle", "nan"],
            "invalid value 'nan' for '--sharp-angle <SHARP_ANGLE>': nan is not a finite number",
        ),
        (
            vec!["cdf", cube, "-o", "x.ply", "--samples", "1000000000000"],
            "1000000000000 is not in 1..=10000000",
        ),
    ] {
        let out = squadgen(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(wrong), "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
#[cfg(unix)]
fn fifos_and_devices_are_refused_before_reading() {
    let dir = std::env::temp_dir().join(format!("squadgen-fifo-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("pipe.obj");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().expect("mkfifo runs");
    assert!(made.success());
    let fifo = fifo.to_str().unwrap();
    let cube =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/io/cube_quads.obj");
    let cube = cube.to_str().unwrap();
    let tetra =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/io/tetra_ascii.stl");
    let tetra = tetra.to_str().unwrap();
    let out_obj = dir.join("out.obj");
    let out_obj = out_obj.to_str().unwrap();
    // Opening a FIFO for reading blocks until a writer comes: a command that opened it would hang
    // here, so the test passing at all shows nothing opened it.
    for (args, what) in [
        (vec!["info", fifo], format!("{fifo}: not a regular file (FIFO)")),
        (vec!["metrics", "/dev/zero"], "/dev/zero: not a regular file (device)".to_owned()),
        (
            vec!["curate", "/dev/zero", cube, "-o", dir.join("c").to_str().unwrap()],
            "/dev/zero: not a regular file (device)".to_owned(),
        ),
        (
            vec!["extract", tetra, "--fields", "/dev/zero", "-o", out_obj],
            "/dev/zero: not a regular file (device)".to_owned(),
        ),
        (
            vec!["recover", dir.to_str().unwrap(), "-o", out_obj],
            "not a regular file (folder)".to_owned(),
        ),
    ] {
        let out = squadgen(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        // curate records the input as unreadable and goes on: exit 1 at the end.
        let code = if args[0] == "curate" { 1 } else { 2 };
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(&what), "{args:?}: {err}");
    }
    assert!(!std::path::Path::new(out_obj).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
