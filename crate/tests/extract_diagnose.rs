//! Where a round trip's refined mesh deviates from its input, per layout face (an ignored,
//! env-driven diagnostic, not an acceptance test): `SQUADGEN_DIAG_MESH=path.obj cargo test
//! --release -p squadgen --test extract_diagnose -- --ignored --nocapture`. Uses the table's
//! settings (chart-side target 0.025, at most 8 levels under the 20k cap); prints the layout faces
//! whose refined vertices lie farthest from the surface, the clusters whose surface the output
//! misses, and writes the layout and refined meshes as OBJ to `SQUADGEN_DIAG_OUT` (default: the
//! system's temporary directory).

use glam::DVec3;
use squadgen::extract::roundtrip::RemeshTarget;
use squadgen::extract::{roundtrip, RoundTripOptions};
use squadgen::mesh::bvh::Bvh;
use squadgen::mesh::{PolyMesh, TriMesh};
use std::io::Write;

fn write_obj(path: &str, positions: &[DVec3], faces: impl Iterator<Item = Vec<u32>>) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    for p in positions {
        writeln!(f, "v {} {} {}", p.x, p.y, p.z).unwrap();
    }
    for face in faces {
        let s: Vec<String> = face.iter().map(|v| (v + 1).to_string()).collect();
        writeln!(f, "f {}", s.join(" ")).unwrap();
    }
}

fn tri_bvh(m: &TriMesh) -> Bvh<[DVec3; 3]> {
    Bvh::new(m.triangles.iter().map(|t| t.map(|v| m.positions[v as usize])).collect())
}

#[test]
#[ignore]
fn diagnose_mesh() {
    let Some(path) = std::env::var_os("SQUADGEN_DIAG_MESH") else {
        eprintln!("SQUADGEN_DIAG_MESH not set");
        return;
    };
    let out_dir = std::env::var("SQUADGEN_DIAG_OUT").unwrap_or_else(|_| std::env::temp_dir().display().to_string());
    let mesh: PolyMesh = squadgen::io::read_mesh_path(std::path::Path::new(&path)).unwrap();
    let mut options = RoundTripOptions { target: RemeshTarget::ChartSide(0.025), ..RoundTripOptions::default() };
    // SQUADGEN_RT_ACROSS=N: N target edges across each chart (default 8; 0: uniform).
    if let Some(n) = std::env::var("SQUADGEN_RT_ACROSS").ok().and_then(|s| s.parse::<f64>().ok()) {
        options.grading = (n > 0.0).then_some(squadgen::extract::chart_size::ChartGrading { edges_across: n, ..Default::default() });
    }
    let levels = std::env::var("SQUADGEN_RT_LEVELS").ok().and_then(|s| s.parse().ok()).unwrap_or(8);
    options.extract.refine.as_mut().unwrap().levels = levels;
    if let Some(m) = std::env::var("SQUADGEN_DIAG_MAX_FACES").ok().and_then(|s| s.parse().ok()) {
        options.extract.refine.as_mut().unwrap().max_faces = m;
    }
    let r = roundtrip(&mesh, &options).unwrap();
    let x = &r.extraction;
    println!(
        "charts {} → {}, irregular {} → {}, S_l {:.3} → {:.3}, Hausdorff {:.5}, levels {}",
        r.input.charts, r.output.charts, r.input.irregular_vertices, r.output.irregular_vertices, r.input.s_l, r.output.s_l, r.output.hausdorff, x.levels
    );
    if !r.component_densify.is_empty() {
        println!("  densification factor per input component: {:?}", r.component_densify);
    }
    // Loop scores of input and output: self-intersections are topological, the rotation index
    // (≤ 1.1 for a simple loop) is geometric.
    for (what, m) in [("input", &mesh), ("output", &x.mesh)] {
        let a = squadgen::metrics::analyze(m, squadgen::metrics::ComplexMode::Evaluation).unwrap();
        let t = a.metrics(None, 0).unwrap().totals;
        println!(
            "  {what}: s_fl {:.3} s_el {:.3} s_fl_si {:.3} s_el_si {:.3} f_spiral {:.3} e_spiral {:.3}",
            t.s_fl, t.s_el, t.s_fl_si, t.s_el_si, t.f_spiral, t.e_spiral
        );
    }
    let (lo, hi) = x.surface.bounding_box().unwrap();
    let diag = (hi - lo).length();
    let lm = &x.layout.mesh;
    write_obj(&format!("{out_dir}/diag_layout.obj"), &lm.positions, lm.faces().map(|f| f.to_vec()));
    write_obj(&format!("{out_dir}/diag_refined.obj"), &x.mesh.positions, x.mesh.faces().map(|f| f.to_vec()));
    // Refined face → layout face: level 1 turns an n-gon into n quads, later levels a quad into 4.
    let per = 4usize.pow(x.levels.saturating_sub(1));
    let mut root = Vec::with_capacity(x.mesh.num_faces());
    for f in 0..lm.num_faces() {
        let n = if x.levels == 0 { 1 } else { lm.face(f).len() * per };
        root.extend(std::iter::repeat(f).take(n));
    }
    // Sheet splits after the last level break this order; the per-face part is skipped then.
    if root.len() != x.mesh.num_faces() {
        println!("  (sheet splits after level {}: per layout face figures skipped)", x.levels);
        root = vec![0; x.mesh.num_faces()];
    }
    // Per layout face: refined area against its cluster's area (a fold or a face spread over
    // its neighbours shows here).
    let mut out_area = vec![0.0f64; lm.num_faces()];
    for (f, face) in x.mesh.faces().enumerate() {
        let p: Vec<DVec3> = face.iter().map(|&v| x.mesh.positions[v as usize]).collect();
        let mut a = DVec3::ZERO;
        for i in 1..p.len() - 1 {
            a += 0.5 * (p[i] - p[0]).cross(p[i + 1] - p[0]);
        }
        out_area[root[f]] += a.length();
    }
    let mut cl_area = vec![0.0f64; x.clustering.count];
    for (t, &k) in x.clustering.face_cluster.iter().enumerate() {
        let [a, b, c] = x.surface.triangle_positions(t);
        cl_area[k as usize] += 0.5 * (b - a).cross(c - a).length();
    }
    let (ta, tc): (f64, f64) = (out_area.iter().sum(), cl_area.iter().sum());
    println!("  area out {ta:.5} vs surface {tc:.5}");
    let mut ratio: Vec<(f64, usize)> = (0..lm.num_faces()).map(|f| (out_area[f] / cl_area[x.layout.face_cluster[f] as usize], f)).collect();
    ratio.sort_by(|a, b| (a.0 - 1.0).abs().total_cmp(&(b.0 - 1.0).abs()).reverse());
    println!("  area ratios farthest from 1: {:?}", &ratio[..ratio.len().min(12)].iter().map(|(r, f)| format!("{f}:{r:.3}")).collect::<Vec<_>>());
    let surf = tri_bvh(&x.surface);
    let vd: Vec<f64> = x.mesh.positions.iter().map(|&p| surf.closest(p).map_or(f64::INFINITY, |h| h.dist2.sqrt()) / diag).collect();
    let mut face_max = vec![(0.0f64, 0u32); lm.num_faces()];
    for (f, face) in x.mesh.faces().enumerate() {
        for &v in face {
            if vd[v as usize] > face_max[root[f]].0 {
                face_max[root[f]] = (vd[v as usize], v);
            }
        }
    }
    let mut order: Vec<usize> = (0..lm.num_faces()).collect();
    order.sort_by(|&a, &b| face_max[b].0.total_cmp(&face_max[a].0));
    let mut cluster_tris = vec![0usize; x.clustering.count];
    for &k in &x.clustering.face_cluster {
        cluster_tris[k as usize] += 1;
    }
    let sp = |v: u32| x.surface.positions[v as usize];
    println!("layout faces farthest out→in:");
    for &f in order.iter().take(8) {
        let face = lm.face(f);
        let k = x.layout.face_cluster[f];
        let sides: Vec<String> = x.layout.sides[f]
            .iter()
            .map(|s| {
                let len: f64 = s.windows(2).map(|w| (sp(w[0]) - sp(w[1])).length()).sum();
                let chord = (sp(s[0]) - sp(*s.last().unwrap())).length();
                format!("{:.4}/{:.4} ({} pts)", len / diag, chord / diag, s.len())
            })
            .collect();
        let (d, v) = face_max[f];
        println!(
            "  face {f} ({} corners, cluster {k}, {} triangles): max {:.4} at vertex {v} {:.4?}; corners {:?}; sides len/chord {:?}",
            face.len(),
            cluster_tris[k as usize],
            d,
            x.mesh.positions[v as usize],
            face,
            sides
        );
    }
    // Surface → output: the clusters whose surface the output misses by more than 1 %.
    let (out_tris, _) = x.mesh.triangulated();
    let outb = tri_bvh(&out_tris);
    let mut miss = vec![(0usize, 0.0f64, DVec3::ZERO); x.clustering.count];
    for (t, tri) in x.surface.triangles.iter().enumerate() {
        let c = tri.iter().map(|&v| sp(v)).sum::<DVec3>() / 3.0;
        let d = outb.closest(c).map_or(f64::INFINITY, |h| h.dist2.sqrt()) / diag;
        let k = x.clustering.face_cluster[t] as usize;
        if d > 0.01 {
            miss[k].0 += 1;
        }
        if d > miss[k].1 {
            miss[k] = (miss[k].0, d, c);
        }
    }
    let mut ks: Vec<usize> = (0..x.clustering.count).filter(|&k| miss[k].0 > 0).collect();
    ks.sort_by(|&a, &b| miss[b].1.total_cmp(&miss[a].1));
    let has_face: std::collections::HashSet<u32> = x.layout.face_cluster.iter().copied().collect();
    println!("clusters missed in→out (> 0.01):");
    for &k in ks.iter().take(10) {
        println!(
            "  cluster {k} ({} triangles, layout face {}): {} missed, max {:.4} at {:.4?}",
            cluster_tris[k],
            if has_face.contains(&(k as u32)) { "yes" } else { "dissolved" },
            miss[k].0,
            miss[k].1,
            miss[k].2
        );
    }
}

/// Loop scores of an input quad mesh under midpoint subdivision (`SQUADGEN_DIAG_MESH`): whether
/// S_l of the same layout depends on the resolution it is measured at.
#[test]
#[ignore]
fn subdivided_input_scores() {
    let Some(path) = std::env::var_os("SQUADGEN_DIAG_MESH") else { return };
    let mut m: PolyMesh = squadgen::io::read_mesh_path(std::path::Path::new(&path)).unwrap();
    for level in 0..4 {
        let a = squadgen::metrics::analyze(&m, squadgen::metrics::ComplexMode::Evaluation).unwrap();
        let t = a.metrics(None, 0).unwrap().totals;
        println!(
            "level {level}: {} faces, charts {}, irregular {}, s_l {:.3} s_fl {:.3} s_el {:.3} s_fl_si {:.3} s_el_si {:.3}",
            t.faces, t.charts, t.irregular_vertices, t.s_l, t.s_fl, t.s_el, t.s_fl_si, t.s_el_si
        );
        let he = squadgen::mesh::HalfEdgeMesh::new(&m).unwrap();
        m = squadgen::metrics::quadify::split_into_quads(&m, &he);
    }
}

/// Round trip of each connected part of `SQUADGEN_DIAG_MESH` alone, at the whole mesh's
/// remeshing target (the table's rule) and with `SQUADGEN_RT_ACROSS` grading: which parts lose
/// charts, and with which densification factor.
#[test]
#[ignore]
fn diagnose_parts() {
    let Some(path) = std::env::var_os("SQUADGEN_DIAG_MESH") else { return };
    let mesh: PolyMesh = squadgen::io::read_mesh_path(std::path::Path::new(&path)).unwrap();
    let (lo, hi) = mesh.bounding_box().unwrap();
    let whole = squadgen::extract::chart_size::median_chart_side(&mesh).map_or(0.0, |s| 0.025 * s).max(0.002 * (hi - lo).length());
    let all_faces: Vec<&[u32]> = mesh.faces().collect();
    let (part_of, parts) = squadgen::mesh::face_components(mesh.num_vertices(), all_faces.iter());
    let grading = match std::env::var("SQUADGEN_RT_ACROSS").ok().and_then(|s| s.parse::<f64>().ok()) {
        Some(n) => (n > 0.0).then_some(squadgen::extract::chart_size::ChartGrading { edges_across: n, ..Default::default() }),
        None => Some(Default::default()),
    };
    // SQUADGEN_DIAG_PARTS=a,b: only these parts; SQUADGEN_RT_DENSIFY=0,1: the factors to try.
    let only: Vec<u32> = std::env::var("SQUADGEN_DIAG_PARTS").map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect()).unwrap_or_default();
    let densify: Vec<u32> = std::env::var("SQUADGEN_RT_DENSIFY").map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect()).unwrap_or(vec![0, 1, 2]);
    for part in (0..parts as u32).filter(|p| only.is_empty() || only.contains(p)) {
        let mut index = vec![u32::MAX; mesh.num_vertices()];
        let mut positions = Vec::new();
        let faces: Vec<Vec<u32>> = mesh
            .faces()
            .enumerate()
            .filter(|(f, _)| part_of[*f] == part)
            .map(|(_, f)| {
                f.iter()
                    .map(|&v| {
                        if index[v as usize] == u32::MAX {
                            index[v as usize] = positions.len() as u32;
                            positions.push(mesh.positions[v as usize]);
                        }
                        index[v as usize]
                    })
                    .collect()
            })
            .collect();
        let sub = PolyMesh::from_faces(positions, faces.iter());
        let (lo, hi) = sub.bounding_box().unwrap();
        let options = RoundTripOptions { target: RemeshTarget::BboxFraction(whole / (hi - lo).length()), grading, hausdorff_samples: 20_000, densify: densify.clone(), ..RoundTripOptions::default() };
        match roundtrip(&sub, &options) {
            Ok(r) => println!(
                "part {part}: {} faces, charts {} → {}, irregular {} → {}, S_l {:.3} → {:.3}, densify {}, layout faces {} ({} non-quad), triangles {}, Hausdorff {:.5}",
                sub.num_faces(),
                r.input.charts,
                r.output.charts,
                r.input.irregular_vertices,
                r.output.irregular_vertices,
                r.input.s_l,
                r.output.s_l,
                r.densify,
                r.extraction.layout.mesh.num_faces(),
                r.extraction.layout.mesh.faces().filter(|f| f.len() != 4).count(),
                r.extraction.surface.num_triangles(),
                r.output.hausdorff
            ),
            Err(e) => println!("part {part}: {} faces, failed: {e}", sub.num_faces()),
        }
    }
}

/// The spiral edge loops (rotation index ≥ 1.1) of a quad mesh (`SQUADGEN_DIAG_LOOPS`, an OBJ
/// such as the refined mesh `diagnose_mesh` writes): where S_el loses area.
#[test]
#[ignore]
fn spiral_loops() {
    use squadgen::metrics::rotation::rotation_index;
    let Some(path) = std::env::var_os("SQUADGEN_DIAG_LOOPS") else { return };
    let m: PolyMesh = squadgen::io::read_mesh_path(std::path::Path::new(&path)).unwrap();
    let he = squadgen::mesh::HalfEdgeMesh::new(&m).unwrap();
    let loops = squadgen::metrics::LoopSet::trace(&he);
    let pos = &m.positions;
    let min_index: f64 = std::env::var("SQUADGEN_DIAG_MIN_INDEX").ok().and_then(|s| s.parse().ok()).unwrap_or(1.1);
    let mut pts = Vec::new();
    for (i, l) in loops.edge_loops.iter().enumerate() {
        l.points_into(&he, pos, &mut pts);
        let r = rotation_index(&pts, l.closed);
        if r >= min_index {
            let (lo, hi) = pts.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), p| (a.min(*p), b.max(*p)));
            if let Ok(dir) = std::env::var("SQUADGEN_DIAG_LOOP_POINTS") {
                let body: String = pts.iter().map(|p| format!("{} {} {}\n", p.x, p.y, p.z)).collect();
                std::fs::write(format!("{dir}/loop_{i}.xyz"), body).unwrap();
            }
            println!(
                "loop {i}: {} edges, closed {}, separatrix {}, index {r:.3}, from {:.4?} to {:.4?}, box {:.4?}..{:.4?}",
                l.halfedges.len(), l.closed, l.separatrix, pts[0], pts[pts.len() - 1], lo, hi
            );
        }
    }
}

/// Input charts without a cluster of their own (`SQUADGEN_DIAG_MESH`, table settings): per
/// chart of the oracle's split, the clusters covering most of it, so that a chart whose seed was
/// lost (its neighbours then trace into pentagons and hexagons) shows with where it lies.
#[test]
#[ignore]
fn unclustered_charts() {
    let Some(path) = std::env::var_os("SQUADGEN_DIAG_MESH") else { return };
    let mesh: PolyMesh = squadgen::io::read_mesh_path(std::path::Path::new(&path)).unwrap();
    let quad = if mesh.is_all_quad() { mesh } else { squadgen::cdf::prepare_quad_mesh(&mesh, true).unwrap().mesh };
    let options = RoundTripOptions { target: RemeshTarget::ChartSide(0.025), ..RoundTripOptions::default() };
    let r = roundtrip(&quad, &options).unwrap();
    let x = &r.extraction;
    let split = squadgen::cdf::ChartSplit::from_quad_mesh(&quad, 130.0).unwrap();
    let (tris, origin) = quad.triangulated();
    let bvh = tri_bvh(&tris);
    // The input chart under a surface triangle (closest input face).
    let chart_under = |t: usize| {
        let [a, b, c] = x.surface.triangle_positions(t);
        split.face_chart[origin[bvh.closest((a + b + c) / 3.0).unwrap().index as usize] as usize] as usize
    };
    let seed_chart: Vec<usize> = x.clustering.seeds.iter().map(|&sd| chart_under(sd as usize)).collect();
    let n = split.charts.len();
    // Per chart: cluster → covered area; and the chart's area.
    let mut cover: Vec<std::collections::HashMap<u32, f64>> = vec![Default::default(); n];
    let mut chart_area = vec![0.0f64; n];
    for (t, &k) in x.clustering.face_cluster.iter().enumerate() {
        let [a, b, c] = x.surface.triangle_positions(t);
        let w = 0.5 * (b - a).cross(c - a).length();
        let chart = chart_under(t);
        *cover[chart].entry(k).or_default() += w;
        chart_area[chart] += w;
    }
    // A cluster's home chart: the chart holding most of its area.
    let mut home: std::collections::HashMap<u32, (usize, f64)> = Default::default();
    for (chart, m) in cover.iter().enumerate() {
        for (&k, &w) in m {
            let e = home.entry(k).or_insert((chart, 0.0));
            if w > e.1 {
                *e = (chart, w);
            }
        }
    }
    let mut cluster_area: std::collections::HashMap<u32, f64> = Default::default();
    for m in &cover {
        for (&k, &w) in m {
            *cluster_area.entry(k).or_default() += w;
        }
    }
    let mut homed = vec![0usize; n];
    for (_, &(chart, _)) in &home {
        homed[chart] += 1;
    }
    println!("charts {n}, clusters {}, charts without a cluster of their own {}, with several {}", x.clustering.count, homed.iter().filter(|&&h| h == 0).count(), homed.iter().filter(|&&h| h > 1).count());
    for chart in 0..n {
        if homed[chart] != 1 {
            let c = &split.charts[chart];
            let centre = c.vertices.iter().map(|v| quad.positions[v.idx()]).sum::<DVec3>() / c.vertices.len() as f64;
            let mut by: Vec<(u32, f64)> = cover[chart].iter().map(|(&k, &w)| (k, w / chart_area[chart])).collect();
            by.sort_by(|a, b| b.1.total_cmp(&a.1));
            println!(
                "chart {chart}: {} clusters homed here, {}×{} faces, area {:.5}, centre {:.4?}, covered by {:.2?}",
                homed[chart], c.size[0], c.size[1], chart_area[chart], centre, &by[..by.len().min(4)]
            );
            // Seeds that fell on this chart, and the charts beside it.
            for (&sd, _) in x.clustering.seeds.iter().zip(&seed_chart).filter(|(_, &ch)| ch == chart) {
                println!("  seed {sd} lies on it, now in cluster {}", x.clustering.face_cluster[sd as usize]);
            }
            let faces: std::collections::HashSet<u32> = c.faces.iter().map(|f| f.0).collect();
            let verts: std::collections::HashSet<u32> = c.vertices.iter().map(|v| v.0).collect();
            let mut beside = std::collections::BTreeMap::new();
            for (f, face) in quad.faces().enumerate() {
                if !faces.contains(&(f as u32)) && face.iter().filter(|v| verts.contains(v)).count() >= 2 {
                    let ch = split.face_chart[f];
                    let d = &split.charts[ch as usize];
                    beside.insert(ch, (d.size, cover[ch as usize].len()));
                }
            }
            let seeds_on = |ch: usize| seed_chart.iter().filter(|&&s| s == ch).count();
            let beside: std::collections::BTreeMap<u32, ([usize; 2], usize, usize)> = beside.into_iter().map(|(ch, (size, n))| (ch, (size, n, seeds_on(ch as usize)))).collect();
            println!("  charts beside it (size, clusters covering, seeds): {beside:?}");
            for &(k, _) in by.iter().take(4) {
                let (h, w) = home[&k];
                println!("  cluster {k} is homed on chart {h} ({}×{} faces), {:.0} % of the cluster's area there", split.charts[h].size[0], split.charts[h].size[1], 100.0 * w / cluster_area[&k]);
            }
        }
    }
}
