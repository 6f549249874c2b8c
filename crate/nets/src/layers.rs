//! Primitive layers shared by the autoencoders and the SiT: PyTorch-layout linear layers,
//! LayerNorm, RMSNorm, GELU variants. Weights come from [`crate::load::Weights`] under the official
//! key names (`{prefix}.weight` [out, in], `{prefix}.bias`).

use burn::tensor::{activation, DType, FloatDType, Tensor};

use crate::error::Result;
use crate::load::{SpecList, Weights};

/// `y = x Wᵀ + b` over the last axis of a rank-3 input.
#[derive(Debug, Clone)]
pub struct Linear {
    /// Transposed weight [in, out] so the forward is a plain matmul, in the dtype it is stored in
    /// (f16 under [`crate::Precision::F16Weights`], widened to the input's at each use).
    wt: Tensor<2>,
    bias: Option<Tensor<1>>,
}

impl Linear {
    /// Declares the parameters of `nn.Linear(d_in, d_out, bias)` under `prefix`.
    pub fn spec(s: &mut SpecList, prefix: &str, d_in: usize, d_out: usize, bias: bool) {
        s.push(format!("{prefix}.weight"), vec![d_out, d_in]);
        if bias {
            s.push(format!("{prefix}.bias"), vec![d_out]);
        }
    }

    /// Takes the parameters declared by [`Linear::spec`].
    pub fn take(w: &mut Weights, prefix: &str, bias: bool) -> Result<Self> {
        let weight: Tensor<2> = w.take(&format!("{prefix}.weight"))?;
        let bias = if bias { Some(w.take(&format!("{prefix}.bias"))?) } else { None };
        Ok(Self { wt: weight.transpose(), bias })
    }

    /// Input width.
    pub fn d_in(&self) -> usize {
        self.wt.dims()[0]
    }

    /// The transposed weight in `dtype` (the stored tensor itself when it already is).
    fn weight_like(&self, dtype: DType) -> Tensor<2> {
        self.wt.clone().cast(FloatDType::from(dtype))
    }

    /// The output width.
    pub fn out_features(&self) -> usize {
        self.wt.dims()[1]
    }

    /// Applies the layer to [B, N, in].
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let [b, n, k] = x.dims();
        let out = self.wt.dims()[1];
        let wt = self.weight_like(x.dtype());
        let y = x.reshape([b * n, k]).matmul(wt);
        let y = match &self.bias {
            Some(bias) => y + bias.clone().unsqueeze_dim::<2>(0),
            None => y,
        };
        y.reshape([b, n, out])
    }

    /// Applies the layer to [B, in].
    pub fn forward2(&self, x: Tensor<2>) -> Tensor<2> {
        let wt = self.weight_like(x.dtype());
        let y = x.matmul(wt);
        match &self.bias {
            Some(bias) => y + bias.clone().unsqueeze_dim::<2>(0),
            None => y,
        }
    }
}

/// LayerNorm over the last axis, optionally with affine parameters.
#[derive(Debug, Clone)]
pub struct LayerNorm {
    affine: Option<(Tensor<1>, Tensor<1>)>,
    eps: f64,
}

impl LayerNorm {
    /// Declares `nn.LayerNorm(dim)` parameters under `prefix`.
    pub fn spec(s: &mut SpecList, prefix: &str, dim: usize) {
        s.push(format!("{prefix}.weight"), vec![dim]);
        s.push(format!("{prefix}.bias"), vec![dim]);
    }

    /// Takes an affine LayerNorm.
    pub fn take(w: &mut Weights, prefix: &str, eps: f64) -> Result<Self> {
        let g = w.take(&format!("{prefix}.weight"))?;
        let b = w.take(&format!("{prefix}.bias"))?;
        Ok(Self { affine: Some((g, b)), eps })
    }

    /// A LayerNorm without learnable parameters (`elementwise_affine=False`).
    pub fn plain(eps: f64) -> Self {
        Self { affine: None, eps }
    }

    /// Normalises [B, N, D] over D.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let mean = x.clone().mean_dim(2);
        let xc = x - mean;
        let var = xc.clone().square().mean_dim(2);
        let y = xc / var.add_scalar(self.eps).sqrt();
        match &self.affine {
            Some((g, b)) => {
                y * g.clone().unsqueeze_dims::<3>(&[0, 1]) + b.clone().unsqueeze_dims::<3>(&[0, 1])
            }
            None => y,
        }
    }
}

/// `nn.RMSNorm(dim)` with a learnable scale; eps defaults to f32 machine epsilon as in PyTorch.
#[derive(Debug, Clone)]
pub struct RmsNorm {
    weight: Tensor<1>,
    eps: f64,
}

/// PyTorch's RMSNorm eps when `eps=None`: `torch.finfo(float32).eps`.
pub const RMS_EPS_F32: f64 = f32::EPSILON as f64;

impl RmsNorm {
    /// Declares the scale of an RMSNorm under `prefix`.
    pub fn spec(s: &mut SpecList, prefix: &str, dim: usize) {
        s.push(format!("{prefix}.weight"), vec![dim]);
    }

    /// Takes the scale.
    pub fn take(w: &mut Weights, prefix: &str) -> Result<Self> {
        Ok(Self { weight: w.take(&format!("{prefix}.weight"))?, eps: RMS_EPS_F32 })
    }

    /// Normalises [B, H, N, D] over D.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let ms = x.clone().square().mean_dim(3);
        let y = x / ms.add_scalar(self.eps).sqrt();
        y * self.weight.clone().unsqueeze_dims::<4>(&[0, 1, 2])
    }
}

/// Exact (erf) GELU, as `F.gelu` default.
pub fn gelu<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    activation::gelu(x)
}

/// Tanh-approximated GELU, as `nn.GELU(approximate="tanh")` in timm's Mlp.
pub fn gelu_tanh<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    activation::gelu_approximate(x)
}

/// SiLU.
pub fn silu<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    activation::silu(x)
}

/// ReLU.
pub fn relu<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    activation::relu(x)
}
