//! Browser tests of the wasm API (`crate/src/wasm`, issue 8), run in headless Chromium by
//! `web/wasm-test.sh` through wasm-bindgen-test: the bindings the page's worker calls, with
//! meshes given as file bytes (OBJ, binary STL, GLB, glTF with its buffer), the section 8
//! metrics and chart colouring of a known layout, triangle-to-quad recovery (section 7.1), the
//! chart distance fields (section 5), and the typed JS errors bad input must give.
//!
//! The test meshes are written here byte by byte (the STL and GLB containers by hand, following
//! their specifications) rather than with the crate's writers, so a reader and a writer that
//! agree on a wrong layout cannot hide each other's bug. Compiled only for wasm32; natively the
//! file is empty.
#![cfg(target_arch = "wasm32")]

use serde_json::{json, Value};
use squadgen::wasm::{best_candidate, load_mesh, supported_formats, version, Mesh};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

/// The Avocado sample (Khronos glTF-Sample-Models, CC0): 406 vertices, 682 triangles in 3
/// pieces, as `squadgen info` and the Khronos model card give them.
const AVOCADO_GLTF: &[u8] = include_bytes!("../../www-assets/samples/Avocado/Avocado.gltf");
const AVOCADO_BIN: &[u8] = include_bytes!("../../www-assets/samples/Avocado/Avocado.bin");

/// A mesh as plain data: positions and faces (0-based vertex indices).
struct Raw {
    positions: Vec<[f64; 3]>,
    faces: Vec<Vec<u32>>,
}

impl Raw {
    /// OBJ text (1-based indices).
    fn obj(&self) -> Vec<u8> {
        let mut s = String::from("# written by crate/tests/wasm_api.rs\n");
        for p in &self.positions {
            s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
        }
        for f in &self.faces {
            let idx: Vec<String> = f.iter().map(|v| (v + 1).to_string()).collect();
            s += &format!("f {}\n", idx.join(" "));
        }
        s.into_bytes()
    }

    /// Binary STL (80-byte header, u32 count, per facet a normal, three corners and a u16),
    /// little endian; the faces must be triangles. The normal is left zero: readers recompute it.
    fn binary_stl(&self) -> Vec<u8> {
        let mut out = vec![0u8; 80];
        out[..22].copy_from_slice(b"binary STL, wasm tests");
        out.extend_from_slice(&(self.faces.len() as u32).to_le_bytes());
        for f in &self.faces {
            assert_eq!(f.len(), 3, "binary STL holds triangles only");
            out.extend_from_slice(&[0u8; 12]);
            for &v in f {
                for c in self.positions[v as usize] {
                    out.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
            out.extend_from_slice(&[0u8; 2]);
        }
        out
    }

    /// Faces as sets of vertex positions, which survives any renumbering of the vertices.
    fn face_keys(&self) -> BTreeSet<Vec<[i64; 3]>> {
        face_keys(&self.positions, &self.faces)
    }
}

/// A position on a fixed lattice (the test meshes have coordinates that are multiples of 1/60).
fn key(p: [f64; 3]) -> [i64; 3] {
    p.map(|c| (c * 60.0).round() as i64)
}

fn face_keys(positions: &[[f64; 3]], faces: &[Vec<u32>]) -> BTreeSet<Vec<[i64; 3]>> {
    faces
        .iter()
        .map(|f| {
            let mut k: Vec<[i64; 3]> = f.iter().map(|&v| key(positions[v as usize])).collect();
            k.sort_unstable();
            k
        })
        .collect()
}

/// The unit cube's surface, each side split into k × k quads, faces outward: 6k² quads and
/// 6k² + 2 vertices; its quad layout is the six sides (6 charts) with the 8 corners as the only
/// irregular vertices (valence 3) and every loop simple.
fn cube(k: u32) -> Raw {
    let mut positions = Vec::new();
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut vertex = |c: [u32; 3]| -> u32 {
        *index.entry(c).or_insert_with(|| {
            positions.push(c.map(|x| x as f64 / k as f64));
            (positions.len() - 1) as u32
        })
    };
    let mut faces = Vec::new();
    for axis in 0..3 {
        let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [0, k] {
            for i in 0..k {
                for j in 0..k {
                    let at = |di: u32, dj: u32| {
                        let mut c = [0; 3];
                        c[axis] = side;
                        c[u] = i + di;
                        c[w] = j + dj;
                        c
                    };
                    // (u, w, axis) is right-handed, so this order faces +axis; flip it at 0.
                    let mut f = vec![
                        vertex(at(0, 0)),
                        vertex(at(1, 0)),
                        vertex(at(1, 1)),
                        vertex(at(0, 1)),
                    ];
                    if side == 0 {
                        f.reverse();
                    }
                    faces.push(f);
                }
            }
        }
    }
    Raw { positions, faces }
}

/// A flat nx × ny grid of unit quads in the z = 0 plane, counter-clockwise.
fn grid(nx: u32, ny: u32) -> Raw {
    let positions =
        (0..=ny).flat_map(|j| (0..=nx).map(move |i| [i as f64, j as f64, 0.0])).collect();
    let id = |i: u32, j: u32| j * (nx + 1) + i;
    let faces = (0..ny)
        .flat_map(|j| {
            (0..nx).map(move |i| vec![id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)])
        })
        .collect();
    Raw { positions, faces }
}

/// Every quad split into two triangles, along alternating diagonals so that no single
/// direction gives the pairing away.
fn triangulated(m: &Raw) -> Raw {
    let mut faces = Vec::new();
    for (n, f) in m.faces.iter().enumerate() {
        let &[a, b, c, d] = f.as_slice() else { panic!("triangulated() takes quads") };
        if n % 2 == 0 {
            faces.extend([vec![a, b, c], vec![a, c, d]]);
        } else {
            faces.extend([vec![a, b, d], vec![b, c, d]]);
        }
    }
    Raw { positions: m.positions.clone(), faces }
}

/// The `.gltf` + `.bin` pair packed into one GLB (glTF 2.0 binary container: 12-byte header,
/// a JSON chunk padded with spaces, a BIN chunk padded with zeros, both to 4 bytes), with the
/// buffer's `uri` removed so it points at the BIN chunk.
fn glb(gltf_json: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut doc: Value = serde_json::from_slice(gltf_json).expect("Avocado.gltf is JSON");
    let buffer = &mut doc["buffers"][0];
    buffer.as_object_mut().expect("buffers[0]").remove("uri");
    buffer["byteLength"] = json!(bin.len());
    let mut json = serde_json::to_vec(&doc).expect("serialise");
    json.resize(json.len().next_multiple_of(4), b' ');
    let mut bin = bin.to_vec();
    bin.resize(bin.len().next_multiple_of(4), 0);
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// A plain object from the API as JSON, to compare with the CLI's keys.
fn to_json(v: JsValue) -> Value {
    serde_wasm_bindgen::from_value(v).expect("a JSON-compatible object")
}

/// `name`, `kind` and `message` of a thrown value, which must be a JS `Error`.
fn error_parts(e: JsValue) -> (String, String, String) {
    let kind =
        js_sys::Reflect::get(&e, &JsValue::from_str("kind")).ok().and_then(|k| k.as_string());
    let e: js_sys::Error = e.dyn_into().expect("the API throws JS Error objects");
    (e.name().into(), kind.unwrap_or_default(), e.message().into())
}

fn expect_err<T>(r: Result<T, JsValue>, what: &str) -> (String, String, String) {
    match r {
        Ok(_) => panic!("{what}: expected an error, got a result"),
        Err(e) => error_parts(e),
    }
}

fn load(name: &str, bytes: &[u8]) -> Mesh {
    load_mesh(name, bytes, None).unwrap_or_else(|e| panic!("{name}: {:?}", error_parts(e)))
}

/// The polygons of an exported OBJ, as position sets.
fn obj_face_keys(text: &str) -> BTreeSet<Vec<[i64; 3]>> {
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).map(|x| x.parse().expect("coordinate")).collect();
                positions.push([c[0], c[1], c[2]]);
            }
            Some("f") => faces.push(
                it.map(|t| t.split('/').next().unwrap().parse::<u32>().expect("index") - 1)
                    .collect::<Vec<_>>(),
            ),
            _ => {}
        }
    }
    face_keys(&positions, &faces)
}

#[wasm_bindgen_test]
fn module_reports_version_and_formats() {
    assert_eq!(version(), env!("CARGO_PKG_VERSION"));
    let formats: BTreeSet<String> = supported_formats().into_iter().collect();
    let expected: BTreeSet<String> =
        ["obj", "ply", "stl", "off", "gltf", "glb"].map(String::from).into();
    assert_eq!(formats, expected);
}

#[wasm_bindgen_test]
fn obj_cube_loads_with_counts_and_render_buffers() {
    let raw = cube(2);
    let mesh = load("cube.obj", &raw.obj());
    assert_eq!(
        (mesh.name(), mesh.num_vertices(), mesh.num_faces()),
        ("cube.obj".to_owned(), 26, 24)
    );
    let info = to_json(mesh.info().unwrap());
    assert_eq!(info["file"], "cube.obj");
    for (k, v) in [("vertices", 26), ("faces", 24), ("quads", 24), ("triangles", 0), ("edges", 48)]
    {
        assert_eq!(info[k], v, "info.{k}");
    }
    for (k, v) in
        [("boundary_edges", 0), ("non_manifold_edges", 0), ("components", 1), ("genus", 0)]
    {
        assert_eq!(info[k], v, "info.{k}");
    }
    // JS has one number type, so 0.0 comes back as the integer 0: compare as f64.
    let bbox: Vec<Vec<f64>> =
        serde_json::from_value(info["bbox"].clone()).expect("bbox [[min], [max]]");
    assert_eq!(bbox, vec![vec![0.0; 3], vec![1.0; 3]]);
    // Render buffers: xyz per vertex, two triangles per quad, each polygon edge once.
    let positions = mesh.positions();
    assert_eq!(positions.len(), 26 * 3);
    assert_eq!(&positions[..3], &raw.positions[0].map(|c| c as f32)[..]);
    let triangles = mesh.triangles();
    assert_eq!(triangles.len(), 48 * 3);
    assert!(triangles.iter().all(|&v| v < 26));
    let per_face = mesh.triangle_faces();
    assert_eq!(per_face.len(), 48);
    assert_eq!(per_face.iter().copied().collect::<BTreeSet<u32>>(), (0..24).collect());
    assert_eq!(mesh.edges().len(), 48 * 2);
}

#[wasm_bindgen_test]
fn binary_stl_loads_welded() {
    let raw = triangulated(&cube(1));
    let bytes = raw.binary_stl();
    assert_eq!(bytes.len(), 84 + 12 * 50);
    let mesh = load("cube.stl", &bytes);
    // The soup's 36 corners weld to the cube's 8 vertices: a closed genus-0 surface.
    assert_eq!((mesh.num_vertices(), mesh.num_faces()), (8, 12));
    let info = to_json(mesh.info().unwrap());
    for (k, v) in
        [("triangles", 12), ("edges", 18), ("boundary_edges", 0), ("components", 1), ("genus", 0)]
    {
        assert_eq!(info[k], v, "info.{k}");
    }
    // The format comes from the bytes when the name has no known extension.
    let by_bytes = load("upload", &bytes);
    assert_eq!((by_bytes.num_vertices(), by_bytes.num_faces()), (8, 12));
}

#[wasm_bindgen_test]
fn glb_and_gltf_with_buffer_load_the_avocado() {
    let glb = glb(AVOCADO_GLTF, AVOCADO_BIN);
    let mesh = load("Avocado.glb", &glb);
    assert_eq!((mesh.num_vertices(), mesh.num_faces()), (406, 682));
    let info = to_json(mesh.info().unwrap());
    assert_eq!((info["triangles"].clone(), info["components"].clone()), (json!(682), json!(3)));

    // The .gltf with its .bin dropped beside it, passed as a Map and as a plain object.
    let files = js_sys::Map::new();
    files.set(&"Avocado.bin".into(), &js_sys::Uint8Array::from(AVOCADO_BIN));
    let from_map =
        load_mesh("Avocado.gltf", AVOCADO_GLTF, Some(files.into())).map_err(error_parts).unwrap();
    assert_eq!((from_map.num_vertices(), from_map.num_faces()), (406, 682));
    assert_eq!(from_map.positions(), mesh.positions());
    let object = js_sys::Object::new();
    js_sys::Reflect::set(&object, &"Avocado.bin".into(), &js_sys::Uint8Array::from(AVOCADO_BIN))
        .unwrap();
    let from_object =
        load_mesh("Avocado.gltf", AVOCADO_GLTF, Some(object)).map_err(error_parts).unwrap();
    assert_eq!(from_object.triangles(), mesh.triangles());

    // Without the buffer the error names the file and the missing URI.
    let (name, kind, message) =
        expect_err(load_mesh("Avocado.gltf", AVOCADO_GLTF, None), "gltf without .bin");
    assert_eq!((name.as_str(), kind.as_str()), ("MeshIoError", "MissingResource"));
    assert!(message.starts_with("Avocado.gltf: missing resource \"Avocado.bin\""), "{message}");
}

#[wasm_bindgen_test]
fn cube_metrics_and_layout() {
    let mesh = load("cube3.obj", &cube(3).obj());
    let m = to_json(mesh.metrics(None).unwrap());
    for (k, v) in
        [("faces", 54), ("quads", 54), ("non_quads", 0), ("charts", 6), ("irregular_vertices", 8)]
    {
        assert_eq!(m[k], v, "metrics.{k}: {m}");
    }
    for k in ["s_l", "s_fl", "s_el", "sj_mean", "sj_min"] {
        let x = m[k].as_f64().unwrap_or_else(|| panic!("metrics.{k} missing: {m}"));
        assert!((x - 1.0).abs() < 1e-9, "metrics.{k} = {x}");
    }
    assert_eq!(m["hausdorff"], Value::Null);
    assert_eq!(m["components"].as_array().map(Vec::len), Some(1));
    // The "layout" complex mode agrees on a cube: each side is one chart either way.
    assert_eq!(to_json(mesh.metrics(Some("layout".into())).unwrap())["charts"], 6);

    let layout = mesh.analyze_layout(None).map_err(error_parts).unwrap();
    assert_eq!(layout.num_charts(), 6);
    let charted = layout.chart_mesh();
    assert_eq!((charted.num_vertices(), charted.num_faces()), (56, 54));
    // Six charts of nine faces, and each chart one side of the cube (all its faces share the
    // coordinate that is 0 or 1 on that side).
    let charts = layout.face_charts();
    assert_eq!(charts.len(), 54);
    let mut sizes: BTreeMap<u32, usize> = BTreeMap::new();
    charts.iter().for_each(|&c| *sizes.entry(c).or_default() += 1);
    assert_eq!(sizes.values().copied().collect::<Vec<_>>(), vec![9; 6], "{sizes:?}");
    let positions = charted.positions();
    let tri_faces = charted.triangle_faces();
    let mut sides: BTreeMap<u32, BTreeSet<(usize, i32)>> = BTreeMap::new();
    for (t, tri) in charted.triangles().chunks(3).enumerate() {
        let chart = charts[tri_faces[t] as usize];
        // The axis and side this triangle lies on: the coordinate its three corners share.
        let p = |v: u32, a: usize| positions[v as usize * 3 + a];
        let axis = (0..3).find(|&a| {
            tri.iter().all(|&v| p(v, a) == p(tri[0], a))
                && (p(tri[0], a) == 0.0 || p(tri[0], a) == 1.0)
        });
        let axis = axis.expect("every cube face lies on a side");
        sides.entry(chart).or_default().insert((axis, p(tri[0], axis) as i32));
    }
    assert!(sides.values().all(|s| s.len() == 1), "a chart spans two sides: {sides:?}");
    assert_eq!(sides.values().flatten().collect::<BTreeSet<_>>().len(), 6);
    // The irregular vertices are exactly the 8 corners.
    let corners: BTreeSet<[i32; 3]> = layout
        .irregular_vertices()
        .iter()
        .map(|&v| {
            let c = [0, 1, 2].map(|a| positions[v as usize * 3 + a]);
            assert!(
                c.iter().all(|&x| x == 0.0 || x == 1.0),
                "irregular vertex {v} at {c:?} is not a corner"
            );
            c.map(|x| x as i32)
        })
        .collect();
    assert_eq!(corners.len(), 8);
}

#[wasm_bindgen_test]
fn recovery_gives_back_the_quads() {
    for (name, quads) in [("grid.obj", grid(4, 3)), ("cube.obj", cube(2))] {
        let tris = triangulated(&quads);
        let mesh = load(name, &tris.obj());
        let mut recovered = mesh.recover_quads().map_err(error_parts).unwrap();
        let report = to_json(recovered.report().unwrap());
        let n = quads.faces.len();
        assert_eq!(report["triangles_in"], 2 * n, "{name}: {report}");
        assert_eq!(report["quads_out"], n, "{name}: {report}");
        assert_eq!(report["triangles_left"], 0, "{name}: {report}");
        assert_eq!(report["all_quad"], true, "{name}: {report}");
        assert_eq!(report["components"], 1, "{name}: {report}");
        let out = recovered.take_mesh().map_err(error_parts).unwrap();
        assert_eq!(out.num_faces(), n);
        // The very quads the triangles came from, whatever the output's vertex order.
        let obj = out.export_mesh("obj").map_err(error_parts).unwrap();
        let got = obj_face_keys(std::str::from_utf8(&obj).expect("OBJ is text"));
        assert_eq!(
            got,
            quads.face_keys(),
            "{name}: recovered faces differ from the original quads"
        );
        // The mesh moves out once.
        let (name2, kind, _) = expect_err(recovered.take_mesh(), "second takeMesh");
        assert_eq!((name2.as_str(), kind.as_str()), ("ArgumentError", "InvalidArgument"));
    }
}

#[wasm_bindgen_test]
fn cdf_on_the_cube() {
    let mesh = load("cube3.obj", &cube(3).obj());
    let mut result = mesh.cdf(false, 0, None).map_err(error_parts).unwrap();
    let report = to_json(result.report().unwrap());
    assert_eq!(
        (report["charts"].clone(), report["vertices"].clone(), report["faces"].clone()),
        (json!(6), json!(56), json!(54))
    );
    assert_eq!(report["repairs"], json!([]));
    let fields = result.take_mesh().map_err(error_parts).unwrap();
    let colors = fields.vertex_colors();
    assert_eq!(colors.len(), 56 * 3);
    // The colour map spans the field: chart borders and chart centres get different colours.
    assert!(colors.chunks(3).collect::<BTreeSet<_>>().len() > 1);
    let (name, kind, _) =
        expect_err(mesh.cdf(false, 0, Some("hue".into())), "unknown colour field");
    assert_eq!((name.as_str(), kind.as_str()), ("ArgumentError", "InvalidArgument"));
}

#[wasm_bindgen_test]
fn bad_input_gives_typed_errors() {
    let cases: [(&str, &[u8], &str, &str, &str); 5] = [
        (
            "bad.obj",
            b"v 0 0 0\nv 1 0 0\nf 1 2 5\n",
            "MeshIoError",
            "IndexOutOfRange",
            "bad.obj:3: face index 5 out of range (mesh has 2 vertices)",
        ),
        (
            "notes.xyz",
            b"\x00\x01 not a mesh",
            "MeshIoError",
            "UnknownFormat",
            "notes.xyz: unknown mesh format",
        ),
        ("two.obj", b"v 0 0 0\nv 1 0\n", "MeshIoError", "Syntax", "two.obj:2: "),
        (
            "broken.glb",
            b"glTF\x02\x00\x00\x00\xff\x00\x00\x00junk",
            "MeshIoError",
            "",
            "broken.glb",
        ),
        ("points.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "MeshError", "Empty", "points.obj: "),
    ];
    for (file, bytes, name, kind, message) in cases {
        let (n, k, m) = expect_err(load_mesh(file, bytes, None), file);
        assert_eq!(n, name, "{file}: {m}");
        if !kind.is_empty() {
            assert_eq!(k, kind, "{file}: {m}");
        } else {
            assert!(!k.is_empty(), "{file}: no kind on the error ({m})");
        }
        assert!(m.starts_with(message), "{file}: message {m:?} does not start with {message:?}");
    }
    // A binary STL whose count promises more facets than it holds.
    let mut stl = triangulated(&cube(1)).binary_stl();
    stl.truncate(84 + 3 * 50 + 10);
    let (n, k, m) = expect_err(load_mesh("short.stl", &stl, None), "short.stl");
    assert_eq!((n.as_str(), k.as_str()), ("MeshIoError", "Truncated"), "{m}");
    assert!(m.starts_with("short.stl: byte 234: truncated binary STL"), "{m}");

    // Bad arguments to a loaded mesh's methods.
    let mesh = load("cube.obj", &cube(1).obj());
    let (n, k, m) = expect_err(mesh.metrics(Some("bogus".into())), "metrics mode");
    assert_eq!((n.as_str(), k.as_str()), ("ArgumentError", "InvalidArgument"), "{m}");
    assert!(m.contains("\"bogus\""), "{m}");
    let (n, _, m) = expect_err(mesh.export_mesh("xyz"), "export format");
    assert_eq!(n, "ArgumentError", "{m}");
    // Extraction needs a triangle mesh and a readable field file.
    let (n, _, m) = expect_err(mesh.extract("fields.npz", b"PK", None, None), "extract on quads");
    assert_eq!(n, "ExtractError", "{m}");
    assert!(m.starts_with("cube.obj: "), "{m}");
    let tris = load("tris.obj", &triangulated(&cube(1)).obj());
    let (n, _, m) = expect_err(
        tris.extract("fields.npz", b"not a zip", None, None),
        "extract with a bad field file",
    );
    assert_eq!(n, "ExtractError", "{m}");
    assert!(m.starts_with("fields.npz: "), "{m}");
    // A refinement target out of range is refused before the field file is read.
    let target = |k: &str, v: &str| (Some(k.to_owned()), Some(v.to_owned()));
    let (kind, value) = target("faces", "0");
    let (n, _, m) = expect_err(tris.extract("fields.npz", b"not a zip", kind, value), "faces 0");
    assert_eq!(n, "ArgumentError", "{m}");
    assert_eq!(m, "refinement target faces: 0 is not in 1..=10000000");
    let (kind, value) = target("edge", "200%");
    let (_, _, m) = expect_err(tris.extract("fields.npz", b"not a zip", kind, value), "edge");
    assert_eq!(m, "refinement target edge: 200 is not in (0, 100]");
}

/// The page's best of k picks with the CLI's rule (squadgen::remesh::candidates): the highest
/// S_l, ties to fewer charts; failed candidates only when nothing else is there.
#[wasm_bindgen_test]
fn best_candidate_follows_the_cli_rule() {
    let js = |v: Value| {
        serde::Serialize::serialize(&v, &serde_wasm_bindgen::Serializer::json_compatible()).unwrap()
    };
    let scored = |seed: u64, s_l: f64, charts: u64| json!({"seed": seed, "s_l": s_l, "charts": charts, "irregular_vertices": 8, "faces": 900, "error": null});
    let failed = |seed: u64| json!({"seed": seed, "s_l": null, "charts": null, "irregular_vertices": null, "faces": null, "error": "no layout"});
    let list = json!([failed(0), scored(1, 0.5, 30), scored(2, 0.9, 40), scored(3, 0.9, 12)]);
    assert_eq!(best_candidate(js(list)).unwrap(), Some(3));
    assert_eq!(best_candidate(js(json!([failed(0), failed(1)]))).unwrap(), None);
    let (n, _, m) = expect_err(best_candidate(js(json!([{"seed": "x"}]))), "bad candidates");
    assert_eq!(n, "ArgumentError", "{m}");
}
