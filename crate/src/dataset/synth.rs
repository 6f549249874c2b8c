//! Procedural pure-quad meshes whose simple layout is known by construction (the synthetic part
//! of the training data, beside the curated meshes of paper §7): polycubes, the same under smooth
//! deformations, revolved and swept capped tubes, shapes with handles, and open height-field
//! sheets. Each family draws its parameters from `StdRng::seed_from_u64(seed)`; a draw that
//! gives a non-manifold surface, a folded face, a loop that is not simple (S_l < 1) or a layout
//! the CDF stage cannot split is redrawn from the same stream, so a seed always names one shape.

use super::DatasetError;
use crate::cdf::{ChartSplit, DEFAULT_SHARP_ANGLE_DEG};
use crate::mesh::{polygon_vector_area, shapes, HalfEdgeMesh, PolyMesh};
use crate::metrics::{layout_metrics, ComplexMode, ComponentMetrics, MetricsOptions};
use glam::DVec3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::{PI, TAU};

/// Draws per shape before a family gives up.
pub const MAX_ATTEMPTS: u32 = 64;

/// A synthetic shape family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// 2–6 unit cells glued face to face, each unit square split into k × k quads.
    Polycube,
    /// A polycube under 1–3 of bend, twist, taper and radial warp.
    Deformed,
    /// A profile revolved around an axis, capped by square grids laid onto the end disks.
    Revolved,
    /// A capped tube swept along a smooth curve.
    Tube,
    /// A torus with random radii, lightly warped (genus 1).
    Torus,
    /// A polycube plate with 1–3 holes (genus 1–3), sometimes deformed.
    Genus,
    /// An open grid sheet displaced as a height field (one chart with boundary).
    Sheet,
}

impl Family {
    /// Every family, in the order `synth` cycles through them.
    pub const ALL: [Family; 7] = [
        Family::Polycube,
        Family::Deformed,
        Family::Revolved,
        Family::Tube,
        Family::Torus,
        Family::Genus,
        Family::Sheet,
    ];

    /// The name in `sources` and the manifest (`family:seed`).
    pub fn name(self) -> &'static str {
        match self {
            Family::Polycube => "polycube",
            Family::Deformed => "deformed",
            Family::Revolved => "revolved",
            Family::Tube => "tube",
            Family::Torus => "torus",
            Family::Genus => "genus",
            Family::Sheet => "sheet",
        }
    }

    /// The family of a name, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// What a shape is known to be by construction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Expected {
    /// Euler characteristic V − E + F.
    pub euler: i64,
    /// Boundary loops.
    pub boundaries: usize,
    /// Charts of the evaluation-mode base complex, where known.
    pub charts: Option<usize>,
    /// Irregular vertices, where known.
    pub irregular: Option<usize>,
}

/// One synthetic shape and how it measured.
#[derive(Clone, Debug)]
pub struct SynthShape {
    /// Its family.
    pub family: Family,
    /// The seed that drew it.
    pub seed: u64,
    /// The pure-quad surface.
    pub mesh: PolyMesh,
    /// What it is by construction.
    pub expected: Expected,
    /// Draws it took (1 = the first was valid).
    pub attempts: u32,
    /// Its evaluation-mode layout metrics (S_l = 1 by the acceptance rule).
    pub metrics: ComponentMetrics,
    /// Charts of the layout-mode complex, the layout its fields encode.
    pub layout_charts: usize,
}

/// The shape of `family` drawn from `seed`.
pub fn synth_shape(family: Family, seed: u64) -> Result<SynthShape, DatasetError> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut last = String::new();
    for attempt in 1..=MAX_ATTEMPTS {
        let (mesh, expected) = match draw(family, &mut rng) {
            Ok(drawn) => drawn,
            Err(why) => {
                last = why;
                continue;
            }
        };
        match check(&mesh, &expected) {
            Ok((metrics, layout_charts)) => {
                return Ok(SynthShape {
                    family,
                    seed,
                    mesh,
                    expected,
                    attempts: attempt,
                    metrics,
                    layout_charts,
                })
            }
            Err(why) => last = why,
        }
    }
    Err(DatasetError::Synth { family: family.name(), attempts: MAX_ATTEMPTS, last })
}

/// The acceptance rule: manifold with the expected topology, all quads, S_l = 1, the expected
/// chart and irregular-vertex counts where known, and a layout the CDF stage can split.
fn check(mesh: &PolyMesh, e: &Expected) -> Result<(ComponentMetrics, usize), String> {
    let he = HalfEdgeMesh::new(mesh).map_err(|err| err.to_string())?;
    let (euler, boundaries) = (he.euler_characteristic(), he.boundary_loops().len());
    if (euler, boundaries) != (e.euler, e.boundaries) {
        return Err(format!("euler {euler}, {boundaries} boundaries; expected {e:?}"));
    }
    let options = MetricsOptions { mode: ComplexMode::Evaluation, hausdorff_samples: 0 };
    let m = layout_metrics(mesh, None, &options).map_err(|err| err.to_string())?.totals;
    if m.non_quads != 0 || m.s_l != 1.0 {
        return Err(format!("{} non-quads, S_l {}", m.non_quads, m.s_l));
    }
    if e.charts.is_some_and(|c| c != m.charts)
        || e.irregular.is_some_and(|i| i != m.irregular_vertices)
    {
        return Err(format!(
            "{} charts, {} irregular; expected {e:?}",
            m.charts, m.irregular_vertices
        ));
    }
    let split =
        ChartSplit::from_quad_mesh(mesh, DEFAULT_SHARP_ANGLE_DEG).map_err(|err| err.to_string())?;
    Ok((m, split.charts.len()))
}

fn draw(family: Family, rng: &mut StdRng) -> Result<(PolyMesh, Expected), String> {
    match family {
        Family::Polycube => {
            let n = rng.gen_range(2..=6);
            let mut mesh = random_polycube(rng, n);
            anisotropic(rng, &mut mesh);
            Ok((mesh, Expected { euler: 2, boundaries: 0, charts: None, irregular: None }))
        }
        Family::Deformed => {
            let n = rng.gen_range(2..=6);
            let mut mesh = random_polycube(rng, n);
            anisotropic(rng, &mut mesh);
            let count = rng.gen_range(1..=3);
            deform(rng, &mut mesh, count)?;
            Ok((mesh, Expected { euler: 2, boundaries: 0, charts: None, irregular: None }))
        }
        Family::Revolved => Ok((revolved(rng), capped_expected())),
        Family::Tube => Ok((swept_tube(rng)?, capped_expected())),
        Family::Torus => {
            let big_r = 1.0;
            let small_r = rng.gen_range(0.2..0.55);
            let n_minor = rng.gen_range(10..=20);
            let n_major = ((n_minor as f64) * big_r / small_r * rng.gen_range(0.7..1.2)) as u32;
            let mut mesh = shapes::torus(n_major.clamp(16, 64), n_minor, big_r, small_r);
            if rng.gen_bool(0.5) {
                deform(rng, &mut mesh, 1)?;
            }
            let e = Expected { euler: 0, boundaries: 0, charts: None, irregular: Some(0) };
            Ok((mesh, e))
        }
        Family::Genus => {
            let holes: i32 = rng.gen_range(1..=3);
            let layers: i32 = rng.gen_range(1..=2);
            let mut cells = Vec::new();
            for x in 0..2 * holes + 1 {
                for y in 0..3 {
                    for z in 0..layers {
                        if !(y == 1 && x % 2 == 1) {
                            cells.push([x, y, z]);
                        }
                    }
                }
            }
            let mut mesh = shapes::polycube(&cells, rng.gen_range(2..=4));
            anisotropic(rng, &mut mesh);
            if rng.gen_bool(0.5) {
                deform(rng, &mut mesh, 1)?;
            }
            let e = Expected {
                euler: 2 - 2 * holes as i64,
                boundaries: 0,
                charts: None,
                irregular: None,
            };
            Ok((mesh, e))
        }
        Family::Sheet => Ok((
            sheet(rng),
            Expected { euler: 1, boundaries: 1, charts: Some(1), irregular: Some(4) },
        )),
    }
}

/// A capped tube is a topological cube: six charts, eight valence-3 rim corners.
fn capped_expected() -> Expected {
    Expected { euler: 2, boundaries: 0, charts: Some(6), irregular: Some(8) }
}

/// `n` cells grown face to face from the origin, then its surface at a random resolution.
fn random_polycube(rng: &mut StdRng, n: usize) -> PolyMesh {
    let mut cells = vec![[0i32, 0, 0]];
    while cells.len() < n {
        let mut c = cells[rng.gen_range(0..cells.len())];
        c[rng.gen_range(0..3)] += if rng.gen_bool(0.5) { 1 } else { -1 };
        if !cells.contains(&c) {
            cells.push(c);
        }
    }
    let k = rng.gen_range(4..=7);
    shapes::polycube(&cells, k)
}

/// Centres the mesh, scales each axis by a random factor, and fits it into [-0.5, 0.5]³.
fn anisotropic(rng: &mut StdRng, mesh: &mut PolyMesh) {
    let s = DVec3::new(rng.gen_range(0.6..1.4), rng.gen_range(0.6..1.4), rng.gen_range(0.6..1.4));
    for p in &mut mesh.positions {
        *p *= s;
    }
    fit_unit_box(mesh);
}

fn fit_unit_box(mesh: &mut PolyMesh) {
    let lo = mesh.positions.iter().fold(DVec3::INFINITY, |a, &p| a.min(p));
    let hi = mesh.positions.iter().fold(DVec3::NEG_INFINITY, |a, &p| a.max(p));
    let (c, ext) = ((lo + hi) * 0.5, (hi - lo).max_element());
    for p in &mut mesh.positions {
        *p = (*p - c) / ext;
    }
}

/// `count` distinct smooth deformations in random order, amplitudes drawn small enough to keep
/// every face unfolded (checked; a fold is an error so that the shape is redrawn).
fn deform(rng: &mut StdRng, mesh: &mut PolyMesh, count: usize) -> Result<(), String> {
    fit_unit_box(mesh);
    let before: Vec<DVec3> =
        mesh.faces().map(|f| polygon_vector_area(&mesh.positions, f)).collect();
    let mut kinds = vec![0u8, 1, 2, 3];
    for _ in 0..count.min(4) {
        let kind = kinds.swap_remove(rng.gen_range(0..kinds.len()));
        // Axes: `w` the deformation's axis, (`a`, `b`) the other two in random order.
        let w = rng.gen_range(0..3usize);
        let (mut a, mut b) = ((w + 1) % 3, (w + 2) % 3);
        if rng.gen_bool(0.5) {
            std::mem::swap(&mut a, &mut b);
        }
        match kind {
            0 => {
                // Bend: the a-axis wraps around a circle of radius 1/κ beside the b side.
                let kappa = rng.gen_range(0.4..1.2) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                for p in &mut mesh.positions {
                    let (x, y) = (p[a], p[b]);
                    let r = 1.0 / kappa - y;
                    p[a] = r * (kappa * x).sin();
                    p[b] = 1.0 / kappa - r * (kappa * x).cos();
                }
            }
            1 => {
                // Twist about w: rotation by τ·w.
                let tau = rng.gen_range(-1.2..1.2);
                for p in &mut mesh.positions {
                    let (s, c) = (tau * p[w]).sin_cos();
                    let (x, y) = (p[a], p[b]);
                    p[a] = c * x - s * y;
                    p[b] = s * x + c * y;
                }
            }
            2 => {
                // Taper along w: the cross-section scales by 1 + α·w.
                let alpha = rng.gen_range(-0.8..0.8);
                for p in &mut mesh.positions {
                    let f = 1.0 + alpha * p[w];
                    p[a] *= f;
                    p[b] *= f;
                }
            }
            _ => {
                // Radial warp: distance from the centre scaled by 1 + β·(product of sines).
                let beta = rng.gen_range(0.03..0.1);
                let om: [f64; 3] = std::array::from_fn(|_| rng.gen_range(2.0..5.0));
                let ph: [f64; 3] = std::array::from_fn(|_| rng.gen_range(0.0..TAU));
                for p in &mut mesh.positions {
                    let f = (0..3).map(|i| (om[i] * p[i] + ph[i]).sin()).product::<f64>();
                    *p *= 1.0 + beta * f;
                }
            }
        }
    }
    check_unfolded(mesh, Some(&before))
}

/// Every quad corner turns the same way as its face (no fold, no bow-tie), and, given the
/// normals before a deformation, no face turned over.
fn check_unfolded(mesh: &PolyMesh, before: Option<&[DVec3]>) -> Result<(), String> {
    for (i, f) in mesh.faces().enumerate() {
        let n = polygon_vector_area(&mesh.positions, f);
        let len = f.len();
        for c in 0..len {
            let p = |k: usize| mesh.positions[f[(c + k) % len] as usize];
            let corner = (p(1) - p(0)).cross(p(len - 1) - p(0));
            if !(corner.dot(n) > 0.0) {
                return Err(format!("face {i} folds at corner {c}"));
            }
        }
        if before.is_some_and(|b| !(b[i].dot(n) > 0.0)) {
            return Err(format!("face {i} turned over"));
        }
    }
    Ok(())
}

/// A vase: a random profile revolved around z, an elliptic cross-section, domed caps.
fn revolved(rng: &mut StdRng) -> PolyMesh {
    let c = rng.gen_range(5..=10);
    let height = rng.gen_range(1.0..3.0);
    let rows = ((height * c as f64 * 4.0 / TAU) * rng.gen_range(0.8..1.5)).ceil() as u32;
    let amp: [f64; 3] = std::array::from_fn(|k| rng.gen_range(-0.25..0.25) / (k + 1) as f64);
    let phase: [f64; 3] = std::array::from_fn(|_| rng.gen_range(0.0..TAU));
    let ellipse = rng.gen_range(0.0..0.25);
    let turn = rng.gen_range(0.0..PI);
    let dome = [rng.gen_range(0.0..0.2), rng.gen_range(0.0..0.25)];
    let radius = move |t: f64, phi: f64| {
        let profile: f64 =
            1.0 + (0..3).map(|k| amp[k] * ((k + 1) as f64 * PI * t + phase[k]).sin()).sum::<f64>();
        profile * (1.0 + ellipse * (2.0 * (phi - turn)).cos())
    };
    shapes::capped_tube(c, rows.clamp(6, 96), move |t, phi, rho| {
        let r = radius(t, phi) * rho;
        let mut z = height * t;
        if rho < 1.0 {
            let rim = radius(t, phi);
            z += if t > 0.5 { 1.0 } else { -1.0 }
                * dome[(t > 0.5) as usize]
                * rim
                * (1.0 - rho * rho);
        }
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

/// A capped tube swept along a smooth curve that runs mostly along x, its radius varying.
fn swept_tube(rng: &mut StdRng) -> Result<PolyMesh, String> {
    let c = rng.gen_range(3..=8);
    let length = rng.gen_range(2.0..5.0);
    let r0 = rng.gen_range(0.2..0.45);
    let amp = [rng.gen_range(0.0..0.6), rng.gen_range(0.0..0.6)];
    let omega = [rng.gen_range(PI..2.5 * PI), rng.gen_range(PI..2.5 * PI)];
    let phase = [rng.gen_range(0.0..TAU), rng.gen_range(0.0..TAU)];
    let swell = rng.gen_range(0.0..0.3);
    let swell_phase = rng.gen_range(0.0..TAU);
    let centre = move |t: f64| {
        DVec3::new(
            length * (t - 0.5),
            amp[0] * (omega[0] * t + phase[0]).sin(),
            amp[1] * (omega[1] * t + phase[1]).sin(),
        )
    };
    let tangent = move |t: f64| {
        DVec3::new(
            length,
            amp[0] * omega[0] * (omega[0] * t + phase[0]).cos(),
            amp[1] * omega[1] * (omega[1] * t + phase[1]).cos(),
        )
        .normalize()
    };
    let radius = move |t: f64| r0 * (1.0 + swell * (PI * t + swell_phase).sin());
    // Curvature bound: the tube must stay thinner than its centre line's bending radius.
    let kappa_max = (0..=200)
        .map(|i| {
            let (t, h) = (i as f64 / 200.0, 1e-4);
            let d = (tangent((t + h).min(1.0)) - tangent((t - h).max(0.0))).length();
            d / (centre((t + h).min(1.0)) - centre((t - h).max(0.0))).length() * radius(t)
        })
        .fold(0.0, f64::max);
    if kappa_max > 0.5 {
        return Err(format!("tube bends too tightly (r·κ = {kappa_max:.2})"));
    }
    let rows = ((length / (TAU * r0 / (4 * c) as f64)) * rng.gen_range(0.5..1.0)).ceil() as u32;
    let dome = [rng.gen_range(0.0..0.4), rng.gen_range(0.0..0.4)];
    let mesh = shapes::capped_tube(c, rows.clamp(8, 128), move |t, phi, rho| {
        let tan = tangent(t);
        let e1 = (DVec3::Z - tan * tan.z).normalize();
        let e2 = tan.cross(e1);
        let r = radius(t) * rho;
        let mut p = centre(t) + r * (phi.cos() * e1 + phi.sin() * e2);
        if rho < 1.0 {
            let out = if t > 0.5 { tan } else { -tan };
            p += out * dome[(t > 0.5) as usize] * radius(t) * (1.0 - rho * rho);
        }
        p
    });
    check_unfolded(&mesh, None)?;
    Ok(mesh)
}

/// An open grid sheet displaced by a few Gaussian bumps of moderate slope.
fn sheet(rng: &mut StdRng) -> PolyMesh {
    let (nx, ny) = (rng.gen_range(10..=40), rng.gen_range(10..=40));
    let mut mesh = shapes::grid(nx, ny);
    let scale = 1.0 / nx.max(ny) as f64;
    let bumps: Vec<(f64, f64, f64, f64)> = (0..rng.gen_range(1..=4))
        .map(|_| {
            let s = rng.gen_range(0.1..0.35);
            (
                rng.gen_range(0.0..nx as f64 * scale),
                rng.gen_range(0.0..ny as f64 * scale),
                s,
                rng.gen_range(-0.8..0.8) * s,
            )
        })
        .collect();
    for p in &mut mesh.positions {
        let (x, y) = (p.x * scale, p.y * scale);
        let z: f64 = bumps
            .iter()
            .map(|&(cx, cy, s, h)| {
                h * (-((x - cx).powi(2) + (y - cy).powi(2)) / (2.0 * s * s)).exp()
            })
            .sum();
        *p = DVec3::new(x, y, z);
    }
    mesh
}
