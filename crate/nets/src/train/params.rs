//! Trainable parameters under the official key names: the leaves the optimiser updates, the
//! published initialisation, and the [`Weights`] the model constructors take, so training runs the
//! same model code as inference (official-architecture.md §1 and §3 for the init rules).

use std::collections::{BTreeMap, HashMap};

use burn::tensor::Tensor;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use squadgen_sampling::standard_normals;

use crate::error::Result;
use crate::host::{Ctx, HostTensor};
use crate::load::{ParamSpec, SpecList, Weights};

/// Named flat parameters (row-major values of the official shape).
pub struct Params {
    map: BTreeMap<String, Param>,
}

/// One parameter: its flat value and official shape.
#[derive(Clone)]
pub struct Param {
    /// Flat values; a gradient-tracking leaf when the context's device has autodiff.
    pub value: Tensor<1>,
    /// The official shape.
    pub shape: Vec<usize>,
}

impl Params {
    /// Freshly initialised parameters for `specs`, deterministic for `seed`.
    pub fn init(specs: &SpecList, seed: u64, ctx: &Ctx) -> Self {
        let mut rng = StdRng::seed_from_u64(seed);
        let map = specs
            .specs
            .iter()
            .map(|s| {
                let data = initial_values(s, &mut rng);
                (s.key.clone(), leaf(ctx, data, s.shape.clone()))
            })
            .collect();
        Self { map }
    }

    /// Parameters from host tensors (a checkpoint), as leaves on `ctx`.
    pub fn from_host(tensors: BTreeMap<String, HostTensor>, ctx: &Ctx) -> Self {
        let map = tensors.into_iter().map(|(k, h)| (k, leaf(ctx, h.data, h.shape))).collect();
        Self { map }
    }

    /// The parameters whose keys start with `prefix` (e.g. `cond_vae.`), the rest dropped.
    pub fn subset(&self, prefix: &str) -> Self {
        let map = self
            .map
            .iter()
            .filter(|(k, _)| k.starts_with(prefix))
            .map(|(k, p)| (k.clone(), p.clone()))
            .collect();
        Self { map }
    }

    /// Adds every parameter of `other` (keys must not clash).
    pub fn merge(&mut self, other: Params) {
        self.map.extend(other.map);
    }

    /// The weights a model is built from; with autodiff, gradients flow back to these leaves.
    pub fn weights(&self) -> Weights {
        Weights::from_flat(self.flat(|t| t))
    }

    /// The same weights without autodiff (a frozen network, evaluation, checkpoints).
    pub fn frozen(&self) -> Weights {
        Weights::from_flat(self.flat(|t| t.inner()))
    }

    fn flat(&self, f: impl Fn(Tensor<1>) -> Tensor<1>) -> HashMap<String, (Tensor<1>, Vec<usize>)> {
        self.map.iter().map(|(k, p)| (k.clone(), (f(p.value.clone()), p.shape.clone()))).collect()
    }

    /// Keys and parameters in key order.
    pub fn iter(&self) -> impl Iterator<Item = (&String, &Param)> {
        self.map.iter()
    }

    /// Replaces the value of `key` (the optimiser's update, made a leaf again on `ctx`'s device).
    pub fn set(&mut self, key: &str, value: Tensor<1>) {
        if let Some(p) = self.map.get_mut(key) {
            let fresh = value.inner();
            p.value = if p.value.is_autodiff() { fresh.autodiff().require_grad() } else { fresh };
        }
    }

    /// Total number of scalars.
    pub fn numel(&self) -> usize {
        self.map.values().map(|p| p.shape.iter().product::<usize>()).sum()
    }

    /// Every parameter read back to the host, under its official key and shape.
    pub fn to_host(&self) -> Result<BTreeMap<String, HostTensor>> {
        self.map
            .iter()
            .map(|(k, p)| {
                let mut h = HostTensor::from_tensor(p.value.clone().inner())?;
                h.shape = p.shape.clone();
                Ok((k.clone(), h))
            })
            .collect()
    }
}

fn leaf(ctx: &Ctx, data: Vec<f32>, shape: Vec<usize>) -> Param {
    let n = data.len();
    Param { value: track(ctx.tensor::<1>(data, vec![n])), shape }
}

/// A leaf that retains its gradient when its device has autodiff; unchanged otherwise.
fn track(t: Tensor<1>) -> Tensor<1> {
    if t.is_autodiff() {
        t.require_grad()
    } else {
        t
    }
}

/// The published initialisation by key: the point embedding's frequency matrix N(0, 1), the
/// SiT timestep MLP N(0, 0.02), the last layer of every output head and every adaLN modulation and
/// the SiT's final linear zero (so training starts from zero outputs and identity blocks), norm
/// scales 1, biases 0, other matrices Xavier-uniform.
fn initial_values(s: &ParamSpec, rng: &mut StdRng) -> Vec<f32> {
    let n = s.numel();
    let key = s.key.as_str();
    let is_matrix = s.shape.len() >= 2;
    let zero = key.contains("adaLN_modulation")
        || key.starts_with("final_layer.linear")
        || is_output_head_last_layer(key);
    if zero {
        return vec![0.0; n];
    }
    if !is_matrix {
        let norm_scale = key.ends_with(".weight") && key.contains("norm");
        return vec![if norm_scale { 1.0 } else { 0.0 }; n];
    }
    if key.ends_with("mlp_pos.weight") {
        return standard_normals(rng, n);
    }
    if key.starts_with("t_embedder.") {
        return standard_normals(rng, n).into_iter().map(|v| 0.02 * v).collect();
    }
    let (fan_out, fan_in) = (s.shape[0] as f32, s.shape[1] as f32);
    let bound = (6.0 / (fan_in + fan_out)).sqrt();
    (0..n).map(|_| rng.gen_range(-bound..bound)).collect()
}

/// `…to_outputs.{k}.4.{weight,bias}`: the head's last Linear, zero-initialised in models_ae.
fn is_output_head_last_layer(key: &str) -> bool {
    key.contains(".to_outputs.") && (key.ends_with(".4.weight") || key.ends_with(".4.bias"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::cpu_ctx;

    fn spec(key: &str, shape: &[usize]) -> ParamSpec {
        ParamSpec { key: key.into(), shape: shape.to_vec() }
    }

    #[test]
    fn init_follows_the_published_rules() {
        let mut rng = StdRng::seed_from_u64(1);
        let zeros = initial_values(&spec("cond_vae.to_outputs.udf.4.weight", &[1, 8]), &mut rng);
        assert!(zeros.iter().all(|v| *v == 0.0));
        let ln = initial_values(&spec("cond_vae.layers.0.0.norm.weight", &[8]), &mut rng);
        assert!(ln.iter().all(|v| *v == 1.0));
        let bias = initial_values(&spec("cond_vae.proj.bias", &[8]), &mut rng);
        assert!(bias.iter().all(|v| *v == 0.0));
        let w = initial_values(&spec("cond_vae.proj.weight", &[64, 32]), &mut rng);
        let bound = (6.0f32 / 96.0).sqrt();
        assert!(w.iter().all(|v| v.abs() <= bound) && w.iter().any(|v| v.abs() > 0.5 * bound));
        let ada = initial_values(&spec("blocks.0.adaLN_modulation.1.weight", &[48, 8]), &mut rng);
        assert!(ada.iter().all(|v| *v == 0.0));
    }

    #[test]
    fn round_trip_through_the_host_keeps_values_and_shapes() {
        let ctx = cpu_ctx();
        let mut specs = SpecList::default();
        specs.push("a.weight".into(), vec![3, 2]);
        specs.push("a.bias".into(), vec![3]);
        let p = Params::init(&specs, 7, &ctx);
        let host = p.to_host().unwrap();
        assert_eq!(host["a.weight"].shape, vec![3, 2]);
        let q = Params::from_host(host.clone(), &ctx);
        assert_eq!(q.to_host().unwrap(), host);
        assert_eq!(p.numel(), 9);
    }
}
