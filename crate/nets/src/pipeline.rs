//! The published inference pipeline from a normalised surface sample to decoded fields:
//! FPS of n latent positions and 4n context points → Geom-AE posterior mode → geometry code →
//! seeded noise, Taubin-smoothed over xyz ⊕ 0.1·normal → ODE over the SiT velocity (dopri5 by
//! default) → denormalise → SQ-VAE decode at the query points (in chunks). The SQ-VAE encoder is
//! not used at inference. Reference: official-architecture.md §5 steps 6–7.

use std::collections::BTreeMap;

use burn::tensor::Tensor;

use crate::error::{NetsError, Result};
use crate::fps::farthest_points_padded;
use crate::host::{Ctx, HostTensor};
use crate::kl_ae::{JointVae, PointSet};
use crate::noise::gaussian;
use crate::sampler::{integrate, Sampler, SolveStats};
use crate::sit::{Sit, SitCondition};
use crate::taubin::{points6, taubin_smooth, TaubinParams};

/// Settings of one generation.
#[derive(Debug, Clone)]
pub struct GenerateOptions {
    /// Latent tokens n (the published inference uses 4096 or 8192); context = 4n.
    pub num_latents: usize,
    /// Noise seed (the published code uses the generation index).
    pub seed: u64,
    /// ODE sampler.
    pub sampler: Sampler,
    /// Initial-noise smoothing; None disables it (`--use_latent_smoothing 0`).
    pub taubin: Option<TaubinParams>,
    /// Query points decoded per chunk.
    pub query_chunk: usize,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        Self {
            num_latents: 4096,
            seed: 0,
            sampler: Sampler::default(),
            taubin: Some(TaubinParams::default()),
            query_chunk: 100_000,
        }
    }
}

/// Decoded fields (`cdf`, `dcdf`, `offset`, ...) at the query points, plus the solver's work.
#[derive(Debug, Clone)]
pub struct Generation {
    /// Output name → [Q, dim] values.
    pub fields: BTreeMap<String, HostTensor>,
    /// The denormalised latent [1, n, C].
    pub latent: HostTensor,
    /// ODE statistics.
    pub stats: SolveStats,
}

fn gather(ctx: &Ctx, rows: &[[f32; 3]], idx: &[usize]) -> Tensor<3> {
    let data: Vec<f32> = idx.iter().flat_map(|&i| rows[i]).collect();
    ctx.tensor(data, vec![1, idx.len(), 3])
}

/// The generation still on the device: per query chunk, output name → [1, Q_chunk, dim]. The
/// browser reads these back asynchronously (WebGPU has no blocking read); [`generate`] reads
/// them back at once.
pub struct DeviceGeneration {
    /// Decoded heads, one map per query chunk, in query order.
    pub chunks: Vec<BTreeMap<String, Tensor<3>>>,
    /// The denormalised latent [1, n, C].
    pub latent: Tensor<3>,
    /// ODE statistics.
    pub stats: SolveStats,
}

impl DeviceGeneration {
    /// Concatenates host copies of the chunks (each head [1, Q_chunk, dim]) into [Q, dim] fields.
    pub fn assemble(
        chunks: Vec<BTreeMap<String, HostTensor>>,
    ) -> Result<BTreeMap<String, HostTensor>> {
        let mut fields: BTreeMap<String, Vec<f32>> = BTreeMap::new();
        let mut dims: BTreeMap<String, usize> = BTreeMap::new();
        for chunk in chunks {
            for (k, h) in chunk {
                dims.insert(k.clone(), *h.shape.last().unwrap_or(&1));
                fields.entry(k).or_default().extend(h.data);
            }
        }
        fields
            .into_iter()
            .map(|(k, data)| {
                let d = dims[&k];
                let h = HostTensor::new(vec![data.len() / d.max(1), d], data)?;
                Ok((k, h))
            })
            .collect()
    }
}

/// Runs the pipeline on surface samples (points and unit normals in the network's normalised
/// frame) and decodes the SQ-VAE outputs at `queries`.
pub fn generate(
    ctx: &Ctx,
    vae: &JointVae,
    sit: &Sit,
    points: &[[f32; 3]],
    normals: &[[f32; 3]],
    queries: &[[f32; 3]],
    opt: &GenerateOptions,
) -> Result<Generation> {
    let g = generate_on_device(ctx, vae, sit, points, normals, queries, opt)?;
    let chunks = g
        .chunks
        .into_iter()
        .map(|c| {
            c.into_iter()
                .map(|(k, t)| Ok((k, HostTensor::from_tensor(t)?)))
                .collect::<Result<BTreeMap<_, _>>>()
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Generation {
        fields: DeviceGeneration::assemble(chunks)?,
        latent: HostTensor::from_tensor(g.latent)?,
        stats: g.stats,
    })
}

/// [`generate`] up to the decoded heads, left on the device (no read-back except what the
/// adaptive sampler needs for its step control).
pub fn generate_on_device(
    ctx: &Ctx,
    vae: &JointVae,
    sit: &Sit,
    points: &[[f32; 3]],
    normals: &[[f32; 3]],
    queries: &[[f32; 3]],
    opt: &GenerateOptions,
) -> Result<DeviceGeneration> {
    if points.len() != normals.len() || points.is_empty() {
        return Err(NetsError::Shape {
            name: "normals".into(),
            got: vec![normals.len()],
            expected: format!("{} normals (one per point, at least one point)", points.len()),
        });
    }
    let dec = vae
        .latent
        .as_ref()
        .ok_or_else(|| NetsError::Config("the checkpoint has no SQ-VAE".into()))?;
    let n = opt.num_latents;
    let idx_ctx = farthest_points_padded(points, 4 * n, opt.seed);
    let idx_lat = &idx_ctx[..n.min(idx_ctx.len())];
    let set = |idx: &[usize]| {
        let mut features = BTreeMap::new();
        features.insert("normal".to_string(), gather(ctx, normals, idx));
        PointSet { xyz: gather(ctx, points, idx), features }
    };
    let (fps, kv) = (set(idx_lat), set(&idx_ctx));
    let (_, code) = vae.geometry_code(&fps, &kv)?;
    let c = sit.cfg.in_channels;
    let mut noise = gaussian(&[1, n, c], opt.seed);
    if let Some(tp) = &opt.taubin {
        let lat_pts: Vec<[f32; 3]> = idx_lat.iter().map(|&i| points[i]).collect();
        let lat_nrm: Vec<[f32; 3]> = idx_lat.iter().map(|&i| normals[i]).collect();
        let p6 = points6(&lat_pts, &lat_nrm, tp.normal_weight);
        let p6 = HostTensor::new(vec![1, n, 6], p6.into_iter().flatten().collect())?;
        noise = taubin_smooth(&p6, &noise, tp)?;
    }
    let cond = SitCondition { code, xyz: fps.xyz.clone(), normal: fps.features["normal"].clone() };
    let prep = sit.prepare(&cond)?;
    let mut v = |x: &Tensor<3>, t: f64| -> Result<Tensor<3>> {
        sit.forward(x.clone(), ctx.tensor(vec![t as f32], vec![1]), &prep)
    };
    let (x1, stats) = integrate(&mut v, ctx.upload("noise", &noise)?, 0.0, 1.0, &opt.sampler)?;
    let z = sit.denormalize(x1);
    let last = dec.last_features(z.clone());
    let chunks = queries
        .chunks(opt.query_chunk.max(1))
        .map(|chunk| {
            let q = gather(ctx, chunk, &(0..chunk.len()).collect::<Vec<_>>());
            dec.query_heads(last.clone(), q)
        })
        .collect();
    Ok(DeviceGeneration { chunks, latent: z, stats })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{JointConfig, SitConfig, VaeConfig, SQVAE_IN_KEYS, SQVAE_OUT_KEYS};
    use crate::load::Weights;
    use crate::test_util::{cpu_ctx, rand_host};

    fn models(ctx: &Ctx) -> (JointVae, Sit) {
        let vae =
            |ins: &[&str], outs: &[&str], latent: usize, geom: Option<usize>, cn: bool| VaeConfig {
                in_keys: ins.iter().map(|s| s.to_string()).collect(),
                out_keys: outs.iter().map(|s| s.to_string()).collect(),
                dim: 16,
                latent_dim: latent,
                depth: 1,
                heads: 2,
                dim_head: 8,
                context_norm: cn,
                geom_code_dim: geom,
                geom_code_and_pe: true,
                grad_norm_in: true,
            };
        let jc = JointConfig {
            cond: vae(&["normal"], &["udf"], 4, None, true),
            latent: Some(vae(&SQVAE_IN_KEYS, &SQVAE_OUT_KEYS, 6, Some(16), false)),
        };
        let sc = SitConfig {
            depth: 2,
            heads: 2,
            head_dim: 8,
            in_channels: 6,
            cond_dim: 16,
            freq_dim: 32,
            mlp_ratio: 4,
            qk_norm: true,
            pecode: true,
            pecode_pe: true,
            target_mu: vec![0.0; 6],
            target_std: vec![1.0; 6],
        };
        let j = JointVae::from_weights(Weights::random(&JointVae::spec(&jc).unwrap(), 1, ctx), &jc)
            .unwrap();
        let s =
            Sit::from_weights(Weights::random(&Sit::spec(&sc).unwrap(), 2, ctx), &sc, ctx).unwrap();
        (j, s)
    }

    #[test]
    fn generate_is_seeded_and_shaped() {
        let ctx = cpu_ctx();
        let (vae, sit) = models(&ctx);
        let rows =
            |h: HostTensor| h.data.chunks_exact(3).map(|r| [r[0], r[1], r[2]]).collect::<Vec<_>>();
        let pts = rows(rand_host(&[200, 3], 1));
        let nrm = rows(rand_host(&[200, 3], 2));
        let q = rows(rand_host(&[7, 3], 3));
        let opt = GenerateOptions {
            num_latents: 16,
            seed: 5,
            sampler: Sampler::Heun { steps: 3 },
            query_chunk: 4,
            ..Default::default()
        };
        let a = generate(&ctx, &vae, &sit, &pts, &nrm, &q, &opt).unwrap();
        assert_eq!(a.latent.shape, vec![1, 16, 6]);
        assert_eq!(a.fields["offset"].shape, vec![7, 3]);
        assert_eq!(a.fields["cdf"].shape, vec![7, 1]);
        assert_eq!(a.stats.evaluations, 6);
        let b = generate(&ctx, &vae, &sit, &pts, &nrm, &q, &opt).unwrap();
        assert_eq!(a.latent, b.latent);
        let c =
            generate(&ctx, &vae, &sit, &pts, &nrm, &q, &GenerateOptions { seed: 6, ..opt.clone() })
                .unwrap();
        assert_ne!(a.latent, c.latent);
        assert!(generate(&ctx, &vae, &sit, &pts, &nrm[..10], &q, &opt).is_err());
    }
}
