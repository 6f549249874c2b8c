//! Extraction acceptance (paper section 6.4 against known layouts): the oracle round trip of
//! `squadgen::extract::roundtrip` on the generated primitives and the pure-quad meshes of
//! `shared/meshes/B_quad`, and `squadgen extract` / `squadgen roundtrip` end to end. The
//! quad-dominant ("mixed") meshes of B_quad run too, split into quads, and are reported in their
//! own summary line: the acceptance rule names the pure-quad meshes.
//!
//! The full table is `#[ignore]` (published discretisation, 0.2 % of the diagonal: about a
//! million triangles per mesh); run it in release:
//! `cargo test --release -p squadgen --test extract_roundtrip -- --ignored --nocapture`
//! (`SQUADGEN_RT_NOISE=0.1` adds noise, `SQUADGEN_RT_CHART_SIDE=F` remeshes at F × the median
//! chart extent, never finer than the published target, `SQUADGEN_RT_ONLY=a,b` keeps the
//! meshes whose name contains a or b, `SQUADGEN_RT_LEVELS=N` allows N refinement levels under
//! the 20k-face cap; `SQUADGEN_RT_VERBOSE`, `_CLUSTERS`, `_DIST` print diagnostics,
//! `SQUADGEN_RT_DENSIFY=0,1` sets the densification factors tried, `SQUADGEN_RT_MAX_FACES=N` or
//! `input` sets the refinement cap).

use squadgen::extract::chart_size::ChartGrading;
use squadgen::extract::DiscretizeTarget;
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
    let target = match std::env::var("SQUADGEN_RT_CHART_SIDE").ok().and_then(|s| s.parse().ok()) {
        Some(f) => DiscretizeTarget::ChartSide(f),
        None => DiscretizeTarget::BboxFraction(0.002),
    };
    let mut options = RoundTripOptions { target, noise, ..RoundTripOptions::default() };
    // SQUADGEN_RT_LEVELS=N: at most N refinement levels (default 3, the published -s 3), still
    // capped at 20k faces.
    if let Some(levels) = std::env::var("SQUADGEN_RT_LEVELS").ok().and_then(|s| s.parse().ok()) {
        if let Some(r) = options.extract.refine.as_mut() {
            r.target = squadgen::refine::RefineTarget::Levels(levels);
        }
    }
    // SQUADGEN_RT_DENSIFY=0,1: the densification factors to try (default 0, 1, 2).
    if let Ok(s) = std::env::var("SQUADGEN_RT_DENSIFY") {
        options.densify = s.split(',').filter_map(|x| x.parse().ok()).collect();
    }
    // SQUADGEN_RT_BBOX=F: remesh at F × the bounding-box diagonal (overrides _CHART_SIDE).
    if let Some(f) = std::env::var("SQUADGEN_RT_BBOX").ok().and_then(|s| s.parse().ok()) {
        options.target = DiscretizeTarget::BboxFraction(f);
    }
    // SQUADGEN_RT_ACROSS=N: grade the discretisation so every chart is at least N target edges
    // across (default 8; 0: uniform); SQUADGEN_RT_FINEST: the smallest target as a fraction of
    // the uniform one (default 1/8).
    if let Some(n) = std::env::var("SQUADGEN_RT_ACROSS").ok().and_then(|s| s.parse::<f64>().ok()) {
        let finest = std::env::var("SQUADGEN_RT_FINEST")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(ChartGrading::default().finest);
        options.grading = (n > 0.0).then_some(ChartGrading { edges_across: n, finest });
    }
    let target = options.target;
    println!("noise {noise}, target {target:?}, grading {:?}", options.grading);
    println!("| mesh | triangles | densify | charts in → out | irregular in → out | S_l in → out | S_l in at out's faces | quads / non-quads | Hausdorff | accepted | seconds (remesh, fields, cluster, layout, refine) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    // Tallies per group: [pure quad (the acceptance set: primitives and pure-quad B_quad), mixed].
    let mut tally = [Tally::default(); 2];
    // SQUADGEN_RT_ONLY=a,b: only the meshes whose name contains one of these.
    let only: Vec<String> = std::env::var("SQUADGEN_RT_ONLY")
        .map(|s| s.split(',').map(str::to_owned).collect())
        .unwrap_or_default();
    let verbose = std::env::var_os("SQUADGEN_RT_VERBOSE").is_some();
    for (name, mesh) in primitives().into_iter().chain(b_quad()) {
        if !only.is_empty() && !only.iter().any(|o| name.contains(o.as_str())) {
            continue;
        }
        // SQUADGEN_RT_MAX_FACES=N caps refinement at N faces; `input`: at the input's own face
        // count, so S_l (which depends on faces per chart) is compared at the input's resolution.
        if let Ok(s) = std::env::var("SQUADGEN_RT_MAX_FACES") {
            let cap = if s == "input" { Some(mesh.num_faces()) } else { s.parse().ok() };
            if let (Some(cap), Some(r)) = (cap, options.extract.refine.as_mut()) {
                r.max_faces = cap;
            }
        }
        let group = usize::from(!mesh.is_all_quad());
        let t = &mut tally[group];
        t.total += 1;
        let name = if group == 1 { format!("{name} (mixed)") } else { name };
        match roundtrip(&mesh, &options) {
            Ok(r) => {
                let (i, o, s) = (r.input, r.output, r.extraction.seconds);
                let same = (i.charts, i.irregular_vertices) == (o.charts, o.irregular_vertices);
                t.same += same as usize;
                t.all_quad += (o.non_quads == 0) as usize;
                t.s_l += (o.s_l >= i.s_l - 0.02) as usize;
                let m = r.input_at_output_faces;
                t.s_l_matched += (o.s_l >= m.s_l - 0.02) as usize;
                t.hausdorff += (o.hausdorff < 0.01) as usize;
                t.accepted += r.accepted() as usize;
                t.charts_in += i.charts;
                t.charts_out += o.charts;
                println!(
                    "| {name} | {} | {} | {} → {} | {} → {} | {:.3} → {:.3} | {:.3} ({} faces) | {} / {} | {:.5} | {} | {:.2}, {:.2}, {:.2}, {:.2}, {:.2} |",
                    r.extraction.surface.num_triangles(),
                    densify_label(&r),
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
                );
                if verbose {
                    println!("    {}", diagnose(&mesh, &r));
                }
            }
            Err(e) => {
                println!("| {name} | error: {e} | | | | | | | no | |");
                if verbose {
                    println!("    {}", diagnose_error(&mesh));
                }
            }
        }
    }
    for (label, t) in ["pure quad (acceptance set)", "mixed (split into quads)"].iter().zip(&tally)
    {
        if t.total > 0 {
            println!(
                "{label}: same charts and irregular vertices {} of {}; all-quad {}; S_l kept {}; Hausdorff < 0.01 {}; accepted (all four criteria) {}; charts in {}, out {} (meshes that extracted); report only: S_l kept against the input at the output's resolution {}",
                t.same, t.total, t.all_quad, t.s_l, t.hausdorff, t.accepted, t.charts_in, t.charts_out, t.s_l_matched
            );
        }
    }
    let t = tally[0];
    if noise == 0.0 {
        assert!(
            10 * t.same >= 9 * t.total,
            "only {} of {} pure-quad meshes keep charts and irregular vertices",
            t.same,
            t.total
        );
        assert_eq!(t.all_quad, t.total, "pure-quad meshes whose output is all-quad");
    }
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
    s_l: usize,
    /// S_l at most 0.02 below the input's at the output's resolution (report only).
    s_l_matched: usize,
    hausdorff: usize,
    accepted: usize,
    charts_in: usize,
    charts_out: usize,
}

/// One line on where a round trip's charts come from (`SQUADGEN_RT_VERBOSE`): the oracle's
/// charts, the seeds and clusters found, and the traced layout's face sizes and vertex valences.
fn diagnose(mesh: &PolyMesh, r: &squadgen::extract::RoundTrip) -> String {
    let x = &r.extraction;
    let oracle = squadgen::extract::OracleSource::new(mesh, 130.0)
        .map(|o| o.split().charts.len())
        .unwrap_or(0);
    let lm = &x.layout.mesh;
    let mut sides = std::collections::BTreeMap::new();
    for f in 0..lm.num_faces() {
        *sides.entry(lm.face(f).len()).or_insert(0usize) += 1;
    }
    let mut valence = vec![0usize; lm.num_vertices()];
    let mut edges = std::collections::BTreeSet::new();
    for f in 0..lm.num_faces() {
        let face = lm.face(f);
        for i in 0..face.len() {
            let (a, b) = (face[i], face[(i + 1) % face.len()]);
            edges.insert((a.min(b), a.max(b)));
        }
    }
    for &(a, b) in &edges {
        valence[a as usize] += 1;
        valence[b as usize] += 1;
    }
    let mut val = std::collections::BTreeMap::new();
    for v in valence {
        *val.entry(v).or_insert(0usize) += 1;
    }
    let mut detail = String::new();
    if x.clustering.count <= 40 && std::env::var_os("SQUADGEN_RT_CLUSTERS").is_some() {
        use squadgen::extract::FieldSource;
        let centres = squadgen::extract::triangle_centres(&x.surface);
        let o = squadgen::extract::OracleSource::new(mesh, 130.0).unwrap().with_densify(r.densify);
        let fields = o.fields(&centres).unwrap();
        let n = x.clustering.count;
        let (mut sum, mut sq, mut area, mut cmax) =
            (vec![glam::DVec3::ZERO; n], vec![0.0; n], vec![0.0; n], vec![0.0f64; n]);
        for (f, &k) in x.clustering.face_cluster.iter().enumerate() {
            let [a, b, c] = x.surface.triangle_positions(f);
            let w = 0.5 * (b - a).cross(c - a).length();
            let p = centres[f] + fields[f].to_centre;
            sum[k as usize] += p * w;
            sq[k as usize] += p.length_squared() * w;
            area[k as usize] += w;
            cmax[k as usize] = cmax[k as usize].max(fields[f].cdf);
        }
        let mut pairs = std::collections::BTreeMap::new();
        let mut owner = std::collections::HashMap::new();
        for (f, t) in x.surface.triangles.iter().enumerate() {
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                if let Some(g) = owner.insert((a.min(b), a.max(b)), f) {
                    let (kf, kg) = (x.clustering.face_cluster[f], x.clustering.face_cluster[g]);
                    if kf != kg {
                        let e = pairs
                            .entry((kf.min(kg), kf.max(kg)))
                            .or_insert((0usize, 0usize, 0.0f64));
                        e.0 += 1;
                        e.1 += (fields[f].cdf > 0.5 && fields[g].cdf > 0.5) as usize;
                        e.2 = e.2.max(fields[f].cdf.min(fields[g].cdf));
                    }
                }
            }
        }
        for ((a, b), (t, c, m)) in pairs {
            detail +=
                &format!("\n      pair {a}-{b}: shared {t}, confused {c}, max min-cdf {m:.3}");
        }
        for &sd in &x.clustering.seeds {
            detail += &format!(
                "\n      seed {sd}: cdf {:.3} at {:.4?} predicted {:.4?}",
                fields[sd as usize].cdf,
                centres[sd as usize],
                centres[sd as usize] + fields[sd as usize].to_centre
            );
        }
        // Per cluster, faces predicting a centre far from the one its highest face predicts.
        let mut top = vec![(f64::NEG_INFINITY, glam::DVec3::ZERO); n];
        for (f, &k) in x.clustering.face_cluster.iter().enumerate() {
            if fields[f].cdf > top[k as usize].0 {
                top[k as usize] = (fields[f].cdf, centres[f] + fields[f].to_centre);
            }
        }
        let mut foreign = vec![
            (
                0usize,
                0usize,
                glam::DVec3::splat(f64::INFINITY),
                glam::DVec3::splat(f64::NEG_INFINITY),
                0.0f64
            );
            n
        ];
        for (f, &k) in x.clustering.face_cluster.iter().enumerate() {
            let k = k as usize;
            let p = centres[f] + fields[f].to_centre;
            if (p - top[k].1).length() > 0.5 * (area[k] / std::f64::consts::PI).sqrt() {
                let e = &mut foreign[k];
                e.0 += 1;
                e.1 += (fields[f].cdf < 0.1) as usize;
                e.2 = e.2.min(centres[f]);
                e.3 = e.3.max(centres[f]);
                e.4 = e.4.max(fields[f].cdf);
            }
        }
        for k in 0..n {
            let e = foreign[k];
            if e.0 > 0 {
                detail += &format!("\n      cluster {k}: {} foreign faces, {} walls, max cdf {:.3}, box {:.3?}..{:.3?}", e.0, e.1, e.4, e.2, e.3);
            }
        }
        for k in 0..n {
            let m = sum[k] / area[k];
            let spread = (sq[k] / area[k] - m.length_squared()).max(0.0).sqrt();
            detail += &format!("\n      cluster {k}: area {:.4} radius {:.4} centre {:.4?} spread {:.4} max cdf {:.3}", area[k], (area[k] / std::f64::consts::PI).sqrt(), m, spread, cmax[k]);
        }
    }
    if std::env::var_os("SQUADGEN_RT_DIST").is_some() {
        use squadgen::mesh::bvh::Bvh;
        let (lo, hi) = x.surface.bounding_box().unwrap();
        let diag = (hi - lo).length();
        let tri = |m: &squadgen::mesh::TriMesh| -> Bvh<[glam::DVec3; 3]> {
            Bvh::new(m.triangles.iter().map(|t| t.map(|v| m.positions[v as usize])).collect())
        };
        let surf = tri(&x.surface);
        let (out_tris, _) = x.mesh.triangulated();
        let outb = tri(&out_tris);
        let worst = |pts: &[glam::DVec3], b: &Bvh<[glam::DVec3; 3]>| {
            pts.iter()
                .enumerate()
                .map(|(i, &p)| (b.closest(p).map_or(f64::INFINITY, |h| h.dist2.sqrt()), i))
                .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
        };
        let (d1, i1) = worst(&x.mesh.positions, &surf);
        let (d2, i2) = worst(&x.surface.positions, &outb);
        detail += &format!(
            "\n      out→in max {:.4} at {:.3?}; in→out max {:.4} at {:.3?}",
            d1 / diag,
            x.mesh.positions[i1],
            d2 / diag,
            x.surface.positions[i2]
        );
    }
    format!(
        "oracle charts {oracle}, seeds {}, clusters {}, layout faces {} (sides {:?}), layout vertex valences {:?}",
        x.clustering.seeds.len(),
        x.clustering.count,
        lm.num_faces(),
        sides,
        val
    ) + &detail
}

/// Why the plain clustering of a failed round trip is no polygon layout: its clusters with more
/// than one boundary loop, with their seeds and neighbours (`SQUADGEN_RT_VERBOSE`).
fn diagnose_error(mesh: &PolyMesh) -> String {
    use squadgen::extract::FieldSource;
    let quad = if mesh.is_all_quad() {
        mesh.clone()
    } else {
        squadgen::cdf::prepare_quad_mesh(mesh, true).unwrap().mesh
    };
    let (tris, _) = quad.triangulated();
    let (lo, hi) = tris.bounding_box().unwrap();
    let published = 0.002 * (hi - lo).length();
    let target = squadgen::extract::chart_size::median_chart_side(&quad)
        .map_or(published, |s| (0.025 * s).max(published));
    let surface = squadgen::discretize::discretize(
        &tris,
        &squadgen::discretize::DiscretizeOptions {
            target_edge: Some(target),
            ..Default::default()
        },
    )
    .unwrap()
    .mesh;
    let centres = squadgen::extract::triangle_centres(&surface);
    let fields =
        squadgen::extract::OracleSource::new(&quad, 130.0).unwrap().fields(&centres).unwrap();
    let features = squadgen::extract::sharp_edges(&surface, 30.0);
    let c = squadgen::extract::cluster_faces(&surface, &fields, &features, &Default::default())
        .unwrap();
    // Boundary edges per cluster, components by union-find over their vertices.
    let mut owner = std::collections::HashMap::new();
    let mut bedges: Vec<Vec<(u32, u32, u32)>> = vec![Vec::new(); c.count];
    for (f, t) in surface.triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            if let Some(g) = owner.insert((a.min(b), a.max(b)), f) {
                let (kf, kg) = (c.face_cluster[f], c.face_cluster[g]);
                if kf != kg {
                    bedges[kf as usize].push((a, b, kg));
                    bedges[kg as usize].push((a, b, kf));
                }
            }
        }
    }
    let mut out = format!("plain clustering: {} seeds, {} clusters", c.seeds.len(), c.count);
    let mut shown = 0;
    for k in 0..c.count {
        let mut parent: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
        fn find(p: &mut std::collections::HashMap<u32, u32>, x: u32) -> u32 {
            let mut r = x;
            while let Some(&q) = p.get(&r) {
                if q == r {
                    break;
                }
                r = q;
            }
            p.insert(x, r);
            r
        }
        for &(a, b, _) in &bedges[k] {
            parent.entry(a).or_insert(a);
            parent.entry(b).or_insert(b);
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                parent.insert(ra, rb);
            }
        }
        let keys: Vec<u32> = parent.keys().copied().collect();
        let mut roots = std::collections::BTreeSet::new();
        for v in keys {
            roots.insert(find(&mut parent, v));
        }
        if roots.len() > 1 && shown < 3 {
            shown += 1;
            let faces: Vec<usize> =
                (0..c.face_cluster.len()).filter(|&f| c.face_cluster[f] == k as u32).collect();
            let seeds: Vec<u32> = c
                .seeds
                .iter()
                .copied()
                .filter(|&s| c.face_cluster[s as usize] == k as u32)
                .collect();
            let mut per_loop: std::collections::BTreeMap<
                u32,
                std::collections::BTreeMap<u32, usize>,
            > = Default::default();
            for &(a, _, n) in &bedges[k] {
                let r = find(&mut parent, a);
                *per_loop.entry(r).or_default().entry(n).or_insert(0) += 1;
            }
            let wall = faces.iter().filter(|&&f| fields[f].cdf < 0.1).count();
            out += &format!(
                "\n      cluster {k}: {} faces ({} walls), seeds {:?} cdf {:?}, loops (neighbour: edges) {:?}",
                faces.len(),
                wall,
                seeds,
                seeds.iter().map(|&s| (fields[s as usize].cdf * 1000.0).round() / 1000.0).collect::<Vec<_>>(),
                per_loop.values().collect::<Vec<_>>()
            );
        }
    }
    out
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
