//! ODE samplers of the flow (t = 0 noise → t = 1 data): the published adaptive dopri5 with
//! torchdiffeq's rules (initial step selection, RMS error norm with atol + rtol·max(|y0|, |y1|),
//! safety 0.9, growth ≤ 10, shrink ≥ 0.2, exponent 1/5, FSAL, steps may overshoot t1 and the
//! result is the 4th-order dense-output interpolant at t1), and fixed-step Euler and Heun.
//! Reference: official-architecture.md §4 (`Sampler.sample_ode`, `odeint(method="dopri5",
//! atol=1e-6, rtol=1e-3)`, result `[-1]`).

use burn::tensor::Tensor;

use crate::error::{NetsError, Result};

/// How to integrate the velocity field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sampler {
    /// Adaptive Dormand–Prince 5(4), as published.
    Dopri5 {
        /// Absolute tolerance (published 1e-6).
        atol: f64,
        /// Relative tolerance (published 1e-3).
        rtol: f64,
        /// Accepted + rejected step cap.
        max_steps: usize,
    },
    /// Explicit Euler with a fixed step count.
    Euler {
        /// Number of steps.
        steps: usize,
    },
    /// Heun (explicit trapezoid) with a fixed step count.
    Heun {
        /// Number of steps.
        steps: usize,
    },
}

impl Default for Sampler {
    fn default() -> Self {
        Sampler::Dopri5 { atol: 1e-6, rtol: 1e-3, max_steps: 10_000 }
    }
}

impl Sampler {
    /// The names [`Sampler::from_name`] accepts.
    pub const NAMES: [&'static str; 3] = ["dopri5", "euler", "heun"];

    /// The sampler called `name` (`dopri5` with the published tolerances, `euler` or `heun`
    /// with `steps` fixed steps); `None` for another name.
    pub fn from_name(name: &str, steps: usize) -> Option<Self> {
        match name {
            "dopri5" => Some(Sampler::default()),
            "euler" => Some(Sampler::Euler { steps }),
            "heun" => Some(Sampler::Heun { steps }),
            _ => None,
        }
    }
}

/// Work done by a solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolveStats {
    /// Velocity evaluations.
    pub evaluations: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
}

/// A velocity field v(x, t).
pub trait Velocity {
    /// Evaluates the field at state x and time t.
    fn velocity(&mut self, x: &Tensor<3>, t: f64) -> Result<Tensor<3>>;
}

impl<F: FnMut(&Tensor<3>, f64) -> Result<Tensor<3>>> Velocity for F {
    fn velocity(&mut self, x: &Tensor<3>, t: f64) -> Result<Tensor<3>> {
        self(x, t)
    }
}

fn scalar(t: Tensor<1>) -> f64 {
    t.into_scalar::<f32>() as f64
}

fn rms(t: Tensor<3>) -> f64 {
    scalar(t.square().mean()).sqrt()
}

/// Integrates from t0 to t1 with the chosen sampler.
pub fn integrate(
    f: &mut impl Velocity,
    x0: Tensor<3>,
    t0: f64,
    t1: f64,
    s: &Sampler,
) -> Result<(Tensor<3>, SolveStats)> {
    match *s {
        Sampler::Dopri5 { atol, rtol, max_steps } => dopri5(f, x0, t0, t1, atol, rtol, max_steps),
        Sampler::Euler { steps } => fixed(f, x0, t0, t1, steps, false).map(|(x, st, _)| (x, st)),
        Sampler::Heun { steps } => fixed(f, x0, t0, t1, steps, true).map(|(x, st, _)| (x, st)),
    }
}

/// Fixed-step Euler/Heun on `linspace(t0, t1, steps + 1)`; also returns the trajectory states.
pub fn fixed(
    f: &mut impl Velocity,
    x0: Tensor<3>,
    t0: f64,
    t1: f64,
    steps: usize,
    heun: bool,
) -> Result<(Tensor<3>, SolveStats, Vec<Tensor<3>>)> {
    if steps == 0 {
        return Err(NetsError::Numeric("a fixed-step sampler needs at least one step".into()));
    }
    let ts: Vec<f64> = (0..=steps).map(|i| linspace_at(t0, t1, steps + 1, i)).collect();
    let mut stats = SolveStats::default();
    let mut x = x0;
    let mut traj = vec![x.clone()];
    for i in 0..steps {
        let dt = ts[i + 1] - ts[i];
        let v = f.velocity(&x, ts[i])?;
        stats.evaluations += 1;
        x = if heun {
            let pred = x.clone() + v.clone().mul_scalar(dt);
            let v2 = f.velocity(&pred, ts[i + 1])?;
            stats.evaluations += 1;
            x + (v + v2).mul_scalar(dt / 2.0)
        } else {
            x + v.mul_scalar(dt)
        };
        stats.accepted += 1;
        traj.push(x.clone());
    }
    Ok((x, stats, traj))
}

/// `torch.linspace(a, b, n)[i]` (computed from both ends, as torch does, so the last point is b).
pub fn linspace_at(a: f64, b: f64, n: usize, i: usize) -> f64 {
    if n <= 1 {
        return a;
    }
    let step = (b - a) / (n - 1) as f64;
    if i < n / 2 {
        a + step * i as f64
    } else {
        b - step * (n - 1 - i) as f64
    }
}

// Dormand–Prince tableau (torchdiffeq dopri5.py).
const ALPHA: [f64; 6] = [1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const BETA: [&[f64]; 6] = [
    &[1.0 / 5.0],
    &[3.0 / 40.0, 9.0 / 40.0],
    &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
    &[19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0],
    &[9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
    &[35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
const C_ERROR: [f64; 7] = [
    35.0 / 384.0 - 1951.0 / 21600.0,
    0.0,
    500.0 / 1113.0 - 22642.0 / 50085.0,
    125.0 / 192.0 - 451.0 / 720.0,
    -2187.0 / 6784.0 + 12231.0 / 42400.0,
    11.0 / 84.0 - 649.0 / 6300.0,
    -1.0 / 60.0,
];
const C_MID: [f64; 7] = [
    6025192743.0 / 30085553152.0 / 2.0,
    0.0,
    51252292925.0 / 65400821598.0 / 2.0,
    -2691868925.0 / 45128329728.0 / 2.0,
    187940372067.0 / 1594534317056.0 / 2.0,
    -1776094331.0 / 19743644256.0 / 2.0,
    11237099.0 / 235043384.0 / 2.0,
];

const SAFETY: f64 = 0.9;
const IFACTOR: f64 = 10.0;
const DFACTOR: f64 = 0.2;
const ORDER: f64 = 5.0;

/// y0 + Σ_j c_j·dt·k_j (skipping zero coefficients).
fn combine(y0: &Tensor<3>, k: &[Tensor<3>], c: &[f64], dt: f64) -> Tensor<3> {
    let mut y = y0.clone();
    for (kj, cj) in k.iter().zip(c) {
        if *cj != 0.0 {
            y = y + kj.clone().mul_scalar(cj * dt);
        }
    }
    y
}

fn weighted(k: &[Tensor<3>], c: &[f64], dt: f64) -> Tensor<3> {
    let mut acc = k[0].clone().mul_scalar(c[0] * dt);
    for (kj, cj) in k.iter().zip(c).skip(1) {
        if *cj != 0.0 {
            acc = acc + kj.clone().mul_scalar(cj * dt);
        }
    }
    acc
}

/// torchdiffeq `_select_initial_step` for a method of order 5 (its `order - 1` = 4 passed in).
fn initial_step(
    f: &mut impl Velocity,
    t0: f64,
    y0: &Tensor<3>,
    f0: &Tensor<3>,
    atol: f64,
    rtol: f64,
) -> Result<f64> {
    let scale = y0.clone().abs().mul_scalar(rtol).add_scalar(atol);
    let d0 = rms(y0.clone() / scale.clone());
    let d1 = rms(f0.clone() / scale.clone());
    let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    let y1 = y0.clone() + f0.clone().mul_scalar(h0);
    let f1 = f.velocity(&y1, t0 + h0)?;
    let d2 = rms((f1 - f0.clone()) / scale) / h0;
    let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / 5.0)
    };
    Ok((100.0 * h0).min(h1))
}

/// Adaptive dopri5 from t0 to t1 > t0, result interpolated at t1.
pub fn dopri5(
    f: &mut impl Velocity,
    y0: Tensor<3>,
    t0: f64,
    t1: f64,
    atol: f64,
    rtol: f64,
    max_steps: usize,
) -> Result<(Tensor<3>, SolveStats)> {
    if t1 <= t0 {
        return Ok((y0, SolveStats::default()));
    }
    let mut stats = SolveStats::default();
    let mut f0 = f.velocity(&y0, t0)?;
    let mut dt = initial_step(f, t0, &y0, &f0, atol, rtol)?;
    stats.evaluations += 2;
    let (mut y, mut t) = (y0, t0);
    loop {
        if stats.accepted + stats.rejected >= max_steps {
            return Err(NetsError::Numeric(format!(
                "dopri5 exceeded {max_steps} steps at t = {t}"
            )));
        }
        if !dt.is_finite() || t + dt <= t {
            return Err(NetsError::Numeric(format!(
                "dopri5 step size underflow at t = {t} (dt = {dt})"
            )));
        }
        let t_next = t + dt;
        let mut k = vec![f0.clone()];
        let mut yi = y.clone();
        for (i, (a, b)) in ALPHA.iter().zip(BETA.iter()).enumerate() {
            let ti = if *a == 1.0 { t_next } else { t + a * dt };
            yi = combine(&y, &k[..=i], b, dt);
            k.push(f.velocity(&yi, ti)?);
            stats.evaluations += 1;
        }
        // FSAL: the last stage state is the 5th-order solution.
        let y1 = yi;
        let err = weighted(&k, &C_ERROR, dt);
        let tol = y.clone().abs().max_pair(y1.clone().abs()).mul_scalar(rtol).add_scalar(atol);
        let ratio = rms(err / tol);
        if !ratio.is_finite() {
            return Err(NetsError::Numeric(format!("non-finite error estimate at t = {t}")));
        }
        let accept = ratio <= 1.0;
        let dt_new = if ratio == 0.0 {
            dt * IFACTOR
        } else {
            let dfac = if ratio < 1.0 { 1.0 } else { DFACTOR };
            dt * IFACTOR.min((SAFETY / ratio.powf(1.0 / ORDER)).max(dfac))
        };
        if accept {
            stats.accepted += 1;
            if t_next >= t1 {
                let y_mid = combine(&y, &k, &C_MID, dt);
                let out = interpolate(&y, &y1, &y_mid, &k[0], &k[6], dt, (t1 - t) / dt);
                return Ok((out, stats));
            }
            f0 = k.pop().unwrap_or(f0);
            y = y1;
            t = t_next;
        } else {
            stats.rejected += 1;
        }
        dt = dt_new;
    }
}

/// Dense output of the last step at fraction x ∈ [0, 1] (torchdiffeq `_interp_fit` + evaluate).
fn interpolate(
    y0: &Tensor<3>,
    y1: &Tensor<3>,
    y_mid: &Tensor<3>,
    f0: &Tensor<3>,
    f1: &Tensor<3>,
    dt: f64,
    x: f64,
) -> Tensor<3> {
    let a = (f1.clone() - f0.clone()).mul_scalar(2.0 * dt)
        - (y1.clone() + y0.clone()).mul_scalar(8.0)
        + y_mid.clone().mul_scalar(16.0);
    let b = (f0.clone().mul_scalar(5.0) - f1.clone().mul_scalar(3.0)).mul_scalar(dt)
        + y0.clone().mul_scalar(18.0)
        + y1.clone().mul_scalar(14.0)
        - y_mid.clone().mul_scalar(32.0);
    let c = (f1.clone() - f0.clone().mul_scalar(4.0)).mul_scalar(dt)
        - y0.clone().mul_scalar(11.0)
        - y1.clone().mul_scalar(5.0)
        + y_mid.clone().mul_scalar(16.0);
    let d = f0.clone().mul_scalar(dt);
    y0.clone()
        + d.mul_scalar(x)
        + c.mul_scalar(x * x)
        + b.mul_scalar(x * x * x)
        + a.mul_scalar(x * x * x * x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::host::HostTensor;
    use crate::test_util::cpu_ctx;

    // dx/dt = -2x + t
    fn lin(x: &Tensor<3>, t: f64) -> Result<Tensor<3>> {
        Ok(x.clone().mul_scalar(-2.0).add_scalar(t))
    }

    fn exact(x0: f64, t: f64) -> f64 {
        // x' = -2x + t → x = t/2 - 1/4 + (x0 + 1/4) e^{-2t}
        t / 2.0 - 0.25 + (x0 + 0.25) * (-2.0 * t).exp()
    }

    #[test]
    fn dopri5_solves_linear_ode() {
        let ctx = cpu_ctx();
        let x0 = ctx.tensor::<3>(vec![1.0, -0.5, 2.0], vec![1, 3, 1]);
        let mut f = lin;
        let (x, st) = dopri5(&mut f, x0, 0.0, 1.0, 1e-8, 1e-7, 10_000).unwrap();
        let h = HostTensor::from_tensor(x).unwrap();
        for (v, x0) in h.data.iter().zip([1.0, -0.5, 2.0]) {
            assert!((*v as f64 - exact(x0, 1.0)).abs() < 1e-5, "{v} vs {}", exact(x0, 1.0));
        }
        assert!(st.accepted > 3 && st.evaluations == 2 + 6 * (st.accepted + st.rejected));
    }

    #[test]
    fn heun_beats_euler() {
        let ctx = cpu_ctx();
        let x0 = ctx.tensor::<3>(vec![1.0], vec![1, 1, 1]);
        let mut f = lin;
        let e = fixed(&mut f, x0.clone(), 0.0, 1.0, 20, false).unwrap().0;
        let h = fixed(&mut f, x0, 0.0, 1.0, 20, true).unwrap().0;
        let ex = exact(1.0, 1.0);
        let ee = (HostTensor::from_tensor(e).unwrap().data[0] as f64 - ex).abs();
        let eh = (HostTensor::from_tensor(h).unwrap().data[0] as f64 - ex).abs();
        assert!(eh < ee / 5.0 && eh < 1e-3, "euler {ee} heun {eh}");
    }

    #[test]
    fn linspace_matches_torch_endpoints() {
        assert_eq!(linspace_at(0.0, 1.0, 5, 4), 1.0);
        assert_eq!(linspace_at(0.0, 1.0, 5, 2), 0.5);
        assert_eq!(linspace_at(0.0, 1.0, 5, 0), 0.0);
    }
}
