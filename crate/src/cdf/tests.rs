//! Acceptance tests of issue 4 on meshes with closed-form fields: planar grids (one chart), the
//! subdivided cube (six charts), continuity everywhere, the (u, v) branches, densification.

use super::fields::{uv_branches, OFFSET_CENTRE, OFFSET_DUAL};
use super::*;
use crate::mesh::{shapes, FaceId, HalfEdgeMesh, PolyMesh};
use glam::DVec3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// An n × n grid over [-1, 1]² in z = 0.
fn square(n: u32) -> PolyMesh {
    let mut m = shapes::grid(n, n);
    for p in m.positions.iter_mut() {
        *p = DVec3::new(2.0 * p.x / n as f64 - 1.0, 2.0 * p.y / n as f64 - 1.0, 0.0);
    }
    m
}

/// Fields at point p of face f of a split.
fn at(split: &ChartSplit, f: usize, p: DVec3, n: u32) -> PointFields {
    let t = split.locate(FaceId(f as u32), p).unwrap();
    split.evaluate(t, p, n)
}

#[test]
fn planar_grid_is_the_flipped_linf_distance() {
    for n in [1u32, 2, 4, 5, 7] {
        let mesh = square(n);
        let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
        assert_eq!(split.charts.len(), 1, "n = {n}");
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..500 {
            let (x, y): (f64, f64) = (rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
            let (i, j) =
                (((x + 1.0) * 0.5 * n as f64) as usize, ((y + 1.0) * 0.5 * n as f64) as usize);
            let f = at(
                &split,
                j.min(n as usize - 1) * n as usize + i.min(n as usize - 1),
                DVec3::new(x, y, 0.0),
                0,
            );
            assert!(
                (f.cdf - (1.0 - x.abs().max(y.abs()))).abs() < 1e-6,
                "n {n} ({x}, {y}): cdf {}",
                f.cdf
            );
            assert!(
                (f.dcdf - x.abs().min(y.abs())).abs() < 1e-6,
                "n {n} ({x}, {y}): dcdf {}",
                f.dcdf
            );
        }
        // The sampler's points obey the same formula, and all values lie in [0, 1].
        let s = split.sample(2000, 3, 0).unwrap();
        for i in 0..s.len() {
            let [x, y, _] = s.position[i].map(|v| v as f64);
            assert!((s.cdf[i] as f64 - (1.0 - x.abs().max(y.abs()))).abs() < 1e-6);
            assert!((s.dcdf[i] as f64 - x.abs().min(y.abs())).abs() < 1e-6);
            assert!((0.0..=1.0).contains(&s.cdf[i]) && (0.0..=1.0).contains(&s.dcdf[i]));
        }
    }
}

#[test]
fn stretched_grid_uses_ring_lengths_and_splits_inside_a_face() {
    // Columns of widths 1, 2, 1, 2.5, 0.5 (total 7, midpoint 3.5 inside column 2, halfway) and rows
    // of heights 2, 0.5, 1.5 (total 4, midpoint 2 on a grid line).
    let (xs, ys) = ([0.0, 1.0, 3.0, 4.0, 6.5, 7.0], [0.0, 2.0, 2.5, 4.0]);
    let mut mesh = shapes::grid(5, 3);
    for p in mesh.positions.iter_mut() {
        *p = DVec3::new(xs[p.x as usize], ys[p.y as usize], 0.0);
    }
    let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
    assert_eq!(split.charts.len(), 1);
    let si = split.metrics[0].split_index;
    // The flow lines sit at 2.5 columns (inside a face) and exactly on row line 1 (or 2 from the
    // other end: the grid's corner 0 is the corner with the lowest vertex id).
    assert!(
        (si[0] - 2.5).abs() < 1e-12 && ((si[1] - 1.0).abs() < 1e-12 || (si[1] - 2.0).abs() < 1e-12),
        "{si:?}"
    );
    let mut rng = StdRng::seed_from_u64(11);
    for _ in 0..300 {
        let (x, y): (f64, f64) = (rng.gen_range(0.0..7.0), rng.gen_range(0.0..4.0));
        let i = xs.partition_point(|&v| v <= x) - 1;
        let j = ys.partition_point(|&v| v <= y) - 1;
        let f = at(&split, j * 5 + i, DVec3::new(x, y, 0.0), 0);
        let (px, py) = ((x - 3.5).abs() / 3.5, (y - 2.0).abs() / 2.0);
        assert!((f.cdf - (1.0 - px.max(py))).abs() < 1e-9, "({x}, {y}) {}", f.cdf);
        assert!((f.dcdf - px.min(py)).abs() < 1e-9);
        assert!(f.offsets[OFFSET_CENTRE].distance(DVec3::new(3.5 - x, 2.0 - y, 0.0)) < 1e-9);
    }
}

#[test]
fn centres_are_one_boundaries_zero_and_offsets_point_at_the_layout() {
    let mesh = square(5);
    let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
    let centres = split.chart_centres();
    assert!(centres[0].length() < 1e-12);
    let f = at(&split, 12, centres[0], 0);
    assert!((f.cdf - 1.0).abs() < 1e-12 && f.dcdf.abs() < 1e-12);
    // Chart sides: the mesh boundary.
    for k in 0..=20 {
        let t = -1.0 + 0.1 * k as f64;
        for p in [
            DVec3::new(t, -1.0, 0.0),
            DVec3::new(1.0, t, 0.0),
            DVec3::new(t, 1.0, 0.0),
            DVec3::new(-1.0, t, 0.0),
        ] {
            let i = (((p.x + 1.0) * 2.5) as usize).min(4);
            let j = (((p.y + 1.0) * 2.5) as usize).min(4);
            let f = at(&split, j * 5 + i, p, 0);
            assert!(f.cdf.abs() < 1e-12, "{p}: {}", f.cdf);
        }
    }
    // Offsets of a point in the (+, +) subchart: own corner (1, 1), then counter-clockwise.
    let p = DVec3::new(0.3, 0.6, 0.0);
    let f = at(&split, 3 * 5 + 3, p, 0);
    let want =
        [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (0.0, 1.0), (0.0, 0.0), (1.0, 0.0)];
    for (k, (x, y)) in want.iter().enumerate() {
        assert!(
            (f.offsets[k] + p).distance(DVec3::new(*x, *y, 0.0)) < 1e-12,
            "{}: {}",
            OFFSET_NAMES[k],
            f.offsets[k] + p
        );
    }
    // Densified once, the subchart is the chart: centre (0.5, 0.5), own corner (0, 1) (nearest
    // to p), then (0, 0), (1, 0), (1, 1).
    let f = at(&split, 3 * 5 + 3, p, 1);
    let want = [(0.0, 1.0), (0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 0.5), (0.5, 0.5), (0.5, 1.0)];
    for (k, (x, y)) in want.iter().enumerate() {
        assert!(
            (f.offsets[k] + p).distance(DVec3::new(*x, *y, 0.0)) < 1e-12,
            "N=1 {}: {}",
            OFFSET_NAMES[k],
            f.offsets[k] + p
        );
    }
}

#[test]
fn fields_are_c0_across_every_edge() {
    for mesh in [square(5), shapes::cube(3), shapes::cube(4)] {
        let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
        let he = HalfEdgeMesh::new(&mesh).unwrap();
        for n in [0, 1, 2] {
            let r = super::check::continuity_defect(&he, &split, n);
            assert!(r.checked > split.triangles.len(), "only {} shared points checked", r.checked);
            assert!(r.max_cdf_jump < 1e-9 && r.max_dcdf_jump < 1e-9, "N = {n}: {r:?}");
        }
    }
}

#[test]
fn cube_has_six_cdf_maxima_at_face_centres_and_eight_dcdf_maxima_at_corners() {
    for k in [3u32, 4] {
        let mesh = shapes::cube(k);
        let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
        assert_eq!(split.charts.len(), 6, "k = {k}");
        let face_centres: Vec<DVec3> =
            [DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z].into();
        let cube_corners: Vec<DVec3> = (0..8)
            .map(|i| {
                DVec3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                )
            })
            .collect();
        // Chart centres are the face centres, one each.
        let mut centres = split.chart_centres();
        for c in &face_centres {
            let i = centres
                .iter()
                .position(|p| p.distance(*c) < 1e-12)
                .unwrap_or_else(|| panic!("no centre at {c}"));
            centres.remove(i);
        }
        // Near-maximal samples cluster at exactly those points (and nowhere else).
        let s = split.sample(20000, 5, 0).unwrap();
        let mut hit_c = [false; 6];
        let mut hit_d = [false; 8];
        for i in 0..s.len() {
            let p = DVec3::from(s.position[i].map(|v| v as f64));
            if s.cdf[i] > 0.9 {
                let j = face_centres
                    .iter()
                    .position(|c| c.distance(p) < 0.15)
                    .unwrap_or_else(|| panic!("cdf {} at {p}", s.cdf[i]));
                hit_c[j] = true;
            }
            if s.dcdf[i] > 0.9 {
                let j = cube_corners
                    .iter()
                    .position(|c| c.distance(p) < 0.15)
                    .unwrap_or_else(|| panic!("dcdf {} at {p}", s.dcdf[i]));
                hit_d[j] = true;
            }
        }
        assert!(hit_c.iter().all(|&h| h) && hit_d.iter().all(|&h| h), "{hit_c:?} {hit_d:?}");
        // Normals keep the mesh's outward orientation in mirrored subcharts too.
        for i in 0..s.len() {
            let (p, n) = (
                DVec3::from(s.position[i].map(|v| v as f64)),
                DVec3::from(s.normal[i].map(|v| v as f64)),
            );
            assert!(p.dot(n) > 0.99, "inward normal {n} at {p}");
        }
        // Vertex values: DCDF = 1 exactly at the 8 corners; CDF = 1 at the 6 centre vertices (k even).
        let (vc, vd) = split.vertex_fields(0);
        let corners_at_one: Vec<usize> = (0..vd.len()).filter(|&v| vd[v] == 1.0).collect();
        assert_eq!(corners_at_one.len(), 8);
        for v in corners_at_one {
            assert!(cube_corners.iter().any(|c| c.distance(mesh.positions[v]) < 1e-12));
        }
        assert_eq!(
            vc.iter().filter(|&&c| (c - 1.0).abs() < 1e-12).count(),
            if k % 2 == 0 { 6 } else { 0 }
        );
        // Chart boundaries are the cube's edges: CDF 0 at every vertex on them, > 0 elsewhere.
        for (v, p) in mesh.positions.iter().enumerate() {
            let on_edge =
                [p.x, p.y, p.z].iter().filter(|c| (c.abs() - 1.0).abs() < 1e-12).count() >= 2;
            assert_eq!(vc[v] == 0.0, on_edge, "vertex {p}: cdf {}", vc[v]);
        }
    }
}

#[test]
fn uv_recovered_from_cdf_and_dcdf_up_to_the_branch() {
    let mesh = shapes::cube(3);
    let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
    let mut rng = StdRng::seed_from_u64(1);
    for _ in 0..2000 {
        let t = rng.gen_range(0..split.triangles.len());
        let [a, b, c] = split.triangle_corners(t as u32);
        let (r1, r2): (f64, f64) = (rng.gen(), rng.gen());
        let s = r1.sqrt();
        let p = a * (1.0 - s) + b * (s * (1.0 - r2)) + c * (s * r2);
        let f = split.evaluate(t as u32, p, 0);
        let br = uv_branches(f.cdf, f.dcdf);
        let ok = br
            .iter()
            .any(|uv| (uv[0] - f.coords[0]).abs() < 1e-12 && (uv[1] - f.coords[1]).abs() < 1e-12);
        assert!(ok, "coords {:?} vs branches {br:?}", f.coords);
        // Off the diagonal the branch is decided by which coordinate is larger.
        if (f.coords[0] - f.coords[1]).abs() > 1e-9 {
            let want = if f.coords[0] < f.coords[1] { br[0] } else { br[1] };
            assert!((want[0] - f.coords[0]).abs() < 1e-12);
        }
    }
}

#[test]
fn densification_multiplies_cdf_maxima() {
    // A 240-step lattice over [-1, 1]² contains every densified centre ±(k + 0.5)/(2N·…) for
    // N ≤ 3; a maximum of the densified CDF is a single lattice point with value 1.
    let mesh = square(4);
    let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
    let steps = 240;
    let count = |n: u32| {
        let mut c = 0;
        for a in 0..=steps {
            for b in 0..=steps {
                let (x, y) =
                    (-1.0 + 2.0 * a as f64 / steps as f64, -1.0 + 2.0 * b as f64 / steps as f64);
                let (i, j) =
                    ((((x + 1.0) * 2.0) as usize).min(3), (((y + 1.0) * 2.0) as usize).min(3));
                if at(&split, j * 4 + i, DVec3::new(x, y, 0.0), n).cdf > 1.0 - 1e-9 {
                    c += 1;
                }
            }
        }
        c
    };
    assert_eq!(count(0), 1);
    // Appendix A.2: ×4^N for N = 1, 2; the formula gives (2N)² per chart, so 36 at N = 3.
    assert_eq!(count(1), 4);
    assert_eq!(count(2), 16);
    assert_eq!(count(3), 36);
    // And on the cube: 6 → 24 chart centres at N = 1 (vertex-free check via samples' peaks).
    let cube = shapes::cube(4);
    let split = ChartSplit::from_quad_mesh(&cube, DEFAULT_SHARP_ANGLE_DEG).unwrap();
    let mut centres: Vec<DVec3> = Vec::new();
    for c in 0..split.charts.len() {
        for k in 0..4u8 {
            let q = split.metric_of(c, k, [0.5, 0.5]);
            centres.push(split.point_at(c, q[0], q[1]));
        }
    }
    assert_eq!(centres.len(), 24);
    for p in &centres {
        let f = split.locate_point(*p).map(|t| split.evaluate(t, *p, 1)).unwrap();
        assert!((f.cdf - 1.0).abs() < 1e-9);
    }
}

#[test]
fn offsets_of_samples_reach_centres_and_corners() {
    let mesh = shapes::cube(3);
    let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
    let s = split.sample(3000, 9, 0).unwrap();
    for i in 0..s.len() {
        let p = DVec3::from(s.position[i].map(|v| v as f64));
        let c = p + DVec3::from(s.offsets[OFFSET_CENTRE][i].map(|v| v as f64));
        let k = p + DVec3::from(s.offsets[OFFSET_DUAL][i].map(|v| v as f64));
        // Centre: a face centre of the cube (one coordinate ±1, others 0); own corner: a cube
        // corner on the same face.
        let mut a = [c.x.abs(), c.y.abs(), c.z.abs()];
        a.sort_by(f64::total_cmp);
        assert!(a[0] < 1e-5 && a[1] < 1e-5 && (a[2] - 1.0).abs() < 1e-5, "centre {c}");
        assert!((k.abs() - DVec3::ONE).length() < 1e-5, "corner {k}");
        // The own corner is, of the four corners of that cube face, the one nearest to p.
        let face_corners: Vec<DVec3> = (0..8)
            .map(|b| {
                DVec3::new(
                    if b & 1 == 0 { -1.0 } else { 1.0 },
                    if b & 2 == 0 { -1.0 } else { 1.0 },
                    if b & 4 == 0 { -1.0 } else { 1.0 },
                )
            })
            .filter(|q| q.dot(c) > 0.5)
            .collect();
        assert_eq!(face_corners.len(), 4);
        assert!(k.dot(c) > 0.5, "corner {k} not on the face of centre {c}");
        let nearest = face_corners.iter().map(|q| q.distance(p)).fold(f64::INFINITY, f64::min);
        assert!(k.distance(p) <= nearest + 1e-5, "corner {k} is not the nearest to {p}");
        for j in 0..3 {
            let g = s.gcdf[i][j].abs() + s.gdcdf[i][j].abs();
            assert!(g.is_finite());
        }
        let gl = DVec3::from(s.gcdf[i].map(|v| v as f64)).length();
        assert!((gl - 1.0).abs() < 1e-5 || gl == 0.0);
    }
}

#[test]
fn sampling_is_deterministic_and_fps_starts_at_zero() {
    let mesh = shapes::cube(2);
    let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
    let a = split.sample(500, 42, 0).unwrap();
    let b = split.sample(500, 42, 0).unwrap();
    let c = split.sample(500, 43, 0).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.position, c.position);
    let idx = farthest_point_sampling(&a.position, 32).unwrap();
    assert_eq!(idx[0], 0);
    let sub = a.select(&idx);
    assert_eq!(sub.len(), 32);
    assert_eq!(sub.position[1], a.position[idx[1] as usize]);
}

#[test]
fn non_quad_input_is_a_typed_error() {
    let tri = PolyMesh::from_faces(vec![DVec3::ZERO, DVec3::X, DVec3::Y], [[0u32, 1, 2]]);
    assert_eq!(
        ChartSplit::from_quad_mesh(&tri, 130.0).unwrap_err(),
        CdfError::NotQuad { face: 0, degree: 3 }
    );
    assert_eq!(ChartSplit::from_quad_mesh(&PolyMesh::new(), 130.0).unwrap_err(), CdfError::Empty);
}

#[test]
fn dual_complex_of_grid_and_cube() {
    let split = ChartSplit::from_quad_mesh(&square(3), DEFAULT_SHARP_ANGLE_DEG).unwrap();
    let duals = split.dual_charts();
    assert_eq!(duals.len(), 4);
    assert!(duals.iter().all(|d| d.subcharts.len() == 1 && (d.centre.x.abs() - 1.0).abs() < 1e-12));
    let cube = shapes::cube(3);
    let split = ChartSplit::from_quad_mesh(&cube, DEFAULT_SHARP_ANGLE_DEG).unwrap();
    let duals = split.dual_charts();
    assert_eq!(duals.len(), 8);
    for d in &duals {
        assert_eq!(d.subcharts.len(), 3);
        assert!((d.centre.abs() - DVec3::ONE).length() < 1e-12);
        assert_eq!(d.centre, cube.positions[d.vertex.idx()]);
    }
}

#[test]
fn charts_sharing_corners_are_the_ones_plain_fields_cannot_describe() {
    use super::chart::charts_sharing_corners;
    // Distinct corner sets: a grid, a cube, an L-shaped polycube.
    for mesh in [square(3), shapes::cube(2), shapes::l_polycube(2)] {
        let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
        assert!(
            charts_sharing_corners(&split.charts).iter().all(|&s| !s),
            "{} charts",
            split.charts.len()
        );
    }
    // A one-chart band and a one-chart torus repeat their own corners.
    for mesh in [shapes::cylinder(16, 4, 1.0, 2.0), shapes::torus(16, 8, 1.0, 0.3)] {
        let split = ChartSplit::from_quad_mesh(&mesh, DEFAULT_SHARP_ANGLE_DEG).unwrap();
        let shares = charts_sharing_corners(&split.charts);
        assert!(
            !shares.is_empty() && shares.iter().all(|&s| s),
            "{} charts: {shares:?}",
            split.charts.len()
        );
    }
}
