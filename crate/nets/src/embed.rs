//! Embeddings: the learned Fourier point embedding with per-feature projections (models_ae /
//! models_sit `PointEmbed`) and the SiT's sinusoidal timestep embedding + MLP.
//! Reference: official-architecture.md §2 (point embedding: raw xyz, then sines, then cosines;
//! features in sorted key order) and §3 (timestep embedding: raw t in [0, 1], cos before sin).

use std::f32::consts::TAU;

use burn::tensor::Tensor;

use crate::config::feature_dim;
use crate::error::{NetsError, Result};
use crate::host::Ctx;
use crate::layers::{silu, Linear};
use crate::load::{key, SpecList, Weights};

/// Learned Fourier features of xyz, optionally fused with per-point input features.
#[derive(Debug, Clone)]
pub struct PointEmbed {
    mlp_pos: Linear,
    mlp_pos_post: Linear,
    features: Vec<(String, Linear)>,
    mlp: Option<Linear>,
}

impl PointEmbed {
    /// Declares the parameters of `PointEmbed(dim, keys)` (keys sorted; empty prefix = bare keys).
    pub fn spec(s: &mut SpecList, prefix: &str, dim: usize, keys: &[String]) -> Result<()> {
        Linear::spec(s, &key(prefix, "mlp_pos"), 3, dim / 2, false);
        Linear::spec(s, &key(prefix, "mlp_pos_post"), dim / 2 * 2 + 3, dim, true);
        for k in keys {
            let kd = feature_dim(k)
                .ok_or_else(|| NetsError::Config(format!("unknown feature `{k}`")))?;
            Linear::spec(s, &key(prefix, &format!("mlp_{k}.0")), kd, dim, true);
        }
        if !keys.is_empty() {
            Linear::spec(s, &key(prefix, "mlp"), dim * (1 + keys.len()), dim, true);
        }
        Ok(())
    }

    /// Takes the parameters declared by [`PointEmbed::spec`].
    pub fn take(w: &mut Weights, prefix: &str, keys: &[String]) -> Result<Self> {
        let mlp_pos = Linear::take(w, &key(prefix, "mlp_pos"), false)?;
        let mlp_pos_post = Linear::take(w, &key(prefix, "mlp_pos_post"), true)?;
        let mut features = Vec::with_capacity(keys.len());
        for k in keys {
            features.push((k.clone(), Linear::take(w, &key(prefix, &format!("mlp_{k}.0")), true)?));
        }
        let mlp =
            if keys.is_empty() { None } else { Some(Linear::take(w, &key(prefix, "mlp"), true)?) };
        Ok(Self { mlp_pos, mlp_pos_post, features, mlp })
    }

    /// Feature names in concat order.
    pub fn feature_keys(&self) -> Vec<&str> {
        self.features.iter().map(|(k, _)| k.as_str()).collect()
    }

    /// Fourier embedding of xyz only (`PointEmbed.query`): [B, N, 3] → [B, N, D].
    pub fn query(&self, xyz: Tensor<3>) -> Tensor<3> {
        let freqs = self.mlp_pos.forward(xyz.clone()).mul_scalar(TAU);
        let f = Tensor::cat(vec![xyz, freqs.clone().sin(), freqs.cos()], 2);
        self.mlp_pos_post.forward(f)
    }

    /// Full embedding with features (one [B, N, dim_k] tensor per key, in [`Self::feature_keys`]
    /// order): [B, N, 3] → [B, N, D].
    pub fn forward(&self, xyz: Tensor<3>, feats: Vec<Tensor<3>>) -> Result<Tensor<3>> {
        if feats.len() != self.features.len() {
            return Err(NetsError::Shape {
                name: "point features".into(),
                got: vec![feats.len()],
                expected: format!(
                    "{} feature tensors ({:?})",
                    self.features.len(),
                    self.feature_keys()
                ),
            });
        }
        check_points("xyz", &xyz)?;
        let [b, n, _] = xyz.dims();
        let base = self.query(xyz);
        let Some(mlp) = &self.mlp else {
            return Ok(base);
        };
        let mut parts = vec![base];
        for ((k, lin), f) in self.features.iter().zip(feats) {
            let [fb, fn_, fd] = f.dims();
            if fd != lin.d_in() || fb != b || fn_ != n {
                return Err(NetsError::Shape {
                    name: k.clone(),
                    got: f.dims().to_vec(),
                    expected: format!("[{b}, {n}, {}]", lin.d_in()),
                });
            }
            parts.push(lin.forward(f));
        }
        Ok(mlp.forward(Tensor::cat(parts, 2)))
    }
}

/// Checks that a point tensor is [B, N, 3].
pub fn check_points(name: &str, xyz: &Tensor<3>) -> Result<()> {
    if xyz.dims()[2] != 3 {
        return Err(NetsError::Shape {
            name: name.into(),
            got: xyz.dims().to_vec(),
            expected: "[B, N, 3]".into(),
        });
    }
    Ok(())
}

/// Sinusoidal features of flow times t ([B]) → [B, dim]: `cat(cos(t·f), sin(t·f))` with
/// f_i = exp(−ln(10000)·i/half), t NOT scaled by 1000.
pub fn timestep_features(ctx: &Ctx, t: Tensor<1>, dim: usize) -> Tensor<2> {
    let half = dim / 2;
    let freqs: Vec<f32> =
        (0..half).map(|i| (-(10000f32.ln()) * i as f32 / half as f32).exp()).collect();
    let freqs: Tensor<2> = ctx.tensor(freqs, vec![1, half]);
    let args = t.unsqueeze_dim::<2>(1) * freqs;
    let mut parts = vec![args.clone().cos(), args.sin()];
    if dim % 2 == 1 {
        let b = parts[0].dims()[0];
        parts.push(ctx.tensor(vec![0.0; b], vec![b, 1]));
    }
    Tensor::cat(parts, 1)
}

/// SiT `TimestepEmbedder`: sinusoidal features → Linear → SiLU → Linear.
#[derive(Debug, Clone)]
pub struct TimestepEmbedder {
    fc1: Linear,
    fc2: Linear,
    freq_dim: usize,
}

impl TimestepEmbedder {
    /// Declares `t_embedder.mlp.{0,2}`.
    pub fn spec(s: &mut SpecList, prefix: &str, freq_dim: usize, hidden: usize) {
        Linear::spec(s, &format!("{prefix}.mlp.0"), freq_dim, hidden, true);
        Linear::spec(s, &format!("{prefix}.mlp.2"), hidden, hidden, true);
    }

    /// Takes the parameters.
    pub fn take(w: &mut Weights, prefix: &str, freq_dim: usize) -> Result<Self> {
        Ok(Self {
            fc1: Linear::take(w, &format!("{prefix}.mlp.0"), true)?,
            fc2: Linear::take(w, &format!("{prefix}.mlp.2"), true)?,
            freq_dim,
        })
    }

    /// [B] times → [B, hidden].
    pub fn forward(&self, ctx: &Ctx, t: Tensor<1>) -> Tensor<2> {
        let f = timestep_features(ctx, t, self.freq_dim);
        self.fc2.forward2(silu(self.fc1.forward2(f)))
    }
}
