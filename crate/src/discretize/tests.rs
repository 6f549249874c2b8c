//! Remeshing tests: edge lengths near the target, cube features kept, topology kept.

use super::*;
use crate::mesh::shapes::{cube, cylinder, torus};
use crate::mesh::{edge_key, polygon_sides, HalfEdgeMesh, PolyMesh};

fn edge_lengths(m: &TriMesh) -> Vec<f64> {
    let mut edges: Vec<[u32; 2]> =
        m.triangles.iter().flat_map(|t| polygon_sides(t).map(|(a, b)| edge_key(a, b))).collect();
    edges.sort_unstable();
    edges.dedup();
    edges
        .iter()
        .map(|e| (m.positions[e[0] as usize] - m.positions[e[1] as usize]).length())
        .collect()
}

fn euler(m: &TriMesh) -> i64 {
    let he = HalfEdgeMesh::new(&PolyMesh::from(m.clone())).expect("manifold");
    he.euler_characteristic()
}

/// All eight corners of the cube [-1, 1]³ are still vertices of `m`.
fn assert_keeps_cube_corners(m: &TriMesh) {
    for s in 0..8 {
        let c = DVec3::new(
            if s & 1 == 0 { -1.0 } else { 1.0 },
            if s & 2 == 0 { -1.0 } else { 1.0 },
            if s & 4 == 0 { -1.0 } else { 1.0 },
        );
        assert!(m.positions.iter().any(|p| (*p - c).length() < 1e-12), "corner {c} lost");
    }
}

fn check_lengths(m: &TriMesh, target: f64) {
    let l = edge_lengths(m);
    let mean = l.iter().sum::<f64>() / l.len() as f64;
    let within =
        l.iter().filter(|&&x| x > 0.5 * target && x < 1.5 * target).count() as f64 / l.len() as f64;
    assert!(mean > 0.8 * target && mean < 1.2 * target, "mean edge {mean} vs target {target}");
    assert!(within > 0.9, "only {within} of edges within [0.5, 1.5] target");
}

#[test]
fn cube_keeps_its_twelve_edges_and_corners() {
    let (input, _) = cube(1).triangulated();
    let target = 0.1;
    let r =
        discretize(&input, &DiscretizeOptions { target_edge: Some(target), ..Default::default() })
            .unwrap();
    assert_eq!(euler(&r.mesh), 2);
    check_lengths(&r.mesh, target);
    assert_keeps_cube_corners(&r.mesh);
    // Every feature edge lies on a cube edge (two coordinates at ±1), and their lengths cover
    // the twelve cube edges (total 24) exactly.
    let on_edge =
        |p: DVec3| p.to_array().iter().filter(|x| (x.abs() - 1.0).abs() < 1e-9).count() >= 2;
    let mut total = 0.0;
    for e in &r.feature_edges {
        let (a, b) = (r.mesh.positions[e[0] as usize], r.mesh.positions[e[1] as usize]);
        assert!(
            on_edge(a) && on_edge(b) && on_edge(0.5 * (a + b)),
            "feature edge off the cube edges: {a} {b}"
        );
        total += (a - b).length();
    }
    assert!((total - 24.0).abs() < 1e-9, "feature length {total}");
    // And the detected features of the output agree with the tracked ones.
    assert_eq!(crate::extract::sharp_edges(&r.mesh, 10.0), r.feature_edges);
    // Every vertex stays on the cube surface.
    for p in &r.mesh.positions {
        assert!((p.abs().max_element() - 1.0).abs() < 1e-9, "vertex {p} off the surface");
    }
}

#[test]
fn torus_lengths_and_topology() {
    let (input, _) = torus(96, 48, 1.0, 0.4).triangulated();
    let target = 0.08;
    let r =
        discretize(&input, &DiscretizeOptions { target_edge: Some(target), ..Default::default() })
            .unwrap();
    assert!(r.feature_edges.is_empty(), "smooth torus has no features: {}", r.feature_edges.len());
    assert_eq!(euler(&r.mesh), euler(&input));
    check_lengths(&r.mesh, target);
    // Vertices on the input surface (to the polygonal torus: within its chordal error).
    for p in &r.mesh.positions {
        let rho = (p.x * p.x + p.y * p.y).sqrt() - 1.0;
        let d = ((rho * rho + p.z * p.z).sqrt() - 0.4).abs();
        assert!(d < 0.01, "vertex {p} is {d} off the torus");
    }
}

#[test]
fn open_cylinder_keeps_boundary() {
    let (input, _) = cylinder(32, 8, 1.0, 2.0).triangulated();
    let before = HalfEdgeMesh::new(&PolyMesh::from(input.clone())).unwrap().boundary_loops().len();
    let r =
        discretize(&input, &DiscretizeOptions { target_edge: Some(0.15), ..Default::default() })
            .unwrap();
    let he = HalfEdgeMesh::new(&PolyMesh::from(r.mesh.clone())).unwrap();
    assert_eq!(he.boundary_loops().len(), before);
    assert_eq!(he.euler_characteristic(), euler(&input));
    check_lengths(&r.mesh, 0.15);
}

#[test]
fn coarsening_and_errors() {
    // From a fine cube to a coarse one: collapses do the work.
    let (input, _) = cube(16).triangulated();
    let r = discretize(&input, &DiscretizeOptions { target_edge: Some(0.3), ..Default::default() })
        .unwrap();
    assert!(r.mesh.triangles.len() < input.triangles.len() / 2);
    assert_eq!(euler(&r.mesh), 2);
    assert_eq!(
        discretize(&TriMesh::default(), &DiscretizeOptions::default()).unwrap_err(),
        DiscretizeError::Empty
    );
    let too_fine = DiscretizeOptions { target_edge: Some(1e-6), ..Default::default() };
    assert!(matches!(discretize(&input, &too_fine), Err(DiscretizeError::TooFine { .. })));
    let mut bad = input.clone();
    bad.triangles.push(bad.triangles[0]);
    assert!(matches!(
        discretize(&bad, &DiscretizeOptions::default()),
        Err(DiscretizeError::NonManifoldEdge(..))
    ));
}

#[test]
fn connectivity_stays_consistent() {
    let (input, _) = cube(1).triangulated();
    let target = vec![0.3; input.num_triangles()];
    let mut w = edit_mesh::EditMesh::new(&input, &target, 10.0, 45.0).unwrap();
    w.check().unwrap();
    w.split_long(4.0 / 3.0);
    w.check().expect("after split");
    w.collapse_short(0.8, 4.0 / 3.0);
    w.check().expect("after collapse");
    w.flip_to_valence();
    w.check().expect("after flip");
}

/// Mean length of the edges of `m` whose two ends pass `keep`.
fn mean_edge_where(m: &TriMesh, keep: &dyn Fn(DVec3) -> bool) -> f64 {
    let mut l = Vec::new();
    for tri in &m.triangles {
        for i in 0..3 {
            let (a, b) = (m.positions[tri[i] as usize], m.positions[tri[(i + 1) % 3] as usize]);
            if keep(a) && keep(b) {
                l.push((a - b).length());
            }
        }
    }
    assert!(!l.is_empty());
    l.iter().sum::<f64>() / l.len() as f64
}

#[test]
fn piecewise_sizing_stays_on_its_own_triangles() {
    // One quad per cube face: the +x face fine (0.05), the rest coarse (0.2). The +y face shares
    // an edge and two corners with it; interpolated from the corners, the fine target would
    // cover half of it.
    let quad = cube(1);
    let (input, origin) = quad.triangulated();
    let fine_face =
        |f: u32| quad.face(f as usize).iter().all(|&v| quad.positions[v as usize].x > 0.99);
    let sizing: Vec<f64> = origin.iter().map(|&f| if fine_face(f) { 0.05 } else { 0.2 }).collect();
    let r = discretize_piecewise(&input, &DiscretizeOptions::default(), &sizing).unwrap();
    assert_eq!(euler(&r.mesh), 2);
    assert_eq!(r.target_edge, 0.2);
    let fine = mean_edge_where(&r.mesh, &|p| p.x > 0.99 && p.y.abs() < 0.8 && p.z.abs() < 0.8);
    assert!(fine > 0.04 && fine < 0.065, "fine face mean edge {fine}");
    // On the +y face, the half next to the fine face is as coarse as the far half.
    let near = mean_edge_where(&r.mesh, &|p| p.y > 0.99 && p.x > 0.3 && p.x < 0.9);
    let far = mean_edge_where(&r.mesh, &|p| p.y > 0.99 && p.x < -0.3);
    assert!(near > 0.16 && near < 0.24, "+y face next to the fine face: mean edge {near}");
    assert!(far > 0.16 && far < 0.24, "+y face far from the fine face: mean edge {far}");
    for p in &r.mesh.positions {
        assert!((p.abs().max_element() - 1.0).abs() < 1e-9, "vertex {p} off the surface");
    }
    assert_keeps_cube_corners(&r.mesh);
    // Between the uniform counts at the two targets.
    let at = |t: f64| {
        discretize(&input, &DiscretizeOptions { target_edge: Some(t), ..Default::default() })
            .unwrap()
            .mesh
            .num_triangles()
    };
    let n = r.mesh.num_triangles();
    assert!(n > at(0.2) && n < at(0.05), "{n} triangles");
}

#[test]
fn piecewise_remeshing_rejects_a_bad_sizing() {
    let (input, _) = cube(1).triangulated();
    let o = DiscretizeOptions::default();
    let bad = |s: &[f64]| {
        matches!(discretize_piecewise(&input, &o, s), Err(DiscretizeError::BadOption(_)))
    };
    assert!(bad(&[0.1; 3]));
    let mut s = vec![0.1; input.num_triangles()];
    s[0] = f64::NAN;
    assert!(bad(&s));
    s[0] = -1.0;
    assert!(bad(&s));
    assert!(matches!(
        discretize_piecewise(&input, &o, &vec![1e-6; input.num_triangles()]),
        Err(DiscretizeError::TooFine { .. })
    ));
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    // Relaxation runs in parallel from a snapshot of the positions, and the flip pass takes the
    // valences in parallel: one thread and two must give the same mesh, bit for bit. A cube
    // (feature lines and corners) beside an open cylinder (boundary) covers every vertex kind.
    let (mut input, _) = cube(2).triangulated();
    let (cyl, _) = cylinder(24, 6, 0.5, 1.5).triangulated();
    let base = input.positions.len() as u32;
    input.positions.extend(cyl.positions.iter().map(|&p| p + DVec3::new(4.0, 0.0, 0.0)));
    input.triangles.extend(cyl.triangles.iter().map(|t| t.map(|v| v + base)));
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            discretize(&input, &DiscretizeOptions { target_edge: Some(0.07), ..Default::default() })
                .unwrap()
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.mesh.num_triangles() > 2000);
    let bits = |r: &Discretized| -> Vec<[u64; 3]> {
        r.mesh.positions.iter().map(|p| p.to_array().map(f64::to_bits)).collect()
    };
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(one.mesh.triangles, two.mesh.triangles);
    assert_eq!(one.feature_edges, two.feature_edges);
}
