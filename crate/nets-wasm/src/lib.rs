//! The SQuadGen networks as a browser module of their own, loaded by the page only when a person
//! asks for Remesh: burn on WebGPU (its wgpu backend, initialised asynchronously with
//! `init_async`) and burn's ndarray CPU backend as the fallback where `navigator.gpu` gives no
//! adapter. It needs no threads: on WebGPU the GPU does the work. The geometry module
//! (crate/src/wasm) prepares the net inputs and extracts the quad mesh from the fields this module
//! generates; see crate/src/remesh for that split and paper §6 / official-architecture.md §5
//! for the pipeline.
//!
//! Checkpoints arrive tensor by tensor ([`NetsSession::begin`], [`NetsSession::put`],
//! [`NetsSession::finish`]): JavaScript reads a safetensors header, then hands over each tensor's
//! byte range from a `File`/`Blob` slice or a fetched response, so the whole file never sits in
//! wasm memory.
//!
//! On other targets the crate compiles to nothing but [`Options`], so workspace builds pass over it.

use serde::Deserialize;

/// Settings of one generation, as JavaScript passes them (all optional).
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(default, rename_all = "camelCase", deny_unknown_fields)]
pub struct Options {
    /// Latent tokens n (context 4n); default 4096 (the published inference).
    pub num_latents: Option<usize>,
    /// Noise seed (default 0, the published first generation).
    pub seed: Option<u64>,
    /// `euler`, `heun` or `dopri5` (default dopri5 on ndarray; on WebGPU only the fixed-step
    /// samplers run, because dopri5's step control needs a blocking read-back).
    pub sampler: Option<String>,
    /// Steps of a fixed-step sampler (default 25).
    pub steps: Option<usize>,
    /// Taubin smoothing of the initial noise (default on, as published).
    pub taubin: Option<bool>,
    /// Query points decoded per chunk (default 100000).
    pub query_chunk: Option<usize>,
}

impl Options {
    /// The library's options; errors name the bad setting.
    pub fn resolve(
        &self,
        webgpu: bool,
    ) -> Result<squadgen_nets::pipeline::GenerateOptions, String> {
        use squadgen_nets::pipeline::GenerateOptions;
        use squadgen_nets::sampler::Sampler;
        use squadgen_nets::taubin::TaubinParams;
        let steps = self.steps.unwrap_or(25);
        let name = self.sampler.clone().unwrap_or_else(|| {
            if webgpu {
                "heun".into()
            } else {
                "dopri5".into()
            }
        });
        let sampler = match Sampler::from_name(&name, steps) {
            Some(Sampler::Dopri5 { .. }) if webgpu => {
                return Err("dopri5 needs blocking read-backs for its step control, which WebGPU \
                            does not allow: use euler or heun on WebGPU, or the ndarray backend"
                    .into())
            }
            Some(sampler) => sampler,
            None => {
                return Err(format!("unknown sampler `{name}` ({})", Sampler::NAMES.join(", ")))
            }
        };
        if steps == 0 {
            return Err("steps must be at least 1".into());
        }
        let num_latents = self.num_latents.unwrap_or(4096);
        if num_latents == 0 {
            return Err("numLatents must be at least 1".into());
        }
        Ok(GenerateOptions {
            num_latents,
            seed: self.seed.unwrap_or(0),
            sampler,
            taubin: if self.taubin.unwrap_or(true) { Some(TaubinParams::default()) } else { None },
            query_chunk: self.query_chunk.unwrap_or(100_000).max(1),
        })
    }
}

#[cfg(target_arch = "wasm32")]
mod bindings;
#[cfg(target_arch = "wasm32")]
pub use bindings::*;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_resolve_and_reject() {
        let o: Options =
            serde_json::from_str(r#"{"numLatents": 16, "sampler": "euler", "steps": 3}"#).unwrap();
        let g = o.resolve(true).unwrap();
        assert_eq!(g.num_latents, 16);
        assert!(matches!(g.sampler, squadgen_nets::sampler::Sampler::Euler { steps: 3 }));
        let d: Options = serde_json::from_str(r#"{"sampler": "dopri5"}"#).unwrap();
        assert!(d.resolve(true).is_err());
        assert!(d.resolve(false).is_ok());
        let bad: Options = serde_json::from_str(r#"{"sampler": "rk4"}"#).unwrap();
        assert!(bad.resolve(false).unwrap_err().contains("rk4"));
        assert!(serde_json::from_str::<Options>(r#"{"stepz": 3}"#).is_err());
    }
}
