//! SQ-Diffuse: the SiT velocity network as published (models_sit.SiT). Timestep embedder (raw flow
//! time, cos-first sinusoids), input projection, per-block geometry injection (linear of the
//! Geom-AE code + a per-block point embedding of xyz and normal, added before every block; the
//! only conditioning path), adaLN-Zero blocks (q/k RMSNorm attention, tanh-GELU MLP), final layer,
//! and the latent (de)normalisation with target_mu/target_std.
//! Reference: official-architecture.md §3; paper §SQ-Diffuse.

use burn::tensor::Tensor;

use crate::attention::{SitAttention, SCORE_BLOCK};
use crate::config::SitConfig;
use crate::embed::{PointEmbed, TimestepEmbedder};
use crate::error::{NetsError, Result};
use crate::host::Ctx;
use crate::layers::{gelu_tanh, silu, LayerNorm, Linear};
use crate::load::{SpecList, Weights};

/// LayerNorm eps of the SiT (no affine parameters).
const LN_EPS: f64 = 1e-6;

/// `x·(1 + scale) + shift` with per-sample [B, H] modulation.
fn modulate(x: Tensor<3>, shift: &Tensor<3>, scale: &Tensor<3>) -> Tensor<3> {
    x * scale.clone().add_scalar(1.0) + shift.clone()
}

/// Splits [B, k·H] into k tensors [B, 1, H].
fn chunks(m: Tensor<2>, k: usize) -> Vec<Tensor<3>> {
    m.chunk(k, 1).into_iter().map(|t| t.unsqueeze_dim::<3>(1)).collect()
}

/// One adaLN-Zero SiT block.
#[derive(Debug, Clone)]
pub struct SitBlock {
    attn: SitAttention,
    fc1: Linear,
    fc2: Linear,
    ada: Linear,
}

impl SitBlock {
    fn spec(s: &mut SpecList, p: &str, cfg: &SitConfig) {
        let h = cfg.hidden();
        SitAttention::spec(s, &format!("{p}.attn"), cfg.heads, cfg.head_dim, cfg.qk_norm);
        Linear::spec(s, &format!("{p}.mlp.fc1"), h, h * cfg.mlp_ratio, true);
        Linear::spec(s, &format!("{p}.mlp.fc2"), h * cfg.mlp_ratio, h, true);
        Linear::spec(s, &format!("{p}.adaLN_modulation.1"), h, 6 * h, true);
    }

    fn take(w: &mut Weights, p: &str, cfg: &SitConfig) -> Result<Self> {
        Ok(Self {
            attn: SitAttention::take(
                w,
                &format!("{p}.attn"),
                cfg.heads,
                cfg.head_dim,
                cfg.qk_norm,
            )?,
            fc1: Linear::take(w, &format!("{p}.mlp.fc1"), true)?,
            fc2: Linear::take(w, &format!("{p}.mlp.fc2"), true)?,
            ada: Linear::take(w, &format!("{p}.adaLN_modulation.1"), true)?,
        })
    }

    /// x [B, N, H], silu(c) [B, H].
    fn forward(&self, x: Tensor<3>, c_act: Tensor<2>) -> Tensor<3> {
        let m = chunks(self.ada.forward2(c_act), 6);
        let (shift_msa, scale_msa, gate_msa, shift_mlp, scale_mlp, gate_mlp) =
            (&m[0], &m[1], &m[2], &m[3], &m[4], &m[5]);
        let ln = LayerNorm::plain(LN_EPS);
        let h = self.attn.forward(modulate(ln.forward(x.clone()), shift_msa, scale_msa));
        let x = x + gate_msa.clone() * h;
        let h = self.mlp(modulate(ln.forward(x.clone()), shift_mlp, scale_mlp));
        x + gate_mlp.clone() * h
    }

    /// The MLP, [`MLP_BLOCK`] hidden activations at a time: it acts on each token alone, and at
    /// 8192 tokens its [N, 4·H] activations (144 MiB at the released width) would exceed the
    /// 128 MiB storage-buffer binding that WebGPU grants by default and lavapipe enforces.
    fn mlp(&self, x: Tensor<3>) -> Tensor<3> {
        let b = x.dims()[0];
        let tokens = MLP_BLOCK / (b * self.fc1.out_features()).max(1);
        self.mlp_in_blocks(x, tokens.max(1))
    }

    /// The MLP over blocks of `tokens` tokens (the last may be shorter).
    fn mlp_in_blocks(&self, x: Tensor<3>, tokens: usize) -> Tensor<3> {
        let run = |x: Tensor<3>| self.fc2.forward(gelu_tanh(self.fc1.forward(x)));
        let n = x.dims()[1];
        if tokens >= n {
            return run(x);
        }
        let parts: Vec<Tensor<3>> = (0..n)
            .step_by(tokens)
            .map(|start| run(x.clone().narrow(1, start, tokens.min(n - start))))
            .collect();
        Tensor::cat(parts, 1)
    }
}

/// Hidden activation elements (B·tokens·mlp hidden) of one MLP block: the attention's score budget,
/// 64 MiB in f32, half of WebGPU's default binding limit.
const MLP_BLOCK: usize = SCORE_BLOCK;

/// Geometry conditioning of one shape: the Geom-AE code and the latent positions with normals.
#[derive(Debug, Clone)]
pub struct SitCondition {
    /// Geom-AE normed last features [B, N, cond_dim].
    pub code: Tensor<3>,
    /// Latent positions [B, N, 3].
    pub xyz: Tensor<3>,
    /// Their normals [B, N, 3].
    pub normal: Tensor<3>,
}

impl SitCondition {
    /// Seeded Gaussian inputs of one velocity evaluation at `n` tokens for the network `c`
    /// (condition, state x [1, n, in_channels], time t = 0.3): what benchmarks of random-weight
    /// networks evaluate.
    pub fn random_velocity_inputs(
        ctx: &Ctx,
        c: &SitConfig,
        n: usize,
    ) -> Result<(Self, Tensor<3>, Tensor<1>)> {
        let up = |shape: &[usize], seed: u64| {
            ctx.upload::<3>("random input", &crate::noise::gaussian(shape, seed))
        };
        let cond = Self {
            code: up(&[1, n, c.cond_dim], 1)?,
            xyz: up(&[1, n, 3], 2)?,
            normal: up(&[1, n, 3], 3)?,
        };
        Ok((cond, up(&[1, n, c.in_channels], 4)?, ctx.tensor::<1>(vec![0.3], vec![1])))
    }
}

/// Per-block injections computed once per shape (they do not depend on x or t).
#[derive(Debug, Clone)]
pub struct PreparedCondition {
    /// One [B, N, H] tensor per block (None when the config injects nothing).
    pub per_block: Vec<Option<Tensor<3>>>,
}

/// The SiT.
pub struct Sit {
    /// Its configuration.
    pub cfg: SitConfig,
    ctx: Ctx,
    t_embedder: TimestepEmbedder,
    input_proj: Linear,
    blocks: Vec<SitBlock>,
    pe_code: Vec<Linear>,
    pe_pts: Vec<PointEmbed>,
    final_ada: Linear,
    final_linear: Linear,
}

impl Sit {
    /// Declares every parameter (bare official keys).
    pub fn spec(cfg: &SitConfig) -> Result<SpecList> {
        let mut s = SpecList::default();
        let h = cfg.hidden();
        TimestepEmbedder::spec(&mut s, "t_embedder", cfg.freq_dim, h);
        Linear::spec(&mut s, "input_proj", cfg.in_channels, h, true);
        for i in 0..cfg.depth {
            SitBlock::spec(&mut s, &format!("blocks.{i}"), cfg);
        }
        Linear::spec(&mut s, "final_layer.linear", h, cfg.in_channels, true);
        Linear::spec(&mut s, "final_layer.adaLN_modulation.1", h, 2 * h, true);
        if cfg.pecode {
            for i in 0..cfg.depth {
                Linear::spec(&mut s, &format!("pe_embed_list.{i}"), cfg.cond_dim, h, false);
            }
        }
        if cfg.pecode_pe {
            for i in 0..cfg.depth {
                PointEmbed::spec(
                    &mut s,
                    &format!("pe_embed_list2.{i}"),
                    h,
                    &["normal".to_string()],
                )?;
            }
        }
        Ok(s)
    }

    /// Builds the SiT from loaded weights; errors if any weight is left over.
    pub fn from_weights(mut w: Weights, cfg: &SitConfig, ctx: &Ctx) -> Result<Self> {
        let t_embedder = TimestepEmbedder::take(&mut w, "t_embedder", cfg.freq_dim)?;
        let input_proj = Linear::take(&mut w, "input_proj", true)?;
        let blocks = (0..cfg.depth)
            .map(|i| SitBlock::take(&mut w, &format!("blocks.{i}"), cfg))
            .collect::<Result<Vec<_>>>()?;
        let final_linear = Linear::take(&mut w, "final_layer.linear", true)?;
        let final_ada = Linear::take(&mut w, "final_layer.adaLN_modulation.1", true)?;
        let pe_code = if cfg.pecode {
            (0..cfg.depth)
                .map(|i| Linear::take(&mut w, &format!("pe_embed_list.{i}"), false))
                .collect::<Result<_>>()?
        } else {
            Vec::new()
        };
        let pe_pts = if cfg.pecode_pe {
            (0..cfg.depth)
                .map(|i| {
                    PointEmbed::take(
                        &mut w,
                        &format!("pe_embed_list2.{i}"),
                        &["normal".to_string()],
                    )
                })
                .collect::<Result<_>>()?
        } else {
            Vec::new()
        };
        w.finish()?;
        Ok(Self {
            cfg: cfg.clone(),
            ctx: ctx.clone(),
            t_embedder,
            input_proj,
            blocks,
            pe_code,
            pe_pts,
            final_ada,
            final_linear,
        })
    }

    /// The timestep embedding c = t_embedder(t): [B] → [B, H].
    pub fn time_embedding(&self, t: Tensor<1>) -> Tensor<2> {
        self.t_embedder.forward(&self.ctx, t)
    }

    /// Injection added before block `i`: pe_embed_list[i](code) + pe_embed_list2[i](xyz, {normal}).
    pub fn injection(&self, i: usize, cond: &SitCondition) -> Result<Option<Tensor<3>>> {
        let a = self.pe_code.get(i).map(|l| l.forward(cond.code.clone()));
        let b = match self.pe_pts.get(i) {
            Some(pe) => Some(pe.forward(cond.xyz.clone(), vec![cond.normal.clone()])?),
            None => None,
        };
        Ok(match (a, b) {
            (Some(a), Some(b)) => Some(a + b),
            (a, b) => a.or(b),
        })
    }

    /// Precomputes every block's injection for one shape.
    pub fn prepare(&self, cond: &SitCondition) -> Result<PreparedCondition> {
        let [_, n, cd] = cond.code.dims();
        if cd != self.cfg.cond_dim || cond.xyz.dims()[1] != n || cond.normal.dims()[1] != n {
            return Err(NetsError::Shape {
                name: "SiT condition".into(),
                got: cond.code.dims().to_vec(),
                expected: format!(
                    "[B, N, {}] code with N latent positions and normals",
                    self.cfg.cond_dim
                ),
            });
        }
        let per_block =
            (0..self.cfg.depth).map(|i| self.injection(i, cond)).collect::<Result<_>>()?;
        Ok(PreparedCondition { per_block })
    }

    /// Velocity v(x, t): x [B, N, C] (normalised latents), t [B] in [0, 1] (0 = noise); the
    /// shapes are checked against the config and the prepared condition.
    pub fn forward(
        &self,
        x: Tensor<3>,
        t: Tensor<1>,
        cond: &PreparedCondition,
    ) -> Result<Tensor<3>> {
        let [b, n, c] = x.dims();
        let cond_shape = cond.per_block.iter().flatten().next().map(|t| t.dims());
        let cond_ok = cond_shape.is_none_or(|[cb, cn, _]| (cb == b || cb == 1) && cn == n);
        if c != self.cfg.in_channels
            || t.dims()[0] != b
            || !cond_ok
            || cond.per_block.len() != self.blocks.len()
        {
            return Err(NetsError::Shape {
                name: "SiT input".into(),
                got: vec![b, n, c, t.dims()[0]],
                expected: format!(
                    "x [B, N, {}] with B times and a condition prepared for N tokens",
                    self.cfg.in_channels
                ),
            });
        }
        Ok(self.forward_unchecked(x, t, cond))
    }

    fn forward_unchecked(&self, x: Tensor<3>, t: Tensor<1>, cond: &PreparedCondition) -> Tensor<3> {
        let c = self.time_embedding(t);
        let c_act = silu(c);
        let mut x = self.input_proj.forward(x);
        for (block, inj) in self.blocks.iter().zip(&cond.per_block) {
            if let Some(inj) = inj {
                x = x + inj.clone();
            }
            x = block.forward(x, c_act.clone());
        }
        let m = chunks(self.final_ada.forward2(c_act), 2);
        let x = modulate(LayerNorm::plain(LN_EPS).forward(x), &m[0], &m[1]);
        self.final_linear.forward(x)
    }

    /// `x·std + mu` per channel (sampler output → SQ-VAE latent).
    pub fn denormalize(&self, x: Tensor<3>) -> Tensor<3> {
        let (mu, std) = self.stats();
        x * std + mu
    }

    /// `(z − mu)/std` per channel (training targets).
    pub fn normalize(&self, z: Tensor<3>) -> Tensor<3> {
        let (mu, std) = self.stats();
        (z - mu) / std
    }

    fn stats(&self) -> (Tensor<3>, Tensor<3>) {
        let c = self.cfg.in_channels;
        (
            self.ctx.tensor(self.cfg.target_mu.clone(), vec![1, 1, c]),
            self.ctx.tensor(self.cfg.target_std.clone(), vec![1, 1, c]),
        )
    }

    /// The context tensors are created in.
    pub fn ctx(&self) -> &Ctx {
        &self.ctx
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::host::HostTensor;
    use crate::test_util::{cpu_ctx, max_abs_diff, permute_rows, rand_host};

    fn tiny() -> SitConfig {
        SitConfig {
            depth: 2,
            heads: 2,
            head_dim: 8,
            in_channels: 4,
            cond_dim: 6,
            freq_dim: 32,
            mlp_ratio: 4,
            qk_norm: true,
            pecode: true,
            pecode_pe: true,
            target_mu: vec![0.5, -1.0, 0.0, 2.0],
            target_std: vec![2.0, 1.0, 0.5, 3.0],
        }
    }

    #[test]
    fn velocity_shape_and_token_equivariance() {
        let ctx = cpu_ctx();
        let cfg = tiny();
        let s = Sit::spec(&cfg).unwrap();
        let sit = Sit::from_weights(Weights::random(&s, 3, &ctx), &cfg, &ctx).unwrap();
        let n = 10;
        let hx = rand_host(&[1, n, 4], 1);
        let hc = rand_host(&[1, n, 6], 2);
        let hp = rand_host(&[1, n, 3], 3);
        let hn = rand_host(&[1, n, 3], 4);
        let run = |x: &HostTensor, c: &HostTensor, p: &HostTensor, nn: &HostTensor| {
            let cond = SitCondition {
                code: ctx.upload("c", c).unwrap(),
                xyz: ctx.upload("p", p).unwrap(),
                normal: ctx.upload("n", nn).unwrap(),
            };
            let prep = sit.prepare(&cond).unwrap();
            let t = ctx.tensor::<1>(vec![0.3], vec![1]);
            HostTensor::from_tensor(sit.forward(ctx.upload("x", x).unwrap(), t, &prep).unwrap())
                .unwrap()
        };
        let v = run(&hx, &hc, &hp, &hn);
        assert_eq!(v.shape, vec![1, n, 4]);
        let perm: Vec<usize> = vec![9, 2, 5, 0, 1, 8, 3, 7, 6, 4];
        let vp = run(
            &permute_rows(&hx, &perm),
            &permute_rows(&hc, &perm),
            &permute_rows(&hp, &perm),
            &permute_rows(&hn, &perm),
        );
        assert!(max_abs_diff(&permute_rows(&v, &perm), &vp) < 1e-5);
        assert!(v.data.iter().any(|x| x.abs() > 1e-4));
    }

    #[test]
    fn the_mlp_in_blocks_of_tokens_is_the_whole_mlp() {
        let ctx = cpu_ctx();
        let cfg = tiny();
        let sit =
            Sit::from_weights(Weights::random(&Sit::spec(&cfg).unwrap(), 5, &ctx), &cfg, &ctx)
                .unwrap();
        let block = &sit.blocks[0];
        let x = rand_host(&[2, 11, cfg.hidden()], 6);
        let whole =
            HostTensor::from_tensor(block.mlp_in_blocks(ctx.upload::<3>("x", &x).unwrap(), 11))
                .unwrap();
        assert_eq!(whole.shape, vec![2, 11, cfg.hidden()]);
        // One token, ragged last blocks (11 = 3·3 + 2 = 2·4 + 3), and one block short of all.
        for tokens in [1, 3, 4, 10] {
            let blocks = HostTensor::from_tensor(
                block.mlp_in_blocks(ctx.upload::<3>("x", &x).unwrap(), tokens),
            )
            .unwrap();
            assert!(max_abs_diff(&whole, &blocks) < 1e-6, "{tokens} tokens per block");
        }
        // At the released width the 8192-token MLP runs in blocks under the budget.
        let tokens = MLP_BLOCK / (4 * 1152);
        assert!(tokens < 8192 && tokens * 4 * 1152 * 4 <= 64 << 20, "{tokens}");
    }

    #[test]
    fn normalisation_roundtrip() {
        let ctx = cpu_ctx();
        let cfg = tiny();
        let sit =
            Sit::from_weights(Weights::random(&Sit::spec(&cfg).unwrap(), 3, &ctx), &cfg, &ctx)
                .unwrap();
        let z = rand_host(&[1, 3, 4], 9);
        let zt = ctx.upload::<3>("z", &z).unwrap();
        let back = HostTensor::from_tensor(sit.denormalize(sit.normalize(zt.clone()))).unwrap();
        assert!(max_abs_diff(&back, &z) < 1e-5);
        let d = HostTensor::from_tensor(sit.denormalize(ctx.tensor(vec![0.0; 12], vec![1, 3, 4])))
            .unwrap();
        assert_eq!(&d.data[..4], &[0.5, -1.0, 0.0, 2.0]);
    }
}
