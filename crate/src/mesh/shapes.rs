//! Procedural quad meshes with known layouts: planar grids, subdivided cubes, an L-shaped
//! polycube, tori, open cylinder bands, a bent tube, a helical strip and a self-crossing ribbon;
//! and, for validation, a Möbius strip and a mesh with a fin and a flipped face.
//!
//! They are the known-answer inputs of the layout analysis (paper section 4: charts, irregular
//! vertices, loop simplicity) and serve later stages (CDF, extraction) as test and benchmark
//! meshes whose base complex is known in closed form. All faces are counter-clockwise seen from
//! outside (or from +z for planar meshes).

use super::PolyMesh;
use glam::DVec3;
use std::f64::consts::TAU;

/// An `nx` × `ny` grid of unit quads in the plane z = 0, vertices row-major from the origin.
pub fn grid(nx: u32, ny: u32) -> PolyMesh {
    let mut positions = Vec::with_capacity(((nx + 1) * (ny + 1)) as usize);
    for j in 0..=ny {
        for i in 0..=nx {
            positions.push(DVec3::new(i as f64, j as f64, 0.0));
        }
    }
    let mut faces = Vec::with_capacity((nx * ny) as usize);
    for j in 0..ny {
        for i in 0..nx {
            let v = j * (nx + 1) + i;
            faces.push([v, v + 1, v + nx + 2, v + nx + 1]);
        }
    }
    PolyMesh::from_faces(positions, faces)
}

/// The cube [-1, 1]³ with every side split into `k` × `k` quads (6k² faces, 8 valence-3
/// corners).
pub fn cube(k: u32) -> PolyMesh {
    let k = k.max(1);
    let mut positions: Vec<DVec3> = Vec::new();
    let mut index = std::collections::HashMap::new();
    // Lattice coordinates are integers in [0, k], so vertices on shared cube edges weld exactly.
    let mut vertex = |c: [u32; 3]| -> u32 {
        *index.entry(c).or_insert_with(|| {
            positions.push(
                DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) * (2.0 / k as f64) - DVec3::ONE,
            );
            (positions.len() - 1) as u32
        })
    };
    let mut faces = Vec::with_capacity(6 * (k * k) as usize);
    // (normal axis, side); u, v span the side so that u × v points outward.
    for axis in 0..3 {
        for high in [false, true] {
            let (mut u, mut v) = ((axis + 1) % 3, (axis + 2) % 3);
            if !high {
                std::mem::swap(&mut u, &mut v);
            }
            let w = if high { k } else { 0 };
            let at = |a: u32, b: u32| {
                let mut c = [0u32; 3];
                c[axis] = w;
                c[u] = a;
                c[v] = b;
                c
            };
            for b in 0..k {
                for a in 0..k {
                    faces.push([
                        vertex(at(a, b)),
                        vertex(at(a + 1, b)),
                        vertex(at(a + 1, b + 1)),
                        vertex(at(a, b + 1)),
                    ]);
                }
            }
        }
    }
    PolyMesh::from_faces(positions, faces)
}

/// The surface of three unit cubes in an L (the cells (0,0), (1,0), (0,1) of the plane, one
/// high), every unit square split into `k` × `k` quads: 14k² faces, 14k² + 2 vertices, ten
/// convex corners of valence 3 and two reflex corners of valence 5.
pub fn l_polycube(k: u32) -> PolyMesh {
    polycube(&[[0, 0, 0], [1, 0, 0], [0, 1, 0]], k)
}

/// The boundary surface of a set of unit cells on the integer lattice (cell `[x, y, z]` is the
/// cube `[x, x+1] × [y, y+1] × [z, z+1]`), every unit square split into `k` × `k` quads,
/// outward. Cells listed twice count once. The result is a manifold only when no two cells
/// meet along an edge or at a corner alone; check with [`super::HalfEdgeMesh::new`]
/// (the dataset stage redraws such sets).
pub fn polycube(cells: &[[i32; 3]], k: u32) -> PolyMesh {
    let k = k.max(1);
    let filled: std::collections::HashSet<[i32; 3]> = cells.iter().copied().collect();
    let mut ordered: Vec<[i32; 3]> = filled.iter().copied().collect();
    ordered.sort_unstable();
    let mut positions: Vec<DVec3> = Vec::new();
    let mut index = std::collections::HashMap::new();
    // Lattice coordinates in units of 1/k, so vertices shared by cells weld exactly.
    let mut vertex = |c: [i32; 3]| -> u32 {
        *index.entry(c).or_insert_with(|| {
            positions.push(DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) / k as f64);
            (positions.len() - 1) as u32
        })
    };
    let ki = k as i32;
    let mut faces = Vec::new();
    for cell in ordered {
        for axis in 0..3 {
            for high in [false, true] {
                let mut next = cell;
                next[axis] += if high { 1 } else { -1 };
                if filled.contains(&next) {
                    continue;
                }
                // Same orientation rule as `cube`: u × v points out of the cell.
                let (mut u, mut v) = ((axis + 1) % 3, (axis + 2) % 3);
                if !high {
                    std::mem::swap(&mut u, &mut v);
                }
                let at = |a: i32, b: i32| {
                    let mut c = [cell[0] * ki, cell[1] * ki, cell[2] * ki];
                    c[axis] += if high { ki } else { 0 };
                    c[u] += a;
                    c[v] += b;
                    c
                };
                for b in 0..ki {
                    for a in 0..ki {
                        faces.push([
                            vertex(at(a, b)),
                            vertex(at(a + 1, b)),
                            vertex(at(a + 1, b + 1)),
                            vertex(at(a, b + 1)),
                        ]);
                    }
                }
            }
        }
    }
    PolyMesh::from_faces(positions, faces)
}

/// Shirley and Chiu's concentric map of the square `[-1, 1]²` onto the unit disk, as polar
/// `(ρ, φ)`: the square's boundary, walked at constant speed, goes round the circle at constant
/// angular speed, with the square's corners at φ = π/4 + jπ/2.
pub fn square_to_disk(a: f64, b: f64) -> (f64, f64) {
    use std::f64::consts::FRAC_PI_4;
    if a == 0.0 && b == 0.0 {
        (0.0, 0.0)
    } else if a.abs() >= b.abs() {
        (a.abs(), if a > 0.0 { FRAC_PI_4 * b / a } else { FRAC_PI_4 * (4.0 + b / a) })
    } else {
        (b.abs(), if b > 0.0 { FRAC_PI_4 * (2.0 - a / b) } else { FRAC_PI_4 * (6.0 - a / b) })
    }
}

/// A closed tube with both ends capped, a topological cube: `4c` quads around, `n_along`
/// along, and each cap a `c` × `c` grid laid onto the end disk by [`square_to_disk`], so the
/// caps are single four-sided charts. `point(t, φ, ρ)` places the surface: `t ∈ [0, 1]` along
/// the tube, `φ` the angle around it, `ρ = 1` on the tube wall; the caps use `t = 0` and `t = 1`
/// with `ρ ∈ [0, 1]` (`ρ = 0` the cap centre). `6` charts, `8` valence-3 vertices on the cap
/// rims (φ = π/4 + jπ/2), `4c² · 2 + 4c · n_along` faces. Faces are oriented consistently, and
/// outward when the tube wall runs counter-clockwise around the `t` direction.
pub fn capped_tube(c: u32, n_along: u32, point: impl Fn(f64, f64, f64) -> DVec3) -> PolyMesh {
    let (c, m) = (c.max(1), n_along.max(1));
    let n = 4 * c;
    // Wall vertex (i, j): angle of the i-th point of the cap rim, row j along.
    let angle = |i: u32| std::f64::consts::FRAC_PI_4 + TAU * (i % n) as f64 / n as f64;
    let mut positions = Vec::new();
    for j in 0..=m {
        for i in 0..n {
            positions.push(point(j as f64 / m as f64, angle(i), 1.0));
        }
    }
    let wall = |i: u32, j: u32| j * n + (i % n);
    let mut faces: Vec<[u32; 4]> = Vec::new();
    for j in 0..m {
        for i in 0..n {
            faces.push([wall(i, j), wall(i + 1, j), wall(i + 1, j + 1), wall(i, j + 1)]);
        }
    }
    // Rim index of the square's boundary point (a, b), counter-clockwise from the corner (1, 1)
    // like `angle`; the concentric map sends it to the same angle.
    let rim = |a: u32, b: u32| -> u32 {
        if b == c {
            c - a
        } else if a == 0 {
            c + (c - b)
        } else if b == 0 {
            2 * c + a
        } else {
            3 * c + b
        }
    };
    for (end, t) in [(0u32, 0.0), (m, 1.0)] {
        let mut id = std::collections::HashMap::new();
        for b in 0..=c {
            for a in 0..=c {
                let on_rim = a == 0 || b == 0 || a == c || b == c;
                let v = if on_rim {
                    wall(rim(a, b) % n, end)
                } else {
                    let (rho, phi) = square_to_disk(
                        2.0 * a as f64 / c as f64 - 1.0,
                        2.0 * b as f64 / c as f64 - 1.0,
                    );
                    positions.push(point(t, phi, rho));
                    (positions.len() - 1) as u32
                };
                id.insert((a, b), v);
            }
        }
        // The wall's end rim runs counter-clockwise seen along +t; the cap grid too, so the far
        // cap keeps the grid's order and the near cap is reversed.
        for b in 0..c {
            for a in 0..c {
                let q = [id[&(a, b)], id[&(a + 1, b)], id[&(a + 1, b + 1)], id[&(a, b + 1)]];
                faces.push(if end == 0 { [q[0], q[3], q[2], q[1]] } else { q });
            }
        }
    }
    PolyMesh::from_faces(positions, faces)
}

/// A torus of `n_major` × `n_minor` quads (major radius `big_r`, tube radius `small_r`): no
/// irregular vertex, no boundary.
pub fn torus(n_major: u32, n_minor: u32, big_r: f64, small_r: f64) -> PolyMesh {
    let (n, m) = (n_major.max(3), n_minor.max(3));
    let mut positions = Vec::with_capacity((n * m) as usize);
    for i in 0..n {
        let a = TAU * i as f64 / n as f64;
        for j in 0..m {
            let b = TAU * j as f64 / m as f64;
            let rr = big_r + small_r * b.cos();
            positions.push(DVec3::new(rr * a.cos(), rr * a.sin(), small_r * b.sin()));
        }
    }
    let id = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut faces = Vec::with_capacity((n * m) as usize);
    for i in 0..n {
        for j in 0..m {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    PolyMesh::from_faces(positions, faces)
}

/// An open cylinder band of `n_around` × `n_rows` quads (radius `radius`, height `height`):
/// two boundary circles, every boundary vertex of valence 3.
pub fn cylinder(n_around: u32, n_rows: u32, radius: f64, height: f64) -> PolyMesh {
    let (n, h) = (n_around.max(3), n_rows.max(1));
    let mut positions = Vec::with_capacity((n * (h + 1)) as usize);
    for j in 0..=h {
        for i in 0..n {
            let a = TAU * i as f64 / n as f64;
            positions.push(DVec3::new(
                radius * a.cos(),
                radius * a.sin(),
                height * j as f64 / h as f64,
            ));
        }
    }
    let id = |i: u32, j: u32| j * n + (i % n);
    let mut faces = Vec::with_capacity((n * h) as usize);
    for j in 0..h {
        for i in 0..n {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    PolyMesh::from_faces(positions, faces)
}

/// An open tube of radius `radius` bent along a circular arc of radius `bend_radius` through
/// `angle` radians in the xy-plane: `n_around` × `n_along` quads, two boundary circles, no
/// irregular vertex. The tube's cross-section circles stay perpendicular to the arc.
pub fn bent_tube(
    n_around: u32,
    n_along: u32,
    radius: f64,
    bend_radius: f64,
    angle: f64,
) -> PolyMesh {
    let (n, m) = (n_around.max(3), n_along.max(1));
    let mut positions = Vec::with_capacity((n * (m + 1)) as usize);
    for j in 0..=m {
        let a = angle * j as f64 / m as f64;
        // Arc point and the cross-section frame: outward radial direction and +z.
        let radial = DVec3::new(a.cos(), a.sin(), 0.0);
        for i in 0..n {
            let b = TAU * i as f64 / n as f64;
            positions
                .push(radial * (bend_radius + radius * b.cos()) + DVec3::Z * (radius * b.sin()));
        }
    }
    let id = |i: u32, j: u32| j * n + (i % n);
    let mut faces = Vec::with_capacity((n * m) as usize);
    for j in 0..m {
        for i in 0..n {
            // Outward: torus orientation (along the arc, then around the section).
            faces.push([id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)]);
        }
    }
    PolyMesh::from_faces(positions, faces)
}

/// A cylinder of `n_around` columns whose seam joins row j to row j + 1, `turns` rows high:
/// its faces along the rows form one face loop spiralling `turns` times around the axis.
/// Vertex `k` sits at angle 2πk/n and height k/n; face `k` is `(k, k+1, k+1+n, k+n)`.
pub fn helix_strip(n_around: u32, turns: u32) -> PolyMesh {
    let n = n_around.max(3);
    let turns = turns.max(1);
    let radius = n as f64 / TAU;
    let num_vertices = n * (turns + 1) + 1;
    let positions = (0..num_vertices)
        .map(|k| {
            let a = TAU * k as f64 / n as f64;
            DVec3::new(radius * a.cos(), radius * a.sin(), k as f64 / n as f64)
        })
        .collect();
    let faces = (0..n * turns).map(|k| [k, k + 1, k + 1 + n, k + n]);
    PolyMesh::from_faces(positions, faces)
}

/// A planar figure-eight ribbon of quads one face wide: two loops of `k` faces each hang off a
/// central square, one entering it through the left and right sides, the other through the
/// bottom and top, so its one long face loop passes the central face twice (a self-intersecting
/// face loop with rotation index 0).
pub fn figure_eight_ribbon(k: u32) -> PolyMesh {
    let k = k.max(4);
    // Central square A B C D; the first loop leaves through B C (going +x), turns clockwise
    // around `o` and comes back in through A B (going +y); the second is its point reflection.
    let (a, b, c, d) = (
        DVec3::new(-1.0, -1.0, 0.0),
        DVec3::new(1.0, -1.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(-1.0, 1.0, 0.0),
    );
    let mut positions = vec![a, b, c, d];
    let mut faces: Vec<[u32; 4]> = vec![[0, 1, 2, 3]];
    for sign in [1.0, -1.0] {
        let (ia, ib, ic) = if sign > 0.0 { (0u32, 1u32, 2u32) } else { (2, 3, 0) };
        let o = DVec3::new(3.0, -3.0, 0.0) * sign;
        let start = (DVec3::new(1.0, 0.0, 0.0) * sign - o)
            .y
            .atan2((DVec3::new(1.0, 0.0, 0.0) * sign - o).x);
        let end = (DVec3::new(0.0, -1.0, 0.0) * sign - o)
            .y
            .atan2((DVec3::new(0.0, -1.0, 0.0) * sign - o).x)
            - TAU;
        // Rungs 1..k-1 on circles of radius 2 (inner) and 4 (outer) around `o`.
        let mut rungs = vec![(ib, ic)];
        for r in 1..k {
            let t = start + (end - start) * r as f64 / k as f64;
            let dir = DVec3::new(t.cos(), t.sin(), 0.0);
            positions.push(o + 2.0 * dir);
            positions.push(o + 4.0 * dir);
            rungs.push((positions.len() as u32 - 2, positions.len() as u32 - 1));
        }
        rungs.push((ib, ia));
        for w in rungs.windows(2) {
            let ((i0, o0), (i1, o1)) = (w[0], w[1]);
            faces.push([i0, i1, o1, o0]);
        }
    }
    PolyMesh::from_faces(positions, faces)
}

/// `mesh` with every quad split along a diagonal drawn from `rng` (either with probability 1/2)
/// and other faces kept: the triangle soups the recovery stage (paper section 7.1) must pair
/// back into the quads.
pub fn split_quads(mesh: &PolyMesh, rng: &mut impl rand::Rng) -> PolyMesh {
    let mut out = PolyMesh::from_faces(mesh.positions.clone(), std::iter::empty::<[u32; 3]>());
    for f in mesh.faces() {
        if let [a, b, c, d] = *f {
            if rng.gen_bool(0.5) {
                out.push_face(&[a, b, c]);
                out.push_face(&[a, c, d]);
            } else {
                out.push_face(&[a, b, d]);
                out.push_face(&[b, c, d]);
            }
        } else {
            out.push_face(f);
        }
    }
    out
}

/// A Möbius strip of `n` quads (at least 3), one quad wide: no orientation of its faces is
/// consistent, so validation must call it non-orientable, not repair it.
pub fn moebius_strip(n: u32) -> PolyMesh {
    let n = n.max(3);
    let mut positions = Vec::new();
    for i in 0..n {
        let t = TAU * i as f64 / n as f64;
        let (c, s) = ((t / 2.0).cos() * 0.3, (t / 2.0).sin() * 0.3);
        positions.push(DVec3::new((1.0 + c) * t.cos(), (1.0 + c) * t.sin(), s));
        positions.push(DVec3::new((1.0 - c) * t.cos(), (1.0 - c) * t.sin(), -s));
    }
    let faces = (0..n).map(|i| {
        let (a, b) = (2 * i, 2 * i + 1);
        // The half twist: the last quad joins the strip's start flipped.
        if i + 1 < n {
            [a, b, b + 2, a + 2]
        } else {
            [a, b, 0, 1]
        }
    });
    PolyMesh::from_faces(positions, faces)
}

/// `mesh` with two repairable defects, as real meshes have them: its first face flipped, and a
/// fin (one more face on the edge of face 1's first two corners, so that edge has three faces).
pub fn with_fin_and_flipped_face(mesh: &PolyMesh) -> PolyMesh {
    let mut positions = mesh.positions.clone();
    let mut faces: Vec<Vec<u32>> = mesh.faces().map(|f| f.to_vec()).collect();
    faces[0].reverse();
    let (a, b) = (faces[1][0], faces[1][1]);
    let n = positions.len() as u32;
    let far = positions.iter().copied().fold(DVec3::splat(f64::MIN), DVec3::max) + DVec3::ONE;
    positions.push(far);
    positions.push(far + DVec3::Y);
    faces.push(if faces[1].len() == 4 { vec![a, b, n, n + 1] } else { vec![a, b, n] });
    PolyMesh::from_faces(positions, faces)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::HalfEdgeMesh;

    fn total_normal_z(m: &PolyMesh) -> f64 {
        m.faces().map(|f| crate::mesh::polygon_vector_area(&m.positions, f).z).sum()
    }

    #[test]
    fn primitives_are_manifold_with_expected_topology() {
        let g = grid(4, 3);
        assert_eq!(HalfEdgeMesh::new(&g).unwrap().euler_characteristic(), 1);
        let c = cube(3);
        let he = HalfEdgeMesh::new(&c).unwrap();
        assert_eq!(
            (he.num_faces(), he.euler_characteristic(), he.boundary_loops().len()),
            (54, 2, 0)
        );
        let t = torus(8, 5, 3.0, 1.0);
        let he = HalfEdgeMesh::new(&t).unwrap();
        assert_eq!((he.euler_characteristic(), he.boundary_loops().len()), (0, 0));
        let cy = cylinder(8, 3, 1.0, 2.0);
        let he = HalfEdgeMesh::new(&cy).unwrap();
        assert_eq!((he.euler_characteristic(), he.boundary_loops().len()), (0, 2));
        let h = helix_strip(16, 4);
        let he = HalfEdgeMesh::new(&h).unwrap();
        assert_eq!(
            (he.num_faces(), he.euler_characteristic(), he.boundary_loops().len()),
            (64, 0, 2)
        );
        let r = figure_eight_ribbon(8);
        let he = HalfEdgeMesh::new(&r).unwrap();
        assert_eq!(he.num_faces(), 17);
        assert_eq!(he.euler_characteristic(), -1, "a disk with two holes");
        assert!(total_normal_z(&g) > 0.0);
        // Every ribbon face faces +z: the two loops are consistently oriented with the centre.
        for f in r.faces() {
            assert!(crate::mesh::polygon_vector_area(&r.positions, f).z > 0.0);
        }
    }

    #[test]
    fn l_polycube_counts_and_corners() {
        for k in [1, 3] {
            let m = l_polycube(k);
            let he = HalfEdgeMesh::new(&m).unwrap();
            assert_eq!(m.num_faces(), 14 * (k * k) as usize);
            assert_eq!(m.num_vertices(), 14 * (k * k) as usize + 2);
            assert_eq!((he.euler_characteristic(), he.boundary_loops().len()), (2, 0));
            let mut valence = vec![0usize; m.num_vertices()];
            for f in m.faces() {
                for &v in f {
                    valence[v as usize] += 1;
                }
            }
            assert_eq!(valence.iter().filter(|&&d| d == 3).count(), 10);
            assert_eq!(valence.iter().filter(|&&d| d == 5).count(), 2);
            assert_eq!(valence.iter().filter(|&&d| d != 4).count(), 12);
            // Outward: the signed volume of the closed surface is the three unit cubes.
            let volume: f64 = m
                .faces()
                .map(|f| {
                    let p = |i: usize| m.positions[f[i] as usize];
                    (p(0).dot(p(1).cross(p(2))) + p(0).dot(p(2).cross(p(3)))) / 6.0
                })
                .sum();
            assert!((volume - 3.0).abs() < 1e-9, "{volume}");
        }
    }

    #[test]
    fn bent_tube_counts_and_orientation() {
        let t = bent_tube(12, 10, 0.5, 2.0, std::f64::consts::FRAC_PI_2);
        let he = HalfEdgeMesh::new(&t).unwrap();
        assert_eq!((t.num_faces(), t.num_vertices()), (120, 132));
        assert_eq!((he.euler_characteristic(), he.boundary_loops().len()), (0, 2));
        // Every face normal points away from the arc (the tube's axis).
        for f in t.faces() {
            let n = crate::mesh::polygon_vector_area(&t.positions, f);
            let c = f.iter().map(|&v| t.positions[v as usize]).sum::<DVec3>() / 4.0;
            let axis = DVec3::new(c.x, c.y, 0.0).normalize() * 2.0;
            assert!(n.dot(c - axis) > 0.0);
        }
        // The last ring lies in the plane x = 0 (a quarter turn).
        assert!(t.positions[120..].iter().all(|p| p.x.abs() < 1e-12));
    }

    #[test]
    fn cube_faces_point_outward() {
        let c = cube(2);
        for f in c.faces() {
            let n = crate::mesh::polygon_vector_area(&c.positions, f);
            let centre = f.iter().map(|&v| c.positions[v as usize]).sum::<DVec3>() / 4.0;
            assert!(n.dot(centre) > 0.0);
        }
    }
}
