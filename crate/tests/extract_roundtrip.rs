//! Extraction acceptance (paper section 6.4 against known layouts): the oracle round trip of
//! `squadgen::extract::roundtrip` on the generated primitives and the pure-quad meshes of
//! `shared/meshes/B_quad`, and `squadgen extract` / `squadgen roundtrip` end to end.
//!
//! The full table is `#[ignore]` (published discretisation, 0.2 % of the diagonal: about a
//! million triangles per mesh); run it in release:
//! `cargo test --release -p squadgen --test extract_roundtrip -- --ignored --nocapture`
//! (`SQUADGEN_RT_NOISE=0.1` adds noise, `SQUADGEN_RT_CHART_SIDE=F` remeshes at F × the median
//! chart extent, never finer than the published target, `SQUADGEN_RT_ONLY=a,b` keeps the
//! meshes whose name contains a or b).

use squadgen::extract::pipeline::RemeshTarget;
use squadgen::extract::{roundtrip, RoundTripOptions};
use squadgen::mesh::primitives::{bent_tube, cube, cylinder, grid, l_polycube, torus};
use squadgen::mesh::PolyMesh;
use std::path::{Path, PathBuf};
use std::process::Command;

fn shared() -> PathBuf {
    std::env::var_os("SQUADGEN_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"))
}

fn squadgen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_squadgen")).args(args).output().expect("run squadgen")
}

/// The generated primitives of the acceptance list.
fn primitives() -> Vec<(String, PolyMesh)> {
    vec![
        ("grid 6x4".into(), grid(6, 4)),
        ("cube 4".into(), cube(4)),
        ("cylinder 32x8".into(), cylinder(32, 8, 1.0, 2.0)),
        ("torus 32x16".into(), torus(32, 16, 3.0, 1.0)),
        ("l_polycube 3".into(), l_polycube(3)),
        ("bent_tube 24x16".into(), bent_tube(24, 16, 0.5, 2.0, std::f64::consts::FRAC_PI_2)),
    ]
}

fn b_quad() -> Vec<(String, PolyMesh)> {
    let dir = shared().join("meshes/B_quad");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("no {} here; B_quad rows skipped", dir.display());
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            let mesh = squadgen::io::read_mesh_path(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (name, mesh)
        })
        .collect()
}

#[test]
#[ignore]
fn roundtrip_table() {
    let noise: f64 = std::env::var("SQUADGEN_RT_NOISE").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let target = match std::env::var("SQUADGEN_RT_CHART_SIDE").ok().and_then(|s| s.parse().ok()) {
        Some(f) => RemeshTarget::ChartSide(f),
        None => RemeshTarget::BboxFraction(0.002),
    };
    let options = RoundTripOptions { target, noise, ..RoundTripOptions::default() };
    println!("noise {noise}, target {target:?}");
    println!("| mesh | triangles | densify | charts in → out | irregular in → out | S_l in → out | quads / non-quads | Hausdorff | accepted | seconds (remesh, fields, cluster, layout, refine) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let (mut total, mut same, mut accepted, mut charts_in, mut charts_out) = (0, 0, 0, 0usize, 0usize);
    // SQUADGEN_RT_ONLY=a,b: only the meshes whose name contains one of these.
    let only: Vec<String> = std::env::var("SQUADGEN_RT_ONLY").map(|s| s.split(',').map(str::to_owned).collect()).unwrap_or_default();
    for (name, mesh) in primitives().into_iter().chain(b_quad()) {
        if !only.is_empty() && !only.iter().any(|o| name.contains(o.as_str())) {
            continue;
        }
        total += 1;
        match roundtrip(&mesh, &options) {
            Ok(r) => {
                let (i, o, s) = (r.input, r.output, r.extraction.seconds);
                if (i.charts, i.irregular_vertices) == (o.charts, o.irregular_vertices) {
                    same += 1;
                }
                accepted += r.accepted() as usize;
                charts_in += i.charts;
                charts_out += o.charts;
                println!(
                    "| {name} | {} | {} | {} → {} | {} → {} | {:.3} → {:.3} | {} / {} | {:.5} | {} | {:.2}, {:.2}, {:.2}, {:.2}, {:.2} |",
                    r.extraction.surface.num_triangles(),
                    r.densify,
                    i.charts,
                    o.charts,
                    i.irregular_vertices,
                    o.irregular_vertices,
                    i.s_l,
                    o.s_l,
                    o.quads,
                    o.non_quads,
                    o.hausdorff,
                    if r.accepted() { "yes" } else { "no" },
                    s.remesh,
                    s.fields,
                    s.cluster,
                    s.layout,
                    s.refine
                );
            }
            Err(e) => println!("| {name} | error: {e} | | | | | | | no | |"),
        }
    }
    println!("same charts and irregular vertices: {same} of {total}; accepted (all four criteria): {accepted} of {total}; charts in {charts_in}, out {charts_out} (meshes that extracted)");
    if noise == 0.0 {
        assert!(10 * same >= 9 * total, "only {same} of {total} keep charts and irregular vertices");
    }
}

fn write_obj(path: &Path, mesh: &PolyMesh) {
    std::fs::write(path, squadgen::io::write_obj("test.obj", mesh).unwrap()).unwrap();
}

#[test]
fn roundtrip_cli_json_and_errors() {
    let dir = std::env::temp_dir().join(format!("squadgen-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("cube.obj");
    write_obj(&input, &cube(4));
    let out = dir.join("out.obj");
    let o = squadgen(&["roundtrip", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--chart-side", "0.025", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["input"]["charts"], 6);
    assert_eq!(j["input"]["irregular_vertices"], 8);
    assert_eq!(j["output"]["charts"], 6);
    assert_eq!(j["output"]["irregular_vertices"], 8);
    assert_eq!(j["output"]["quads"], 384);
    assert_eq!(j["output"]["non_quads"], 0);
    assert!(j["output"]["hausdorff"].as_f64().unwrap() < 1e-6);
    assert!(j["output"]["s_l"].as_f64().unwrap() >= 0.98);
    for k in ["remesh", "cluster", "layout", "refine"] {
        assert!(j["seconds"][k].as_f64().unwrap() >= 0.0, "seconds.{k}");
    }
    let written = squadgen::io::read_mesh_path(&out).unwrap();
    assert_eq!(written.num_faces(), 384);
    assert!(written.is_all_quad());
    // Noise runs and is reproducible; bad arguments and inputs are exit 2, never a panic.
    let noisy = |seed: &str| squadgen(&["roundtrip", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--chart-side", "0.025", "--noise", "0.1", "--seed", seed, "--json"]);
    let (a, b) = (noisy("5"), noisy("5"));
    assert_eq!(a.status.code(), b.status.code());
    assert!(a.status.code() == Some(0) || a.status.code() == Some(2), "{:?}", a.status);
    if a.status.success() {
        let (ja, jb): (serde_json::Value, serde_json::Value) = (serde_json::from_slice(&a.stdout).unwrap(), serde_json::from_slice(&b.stdout).unwrap());
        assert_eq!(ja["output"], jb["output"]);
    }
    let bad = squadgen(&["roundtrip", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--noise=-1"]);
    assert_eq!(bad.status.code(), Some(2));
    let broken = dir.join("broken.obj");
    std::fs::write(&broken, b"v 0 0 0\nf 1 2 3 4\n").unwrap();
    let bad_file = squadgen(&["roundtrip", broken.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(bad_file.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad_file.stderr));
    assert!(String::from_utf8_lossy(&bad_file.stderr).contains("broken.obj"));
    let missing = squadgen(&["roundtrip", dir.join("nope.obj").to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn extract_cli_reads_safetensors_fields() {
    use safetensors::tensor::TensorView;
    use safetensors::Dtype;
    use squadgen::extract::{FieldSource, OracleSource};
    let dir = std::env::temp_dir().join(format!("squadgen-ex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A remeshed cube and the oracle's fields per triangle, as a field file.
    let quad = cube(4);
    let r = squadgen::remesh::remesh(&quad.triangulated().0, &squadgen::remesh::RemeshOptions { target_edge: Some(0.08), ..Default::default() }).unwrap();
    let centres = squadgen::extract::pipeline::triangle_centres(&r.mesh);
    let f = OracleSource::new(&quad, 130.0).unwrap().fields(&centres).unwrap();
    let bytes = |v: Vec<f32>| v.into_iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let n = f.len();
    let cdf = bytes(f.iter().map(|v| v.cdf as f32).collect());
    let dcdf = bytes(f.iter().map(|v| v.dcdf as f32).collect());
    let off = bytes(f.iter().flat_map(|v| v.to_dual_centre.to_array().map(|x| x as f32)).collect());
    let offc = bytes(f.iter().flat_map(|v| v.to_centre.to_array().map(|x| x as f32)).collect());
    let views = vec![
        ("cdf", TensorView::new(Dtype::F32, vec![n], &cdf).unwrap()),
        ("dcdf", TensorView::new(Dtype::F32, vec![n], &dcdf).unwrap()),
        ("offset", TensorView::new(Dtype::F32, vec![n, 3], &off).unwrap()),
        ("offsetc", TensorView::new(Dtype::F32, vec![n, 3], &offc).unwrap()),
    ];
    let fields = dir.join("fields.safetensors");
    std::fs::write(&fields, safetensors::serialize(views, &None).unwrap()).unwrap();
    let mesh = dir.join("tri.obj");
    write_obj(&mesh, &r.mesh.to_poly());
    let out = dir.join("quads.ply");
    let o = squadgen(&["extract", mesh.to_str().unwrap(), "--fields", fields.to_str().unwrap(), "-o", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["clusters"], 6);
    assert_eq!(j["layout_faces"], 6);
    assert_eq!(j["output"]["charts"], 6);
    assert_eq!(j["output"]["irregular_vertices"], 8);
    assert_eq!(j["output"]["non_quads"], 0);
    assert!(j["output"]["hausdorff"].as_f64().unwrap() < 0.01);
    assert_eq!(squadgen::io::read_mesh_path(&out).unwrap().num_faces(), 384);
    // Fields for another mesh, an unknown extension, a quad input: exit 2 with the file named.
    let other = dir.join("other.obj");
    write_obj(&other, &cube(3).triangulated().0.to_poly());
    let wrong = squadgen(&["extract", other.to_str().unwrap(), "--fields", fields.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(wrong.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("fields.safetensors"));
    let txt = dir.join("fields.txt");
    std::fs::write(&txt, b"cdf").unwrap();
    assert_eq!(squadgen(&["extract", mesh.to_str().unwrap(), "--fields", txt.to_str().unwrap(), "-o", out.to_str().unwrap()]).status.code(), Some(2));
    let quads = dir.join("quads.obj");
    write_obj(&quads, &quad);
    assert_eq!(squadgen(&["extract", quads.to_str().unwrap(), "--fields", fields.to_str().unwrap(), "-o", out.to_str().unwrap()]).status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}
