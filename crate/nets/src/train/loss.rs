//! The published training losses (paper §6.1–6.3; official-architecture.md §1, §3, §4):
//! Geom-AE: L1 on the truncated UDF at surface, near-surface and bounding-box queries with weights
//! 1, 1, 0.1; SQ-VAE: L1 on every decoded field (weight 1 each) plus KL with weight 0.001, its
//! latent queries conditioned on the frozen Geom-AE's code; SiT: velocity matching on the linear
//! path x_t = t·x1 + (1 − t)·x0 (t = 0 noise, t = 1 data), target x1 − x0, mean squared error.

use std::collections::BTreeMap;

use burn::tensor::Tensor;

use crate::error::{NetsError, Result};
use crate::kl_ae::{KlAutoEncoder, PointSet};
use crate::sit::{Sit, SitCondition};

/// The published truncation of the Geom-AE's UDF target: distances above it read as 1 (the
/// official extraction multiplies the decoded value by this to get distances back).
pub const UDF_TRUNCATION: f32 = 0.08;

/// The published weights of the Geom-AE's three query sets.
pub const UDF_WEIGHTS: [f64; 3] = [1.0, 1.0, 0.1];

/// The published KL weight of the SQ-VAE.
pub const SQ_VAE_KL_WEIGHT: f64 = 0.001;

/// A scalar loss and its named parts (each already weighted as it enters the total).
pub struct Loss {
    /// The loss to back-propagate, shape [1].
    pub total: Tensor<1>,
    /// Named parts, shape [1] each.
    pub parts: Vec<(String, Tensor<1>)>,
}

/// The latent and context point sets of a batch ([B, n, ·] and [B, 4n, ·]).
pub struct SurfaceSets {
    /// The latent positions (farthest-point subset of n) with their features.
    pub latent: PointSet,
    /// The key/value set (farthest-point subset of 4n) with their features.
    pub context: PointSet,
}

/// Geom-AE query points and truncated-UDF targets, concatenated in the order surface, near, box.
pub struct UdfTargets {
    /// [B, Qs + Qn + Qb, 3].
    pub points: Tensor<3>,
    /// [B, Qs + Qn + Qb, 1], in [0, 1].
    pub tudf: Tensor<3>,
    /// (Qs, Qn, Qb).
    pub counts: [usize; 3],
}

/// SQ-VAE query points on the surface and the fields there, by head name.
pub struct FieldTargets {
    /// [B, Q, 3].
    pub points: Tensor<3>,
    /// head → [B, Q, width].
    pub values: BTreeMap<String, Tensor<3>>,
}

fn l1(a: Tensor<3>, b: Tensor<3>) -> Tensor<1> {
    (a - b).abs().mean()
}

/// Geom-AE: encode, sample the posterior with `eps` ([B, n, latent_dim] standard normals),
/// decode the `udf` head at all query points, weighted L1 per set.
pub fn geom_ae_loss(
    ae: &KlAutoEncoder,
    sets: &SurfaceSets,
    targets: &UdfTargets,
    eps: Tensor<3>,
) -> Result<Loss> {
    let post = ae.encode(&sets.latent, &sets.context, None)?;
    let last = ae.last_features(post.sample_with(eps));
    let heads = ae.query_heads(last, targets.points.clone());
    let udf = heads.get("udf").ok_or_else(|| NetsError::MissingTensor("udf head".into()))?;
    let mut parts = Vec::new();
    let mut total: Option<Tensor<1>> = None;
    let mut start = 0;
    for (i, name) in ["surface", "near", "box"].iter().enumerate() {
        let q = targets.counts[i];
        if q == 0 {
            continue;
        }
        let pred = udf.clone().narrow(1, start, q);
        let want = targets.tudf.clone().narrow(1, start, q);
        let part = l1(pred, want).mul_scalar(UDF_WEIGHTS[i]);
        total = Some(match total {
            Some(t) => t + part.clone(),
            None => part.clone(),
        });
        parts.push((format!("udf_{name}"), part));
        start += q;
    }
    let total = total.ok_or_else(|| NetsError::MissingTensor("Geom-AE query points".into()))?;
    Ok(Loss { total, parts })
}

/// The geometry code the SQ-VAE and SiT are conditioned on: the Geom-AE's posterior mode through
/// its decoder trunk and context norm (as inference computes it). Pass a frozen Geom-AE.
pub fn geometry_code(geom: &KlAutoEncoder, sets: &SurfaceSets) -> Result<Tensor<3>> {
    let post = geom.encode(&sets.latent, &sets.context, None)?;
    Ok(geom.last_features_and_norm(post.mode()))
}

/// SQ-VAE: encode the layout fields with the geometry code in the latent queries, sample with
/// `eps`, decode every head at the query points; L1 per head plus the weighted KL.
pub fn sq_vae_loss(
    vae: &KlAutoEncoder,
    code: Tensor<3>,
    sets: &SurfaceSets,
    targets: &FieldTargets,
    eps: Tensor<3>,
) -> Result<Loss> {
    let post = vae.encode(&sets.latent, &sets.context, Some(code))?;
    let kl = post.kl().mean().mul_scalar(SQ_VAE_KL_WEIGHT);
    let out = vae.query_heads(vae.last_features(post.sample_with(eps)), targets.points.clone());
    let mut parts = Vec::new();
    let mut total = kl.clone();
    for head in vae.cfg.heads_out() {
        let pred = out.get(&head).ok_or_else(|| NetsError::MissingTensor(head.clone()))?;
        let want =
            targets.values.get(&head).ok_or_else(|| NetsError::MissingTensor(head.clone()))?;
        let part = l1(pred.clone(), want.clone());
        total = total + part.clone();
        parts.push((head, part));
    }
    parts.push(("kl".into(), kl));
    Ok(Loss { total, parts })
}

/// SiT: velocity matching at times `t` [B] between noise `x0` and normalised latents `x1`
/// (both [B, n, C]).
pub fn sit_loss(
    sit: &Sit,
    x1: Tensor<3>,
    x0: Tensor<3>,
    t: Tensor<1>,
    cond: &SitCondition,
) -> Result<Loss> {
    let [b, _, _] = x1.dims();
    let tb = t.clone().reshape([b, 1, 1]);
    let xt = x1.clone() * tb.clone() + x0.clone() * (tb.neg().add_scalar(1.0));
    let v = sit.forward(xt, t, &sit.prepare(cond)?)?;
    let total = (v - (x1 - x0)).square().mean();
    Ok(Loss { total: total.clone(), parts: vec![("velocity".into(), total)] })
}
