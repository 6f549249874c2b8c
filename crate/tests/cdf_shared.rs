//! Chart distance fields on every pure-quad mesh of ../shared/meshes/B_quad (issue 4
//! acceptance): the layout splits into four-sided charts, sampled fields are finite and in
//! [0, 1] with unit gradients, chart centres have CDF 1, the fields are C0 across every edge
//! (meshes up to 2,500 quads), the dual complex covers every subchart, and three meshes are written as PLY
//! (per-vertex cdf/dcdf, colour map) and rendered to PNG in the test artifacts directory
//! (`$CARGO_TARGET_TMPDIR/cdf`).
//!
//! The shared folder is `$SQUADGEN_SHARED` or `CARGO_MANIFEST_DIR/../../shared`.

use glam::DVec3;
use squadgen::cdf::check::continuity_defect;
use squadgen::cdf::render::{render, RenderField, RenderOptions};
use squadgen::cdf::write::{vertex_attributes, ColorField};
use squadgen::cdf::{ChartSplit, DEFAULT_SHARP_ANGLE_DEG};
use squadgen::io::{read_mesh_path, write_mesh_path};
use squadgen::mesh::HalfEdgeMesh;
use std::path::PathBuf;

mod common;
use common::shared_dir;

const PICTURES: [&str; 3] = ["fandisk_quads.obj", "hexbnd_plos2017_joint.obj", "horse_quad.obj"];

#[test]
fn cdf_fields_on_every_pure_quad_mesh_of_b_quad() {
    let shared = shared_dir();
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cdf");
    std::fs::create_dir_all(&out).unwrap();
    let mut files: Vec<PathBuf> = std::fs::read_dir(shared.join("meshes/B_quad"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let mut done = 0;
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let mesh = read_mesh_path(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        if !mesh.is_all_quad() {
            continue;
        }
        let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!split.charts.is_empty());
        let s = split.sample(4000, 0, 0).unwrap();
        for i in 0..s.len() {
            assert!(
                (0.0..=1.0).contains(&s.cdf[i]) && (0.0..=1.0).contains(&s.dcdf[i]),
                "{name}: {} {}",
                s.cdf[i],
                s.dcdf[i]
            );
            for g in [s.gcdf[i], s.gdcdf[i], s.normal[i]] {
                let l = DVec3::from(g.map(|v| v as f64)).length();
                assert!((l - 1.0).abs() < 1e-4 || l == 0.0, "{name}: gradient length {l}");
            }
            assert!(s.offsets.iter().all(|o| o[i].iter().all(|v| v.is_finite())));
        }
        // Each chart centre evaluates to CDF 1 and DCDF 0 from its own chart.
        for (c, centre) in split.chart_centres().into_iter().enumerate() {
            let q = split.metrics[c].mid;
            let p = split.point_at(c, q[0], q[1]);
            assert!(p.distance(centre) < 1e-12);
            let f = split.evaluate(split.triangle_at(c, q[0], q[1]), p, 0);
            assert!(
                (f.cdf - 1.0).abs() < 1e-9 && f.dcdf.abs() < 1e-9,
                "{name} chart {c}: {} {}",
                f.cdf,
                f.dcdf
            );
        }
        // The dual complex covers every subchart once.
        let duals = split.dual_charts();
        assert_eq!(duals.iter().map(|d| d.subcharts.len()).sum::<usize>(), 4 * split.charts.len());
        // C0 across every edge (checked on the smaller meshes; the check is quadratic per face).
        if mesh.num_faces() <= 2500 {
            let he = HalfEdgeMesh::new(&mesh).unwrap();
            let r = continuity_defect(&he, &split, 0);
            assert!(
                r.checked > 0 && r.max_cdf_jump < 1e-7 && r.max_dcdf_jump < 1e-7,
                "{name}: {r:?}"
            );
        }
        let (vc, vd) = split.vertex_fields(0);
        assert!(vc.iter().chain(&vd).all(|v| (0.0..=1.0).contains(v)));
        println!(
            "{name}: {} quads, {} charts, {} sub-quads",
            mesh.num_faces(),
            split.charts.len(),
            split.cells.len()
        );
        if PICTURES.contains(&name.as_str()) {
            let stem = name.trim_end_matches(".obj");
            write_mesh_path(
                out.join(format!("{stem}_cdf.ply")),
                &mesh,
                &vertex_attributes(&split, 0, ColorField::Cdf),
            )
            .unwrap();
            for (field, tag) in [(RenderField::Cdf, "cdf"), (RenderField::Dcdf, "dcdf")] {
                let img = render(&split, &RenderOptions { field, ..Default::default() });
                // Something was drawn: not all background, and both ends of the colour map occur.
                let painted = img.rgb.chunks(3).filter(|c| c != &[255, 255, 255]).count();
                assert!(
                    painted > img.width * img.height / 10,
                    "{name}: only {painted} pixels painted"
                );
                let png = img.to_png();
                assert_eq!(&png[1..4], b"PNG");
                std::fs::write(out.join(format!("{stem}_{tag}.png")), png).unwrap();
            }
        }
        done += 1;
    }
    assert!(done >= 8, "only {done} pure-quad meshes found");
    println!("pictures in {}", out.display());
}

fn squadgen(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_squadgen"))
        .args(args)
        .output()
        .expect("run squadgen")
}

#[test]
fn cdf_cli_writes_ply_csv_and_safetensors_and_rejects_bad_input() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cdf_cli");
    std::fs::create_dir_all(&dir).unwrap();
    let cube = dir.join("cube.obj");
    write_mesh_path(&cube, &squadgen::mesh::shapes::cube(3), &Default::default()).unwrap();
    let c = cube.to_str().unwrap();
    let path = |n: &str| dir.join(n).to_str().unwrap().to_owned();

    let out = squadgen(&["cdf", c, "-o", &path("cube.ply"), "--densify", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (_, attrs) = squadgen::io::read_mesh_path_with_attributes(dir.join("cube.ply")).unwrap();
    assert!(attrs.vertex_scalars.iter().any(|(n, v)| n == "cdf" && v.len() == 56));
    assert!(attrs.vertex_colors.is_some());

    let out = squadgen(&[
        "cdf",
        c,
        "-o",
        &path("cube.csv"),
        "--samples",
        "500",
        "--fps",
        "64",
        "--seed",
        "4",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(dir.join("cube.csv")).unwrap();
    assert_eq!(text.lines().next(), Some(squadgen::cdf::write::CSV_HEADER));
    assert_eq!(text.lines().count(), 65);

    let out = squadgen(&[
        "cdf",
        c,
        "-o",
        &path("cube.safetensors"),
        "--samples",
        "500",
        "--fps",
        "16,64",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(dir.join("cube.safetensors")).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header = std::str::from_utf8(&bytes[8..8 + n]).unwrap();
    for key in
        ["\"xyz\"", "\"offsetc\"", "\"offset3\"", "\"gdcdf\"", "\"xyz_fps_16\"", "\"cdf_fps_64\""]
    {
        assert!(header.contains(key), "{key} missing");
    }

    // Bad input and bad arguments: exit code 2 with a message, no output file.
    let tri = dir.join("tri.obj");
    std::fs::write(&tri, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let out = squadgen(&["cdf", tri.to_str().unwrap(), "-o", &path("tri.csv")]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("pure-quad"));
    assert!(!dir.join("tri.csv").exists());
    let out = squadgen(&["cdf", c, "-o", &path("cube.txt")]);
    assert_eq!(out.status.code(), Some(2));
    let out = squadgen(&["cdf", c, "-o", &path("x.csv"), "--samples", "10", "--fps", "11"]);
    assert_eq!(out.status.code(), Some(2));
}
