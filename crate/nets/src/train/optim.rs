//! The optimiser of every net (paper §8, "Experimental Setup": AdamW; the autoencoders' learning
//! rate decays from 1e-4 to 1e-6 on a cosine, the SiT's stays at 1e-4): burn's AdamW step applied
//! per named parameter, a linear warm-up, clipping by the global gradient norm (PyTorch's
//! `clip_grad_norm_`), and an exponential moving average of the weights (the SiT's EMA).
//! Optimiser moments and the EMA travel with a checkpoint so that `--resume` continues exactly.

use std::collections::BTreeMap;

use burn::optim::{AdamW, AdamWConfig, AdamWState, AdaptiveMomentumState, Optimizer as _};
use burn::tensor::Tensor;
use serde::{Deserialize, Serialize};

use super::params::Params;
use crate::error::{NetsError, Result};
use crate::host::{Ctx, HostTensor};
use burn::tensor::Gradients;

/// Optimiser settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimConfig {
    /// Peak learning rate (published 1e-4).
    pub lr: f64,
    /// Learning rate at the last step of the cosine (published 1e-6; equal to `lr` for the SiT).
    pub lr_min: f64,
    /// Steps of linear warm-up from 0 to `lr`.
    pub warmup_steps: usize,
    /// AdamW decoupled weight decay (PyTorch's default 0.01).
    pub weight_decay: f64,
    /// Largest global gradient norm; larger gradients are scaled down to it.
    pub clip_norm: f64,
    /// EMA decay of the weights (None: no EMA).
    pub ema_decay: Option<f64>,
}

impl Default for OptimConfig {
    fn default() -> Self {
        Self {
            lr: 1e-4,
            lr_min: 1e-6,
            warmup_steps: 100,
            weight_decay: 0.01,
            clip_norm: 1.0,
            ema_decay: None,
        }
    }
}

/// The learning rate at `step` (0-based) of `total` steps: linear warm-up, then a cosine from `lr`
/// down to `lr_min` at the last step.
pub fn learning_rate(cfg: &OptimConfig, step: usize, total: usize) -> f64 {
    if step < cfg.warmup_steps {
        return cfg.lr * (step + 1) as f64 / cfg.warmup_steps as f64;
    }
    let span = total.saturating_sub(cfg.warmup_steps).max(1) as f64;
    let progress = ((step - cfg.warmup_steps) as f64 / span).min(1.0);
    cfg.lr_min + 0.5 * (cfg.lr - cfg.lr_min) * (1.0 + (std::f64::consts::PI * progress).cos())
}

/// What one optimiser step did.
#[derive(Debug, Clone, Copy)]
pub struct StepReport {
    /// Global gradient norm before clipping.
    pub grad_norm: f64,
    /// Learning rate used.
    pub lr: f64,
}

/// AdamW over named parameters, with its per-parameter state and the optional EMA.
pub struct Optimizer {
    cfg: OptimConfig,
    adamw: AdamW,
    states: BTreeMap<String, AdamWState<1>>,
    ema: Option<BTreeMap<String, Tensor<1>>>,
}

impl Optimizer {
    /// A fresh optimiser (no moments yet; the EMA starts at the current weights).
    pub fn new(cfg: &OptimConfig, params: &Params) -> Self {
        let adamw = AdamWConfig::new()
            .with_weight_decay(cfg.weight_decay as f32)
            .with_epsilon(1e-8)
            .build();
        let ema = cfg
            .ema_decay
            .map(|_| params.iter().map(|(k, p)| (k.clone(), p.value.clone().inner())).collect());
        Self { cfg: cfg.clone(), adamw, states: BTreeMap::new(), ema }
    }

    /// One step: reads each parameter's gradient, clips by the global norm, applies AdamW at `lr`
    /// and updates the EMA. Parameters without a gradient (unused by the loss) stay unchanged.
    pub fn step(&mut self, params: &mut Params, grads: &Gradients, lr: f64) -> Result<StepReport> {
        let mut found: Vec<(String, Tensor<1>, Tensor<1>)> = Vec::new();
        for (k, p) in params.iter() {
            if let Some(g) = p.value.grad(grads) {
                found.push((k.clone(), p.value.clone().inner(), g));
            }
        }
        let grad_norm = global_norm(found.iter().map(|(_, _, g)| g))?;
        let scale =
            if grad_norm > self.cfg.clip_norm { self.cfg.clip_norm / grad_norm } else { 1.0 };
        for (k, value, g) in found {
            let g = if scale < 1.0 { g.mul_scalar(scale) } else { g };
            let state = self.states.remove(&k);
            let (updated, state) = self.adamw.step(lr, value, g, state);
            if let Some(s) = state {
                self.states.insert(k.clone(), s);
            }
            if let (Some(ema), Some(decay)) = (self.ema.as_mut(), self.cfg.ema_decay) {
                if let Some(e) = ema.get_mut(&k) {
                    *e = e.clone().mul_scalar(decay) + updated.clone().mul_scalar(1.0 - decay);
                }
            }
            params.set(&k, updated);
        }
        Ok(StepReport { grad_norm, lr })
    }

    /// The EMA weights, when configured.
    pub fn ema(&self) -> Option<&BTreeMap<String, Tensor<1>>> {
        self.ema.as_ref()
    }

    /// The state as host tensors (`{key}.m`, `{key}.v`, `{key}.ema`) and the AdamW step count
    /// per key, for a checkpoint.
    pub fn to_host(&self) -> Result<(BTreeMap<String, HostTensor>, BTreeMap<String, usize>)> {
        let mut tensors = BTreeMap::new();
        let mut times = BTreeMap::new();
        for (k, s) in &self.states {
            let m = &s.momentum;
            tensors.insert(format!("{k}.m"), HostTensor::from_tensor(m.moment_1.clone())?);
            tensors.insert(format!("{k}.v"), HostTensor::from_tensor(m.moment_2.clone())?);
            times.insert(k.clone(), m.time);
        }
        if let Some(ema) = &self.ema {
            for (k, e) in ema {
                tensors.insert(format!("{k}.ema"), HostTensor::from_tensor(e.clone())?);
            }
        }
        Ok((tensors, times))
    }

    /// Restores the state written by [`Self::to_host`].
    pub fn restore(
        &mut self,
        tensors: &BTreeMap<String, HostTensor>,
        times: &BTreeMap<String, usize>,
        ctx: &Ctx,
    ) -> Result<()> {
        let inner = ctx.on(ctx.device.clone().inner());
        let get = |name: String| -> Result<Tensor<1>> {
            let h = tensors.get(&name).ok_or_else(|| NetsError::MissingTensor(name.clone()))?;
            Ok(inner.tensor(h.data.clone(), vec![h.len()]))
        };
        self.states.clear();
        for (k, &time) in times {
            let momentum = AdaptiveMomentumState {
                time,
                moment_1: get(format!("{k}.m"))?,
                moment_2: get(format!("{k}.v"))?,
                max_moment_2: None,
            };
            self.states.insert(k.clone(), AdamWState { momentum });
        }
        if let Some(ema) = self.ema.as_mut() {
            for (k, e) in ema.iter_mut() {
                *e = get(format!("{k}.ema"))?;
            }
        }
        Ok(())
    }
}

/// sqrt(Σ‖g‖²) over all gradients, on the host.
fn global_norm<'a>(grads: impl Iterator<Item = &'a Tensor<1>>) -> Result<f64> {
    let mut total = 0.0f64;
    for g in grads {
        let s = HostTensor::from_tensor(g.clone().square().sum())?;
        total += s.data.first().copied().unwrap_or(0.0) as f64;
    }
    Ok(total.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_warms_up_then_decays_to_the_floor() {
        let cfg = OptimConfig { lr: 1e-3, lr_min: 1e-5, warmup_steps: 10, ..Default::default() };
        assert!((learning_rate(&cfg, 0, 110) - 1e-4).abs() < 1e-12);
        assert!((learning_rate(&cfg, 9, 110) - 1e-3).abs() < 1e-12);
        assert!((learning_rate(&cfg, 10, 110) - 1e-3).abs() < 1e-12);
        let mid = learning_rate(&cfg, 60, 110);
        assert!((mid - (1e-5 + 0.5 * (1e-3 - 1e-5))).abs() < 1e-9, "{mid}");
        assert!((learning_rate(&cfg, 110, 110) - 1e-5).abs() < 1e-12);
        let flat = OptimConfig { lr_min: 1e-3, ..cfg };
        assert!((learning_rate(&flat, 80, 110) - 1e-3).abs() < 1e-12);
    }
}
