//! The hostile-input corpus (issue 25's acceptance): broken, hostile and odd files for each of the
//! issue's six groups, generated here so that nothing large is committed, and the subcommands run
//! on them as a user (or an attacker) would (the round trip of a repaired mesh, tens of seconds
//! of remeshing, is in `cli_repair.rs`). Each run is a child process under a time limit and
//! an address-space limit, and every run is checked for what a user is promised:
//! - no signal (no panic abort, no allocation abort) and no hang;
//! - the exit code the README states (0 done, 1 a check that ran and failed, 2 bad input or
//!   usage), and stderr naming the problem;
//! - no NaN or infinity in a success report or output file;
//! - no output file left behind on failure (nor the temporary file of an atomic write);
//! - for the glTF cases, no bytes of a file outside the model's folder in any output;
//! - peak resident memory of every run under [`PEAK_RSS_BOUND_MIB`].

use glam::DVec3;
use squadgen::mesh::{shapes, PolyMesh};
use std::fs;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Wall-clock limit of one run (debug build, a loaded 2-core CI machine); the slowest case, the
/// round trip of a repaired cube, takes a few seconds.
const TIME_LIMIT: Duration = Duration::from_secs(90);
/// Address-space limit of one run (`ulimit -v`): a bomb that tries to allocate gigabytes fails
/// inside the limit instead of taking the CI machine's memory, and must fail with a typed error.
const ADDRESS_SPACE_KIB: u64 = 4 << 20;
/// The stated bound on any run's peak resident memory (README, "Limits"): the inputs here are
/// small, so what is measured is the program's base plus what a hostile count made it allocate.
const PEAK_RSS_BOUND_MIB: i64 = 512;

/// One run: arguments (relative to the corpus folder), the exit code the README promises, and
/// what stderr must say.
struct Case {
    name: String,
    args: Vec<String>,
    code: i32,
    says: Vec<String>,
    /// Files the run writes (relative to the corpus folder): present after success, absent after
    /// a failure.
    outputs: Vec<String>,
}

fn case(name: &str, args: &[&str], code: i32, says: &[&str]) -> Case {
    Case {
        name: name.to_owned(),
        args: args.iter().map(|a| a.to_string()).collect(),
        code,
        says: says.iter().map(|s| s.to_string()).collect(),
        outputs: Vec::new(),
    }
}

impl Case {
    fn writing(mut self, outputs: &[&str]) -> Self {
        self.outputs = outputs.iter().map(|o| o.to_string()).collect();
        self
    }
}

/// What a run did.
struct Ran {
    code: Option<i32>,
    signal: Option<i32>,
    stdout: String,
    stderr: String,
    seconds: f64,
    peak_rss_kib: i64,
}

/// Runs squadgen in `dir` under the limits; `None` when it ran past [`TIME_LIMIT`] (it is killed).
// The child is reaped by `wait4` (for its resource usage), which clippy cannot see.
#[allow(clippy::zombie_processes)]
fn run(dir: &Path, args: &[String], log: &str) -> Option<Ran> {
    let (out_path, err_path) =
        (dir.join(format!("{log}.stdout")), dir.join(format!("{log}.stderr")));
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {ADDRESS_SPACE_KIB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_squadgen"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(fs::File::create(&out_path).unwrap())
        .stderr(fs::File::create(&err_path).unwrap())
        .spawn()
        .expect("start squadgen");
    let pid = child.id() as libc::pid_t;
    let t0 = Instant::now();
    let (status, usage) = loop {
        let mut status = 0;
        // SAFETY: wait4 writes the child's status and resource usage into the two locals.
        let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
        let got = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if got == pid {
            break (std::process::ExitStatus::from_raw(status), usage);
        }
        assert_eq!(got, 0, "wait4 failed");
        if t0.elapsed() > TIME_LIMIT {
            child.kill().ok();
            child.wait().ok();
            return None;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    Some(Ran {
        code: status.code(),
        signal: status.signal(),
        stdout: fs::read_to_string(&out_path).unwrap_or_default(),
        stderr: fs::read_to_string(&err_path).unwrap_or_default(),
        seconds: t0.elapsed().as_secs_f64(),
        peak_rss_kib: usage.ru_maxrss,
    })
}

/// A non-finite number written out by a report or an output file: `NaN`, `nan`, `inf`, `-inf`
/// as a token of its own.
fn non_finite_token(text: &str) -> Option<&str> {
    text.split(|c: char| c.is_whitespace() || ",:[]{}\"".contains(c)).find(|t| {
        matches!(t.to_ascii_lowercase().trim_start_matches(['-', '+']), "nan" | "inf" | "infinity")
    })
}

fn obj(mesh: &PolyMesh) -> Vec<u8> {
    squadgen::io::write_obj("corpus.obj", mesh).unwrap()
}

/// Two cubes that touch at one corner: a pinched (non-manifold) vertex.
fn bow_tie() -> PolyMesh {
    let a = shapes::cube(1);
    let corner = a.positions.iter().copied().fold(DVec3::splat(f64::MIN), DVec3::max);
    let low = a.positions.iter().copied().fold(DVec3::splat(f64::MAX), DVec3::min);
    let shift = corner - low;
    let n = a.num_vertices() as u32;
    let mut positions = a.positions.clone();
    positions.extend(a.positions.iter().map(|&p| p + shift));
    let mut faces: Vec<Vec<u32>> = a.faces().map(|f| f.to_vec()).collect();
    faces.extend(a.faces().map(|f| f.iter().map(|&v| v + n).collect()));
    // The second cube's lowest corner is the first cube's highest: weld it by index.
    let low_b = (0..a.num_vertices()).find(|&v| a.positions[v] == low).unwrap() as u32 + n;
    let high_a = (0..a.num_vertices()).find(|&v| a.positions[v] == corner).unwrap() as u32;
    for f in faces.iter_mut() {
        for v in f.iter_mut() {
            if *v == low_b {
                *v = high_a;
            }
        }
    }
    PolyMesh::from_faces(positions, faces)
}

fn triangulated(mesh: &PolyMesh) -> PolyMesh {
    let faces =
        mesh.faces().flat_map(|f| (1..f.len() - 1).map(move |i| vec![f[0], f[i], f[i + 1]]));
    PolyMesh::from_faces(mesh.positions.clone(), faces.collect::<Vec<_>>())
}

/// A glTF of one triangle whose buffer is the external resource `uri`, declared `byte_length`
/// long; the binary layout is three f32 positions then three u16 indices (`triangle_bin`).
fn gltf_with_buffer(uri: &str, byte_length: usize) -> Vec<u8> {
    serde_json::to_vec_pretty(&serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": byte_length, "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ]
    }))
    .unwrap()
}

/// One triangle's buffer for [`gltf_with_buffer`]: positions scaled by `scale` (a marker that
/// shows in `info`'s bounding box if the file was read), then indices 0 1 2.
fn triangle_bin(scale: f32) -> Vec<u8> {
    let mut bin = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [scale, 0.0, 0.0], [0.0, scale, 0.0]] {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    bin.extend_from_slice(&[0, 0]);
    bin
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A zip archive of deflated entries whose headers declare `declared` uncompressed bytes each
/// (the real size when `None`): the container of `.npz` field files.
fn zip(entries: &[(&str, Vec<u8>, Option<u32>)]) -> Vec<u8> {
    let (mut out, mut central) = (Vec::new(), Vec::new());
    for (name, data, declared) in entries {
        let packed = miniz_oxide::deflate::compress_to_vec(data, 6);
        let size = declared.unwrap_or(data.len() as u32);
        let crc = crc32(data);
        let offset = out.len() as u32;
        let fields = |h: &mut Vec<u8>| {
            h.extend_from_slice(&[20, 0, 0, 0, 8, 0, 0, 0, 0x21, 0]); // version, flags, deflate, time
            h.extend_from_slice(&crc.to_le_bytes());
            h.extend_from_slice(&(packed.len() as u32).to_le_bytes());
            h.extend_from_slice(&size.to_le_bytes());
            h.extend_from_slice(&(name.len() as u16).to_le_bytes());
            h.extend_from_slice(&[0, 0]); // extra length
        };
        out.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        fields(&mut out);
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(&packed);
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&[20, 0]); // made by
        fields(&mut central);
        central.extend_from_slice(&[0; 6]); // comment length, disk, internal attributes
        central.extend_from_slice(&[0; 4]); // external attributes
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(name.as_bytes());
    }
    let (cd_offset, cd_len) = (out.len() as u32, central.len() as u32);
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&[0; 4]);
    let n = (entries.len() as u16).to_le_bytes();
    out.extend_from_slice(&n);
    out.extend_from_slice(&n);
    out.extend_from_slice(&cd_len.to_le_bytes());
    out.extend_from_slice(&cd_offset.to_le_bytes());
    out.extend_from_slice(&[0, 0]);
    out
}

/// A `.npy` header of float32 with `shape`, followed by `body`.
fn npy(shape: &str, body: &[u8]) -> Vec<u8> {
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(body);
    out
}

/// Writes the corpus into `dir` and returns the cases that run on it.
fn corpus(dir: &Path) -> Vec<Case> {
    let put = |name: &str, bytes: &[u8]| {
        let path = dir.join(name);
        fs::create_dir_all(path.parent().unwrap()).unwrap();
        fs::write(path, bytes).unwrap();
    };
    let cube = shapes::cube(2);
    put("cube.obj", &obj(&cube));
    put("fin.obj", &obj(&shapes::with_fin_and_flipped_face(&cube)));
    put("fin_tri.obj", &obj(&shapes::with_fin_and_flipped_face(&triangulated(&cube))));
    put("bow_tie.obj", &obj(&bow_tie()));
    put("moebius.obj", &obj(&shapes::moebius_strip(8)));
    let mut doubled: Vec<Vec<u32>> = cube.faces().map(|f| f.to_vec()).collect();
    doubled.push(doubled[3].clone());
    put("duplicate_face.obj", &obj(&PolyMesh::from_faces(cube.positions.clone(), doubled)));
    put("tri_cube.obj", &obj(&triangulated(&cube)));
    put("tri_cube40.obj", &obj(&triangulated(&shapes::cube(40))));

    let mut cases = vec![
        // 1. Real meshes with defects: repaired by default and said so; --strict refuses.
        case("1/metrics-fin", &["metrics", "fin.obj", "--json"], 0, &["fin.obj: repaired: "]),
        case(
            "1/metrics-fin-strict",
            &["metrics", "fin.obj", "--strict"],
            2,
            &["fin.obj", "not a manifold surface"],
        ),
        case(
            "1/recover-fin",
            &["recover", "fin_tri.obj", "-o", "1-recovered.obj", "--json"],
            0,
            &["repaired: "],
        )
        .writing(&["1-recovered.obj"]),
        case("1/cdf-fin", &["cdf", "fin.obj", "-o", "1-cdf.ply"], 0, &["repaired: "])
            .writing(&["1-cdf.ply"]),
        case(
            "1/metrics-pinched-vertex",
            &["metrics", "bow_tie.obj", "--json"],
            0,
            &["non-manifold vertices"],
        ),
        case(
            "1/metrics-duplicate-face",
            &["metrics", "duplicate_face.obj", "--json"],
            0,
            &["duplicate"],
        ),
        case("1/curate-fin", &["curate", "fin.obj", "-o", "1-curated"], 0, &["repaired: "]),
    ];

    // 2. glTF resources outside the model's folder: refused, naming the URI; the file's bytes
    // (a triangle scaled by 777) never reach an output.
    put("secret.bin", &triangle_bin(777.0));
    put("model/inside.bin", &triangle_bin(1.0));
    let mut padded = triangle_bin(1.0);
    padded.extend(std::iter::repeat_n(0xAB, 1 << 16));
    put("model/padded.bin", &padded);
    fs::create_dir_all(dir.join("model/folder.bin")).unwrap();
    let secret = dir.join("secret.bin");
    let outside = [
        ("parent", "../secret.bin".to_owned()),
        ("percent-parent", "%2e%2e/secret.bin".to_owned()),
        ("percent-slash", "..%2fsecret.bin".to_owned()),
        ("down-and-up", "sub/../../secret.bin".to_owned()),
        ("absolute", secret.display().to_string()),
        ("file-url", format!("file://{}", secret.display())),
        ("passwd", "/etc/passwd".to_owned()),
        ("dev-zero", "/dev/zero".to_owned()),
    ];
    for (what, uri) in &outside {
        let file = format!("model/{what}.gltf");
        put(&file, &gltf_with_buffer(uri, 44));
        cases.push(case(&format!("2/info-{what}"), &["info", &file], 2, &[&file]));
        cases.push(
            case(
                &format!("2/metrics-{what}"),
                &["metrics", &file, "--charts-out", &format!("2-{what}.ply")],
                2,
                &[&file],
            )
            .writing(&[&format!("2-{what}.ply")]),
        );
    }
    put("model/inside.gltf", &gltf_with_buffer("inside.bin", 44));
    put("model/padded.gltf", &gltf_with_buffer("padded.bin", 44));
    put("model/folder.gltf", &gltf_with_buffer("folder.bin", 44));
    put("model/missing.gltf", &gltf_with_buffer("missing.bin", 44));
    cases.extend([
        case("2/info-inside", &["info", "model/inside.gltf", "--json"], 0, &[]),
        // Read up to the declared byte length: the 64 KB of padding after it are not read as data.
        case("2/info-longer-file", &["info", "model/padded.gltf", "--json"], 0, &[]),
        case("2/info-folder-as-buffer", &["info", "model/folder.gltf"], 2, &["folder.bin"]),
        case("2/info-missing-buffer", &["info", "model/missing.gltf"], 2, &["missing.bin"]),
    ]);

    // 3. Non-finite and degenerate data: an error naming the element, for every format.
    for (value, tag) in [("nan", "nan"), ("inf", "inf"), ("-inf", "neginf"), ("1e400", "huge")] {
        let tri = format!("v 0 0 0\nv {value} 0 0\nv 0 1 0\nf 1 2 3\n");
        put(&format!("{tag}.obj"), tri.as_bytes());
        put(
            &format!("{tag}.ply"),
            format!("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n{value} 0 0\n0 1 0\n3 0 1 2\n").as_bytes(),
        );
        put(
            &format!("{tag}.off"),
            format!("OFF\n3 1 0\n0 0 0\n{value} 0 0\n0 1 0\n3 0 1 2\n").as_bytes(),
        );
        put(
            &format!("{tag}.stl"),
            format!("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex {value} 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n").as_bytes(),
        );
        for ext in ["obj", "ply", "off", "stl"] {
            let file = format!("{tag}.{ext}");
            for command in ["info", "recover", "roundtrip"] {
                let out = format!("3-{command}-{tag}-{ext}.obj");
                let mut args = vec![command, &file];
                if command != "info" {
                    args.extend(["-o", &out]);
                }
                cases.push(
                    case(&format!("3/{command}-{file}"), &args, 2, &[&file, "not a finite number"])
                        .writing(&[&out]),
                );
            }
        }
    }
    let mut nan_bin = triangle_bin(1.0);
    nan_bin[12..16].copy_from_slice(&f32::NAN.to_le_bytes());
    put("model/nan.bin", &nan_bin);
    put("model/nan.gltf", &gltf_with_buffer("nan.bin", 44));
    put("collinear.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n");
    put("one_point.obj", b"v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n");
    put("two_vertex_face.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n");
    put("one_vertex_face.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1\n");
    put(
        "short_row.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n",
    );
    let mut draco: serde_json::Value =
        serde_json::from_slice(&gltf_with_buffer("inside.bin", 44)).unwrap();
    draco["extensionsUsed"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    draco["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    put("model/draco.gltf", &serde_json::to_vec(&draco).unwrap());
    cases.extend([
        case(
            "3/info-gltf-nan",
            &["info", "model/nan.gltf"],
            2,
            &["nan.gltf", "not a finite number"],
        ),
        case(
            "3/metrics-reference-nan",
            &["metrics", "cube.obj", "--reference", "nan.obj"],
            2,
            &["nan.obj", "not a finite number"],
        ),
        case(
            "3/cdf-sharp-angle-nan",
            &["cdf", "cube.obj", "-o", "3-cdf.ply", "--sharp-angle", "nan"],
            2,
            &["not a finite number"],
        )
        .writing(&["3-cdf.ply"]),
        case(
            "3/metrics-collinear",
            &["metrics", "collinear.obj"],
            2,
            &["collinear.obj", "zero area"],
        ),
        case(
            "3/recover-collinear",
            &["recover", "collinear.obj", "-o", "3-collinear.obj"],
            2,
            &["collinear.obj", "zero area"],
        ),
        case("3/metrics-one-point", &["metrics", "one_point.obj"], 2, &["one_point.obj"]),
        case(
            "3/info-two-vertex-face",
            &["info", "two_vertex_face.obj"],
            2,
            &["two_vertex_face.obj"],
        ),
        case(
            "3/info-one-vertex-face",
            &["info", "one_vertex_face.obj"],
            2,
            &["one_vertex_face.obj"],
        ),
        case("3/info-short-ply-row", &["info", "short_row.ply"], 2, &["short_row.ply"]),
        case("3/info-draco", &["info", "model/draco.gltf"], 2, &["KHR_draco_mesh_compression"]),
        case(
            "3/curate-draco",
            &["curate", "model/draco.gltf", "-o", "3-curated"],
            1,
            &["KHR_draco_mesh_compression"],
        ),
    ]);

    // 4. Size and resource bombs: refused before allocating, or a typed error when memory runs
    // out; nothing runs until killed.
    let field = npy("(3, 1)", &[0u8; 12]);
    put("bomb_declared.npz", &zip(&[("cdf.npy", field.clone(), Some(0xFFFF_FFF0))]));
    put(
        "bomb_inflates.npz",
        &zip(&[("cdf.npy", npy("(3, 1)", &vec![0u8; 64 << 20]), Some(field.len() as u32))]),
    );
    put("bomb_shape.npz", &zip(&[("cdf.npy", npy("(1000000000000, 1)", &[0u8; 12]), None)]));
    put("bomb_near_limit.npz", &zip(&[("cdf.npy", field, Some(1 << 30))]));
    put("huge_vertex_count.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0\0\0");
    put("huge_face_count.off", b"OFF\n3 4000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&4_000_000_000u32.to_le_bytes());
    stl.extend_from_slice(&[0u8; 50]);
    put("huge_triangle_count.stl", &stl);
    put("huge_index.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4000000000\n");
    std::process::Command::new("mkfifo").arg(dir.join("fifo.obj")).status().expect("mkfifo");
    for (bomb, says) in [
        ("bomb_declared", "above the limit of 1073741824"),
        ("bomb_inflates", "more data than the 140 bytes declared"),
        ("bomb_shape", "truncated data for shape [1000000000000, 1]"),
        ("bomb_near_limit", "bytes of data, 1073741824 declared"),
    ] {
        let file = format!("{bomb}.npz");
        let out = format!("4-{bomb}.obj");
        cases.push(
            case(
                &format!("4/extract-{bomb}"),
                &["extract", "tri_cube.obj", "--fields", &file, "-o", &out],
                2,
                &[&file, says],
            )
            .writing(&[&out]),
        );
    }
    cases.extend([
        case(
            "4/info-huge-vertex-count",
            &["info", "huge_vertex_count.ply"],
            2,
            &["huge_vertex_count.ply"],
        ),
        case(
            "4/info-huge-face-count",
            &["info", "huge_face_count.off"],
            2,
            &["huge_face_count.off"],
        ),
        case(
            "4/info-huge-triangle-count",
            &["info", "huge_triangle_count.stl"],
            2,
            &["huge_triangle_count.stl"],
        ),
        case("4/info-huge-index", &["info", "huge_index.obj"], 2, &["huge_index.obj"]),
        case(
            "4/cdf-samples",
            &["cdf", "cube.obj", "-o", "4-cdf.ply", "--samples", "1000000000000"],
            2,
            &["--samples"],
        )
        .writing(&["4-cdf.ply"]),
        case(
            "4/extract-smooth",
            &[
                "extract",
                "tri_cube.obj",
                "--fields",
                "x.npz",
                "-o",
                "4-x.obj",
                "--smooth",
                "4000000000",
            ],
            2,
            &["--smooth"],
        ),
        case(
            "4/roundtrip-levels",
            &["roundtrip", "cube.obj", "-o", "4-x.obj", "--levels", "60"],
            2,
            &["--levels"],
        ),
        case(
            "4/roundtrip-max-faces",
            &["roundtrip", "cube.obj", "-o", "4-x.obj", "--max-faces", "1000000000"],
            2,
            &["--max-faces"],
        ),
        case(
            "4/roundtrip-triangles",
            &["roundtrip", "tri_cube40.obj", "-o", "4-tri.obj"],
            2,
            &["tri_cube40.obj", "not a quad layout"],
        ),
        case("4/info-fifo", &["info", "fifo.obj"], 2, &["fifo.obj", "not a regular file"]),
        case(
            "4/metrics-dev-zero",
            &["metrics", "/dev/zero"],
            2,
            &["/dev/zero", "not a regular file"],
        ),
        case(
            "4/curate-dev-zero",
            &["curate", "/dev/zero", "cube.obj", "-o", "4-curated"],
            1,
            &["/dev/zero", "not a regular file"],
        ),
    ]);

    // 5. Partial outputs: a write that fails leaves neither the output nor its temporary file.
    fs::create_dir_all(dir.join("5-taken.ply/inside")).unwrap();
    put("5-file", b"a file, not a folder");
    cases.extend([
        // The rename onto a non-empty folder fails after the whole file was written.
        case("5/cdf-onto-folder", &["cdf", "cube.obj", "-o", "5-taken.ply"], 2, &["5-taken.ply"]),
        case(
            "5/cdf-below-a-file",
            &["cdf", "cube.obj", "-o", "5-file/out.ply"],
            2,
            &["5-file/out.ply"],
        ),
        case(
            "5/extract-bad-fields",
            &["extract", "tri_cube.obj", "--fields", "short_row.ply", "-o", "5-extract.obj"],
            2,
            &["short_row.ply"],
        )
        .writing(&["5-extract.obj"]),
    ]);

    // 6. Exit codes and small things.
    let mut bom = b"\xEF\xBB\xBF".to_vec();
    bom.extend_from_slice(&obj(&cube));
    put("bom.obj", &bom);
    cases.extend([
        case("6/info-bom", &["info", "bom.obj", "--json"], 0, &[]),
        case(
            "6/charts-out-unknown",
            &["metrics", "cube.obj", "--charts-out", "6-charts.txt"],
            2,
            &[".ply"],
        )
        .writing(&["6-charts.txt"]),
        case(
            "6/charts-out-bare",
            &["metrics", "cube.obj", "--charts-out", "6-charts"],
            2,
            &[".ply"],
        )
        .writing(&["6-charts"]),
        case(
            "6/metrics-moebius",
            &["metrics", "moebius.obj"],
            2,
            &["moebius.obj", "cannot be oriented"],
        ),
        case(
            "6/metrics-moebius-strict",
            &["metrics", "moebius.obj", "--strict"],
            2,
            &["moebius.obj", "cannot be oriented"],
        ),
        case(
            "6/cdf-moebius",
            &["cdf", "moebius.obj", "-o", "6-cdf.ply"],
            2,
            &["moebius.obj", "cannot be oriented"],
        )
        .writing(&["6-cdf.ply"]),
    ]);
    cases
}

#[test]
fn every_hostile_input_is_contained() {
    let dir = std::env::temp_dir().join(format!("squadgen-hostile-corpus-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    let cases = corpus(&dir);
    // SAFETY: getrusage writes the test process's own usage into the local.
    let mut me: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut me) };
    eprintln!("test process peak {} MiB", me.ru_maxrss / 1024);
    let mut failures = Vec::new();
    let (mut peak, mut slowest) = ((0i64, String::new()), (0f64, String::new()));
    for (i, c) in cases.iter().enumerate() {
        let Some(ran) = run(&dir, &c.args, &format!("log-{i}")) else {
            failures.push(format!("{}: still running after {TIME_LIMIT:?}: {:?}", c.name, c.args));
            continue;
        };
        let mut wrong = Vec::new();
        if let Some(s) = ran.signal {
            wrong.push(format!("killed by signal {s}"));
        }
        if ran.code != Some(c.code) {
            wrong.push(format!("exit {:?}, expected {}", ran.code, c.code));
        }
        for s in &c.says {
            if !ran.stderr.contains(s.as_str()) {
                wrong.push(format!("stderr does not say {s:?}"));
            }
        }
        if ran.stderr.contains("panicked") {
            wrong.push("a panic".into());
        }
        if ran.code == Some(0) {
            if let Some(t) = non_finite_token(&ran.stdout) {
                wrong.push(format!("{t:?} in the report"));
            }
            if ran.stdout.contains("777") {
                wrong.push("the outside file's marker in the report".into());
            }
        }
        for out in &c.outputs {
            let path = dir.join(out);
            match (ran.code == Some(0), path.exists()) {
                (true, false) => wrong.push(format!("no output {out}")),
                (false, true) => wrong.push(format!("output {out} left after a failure")),
                (true, true) if path.is_file() => {
                    let text = String::from_utf8_lossy(&fs::read(&path).unwrap()).into_owned();
                    if let Some(t) = non_finite_token(&text) {
                        wrong.push(format!("{t:?} in {out}"));
                    }
                }
                _ => {}
            }
        }
        let temps: Vec<String> = walk(&dir)
            .into_iter()
            .filter(|p| p.extension().is_some_and(|e| e == "tmp"))
            .map(|p| p.display().to_string())
            .collect();
        if !temps.is_empty() {
            wrong.push(format!("temporary files left: {temps:?}"));
        }
        if ran.peak_rss_kib > peak.0 {
            peak = (ran.peak_rss_kib, c.name.clone());
        }
        if ran.seconds > slowest.0 {
            slowest = (ran.seconds, c.name.clone());
        }
        if !wrong.is_empty() {
            failures.push(format!(
                "{}: {}\n  args: {:?}\n  stderr: {}",
                c.name,
                wrong.join("; "),
                c.args,
                ran.stderr.trim()
            ));
        }
    }
    // The folder-as-output case: the folder is untouched.
    assert!(dir.join("5-taken.ply/inside").is_dir());
    eprintln!(
        "{} runs; peak resident memory {} MiB ({}); slowest {:.1} s ({})",
        cases.len(),
        peak.0 / 1024,
        peak.1,
        slowest.0,
        slowest.1
    );
    assert!(
        failures.is_empty(),
        "{} of {} runs broke a promise:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    assert!(
        peak.0 / 1024 <= PEAK_RSS_BOUND_MIB,
        "peak resident memory {} MiB in {} is above the stated {PEAK_RSS_BOUND_MIB} MiB",
        peak.0 / 1024,
        peak.1
    );
    fs::remove_dir_all(&dir).ok();
}

/// Every file under `dir`.
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                todo.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}
