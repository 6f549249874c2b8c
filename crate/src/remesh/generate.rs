//! The networks on top of the preprocessing, natively (the `nets` feature): checkpoints from
//! files (streamed tensor by tensor by `squadgen_nets::load`), the published generation
//! (`squadgen_nets::pipeline::generate`) on the prepared inputs, and the fields in the form
//! [`super::field_source`] and [`super::field_safetensors`] take. The browser does the same with
//! crate/nets-wasm between the geometry module's preparation and extraction.

use std::path::Path;

use squadgen_nets::kl_ae::JointVae;
use squadgen_nets::pipeline::{generate as run_pipeline, GenerateOptions};
use squadgen_nets::sampler::SolveStats;
use squadgen_nets::sit::Sit;
use squadgen_nets::{Ctx, NetsConfig, NetsError, Weights};

use super::checkpoint::{role_specs, Role};
use super::{NetFields, NetInputs};

/// Why the networks could not run.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// A checkpoint file could not be opened.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The system error.
        source: std::io::Error,
    },
    /// A checkpoint does not match the config, or the networks failed.
    #[error("{context}: {source}")]
    Nets {
        /// The file or stage.
        context: String,
        /// The networks' error.
        source: NetsError,
    },
}

/// The two checkpoints of the published inference, built for one config.
pub struct Models {
    /// `sqvae_geomae.safetensors`: Geom-AE + SQ-VAE.
    pub vae: JointVae,
    /// `sqdiffuse.safetensors`: the SiT.
    pub sit: Sit,
}

impl Models {
    /// Loads both files (strict key and shape check against `cfg` before any tensor is read).
    pub fn load(
        cfg: &NetsConfig,
        vae: &Path,
        sit: &Path,
        ctx: &Ctx,
    ) -> Result<Self, GenerateError> {
        let open = |p: &Path| {
            std::fs::File::open(p)
                .map(std::io::BufReader::new)
                .map_err(|source| GenerateError::Io { path: p.display().to_string(), source })
        };
        let nets = |p: &Path| {
            let context = p.display().to_string();
            move |source| GenerateError::Nets { context, source }
        };
        let spec_v = role_specs(cfg, Role::Vae).map_err(nets(vae))?;
        let w = Weights::load(open(vae)?, &spec_v, ctx.precision, ctx).map_err(nets(vae))?;
        let vae_m = JointVae::from_weights(w, &cfg.sqvae).map_err(nets(vae))?;
        let spec_s = role_specs(cfg, Role::Sit).map_err(nets(sit))?;
        let w = Weights::load(open(sit)?, &spec_s, ctx.precision, ctx).map_err(nets(sit))?;
        let sit_m = Sit::from_weights(w, &cfg.sit, ctx).map_err(nets(sit))?;
        Ok(Self { vae: vae_m, sit: sit_m })
    }
}

/// Generates the fields at the query points of `inputs`.
pub fn generate(
    ctx: &Ctx,
    models: &Models,
    inputs: &NetInputs,
    options: &GenerateOptions,
) -> Result<(NetFields, SolveStats), GenerateError> {
    let g = run_pipeline(
        ctx,
        &models.vae,
        &models.sit,
        &inputs.points,
        &inputs.normals,
        &inputs.queries,
        options,
    )
    .map_err(|source| GenerateError::Nets { context: "generation".into(), source })?;
    let fields = g
        .fields
        .into_iter()
        .map(|(k, h)| {
            let w = h.shape.get(1).copied().unwrap_or(1);
            (k, (w, h.data))
        })
        .collect();
    Ok((fields, g.stats))
}
