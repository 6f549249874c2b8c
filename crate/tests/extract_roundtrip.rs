//! Extraction acceptance (paper section 6.4 against known layouts): the oracle round trip of
//! `squadgen::extract::roundtrip` on the generated primitives and the pure-quad meshes of
//! `shared/meshes/B_quad`, and `squadgen extract` / `squadgen roundtrip` end to end. The
//! quad-dominant ("mixed") meshes of B_quad run too, split into quads, and are reported in their
//! own summary line: the acceptance rule names the pure-quad meshes.
//!
//! CI runs the acceptance rule on a subset (`refine_targets.rs`: primitives and B_quad meshes at
//! a 1 % discretisation). The full table here is `#[ignore]`: the published discretisation
//! (0.2 % of the diagonal, about a million triangles per mesh) at the default refinement target,
//! a few minutes per mesh in release:
//! `cargo test --release -p squadgen --test extract_roundtrip -- --ignored --nocapture`
//! (`SQUADGEN_RT_NOISE=0.1` adds that noise to the fields and only reports; `SQUADGEN_RT_ONLY=a,b`
//! keeps the meshes whose name contains a or b). It fails when a pure-quad mesh is not accepted.
//! Diagnostics of one mesh's round trip: `crate/examples/extract_diagnose.rs`.

use squadgen::extract::{roundtrip, RoundTripOptions};
use squadgen::mesh::shapes::{bent_tube, cube, cylinder, grid, l_polycube, torus};
use squadgen::mesh::PolyMesh;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::shared_dir as shared;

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
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            let mesh =
                squadgen::io::read_mesh_path(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (name, mesh)
        })
        .collect()
}

#[test]
#[ignore]
fn roundtrip_table() {
    let noise: f64 =
        std::env::var("SQUADGEN_RT_NOISE").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let options = RoundTripOptions { noise, ..RoundTripOptions::default() };
    let only: Vec<String> = std::env::var("SQUADGEN_RT_ONLY")
        .map(|s| s.split(',').map(str::to_owned).collect())
        .unwrap_or_default();
    println!("noise {noise}, target {:?}, grading {:?}", options.target, options.grading);
    println!("| mesh | triangles | densify | charts in → out | irregular in → out | S_l in → out | S_l in at out's faces | quads / non-quads | Hausdorff | accepted | seconds (remesh, fields, cluster, layout, refine) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    // Tallies per group: [pure quad (the acceptance set: primitives and pure-quad B_quad), mixed].
    let mut tally = [Tally::default(); 2];
    let mut rejected = Vec::new();
    for (name, mesh) in primitives().into_iter().chain(b_quad()) {
        if !only.is_empty() && !only.iter().any(|o| name.contains(o.as_str())) {
            continue;
        }
        let group = usize::from(!mesh.is_all_quad());
        let t = &mut tally[group];
        t.total += 1;
        let name = if group == 1 { format!("{name} (mixed)") } else { name };
        match roundtrip(&mesh, &options) {
            Ok(r) => {
                t.add(&r);
                println!("{}", table_row(&name, &r));
                if group == 0 && !r.accepted() {
                    rejected.push(name);
                }
            }
            Err(e) => {
                println!("| {name} | error: {e} | | | | | | | no | |");
                if group == 0 {
                    rejected.push(name);
                }
            }
        }
    }
    for (label, t) in ["pure quad (acceptance set)", "mixed (split into quads)"].iter().zip(&tally)
    {
        if t.total > 0 {
            println!(
                "{label}: same charts and irregular vertices {} of {}; all-quad {}; S_l ≥ input at the output's resolution − 0.02 {}; Hausdorff < 0.01 {}; accepted (all four) {}; charts in {}, out {} (meshes that extracted)",
                t.same, t.total, t.all_quad, t.s_l_matched, t.hausdorff, t.accepted, t.charts_in, t.charts_out
            );
        }
    }
    if noise == 0.0 {
        assert!(rejected.is_empty(), "pure-quad meshes not accepted: {rejected:?}");
    }
}

/// One row of the table.
fn table_row(name: &str, r: &squadgen::extract::RoundTrip) -> String {
    let (i, o, s) = (r.input, r.output, r.extraction.seconds);
    let m = r.input_at_output_faces;
    format!(
        "| {name} | {} | {} | {} → {} | {} → {} | {:.3} → {:.3} | {:.3} ({} faces) | {} / {} | {:.5} | {} | {:.2}, {:.2}, {:.2}, {:.2}, {:.2} |",
        r.extraction.surface.num_triangles(),
        densify_label(r),
        i.charts,
        o.charts,
        i.irregular_vertices,
        o.irregular_vertices,
        i.s_l,
        o.s_l,
        m.s_l,
        m.faces,
        o.quads,
        o.non_quads,
        o.hausdorff,
        if r.accepted() { "yes" } else { "no" },
        s.remesh,
        s.fields,
        s.cluster,
        s.layout,
        s.refine
    )
}

/// The densify column: one factor, or "per part" with the factors and how many parts had each.
fn densify_label(r: &squadgen::extract::RoundTrip) -> String {
    if r.component_densify.is_empty() {
        return r.densify.to_string();
    }
    let mut count = std::collections::BTreeMap::new();
    for &n in &r.component_densify {
        *count.entry(n).or_insert(0usize) += 1;
    }
    let parts: Vec<String> = count.iter().map(|(n, k)| format!("{n}×{k}")).collect();
    format!("per part {}", parts.join(" "))
}

/// Counts of one group of round-trip rows.
#[derive(Clone, Copy, Default)]
struct Tally {
    total: usize,
    same: usize,
    all_quad: usize,
    /// S_l at most 0.02 below the input's at the output's resolution.
    s_l_matched: usize,
    hausdorff: usize,
    accepted: usize,
    charts_in: usize,
    charts_out: usize,
}

impl Tally {
    /// Counts a round trip that extracted.
    fn add(&mut self, r: &squadgen::extract::RoundTrip) {
        let (i, o) = (r.input, r.output);
        self.same +=
            usize::from((i.charts, i.irregular_vertices) == (o.charts, o.irregular_vertices));
        self.all_quad += usize::from(o.non_quads == 0);
        self.s_l_matched += usize::from(o.s_l >= r.input_at_output_faces.s_l - 0.02);
        self.hausdorff += usize::from(o.hausdorff < 0.01);
        self.accepted += usize::from(r.accepted());
        self.charts_in += i.charts;
        self.charts_out += o.charts;
    }
}

fn write_obj(path: &Path, mesh: &PolyMesh) {
    std::fs::write(path, squadgen::io::write_obj("test.obj", mesh).unwrap()).unwrap();
}

/// The Dolphin at the published discretisation: a 58-quad layout whose two tapering strip charts
/// are narrow only at their ends. The per-face grading must refine those ends alone, near the
/// uniform remesh's 278k triangles rather than the whole strips, and the round trip must still
/// be accepted.
#[test]
fn the_dolphin_is_graded_only_where_its_charts_are_narrow() {
    let path = shared().join("meshes/B_quad/hexbnd_sweep2016_Dolphin_1.obj");
    let mesh = squadgen::io::read_mesh_path(&path).unwrap();
    let r = roundtrip(&mesh, &RoundTripOptions { hausdorff_samples: 20_000, ..Default::default() })
        .unwrap();
    let triangles = r.extraction.surface.num_triangles();
    assert!((278_000..320_000).contains(&triangles), "{triangles} triangles");
    assert_eq!((r.output.charts, r.output.irregular_vertices), (6, 8));
    assert!(r.accepted(), "{:?}", r.output);
}

#[test]
fn roundtrip_cli_json_and_errors() {
    let dir = std::env::temp_dir().join(format!("squadgen-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("cube.obj");
    write_obj(&input, &cube(4));
    let out = dir.join("out.obj");
    let o = squadgen(&[
        "roundtrip",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--chart-side",
        "0.025",
        "--json",
        "--progress",
        "--levels",
        "3",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // --progress: one stderr line per stage, in order; stdout stays the JSON object alone.
    let log = String::from_utf8_lossy(&o.stderr);
    let order = [
        "remeshing 192 triangles",
        "trial layouts",
        "fields at",
        "clustering",
        "layout of 6 clusters",
        "refining a layout of 6 faces",
        "measuring",
    ];
    let lines: Vec<&str> = log.lines().collect();
    assert_eq!(lines.len(), order.len(), "{log}");
    for (line, what) in lines.iter().zip(order) {
        assert!(line.starts_with("squadgen: ") && line.contains(what), "{what}: {log}");
    }
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["repairs"], serde_json::json!([]), "a clean cube needs no repair");
    assert_eq!(j["input"]["charts"], 6);
    assert_eq!(j["input"]["irregular_vertices"], 8);
    assert_eq!(j["output"]["charts"], 6);
    assert_eq!(j["output"]["irregular_vertices"], 8);
    assert_eq!(j["output"]["quads"], 384);
    assert_eq!(j["output"]["non_quads"], 0);
    assert!(j["output"]["hausdorff"].as_f64().unwrap() < 1e-6);
    assert!(j["output"]["s_l"].as_f64().unwrap() >= 0.98);
    // The 96-quad input subdivided once has the output's 384 faces.
    assert_eq!(j["input_at_output_faces"]["levels"], 1);
    assert_eq!(j["input_at_output_faces"]["faces"], 384);
    assert_eq!(j["input_at_output_faces"]["s_l"], 1.0);
    for k in ["remesh", "cluster", "layout", "refine"] {
        assert!(j["seconds"][k].as_f64().unwrap() >= 0.0, "seconds.{k}");
    }
    let written = squadgen::io::read_mesh_path(&out).unwrap();
    assert_eq!(written.num_faces(), 384);
    assert!(written.is_all_quad());
    assert_eq!(j["target"], serde_json::json!({"kind": "levels", "value": 3}));
    assert_eq!(j["reached"]["faces"], 384);
    assert_eq!(
        (j["reached"]["met"].as_bool(), j["reached"]["capped"].as_bool()),
        (Some(true), Some(false))
    );
    // The default target (a deviation of 0.5 % of the diagonal) and the others: each reported
    // as asked, met, the layout kept; two targets at once are an argument error.
    let run = |extra: &[&str]| {
        let mut a = vec!["roundtrip", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
        a.extend_from_slice(&["--chart-side", "0.025", "--json"]);
        a.extend_from_slice(extra);
        let o = squadgen(&a);
        assert!(o.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    for (extra, kind, value) in [
        (&[][..], "max_deviation", 0.005),
        (&["--max-deviation", "0.002"][..], "max_deviation", 0.002),
        (&["--faces", "1000"][..], "faces", 1000.0),
        // 5 % of the cube's diagonal (2·√3).
        (&["--edge", "5%"][..], "edge_length", 0.05 * 12f64.sqrt()),
        (&["--edge", "0.2"][..], "edge_length", 0.2),
    ] {
        let j = run(extra);
        assert_eq!(j["target"]["kind"], kind, "{extra:?}");
        assert!((j["target"]["value"].as_f64().unwrap() - value).abs() < 1e-12, "{extra:?}");
        assert_eq!(j["reached"]["met"], true, "{extra:?}: {}", j["reached"]);
        assert_eq!(
            (j["output"]["charts"].as_u64(), j["output"]["irregular_vertices"].as_u64()),
            (Some(6), Some(8))
        );
        if kind == "faces" {
            let faces = j["reached"]["faces"].as_u64().unwrap();
            assert!((900..=1100).contains(&faces), "{faces}");
        }
    }
    for both in
        [&["--faces", "100", "--max-deviation", "0.01"][..], &["--levels", "2", "--edge", "1%"]]
    {
        let mut a = vec!["roundtrip", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
        a.extend_from_slice(both);
        assert_eq!(squadgen(&a).status.code(), Some(2), "{both:?}");
    }
    let bad_edge = squadgen(&[
        "roundtrip",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--edge",
        "0%",
    ]);
    assert_eq!(bad_edge.status.code(), Some(2));
    // Noise runs and is reproducible; bad arguments and inputs are exit 2, never a panic.
    let noisy = |seed: &str| {
        squadgen(&[
            "roundtrip",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--chart-side",
            "0.025",
            "--noise",
            "0.1",
            "--seed",
            seed,
            "--json",
        ])
    };
    let (a, b) = (noisy("5"), noisy("5"));
    assert_eq!(a.status.code(), b.status.code());
    // Without --progress, and stderr not a terminal, no stage lines.
    assert!(
        !String::from_utf8_lossy(&a.stderr).contains("clustering"),
        "{}",
        String::from_utf8_lossy(&a.stderr)
    );
    // 0: accepted; 1: ran, not accepted (the JSON still printed); 2: refused.
    assert!(matches!(a.status.code(), Some(0..=2)), "{:?}", a.status);
    if a.status.code() != Some(2) {
        let (ja, jb): (serde_json::Value, serde_json::Value) = (
            serde_json::from_slice(&a.stdout).unwrap(),
            serde_json::from_slice(&b.stdout).unwrap(),
        );
        assert_eq!(ja["output"], jb["output"]);
        assert_eq!(
            ja["accepted"].as_bool(),
            Some(a.status.success()),
            "exit 0 exactly when accepted"
        );
    }
    let bad = squadgen(&[
        "roundtrip",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--noise=-1",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let bad_grading = squadgen(&[
        "roundtrip",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--edges-across=-1",
    ]);
    assert_eq!(bad_grading.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad_grading.stderr).contains("--edges-across"));
    let broken = dir.join("broken.obj");
    std::fs::write(&broken, b"v 0 0 0\nf 1 2 3 4\n").unwrap();
    let bad_file = squadgen(&["roundtrip", broken.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(bad_file.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad_file.stderr));
    assert!(String::from_utf8_lossy(&bad_file.stderr).contains("broken.obj"));
    // A triangle mesh is not a quad layout: refused at once, not split and traced for minutes.
    let tri = dir.join("cube_tri.obj");
    write_obj(&tri, &PolyMesh::from(cube(40).triangulated().0));
    let started = std::time::Instant::now();
    let refused = squadgen(&["roundtrip", tri.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cube_tri.obj") && err.contains("not a quad layout: 0 of 19200 faces"),
        "{err}"
    );
    assert!(started.elapsed().as_secs() < 60, "refused before any remeshing");
    let missing = squadgen(&[
        "roundtrip",
        dir.join("nope.obj").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(missing.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Remeshes `quad` at `edge` and writes the surface (`tri.obj`) and the oracle's plain fields
/// per triangle (`fields.safetensors`) into `dir`.
fn write_field_file(dir: &Path, quad: &PolyMesh, edge: f64) -> (PathBuf, PathBuf) {
    use safetensors::tensor::TensorView;
    use safetensors::Dtype;
    use squadgen::extract::{FieldSource, OracleSource};
    let r = squadgen::discretize::discretize(
        &quad.triangulated().0,
        &squadgen::discretize::DiscretizeOptions { target_edge: Some(edge), ..Default::default() },
    )
    .unwrap();
    let centres = squadgen::extract::triangle_centres(&r.mesh);
    let f = OracleSource::new(quad, 130.0).unwrap().fields(&centres).unwrap();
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
    (mesh, fields)
}

/// Plain fields of a one-chart open cylinder close no polygon layout. `squadgen extract` retries
/// with the file's fields densified (factors 1 and 2); pointwise densification keeps the chart
/// centre offsets for factor 2, which do not separate the band's subcharts, so this input still
/// ends in exit 2 with the mesh named: a typed error, no panic (the oracle round trip densifies
/// exactly and extracts it).
#[test]
fn extract_cli_one_chart_band_is_a_clean_error() {
    let dir = std::env::temp_dir().join(format!("squadgen-exd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mesh, fields) = write_field_file(&dir, &cylinder(32, 8, 1.0, 2.0), 0.06);
    let out = dir.join("quads.obj");
    let o = squadgen(&[
        "extract",
        mesh.to_str().unwrap(),
        "--fields",
        fields.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("tri.obj") && err.contains("layout"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn extract_cli_reads_safetensors_fields() {
    let dir = std::env::temp_dir().join(format!("squadgen-ex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A remeshed cube and the oracle's fields per triangle, as a field file.
    let quad = cube(4);
    let (mesh, fields) = write_field_file(&dir, &quad, 0.08);
    let out = dir.join("quads.ply");
    let extract = |mesh: &Path, fields: &Path, extra: &[&str]| {
        let (mesh, fields, out) =
            (mesh.to_str().unwrap(), fields.to_str().unwrap(), out.to_str().unwrap());
        squadgen(&[&["extract", mesh, "--fields", fields, "-o", out][..], extra].concat())
    };
    let o = extract(&mesh, &fields, &["--json", "--progress", "--levels", "3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The file's mesh is used as is: no remeshing line.
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(
        !log.contains("remeshing")
            && log.contains("layout of 6 clusters")
            && log.contains("refining"),
        "{log}"
    );
    assert_eq!(log.lines().count(), 4, "{log}");
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["clusters"], 6);
    assert_eq!(j["layout_faces"], 6);
    assert_eq!(j["unfolded_charts"], 0);
    assert_eq!(j["output"]["charts"], 6);
    assert_eq!(j["output"]["irregular_vertices"], 8);
    assert_eq!(j["output"]["non_quads"], 0);
    assert!(j["output"]["hausdorff"].as_f64().unwrap() < 0.01);
    assert_eq!(squadgen::io::read_mesh_path(&out).unwrap().num_faces(), 384);
    assert_eq!(j["target"], serde_json::json!({"kind": "levels", "value": 3}));
    assert_eq!(j["reached"]["faces"], 384);
    assert_eq!(j["reached"]["met"], true);
    assert_eq!(j["reached"]["capped"], false);
    // A face target, on the same files.
    let o = extract(&mesh, &fields, &["--json", "--faces", "1000"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["target"], serde_json::json!({"kind": "faces", "value": 1000}));
    let faces = j["reached"]["faces"].as_u64().unwrap();
    assert!((900..=1100).contains(&faces), "{faces}");
    assert_eq!(j["output"]["charts"], 6);
    assert_eq!(j["output"]["irregular_vertices"], 8);
    // Fields for another mesh, an unknown extension, a quad input: exit 2 with the file named.
    let other = dir.join("other.obj");
    write_obj(&other, &cube(3).triangulated().0.to_poly());
    let wrong = extract(&other, &fields, &[]);
    assert_eq!(wrong.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("fields.safetensors"));
    let txt = dir.join("fields.txt");
    std::fs::write(&txt, b"cdf").unwrap();
    assert_eq!(extract(&mesh, &txt, &[]).status.code(), Some(2));
    let quads = dir.join("quads.obj");
    write_obj(&quads, &quad);
    assert_eq!(extract(&quads, &fields, &[]).status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}
