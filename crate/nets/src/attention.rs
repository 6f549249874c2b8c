//! Multi-head attention: the autoencoders' `Attention` (separate q and kv projections, no bias,
//! explicit scale dim_head^-1/2; one head of width D for cross-attention, 8×64 for self-attention)
//! and the SiT's fused-qkv attention with RMSNorm on q and k. Reference: official-architecture.md
//! §1 (models_ae.Attention) and §3 (SiT attention, timm layout (B, N, 3, heads, d)).
//!
//! # The kernel
//!
//! Both layers compute `softmax(q kᵀ · scale) v` through [`attend`]. The plain form
//! ([`plain`]) materialises the whole [B, h, N, M] score tensor: 4 GiB per SiT block at 8192
//! tokens, more than a WebGPU buffer may hold. [`blockwise`] never holds more than one
//! [B, h, Bq, Bk] score block: the FlashAttention scheme (Dao et al. 2022, "FlashAttention: Fast
//! and Memory-Efficient Exact Attention with IO-Awareness") built on the online softmax
//! (Milakov & Gimelshein 2018, "Online normalizer calculation for softmax"), written in plain burn
//! tensor ops so that the same code runs on ndarray, on wgpu and in the browser.
//!
//! For each block of Bq queries (q pre-multiplied by the scale), the key/value blocks
//! j = 1, 2, … are visited in order, keeping per query row
//!
//! * `m`   = max over the keys seen so far of the score s = q·k,
//! * `l`   = Σ exp(s − m) over those keys,
//! * `acc` = Σ exp(s − m) · v over those keys,
//!
//! so that after the last block `acc / l` is exactly the softmax-weighted sum. A new block with
//! block maximum m_b moves the reference to m' = max(m, m_b) and rescales the old sums by
//! α = exp(m − m'): l ← α·l + Σ exp(s − m'), acc ← α·acc + exp(s − m')·v. The first block
//! initialises the state from its own maximum, so no −∞ ever enters an exponent. Every exponent
//! is ≤ 0, as in the plain softmax. Ragged last blocks (N or M not a multiple of the block) are
//! just shorter blocks. Peak memory is the inputs, the output and one block's scores, so it grows
//! linearly in N and M for fixed block sizes; [`choose`] picks the plain kernel when the whole
//! score tensor fits in one block's budget anyway.

use std::cell::Cell;

use burn::tensor::{activation::softmax, Tensor};

use crate::error::Result;
use crate::layers::{Linear, RmsNorm};
use crate::load::{SpecList, Weights};

/// Score elements (B·h·Bq·Bk) of one block: 2^24, 64 MiB in f32, half of WebGPU's default
/// 128 MiB storage-buffer binding limit (lavapipe refuses 256 MiB buffers; on ndarray the speed
/// is flat from 128×1024 to 1024×2048 blocks: crate/nets/BENCHMARKS.md).
pub const SCORE_BLOCK: usize = 1 << 24;
/// Keys per block when the context is longer than this.
pub const KEY_BLOCK: usize = 2048;

/// Block sizes of the blockwise kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Blocks {
    /// Queries per block (the last block may be shorter).
    pub queries: usize,
    /// Keys per block (the last block may be shorter).
    pub keys: usize,
}

/// How an attention is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// The whole score tensor at once (small sizes; the test oracle).
    Plain,
    /// Online softmax over key blocks, one query block at a time.
    Blockwise(Blocks),
}

thread_local! {
    static FORCED: Cell<Option<Kernel>> = const { Cell::new(None) };
}

/// Runs `f` with every attention computed on this thread using `kernel` instead of [`choose`]'s
/// pick (parity runs of the blockwise path at fixture sizes, before/after benchmarks).
pub fn with_kernel<R>(kernel: Kernel, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<Kernel>);
    impl Drop for Restore {
        fn drop(&mut self) {
            FORCED.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(FORCED.with(|c| c.replace(Some(kernel))));
    f()
}

/// The kernel for a batch of `b`×`heads` attentions of `n` queries onto `m` keys: the one forced
/// by [`with_kernel`], else plain when all B·h·N·M scores fit in [`SCORE_BLOCK`], else blockwise
/// with at most [`KEY_BLOCK`] keys and [`SCORE_BLOCK`] scores per block.
pub fn choose(b: usize, heads: usize, n: usize, m: usize) -> Kernel {
    if let Some(k) = FORCED.with(Cell::get) {
        return k;
    }
    let rows = (b * heads).max(1);
    if rows.saturating_mul(n).saturating_mul(m) <= SCORE_BLOCK {
        return Kernel::Plain;
    }
    let keys = m.clamp(1, KEY_BLOCK);
    let queries = (SCORE_BLOCK / (rows * keys)).clamp(1, n.max(1));
    Kernel::Blockwise(Blocks { queries, keys })
}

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
    attend(split(q, n), split(k, m), split(v, m), scale).swap_dims(1, 2).reshape([b, n, inner])
}

/// Attention on head-split tensors q [B, h, N, d], k/v [B, h, M, d] with the kernel [`choose`]
/// picks.
pub fn attend(q: Tensor<4>, k: Tensor<4>, v: Tensor<4>, scale: f64) -> Tensor<4> {
    let [b, h, n, _] = q.dims();
    match choose(b, h, n, k.dims()[2]) {
        Kernel::Plain => plain(q, k, v, scale),
        Kernel::Blockwise(blocks) => blockwise(q, k, v, scale, blocks),
    }
}

/// The plain kernel: the full [B, h, N, M] score tensor, then softmax and the value product.
pub fn plain(q: Tensor<4>, k: Tensor<4>, v: Tensor<4>, scale: f64) -> Tensor<4> {
    let scores = q.matmul(k.swap_dims(2, 3)).mul_scalar(scale);
    softmax(scores, 3).matmul(v)
}

/// The blockwise kernel (module docs): query blocks of `blocks.queries` rows, each reduced over
/// key blocks of `blocks.keys` with the online softmax; the same result as [`plain`] up to
/// rounding.
pub fn blockwise(
    q: Tensor<4>,
    k: Tensor<4>,
    v: Tensor<4>,
    scale: f64,
    blocks: Blocks,
) -> Tensor<4> {
    let n = q.dims()[2];
    if n == 0 || k.dims()[2] == 0 {
        return plain(q, k, v, scale); // nothing to block (and no key to start the state from)
    }
    let bq = blocks.queries.max(1);
    let q = q.mul_scalar(scale);
    let outs: Vec<Tensor<4>> = (0..n)
        .step_by(bq)
        .map(|start| {
            query_block(q.clone().narrow(2, start, bq.min(n - start)), &k, &v, blocks.keys)
        })
        .collect();
    if outs.len() == 1 {
        outs.into_iter().next().expect("one block")
    } else {
        Tensor::cat(outs, 2)
    }
}

/// One query block q [B, h, Bq, d] (already scaled) against every key block: the running state
/// (m, l, acc) of the module docs, then acc / l.
fn query_block(q: Tensor<4>, k: &Tensor<4>, v: &Tensor<4>, key_block: usize) -> Tensor<4> {
    let m_len = k.dims()[2];
    let bk = key_block.max(1);
    let mut state: Option<(Tensor<4>, Tensor<4>, Tensor<4>)> = None;
    for start in (0..m_len).step_by(bk) {
        let len = bk.min(m_len - start);
        let kb = k.clone().narrow(2, start, len);
        let vb = v.clone().narrow(2, start, len);
        let s = q.clone().matmul(kb.swap_dims(2, 3));
        let block_max = s.clone().max_dim(3);
        state = Some(match state {
            None => {
                let p = (s - block_max.clone()).exp();
                (block_max, p.clone().sum_dim(3), p.matmul(vb))
            }
            Some((m, l, acc)) => {
                let m_new = m.clone().max_pair(block_max);
                let alpha = (m - m_new.clone()).exp();
                let p = (s - m_new.clone()).exp();
                (m_new, l * alpha.clone() + p.clone().sum_dim(3), acc * alpha + p.matmul(vb))
            }
        });
    }
    let (_, l, acc) = state.expect("blockwise: at least one key");
    acc / l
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
        let o = attend(q, k, v, (self.head_dim as f64).powf(-0.5));
        self.proj.forward(o.swap_dims(1, 2).reshape([b, n, h]))
    }
}
