//! Multi-head attention: the autoencoders' `Attention` (separate q and kv projections, no bias,
//! explicit scale dim_head^-1/2; one head of width D for cross-attention, 8×64 for self-attention)
//! and the SiT's fused-qkv attention with RMSNorm on q and k. Reference: official-architecture.md
//! §1 (models_ae.Attention) and §3 (SiT attention, timm layout (B, N, 3, heads, d)).

use burn::tensor::{activation::softmax, Tensor};

use crate::error::Result;
use crate::layers::{Linear, RmsNorm};
use crate::load::{SpecList, Weights};

/// softmax(q kᵀ · scale) v over heads: q [B, N, h·d], k/v [B, M, h·d] → [B, N, h·d].
pub fn scaled_dot_product(
    q: Tensor<3>,
    k: Tensor<3>,
    v: Tensor<3>,
    heads: usize,
    scale: f64,
) -> Tensor<3> {
    let [b, n, inner] = q.dims();
    let m = k.dims()[1];
    let d = inner / heads;
    let split = |t: Tensor<3>, len: usize| t.reshape([b, len, heads, d]).swap_dims(1, 2);
    split4(split(q, n), split(k, m), split(v, m), scale).swap_dims(1, 2).reshape([b, n, inner])
}

/// Attention on head-split tensors [B, h, N, d].
fn split4(q: Tensor<4>, k: Tensor<4>, v: Tensor<4>, scale: f64) -> Tensor<4> {
    let scores = q.matmul(k.swap_dims(2, 3)).mul_scalar(scale);
    softmax(scores, 3).matmul(v)
}

/// models_ae `Attention(query_dim, context_dim, heads, dim_head)`.
#[derive(Debug, Clone)]
pub struct Attention {
    to_q: Linear,
    to_kv: Linear,
    to_out: Linear,
    heads: usize,
    scale: f64,
}

impl Attention {
    /// Declares `{prefix}.to_q`, `.to_kv`, `.to_out`.
    pub fn spec(
        s: &mut SpecList,
        prefix: &str,
        dim: usize,
        context_dim: usize,
        heads: usize,
        dim_head: usize,
    ) {
        let inner = heads * dim_head;
        Linear::spec(s, &format!("{prefix}.to_q"), dim, inner, false);
        Linear::spec(s, &format!("{prefix}.to_kv"), context_dim, 2 * inner, false);
        Linear::spec(s, &format!("{prefix}.to_out"), inner, dim, true);
    }

    /// Takes the parameters.
    pub fn take(w: &mut Weights, prefix: &str, heads: usize, dim_head: usize) -> Result<Self> {
        Ok(Self {
            to_q: Linear::take(w, &format!("{prefix}.to_q"), false)?,
            to_kv: Linear::take(w, &format!("{prefix}.to_kv"), false)?,
            to_out: Linear::take(w, &format!("{prefix}.to_out"), true)?,
            heads,
            scale: (dim_head as f64).powf(-0.5),
        })
    }

    /// x [B, N, D] attends to context [B, M, Dc].
    pub fn forward(&self, x: Tensor<3>, context: Tensor<3>) -> Tensor<3> {
        let q = self.to_q.forward(x);
        let kv = self.to_kv.forward(context);
        let inner = kv.dims()[2] / 2;
        // First half is k, second v (`chunk(2, dim=-1)`).
        let (k, v) = (kv.clone().narrow(2, 0, inner), kv.narrow(2, inner, inner));
        self.to_out.forward(scaled_dot_product(q, k, v, self.heads, self.scale))
    }
}

/// SiT/timm attention: fused qkv with bias, optional RMSNorm on q and k, default scale.
#[derive(Debug, Clone)]
pub struct SitAttention {
    qkv: Linear,
    q_norm: Option<RmsNorm>,
    k_norm: Option<RmsNorm>,
    proj: Linear,
    heads: usize,
    head_dim: usize,
}

impl SitAttention {
    /// Declares `{prefix}.qkv`, `.q_norm`, `.k_norm`, `.proj`.
    pub fn spec(s: &mut SpecList, prefix: &str, heads: usize, head_dim: usize, qk_norm: bool) {
        let h = heads * head_dim;
        Linear::spec(s, &format!("{prefix}.qkv"), h, 3 * h, true);
        if qk_norm {
            RmsNorm::spec(s, &format!("{prefix}.q_norm"), head_dim);
            RmsNorm::spec(s, &format!("{prefix}.k_norm"), head_dim);
        }
        Linear::spec(s, &format!("{prefix}.proj"), h, h, true);
    }

    /// Takes the parameters.
    pub fn take(
        w: &mut Weights,
        prefix: &str,
        heads: usize,
        head_dim: usize,
        qk_norm: bool,
    ) -> Result<Self> {
        let qkv = Linear::take(w, &format!("{prefix}.qkv"), true)?;
        let (q_norm, k_norm) = if qk_norm {
            (
                Some(RmsNorm::take(w, &format!("{prefix}.q_norm"))?),
                Some(RmsNorm::take(w, &format!("{prefix}.k_norm"))?),
            )
        } else {
            (None, None)
        };
        let proj = Linear::take(w, &format!("{prefix}.proj"), true)?;
        Ok(Self { qkv, q_norm, k_norm, proj, heads, head_dim })
    }

    /// Self-attention over [B, N, H].
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let [b, n, h] = x.dims();
        // (B, N, 3, heads, d) → three [B, heads, N, d]
        let qkv = self.qkv.forward(x).reshape([b, n, 3, self.heads * self.head_dim]);
        let part = |i: usize| {
            qkv.clone().narrow(2, i, 1).reshape([b, n, self.heads, self.head_dim]).swap_dims(1, 2)
        };
        let (mut q, mut k, v) = (part(0), part(1), part(2));
        if let Some(nq) = &self.q_norm {
            q = nq.forward(q);
        }
        if let Some(nk) = &self.k_norm {
            k = nk.forward(k);
        }
        let o = split4(q, k, v, (self.head_dim as f64).powf(-0.5));
        self.proj.forward(o.swap_dims(1, 2).reshape([b, n, h]))
    }
}
