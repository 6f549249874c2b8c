//! The KL autoencoder as published (models_ae.KLAutoEncoder), instantiated as Geom-AE (`cond_vae`)
//! and SQ-VAE (`latent_vae`), and the joint checkpoint holding both. Encoder: one-head cross-
//! attention of the latent queries onto the point-embedded context set + GEGLU feed-forward
//! (pre-norm, residual), diagonal Gaussian with log-variance clamped to [-10, 10]. Decoder: proj,
//! L pre-norm self-attention/FF layers, one-head cross-attention of query points onto the latent
//! set WITHOUT residual, per-output MLP heads with the published post-scaling (offset /7,
//! offset1/offset2 /3.5, normal normalised). Reference: official-architecture.md §1; paper §Geom-AE
//! and §SQ-VAE.

use std::collections::BTreeMap;

use burn::tensor::Tensor;

use crate::attention::Attention;
use crate::config::{feature_dim, split_out_key, JointConfig, VaeConfig};
use crate::embed::PointEmbed;
use crate::error::{NetsError, Result};
use crate::layers::{gelu, relu, LayerNorm, Linear};
use crate::load::{SpecList, Weights};

/// LayerNorm eps of the autoencoders (`nn.LayerNorm` default).
const LN_EPS: f64 = 1e-5;

/// GEGLU feed-forward: Linear(D, 8D) → x·gelu(gates) → Linear(4D, D).
#[derive(Debug, Clone)]
pub struct FeedForward {
    net0: Linear,
    net2: Linear,
}

impl FeedForward {
    /// Declares `{prefix}.net.0` and `.net.2`.
    pub fn spec(s: &mut SpecList, prefix: &str, dim: usize) {
        Linear::spec(s, &format!("{prefix}.net.0"), dim, dim * 8, true);
        Linear::spec(s, &format!("{prefix}.net.2"), dim * 4, dim, true);
    }

    /// Takes the parameters.
    pub fn take(w: &mut Weights, prefix: &str) -> Result<Self> {
        Ok(Self {
            net0: Linear::take(w, &format!("{prefix}.net.0"), true)?,
            net2: Linear::take(w, &format!("{prefix}.net.2"), true)?,
        })
    }

    /// [B, N, D] → [B, N, D].
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let h = self.net0.forward(x);
        let half = h.dims()[2] / 2;
        // `x, gates = chunk(2)`: the first half is the value, the second the gate.
        let (a, gates) = (h.clone().narrow(2, 0, half), h.narrow(2, half, half));
        self.net2.forward(a * gelu(gates))
    }
}

/// Points with their per-point features (features keyed by name, e.g. `normal`).
#[derive(Debug, Clone)]
pub struct PointSet {
    /// [B, N, 3].
    pub xyz: Tensor<3>,
    /// name → [B, N, dim_k].
    pub features: BTreeMap<String, Tensor<3>>,
}

/// Diagonal Gaussian posterior with the clamped log-variance.
#[derive(Debug, Clone)]
pub struct Posterior {
    /// [B, N, C].
    pub mean: Tensor<3>,
    /// log σ², clamped to [-10, 10].
    pub logvar: Tensor<3>,
}

impl Posterior {
    /// The mode (= mean), what inference uses.
    pub fn mode(&self) -> Tensor<3> {
        self.mean.clone()
    }

    /// mean + σ·ε with ε from the given standard-normal tensor.
    pub fn sample_with(&self, eps: Tensor<3>) -> Tensor<3> {
        self.mean.clone() + self.logvar.clone().mul_scalar(0.5).exp() * eps
    }

    /// KL to N(0, I): 0.5·mean(μ² + σ² − 1 − log σ²) over tokens and channels → [B].
    pub fn kl(&self) -> Tensor<1> {
        let [b, _, _] = self.mean.dims();
        let t = self.mean.clone().square() + self.logvar.clone().exp() - self.logvar.clone();
        t.sub_scalar(1.0).mean_dims(&[1, 2]).reshape([b]).mul_scalar(0.5)
    }
}

struct Layer {
    attn_norm: LayerNorm,
    attn: Attention,
    ff_norm: LayerNorm,
    ff: FeedForward,
}

/// One KL autoencoder.
pub struct KlAutoEncoder {
    /// Its configuration.
    pub cfg: VaeConfig,
    point_embed: PointEmbed,
    enc_norm: LayerNorm,
    enc_norm_ctx: Option<LayerNorm>,
    enc_attn: Attention,
    enc_ff_norm: LayerNorm,
    enc_ff: FeedForward,
    layers: Vec<Layer>,
    dec_norm: LayerNorm,
    dec_norm_ctx: Option<LayerNorm>,
    dec_attn: Attention,
    heads: Vec<(String, [Linear; 3])>,
    proj: Linear,
    mean_fc: Linear,
    logvar_fc: Linear,
    proj_geom: Option<Linear>,
}

impl KlAutoEncoder {
    /// Declares every parameter under `prefix` (e.g. `cond_vae`).
    pub fn spec(s: &mut SpecList, prefix: &str, cfg: &VaeConfig) -> Result<()> {
        let d = cfg.dim;
        PointEmbed::spec(s, &format!("{prefix}.point_embed"), d, &cfg.in_keys)?;
        let cab = format!("{prefix}.cross_attend_blocks");
        LayerNorm::spec(s, &format!("{cab}.0.norm"), d);
        if cfg.context_norm {
            LayerNorm::spec(s, &format!("{cab}.0.norm_context"), d);
        }
        Attention::spec(s, &format!("{cab}.0.fn"), d, d, 1, d);
        LayerNorm::spec(s, &format!("{cab}.1.norm"), d);
        FeedForward::spec(s, &format!("{cab}.1.fn"), d);
        for i in 0..cfg.depth {
            let l = format!("{prefix}.layers.{i}");
            LayerNorm::spec(s, &format!("{l}.0.norm"), d);
            Attention::spec(s, &format!("{l}.0.fn"), d, d, cfg.heads, cfg.dim_head);
            LayerNorm::spec(s, &format!("{l}.1.norm"), d);
            FeedForward::spec(s, &format!("{l}.1.fn"), d);
        }
        let dca = format!("{prefix}.decoder_cross_attn");
        LayerNorm::spec(s, &format!("{dca}.norm"), d);
        if cfg.context_norm {
            LayerNorm::spec(s, &format!("{dca}.norm_context"), d);
        }
        Attention::spec(s, &format!("{dca}.fn"), d, d, 1, d);
        for k in cfg.heads_out() {
            let kd = feature_dim(&k)
                .ok_or_else(|| NetsError::Config(format!("unknown output `{k}`")))?;
            let h = format!("{prefix}.to_outputs.{k}");
            Linear::spec(s, &format!("{h}.0"), d, d, true);
            Linear::spec(s, &format!("{h}.2"), d, d, true);
            Linear::spec(s, &format!("{h}.4"), d, kd, true);
        }
        Linear::spec(s, &format!("{prefix}.proj"), cfg.latent_dim, d, true);
        Linear::spec(s, &format!("{prefix}.mean_fc"), d, cfg.latent_dim, true);
        Linear::spec(s, &format!("{prefix}.logvar_fc"), d, cfg.latent_dim, true);
        if let Some(gd) = cfg.geom_code_dim {
            Linear::spec(s, &format!("{prefix}.proj_geom_code_fps"), gd, d, true);
        }
        Ok(())
    }

    /// Builds the module from loaded weights.
    pub fn take(w: &mut Weights, prefix: &str, cfg: &VaeConfig) -> Result<Self> {
        let d = cfg.dim;
        let cab = format!("{prefix}.cross_attend_blocks");
        let dca = format!("{prefix}.decoder_cross_attn");
        let ln = |w: &mut Weights, p: String| LayerNorm::take(w, &p, LN_EPS);
        let point_embed = PointEmbed::take(w, &format!("{prefix}.point_embed"), &cfg.in_keys)?;
        let enc_norm = ln(w, format!("{cab}.0.norm"))?;
        let enc_norm_ctx =
            if cfg.context_norm { Some(ln(w, format!("{cab}.0.norm_context"))?) } else { None };
        let enc_attn = Attention::take(w, &format!("{cab}.0.fn"), 1, d)?;
        let enc_ff_norm = ln(w, format!("{cab}.1.norm"))?;
        let enc_ff = FeedForward::take(w, &format!("{cab}.1.fn"))?;
        let mut layers = Vec::with_capacity(cfg.depth);
        for i in 0..cfg.depth {
            let l = format!("{prefix}.layers.{i}");
            layers.push(Layer {
                attn_norm: ln(w, format!("{l}.0.norm"))?,
                attn: Attention::take(w, &format!("{l}.0.fn"), cfg.heads, cfg.dim_head)?,
                ff_norm: ln(w, format!("{l}.1.norm"))?,
                ff: FeedForward::take(w, &format!("{l}.1.fn"))?,
            });
        }
        let dec_norm = ln(w, format!("{dca}.norm"))?;
        let dec_norm_ctx =
            if cfg.context_norm { Some(ln(w, format!("{dca}.norm_context"))?) } else { None };
        let dec_attn = Attention::take(w, &format!("{dca}.fn"), 1, d)?;
        let mut heads = Vec::new();
        for k in cfg.heads_out() {
            let h = format!("{prefix}.to_outputs.{k}");
            heads.push((
                k,
                [
                    Linear::take(w, &format!("{h}.0"), true)?,
                    Linear::take(w, &format!("{h}.2"), true)?,
                    Linear::take(w, &format!("{h}.4"), true)?,
                ],
            ));
        }
        let proj = Linear::take(w, &format!("{prefix}.proj"), true)?;
        let mean_fc = Linear::take(w, &format!("{prefix}.mean_fc"), true)?;
        let logvar_fc = Linear::take(w, &format!("{prefix}.logvar_fc"), true)?;
        let proj_geom = match cfg.geom_code_dim {
            Some(_) => Some(Linear::take(w, &format!("{prefix}.proj_geom_code_fps"), true)?),
            None => None,
        };
        Ok(Self {
            cfg: cfg.clone(),
            point_embed,
            enc_norm,
            enc_norm_ctx,
            enc_attn,
            enc_ff_norm,
            enc_ff,
            layers,
            dec_norm,
            dec_norm_ctx,
            dec_attn,
            heads,
            proj,
            mean_fc,
            logvar_fc,
            proj_geom,
        })
    }

    /// The point embedding (shared by encoder sets and decoder queries).
    pub fn point_embed(&self) -> &PointEmbed {
        &self.point_embed
    }

    /// Point-embeds a set with its configured features (gradient features normalised when
    /// `gcolor_grad_norm_in`), as the official `get_input` + `point_embed`.
    pub fn embed_set(&self, set: &PointSet) -> Result<Tensor<3>> {
        let mut feats = Vec::with_capacity(self.cfg.in_keys.len());
        for k in &self.cfg.in_keys {
            let f = set.features.get(k).ok_or_else(|| NetsError::MissingTensor(k.clone()))?.clone();
            let f = if self.cfg.grad_norm_in && (k == "gcdf" || k == "gdcdf") {
                let norm = f.clone().square().sum_dim(2).sqrt();
                f / norm.add_scalar(1e-6)
            } else {
                f
            };
            feats.push(f);
        }
        self.point_embed.forward(set.xyz.clone(), feats)
    }

    /// The latent query embeddings: point embedding of the latent positions, or (SQ-VAE) the
    /// projected geometry code plus that embedding.
    pub fn latent_queries(
        &self,
        fps: &PointSet,
        geom_code: Option<Tensor<3>>,
    ) -> Result<Tensor<3>> {
        match (&self.proj_geom, geom_code) {
            (Some(p), Some(code)) => {
                let g = p.forward(code);
                if self.cfg.geom_code_and_pe {
                    Ok(g + self.embed_set(fps)?)
                } else {
                    Ok(g)
                }
            }
            (Some(_), None) => {
                Err(NetsError::MissingTensor("geometry code for the SQ-VAE queries".into()))
            }
            (None, _) => self.embed_set(fps),
        }
    }

    /// Encoder on already embedded queries [B, N, D] and context [B, M, D].
    pub fn encode_embedded(&self, queries: Tensor<3>, context: Tensor<3>) -> Posterior {
        let ctx = match &self.enc_norm_ctx {
            Some(n) => n.forward(context),
            None => context,
        };
        let x = self.enc_attn.forward(self.enc_norm.forward(queries.clone()), ctx) + queries;
        let x = self.enc_ff.forward(self.enc_ff_norm.forward(x.clone())) + x;
        let mean = self.mean_fc.forward(x.clone());
        let logvar = self.logvar_fc.forward(x).clamp(-10.0, 10.0);
        Posterior { mean, logvar }
    }

    /// Encodes: latent queries at `fps` attend to the embedded context set `kv`.
    pub fn encode(
        &self,
        fps: &PointSet,
        kv: &PointSet,
        geom_code: Option<Tensor<3>>,
    ) -> Result<Posterior> {
        let q = self.latent_queries(fps, geom_code)?;
        let c = self.embed_set(kv)?;
        Ok(self.encode_embedded(q, c))
    }

    /// Decoder trunk (`return_last_features`): proj + L self-attention layers. [B, N, C] → [B, N, D].
    pub fn last_features(&self, z: Tensor<3>) -> Tensor<3> {
        let mut x = self.proj.forward(z);
        for l in &self.layers {
            let h = l.attn_norm.forward(x.clone());
            x = l.attn.forward(h.clone(), h) + x;
            x = l.ff.forward(l.ff_norm.forward(x.clone())) + x;
        }
        x
    }

    /// Last features passed through the decoder's context norm when it has one
    /// (`return_last_features_and_norm`; the Geom-AE "geometry code").
    pub fn last_features_and_norm(&self, z: Tensor<3>) -> Tensor<3> {
        self.norm_context(self.last_features(z))
    }

    fn norm_context(&self, x: Tensor<3>) -> Tensor<3> {
        match &self.dec_norm_ctx {
            Some(n) => n.forward(x),
            None => x,
        }
    }

    /// Decodes every head at query points q [B, Q, 3] from last features [B, N, D]
    /// (`query_last_features`), post-scaled. Keys are head names (no suffix).
    pub fn query_heads(&self, last: Tensor<3>, q: Tensor<3>) -> BTreeMap<String, Tensor<3>> {
        let qe = self.dec_norm.forward(self.point_embed.query(q));
        let lat = self.dec_attn.forward(qe, self.norm_context(last));
        self.heads
            .iter()
            .map(|(k, [a, b, c])| {
                let y = c.forward(relu(b.forward(relu(a.forward(lat.clone())))));
                (k.clone(), post_scale(k, y))
            })
            .collect()
    }

    /// Decodes the configured outputs at the query sets they name (`xyz_query`, `xyz_near`, ...).
    pub fn decode(
        &self,
        z: Tensor<3>,
        query_sets: &BTreeMap<String, Tensor<3>>,
    ) -> Result<BTreeMap<String, Tensor<3>>> {
        let last = self.last_features(z);
        let mut per_set: BTreeMap<&str, BTreeMap<String, Tensor<3>>> = BTreeMap::new();
        let mut out = BTreeMap::new();
        for key in &self.cfg.out_keys {
            let (head, set) = split_out_key(key);
            if !per_set.contains_key(set) {
                let q =
                    query_sets.get(set).ok_or_else(|| NetsError::MissingTensor(set.to_string()))?;
                crate::embed::check_points(set, q)?;
                if q.dims()[0] != last.dims()[0] {
                    return Err(NetsError::Shape {
                        name: set.to_string(),
                        got: q.dims().to_vec(),
                        expected: format!("batch {} like the latent", last.dims()[0]),
                    });
                }
                per_set.insert(set, self.query_heads(last.clone(), q.clone()));
            }
            let t =
                per_set[set].get(head).ok_or_else(|| NetsError::MissingTensor(head.to_string()))?;
            out.insert(key.clone(), t.clone());
        }
        Ok(out)
    }
}

/// The published output post-scaling.
fn post_scale(key: &str, y: Tensor<3>) -> Tensor<3> {
    match key {
        "normal" => {
            let n = y.clone().square().sum_dim(2).sqrt().clamp_min(1e-12);
            y / n
        }
        "offset" => y.div_scalar(7.0),
        "offset1" | "offset2" => y.div_scalar(3.5),
        _ => y,
    }
}

/// The joint checkpoint (`KLAutoEncoderJoint`): `cond_vae.*` (Geom-AE) and `latent_vae.*` (SQ-VAE).
pub struct JointVae {
    /// Geom-AE.
    pub cond: KlAutoEncoder,
    /// SQ-VAE.
    pub latent: Option<KlAutoEncoder>,
}

impl JointVae {
    /// Declares both autoencoders under their official prefixes.
    pub fn spec(cfg: &JointConfig) -> Result<SpecList> {
        let mut s = SpecList::default();
        KlAutoEncoder::spec(&mut s, "cond_vae", &cfg.cond)?;
        if let Some(l) = &cfg.latent {
            KlAutoEncoder::spec(&mut s, "latent_vae", l)?;
        }
        Ok(s)
    }

    /// Builds both from loaded weights; errors if any weight is left over.
    pub fn from_weights(mut w: Weights, cfg: &JointConfig) -> Result<Self> {
        let cond = KlAutoEncoder::take(&mut w, "cond_vae", &cfg.cond)?;
        let latent = match &cfg.latent {
            Some(l) => Some(KlAutoEncoder::take(&mut w, "latent_vae", l)?),
            None => None,
        };
        w.finish()?;
        Ok(Self { cond, latent })
    }

    /// The geometry code the SQ-VAE and SiT consume: Geom-AE posterior mode → normed last features.
    pub fn geometry_code(&self, fps: &PointSet, kv: &PointSet) -> Result<(Posterior, Tensor<3>)> {
        let post = self.cond.encode(fps, kv, None)?;
        let code = self.cond.last_features_and_norm(post.mode());
        Ok((post, code))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::host::{Ctx, HostTensor};
    use crate::test_util::{cpu_ctx, max_abs_diff, permute_rows, rand_host};

    fn tiny_cfg() -> VaeConfig {
        VaeConfig {
            in_keys: vec!["cdf".into(), "normal".into()],
            out_keys: vec!["udf_near".into(), "offset".into()],
            dim: 16,
            latent_dim: 4,
            depth: 2,
            heads: 2,
            dim_head: 8,
            context_norm: true,
            geom_code_dim: None,
            geom_code_and_pe: false,
            grad_norm_in: true,
        }
    }

    fn set(ctx: &Ctx, n: usize, seed: u64) -> (PointSet, Vec<HostTensor>) {
        let xyz = rand_host(&[1, n, 3], seed);
        let cdf = rand_host(&[1, n, 1], seed + 1);
        let nrm = rand_host(&[1, n, 3], seed + 2);
        (mk(ctx, &xyz, &cdf, &nrm), vec![xyz, cdf, nrm])
    }

    fn mk(ctx: &Ctx, xyz: &HostTensor, cdf: &HostTensor, nrm: &HostTensor) -> PointSet {
        let mut features = BTreeMap::new();
        features.insert("cdf".into(), ctx.upload::<3>("cdf", cdf).unwrap());
        features.insert("normal".into(), ctx.upload::<3>("normal", nrm).unwrap());
        PointSet { xyz: ctx.upload("xyz", xyz).unwrap(), features }
    }

    fn model(ctx: &Ctx) -> KlAutoEncoder {
        let cfg = tiny_cfg();
        let mut s = SpecList::default();
        KlAutoEncoder::spec(&mut s, "m", &cfg).unwrap();
        let mut w = Weights::random(&s, 7, ctx);
        let m = KlAutoEncoder::take(&mut w, "m", &cfg).unwrap();
        assert!(w.remaining().is_empty(), "spec and take disagree: {:?}", w.remaining());
        m
    }

    #[test]
    fn shapes() {
        let ctx = cpu_ctx();
        let m = model(&ctx);
        let (fps, _) = set(&ctx, 8, 1);
        let (kv, _) = set(&ctx, 32, 10);
        let post = m.encode(&fps, &kv, None).unwrap();
        assert_eq!(post.mean.dims(), [1, 8, 4]);
        assert_eq!(post.kl().dims(), [1]);
        assert_eq!(m.last_features(post.mode()).dims(), [1, 8, 16]);
        let mut qs = BTreeMap::new();
        qs.insert("xyz_near".to_string(), ctx.upload::<3>("q", &rand_host(&[1, 5, 3], 3)).unwrap());
        qs.insert(
            "xyz_query".to_string(),
            ctx.upload::<3>("q", &rand_host(&[1, 6, 3], 4)).unwrap(),
        );
        let out = m.decode(post.mode(), &qs).unwrap();
        assert_eq!(out["udf_near"].dims(), [1, 5, 1]);
        assert_eq!(out["offset"].dims(), [1, 6, 3]);
        let bad = ctx.upload::<3>("q", &rand_host(&[1, 5, 2], 3)).unwrap();
        let mut bad_qs = qs.clone();
        bad_qs.insert("xyz_near".to_string(), bad);
        assert!(m.decode(post.mode(), &bad_qs).is_err(), "2-D query points must be rejected");
        qs.remove("xyz_near");
        assert!(m.decode(post.mode(), &qs).is_err(), "a missing query set must be an error");
    }

    #[test]
    fn latent_set_is_permutation_equivariant() {
        let ctx = cpu_ctx();
        let m = model(&ctx);
        let (fps, h) = set(&ctx, 8, 1);
        let (kv, hk) = set(&ctx, 32, 10);
        let perm: Vec<usize> = vec![3, 7, 0, 5, 1, 6, 2, 4];
        let fps_p = mk(
            &ctx,
            &permute_rows(&h[0], &perm),
            &permute_rows(&h[1], &perm),
            &permute_rows(&h[2], &perm),
        );
        let kperm: Vec<usize> = (0..32).rev().collect();
        let kv_p = mk(
            &ctx,
            &permute_rows(&hk[0], &kperm),
            &permute_rows(&hk[1], &kperm),
            &permute_rows(&hk[2], &kperm),
        );
        let a = m.encode(&fps, &kv, None).unwrap().mode();
        let b = m.encode(&fps_p, &kv_p, None).unwrap().mode();
        let ha = HostTensor::from_tensor(a.clone()).unwrap();
        let hb = HostTensor::from_tensor(b.clone()).unwrap();
        // latents follow the query permutation; the context order does not matter
        assert!(max_abs_diff(&permute_rows(&ha, &perm), &hb) < 1e-5);
        let fa = HostTensor::from_tensor(m.last_features(a.clone())).unwrap();
        let fb = HostTensor::from_tensor(m.last_features(b.clone())).unwrap();
        assert!(max_abs_diff(&permute_rows(&fa, &perm), &fb) < 1e-5);
        // decoded fields do not depend on the latent order
        let q = ctx.upload::<3>("q", &rand_host(&[1, 5, 3], 3)).unwrap();
        let da =
            HostTensor::from_tensor(m.query_heads(m.last_features(a), q.clone())["udf"].clone())
                .unwrap();
        let db =
            HostTensor::from_tensor(m.query_heads(m.last_features(b), q)["udf"].clone()).unwrap();
        assert!(max_abs_diff(&da, &db) < 1e-5);
        assert!(da.data.iter().any(|v| v.abs() > 1e-6), "degenerate output");
    }

    #[test]
    fn kl_of_standard_posterior_is_zero() {
        let ctx = cpu_ctx();
        let p = Posterior {
            mean: ctx.tensor(vec![0.0; 12], vec![1, 3, 4]),
            logvar: ctx.tensor(vec![0.0; 12], vec![1, 3, 4]),
        };
        let kl = HostTensor::from_tensor(p.kl()).unwrap();
        assert!(kl.data[0].abs() < 1e-7);
        let p2 =
            Posterior { mean: ctx.tensor(vec![1.0; 12], vec![1, 3, 4]), logvar: p.logvar.clone() };
        assert!((HostTensor::from_tensor(p2.kl()).unwrap().data[0] - 0.5).abs() < 1e-6);
    }
}
