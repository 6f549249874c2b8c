//! Unit tests of the recovery pipeline on small constructed meshes: each step (loop growing,
//! loop shifting, the Blossom fallback, seam welding) is checked on an input where it matters.

use super::*;
use crate::mesh::shapes;
use glam::DVec3;
use rand::{rngs::StdRng, SeedableRng};
use std::collections::BTreeSet;

fn split(mesh: &PolyMesh, seed: u64) -> PolyMesh {
    crate::mesh::shapes::split_quads(mesh, &mut StdRng::seed_from_u64(seed))
}

fn vertex_sets(faces: impl Iterator<Item = Vec<u32>>) -> BTreeSet<Vec<u32>> {
    faces
        .map(|mut f| {
            f.sort_unstable();
            f
        })
        .collect()
}

fn same_faces(original: &PolyMesh, r: &Recovery) -> bool {
    let want = vertex_sets(
        original.faces().map(|f| f.iter().map(|&v| r.vertex_representative[v as usize]).collect()),
    );
    let got = vertex_sets(r.components.iter().flat_map(|c| {
        c.mesh
            .faces()
            .map(|f| f.iter().map(|&v| c.vertex_map[v as usize]).collect())
            .collect::<Vec<_>>()
    }));
    want == got
}

/// A row of `n` parallelograms sheared by −0.7, split along the diagonal from (i, 0) to
/// (i + 0.3, 1): the wrong pairing (across the slanted sides) is more rectangular than the true
/// one, so greedy merging leaves a triangle at each end of the row.
fn sheared_row(n: u32) -> (PolyMesh, PolyMesh) {
    let s = -0.7;
    let mut positions = Vec::new();
    for i in 0..=n {
        positions.push(DVec3::new(i as f64, 0.0, 0.0));
    }
    for i in 0..=n {
        positions.push(DVec3::new(i as f64 + s, 1.0, 0.0));
    }
    let top = |i: u32| n + 1 + i;
    let quads =
        PolyMesh::from_faces(positions.clone(), (0..n).map(|i| [i, i + 1, top(i + 1), top(i)]));
    let tris = PolyMesh::from_faces(
        positions,
        (0..n).flat_map(|i| [[i, i + 1, top(i + 1)], [i, top(i + 1), top(i)]]),
    );
    (quads, tris)
}

#[test]
fn loop_growing_recovers_a_split_grid() {
    let quads = shapes::grid(9, 6);
    let tris = split(&quads, 3);
    let opts =
        RecoverOptions { loop_shifting: false, blossom_fallback: false, ..Default::default() };
    let r = recover(&tris, &opts).unwrap();
    assert!(r.all_quad());
    assert_eq!(r.quads_out(), 54);
    assert!(same_faces(&quads, &r));
    assert_eq!(r.components[0].method, Method::LoopGrowing);
}

#[test]
fn loop_shifting_absorbs_dangling_triangles() {
    let (quads, tris) = sheared_row(8);
    let plain =
        RecoverOptions { loop_shifting: false, blossom_fallback: false, ..Default::default() };
    let r = recover(&tris, &plain).unwrap();
    assert_eq!(r.triangles_left(), 2, "greedy merging pairs across the slanted sides");
    let shifting = RecoverOptions { blossom_fallback: false, ..Default::default() };
    let r = recover(&tris, &shifting).unwrap();
    assert!(r.all_quad());
    assert!(r.components[0].shifts >= 1);
    assert!(same_faces(&quads, &r));
}

#[test]
fn blossom_fallback_absorbs_dangling_triangles() {
    let (quads, tris) = sheared_row(8);
    let opts = RecoverOptions { loop_shifting: false, ..Default::default() };
    let r = recover(&tris, &opts).unwrap();
    assert!(r.all_quad());
    assert_eq!(r.components[0].method, Method::Blossom);
    assert!(same_faces(&quads, &r));
    // The local variant, as used on large components, reaches the same result.
    let local = RecoverOptions { full_blossom_limit: 0, ..opts };
    let r = recover(&tris, &local).unwrap();
    assert!(r.all_quad());
    assert_eq!(r.components[0].method, Method::LocalBlossom);
    assert!(same_faces(&quads, &r));
}

#[test]
fn sharp_edges_and_non_convex_pairs_are_merged_only_by_the_fallback() {
    let strict = RecoverOptions { fallback_any_pair: false, ..Default::default() };
    // Two triangles folded at 90° along the x axis (a roof): dihedral below 120°.
    let fold = PolyMesh::from_faces(
        vec![
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 0.0, 1.0),
        ],
        [[0u32, 1, 2], [1, 0, 3]],
    );
    let r = recover(&fold, &strict).unwrap();
    assert_eq!(r.triangles_left(), 2);
    let r = recover(&fold, &RecoverOptions::default()).unwrap();
    assert_eq!((r.triangles_left(), r.components[0].method), (0, Method::Blossom));
    // A flat dart (reflex corner at 3) is not convex.
    let dart = PolyMesh::from_faces(
        vec![
            DVec3::ZERO,
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(0.5, 1.0, 0.0),
        ],
        [[0u32, 1, 3], [1, 2, 3]],
    );
    let r = recover(&dart, &strict).unwrap();
    assert_eq!(r.triangles_left(), 2);
    // With a permissive threshold loop growing merges the fold itself.
    let r = recover(&fold, &RecoverOptions { min_dihedral_deg: 60.0, ..strict }).unwrap();
    assert_eq!((r.triangles_left(), r.components[0].method), (0, Method::LoopGrowing));
}

#[test]
fn seams_are_welded_and_reported() {
    // A split grid cut into two halves whose seam vertices are duplicated.
    let quads = shapes::grid(4, 2);
    let tris = split(&quads, 9);
    let mut positions = tris.positions.clone();
    let mut faces: Vec<Vec<u32>> = tris.faces().map(|f| f.to_vec()).collect();
    let n = positions.len() as u32;
    positions.extend(tris.positions.clone());
    for f in &mut faces {
        let centroid: f64 = f.iter().map(|&v| tris.positions[v as usize].x).sum::<f64>() / 3.0;
        if centroid > 2.0 {
            f.iter_mut().for_each(|v| *v += n);
        }
    }
    let seamed = PolyMesh::from_faces(positions, &faces);
    let r = recover(&seamed, &RecoverOptions::default()).unwrap();
    assert_eq!(r.components.len(), 1);
    assert_eq!(r.preprocess.welded_vertices, 3);
    assert!(r.all_quad());
    let unwelded =
        recover(&seamed, &RecoverOptions { weld_tolerance: -1.0, ..Default::default() }).unwrap();
    assert_eq!(unwelded.components.len(), 2);
}

#[test]
fn orientation_is_repaired_and_result_is_deterministic() {
    let quads = shapes::cube(3);
    let mut tris = split(&quads, 4);
    // Flip one triangle.
    tris.face_mut(5).reverse();
    let a = recover(&tris, &RecoverOptions::default()).unwrap();
    assert_eq!(a.preprocess.reoriented_faces, 1);
    assert!(a.all_quad());
    let b = recover(&tris, &RecoverOptions::default()).unwrap();
    assert_eq!(
        a.mesh().faces().map(|f| f.to_vec()).collect::<Vec<_>>(),
        b.mesh().faces().map(|f| f.to_vec()).collect::<Vec<_>>()
    );
}

#[test]
fn existing_quads_are_kept() {
    let quads = shapes::grid(3, 3);
    let r = recover(&quads, &RecoverOptions::default()).unwrap();
    assert_eq!(r.triangles_in, 0);
    assert_eq!(r.quads_out(), 9);
    assert!(same_faces(&quads, &r));
}

/// Components run in parallel; the result must not depend on how many threads there are.
#[test]
fn components_in_parallel_give_the_same_result_on_any_thread_count() {
    // Six separate shapes, each split along random diagonals, in one mesh.
    let mut quads = PolyMesh::new();
    let parts = [
        shapes::cube(3),
        shapes::torus(12, 6, 2.0, 0.5),
        shapes::grid(5, 4),
        shapes::cylinder(10, 3, 1.0, 2.0),
        shapes::l_polycube(1),
        shapes::cube(1),
    ];
    for (i, part) in parts.iter().enumerate() {
        let base = quads.positions.len() as u32;
        let offset = DVec3::new(10.0 * i as f64, 0.0, 0.0);
        quads.positions.extend(part.positions.iter().map(|&p| p + offset));
        for f in part.faces() {
            quads.push_face(&f.iter().map(|&v| v + base).collect::<Vec<_>>());
        }
    }
    let tris = split(&quads, 7);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| recover(&tris, &RecoverOptions::default()).unwrap())
    };
    let (one, four) = (run(1), run(4));
    assert_eq!(one.components.len(), parts.len());
    assert!(one.all_quad() && same_faces(&quads, &one));
    let faces = |r: &Recovery| {
        r.components
            .iter()
            .map(|c| (c.vertex_map.clone(), c.mesh.faces().map(|f| f.to_vec()).collect::<Vec<_>>()))
            .collect::<Vec<_>>()
    };
    assert_eq!(faces(&one), faces(&four));
}
