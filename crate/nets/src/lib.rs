//! SQuadGen networks in burn: the published Geom-AE and SQ-VAE (KL autoencoders) and SQ-Diffuse
//! (SiT velocity model), with checkpoint loading under the official key names, the published
//! samplers (dopri5, plus Euler/Heun), Taubin-smoothed initial noise, farthest-point sampling, and
//! a parity harness against fixtures made with the official code. One code path serves every
//! backend: burn 0.22 picks the backend at run time from its `Device` (see [`device`]).
//!
//! Pipeline: [`fps`] picks latent positions → [`kl_ae::JointVae::geometry_code`] (Geom-AE) →
//! [`noise`] + [`taubin`] → [`sampler`] over [`sit::Sit`] → [`sit::Sit::denormalize`] →
//! SQ-VAE [`kl_ae::KlAutoEncoder::decode`] at query points.

pub mod attention;
pub mod config;
pub mod device;
pub mod embed;
pub mod error;
pub mod fps;
pub mod host;
pub mod info;
pub mod kl_ae;
pub mod layers;
pub mod load;
pub mod noise;
pub mod parity;
pub mod pipeline;
pub mod sampler;
pub mod sit;
pub mod taubin;
#[cfg(test)]
mod test_util;
#[cfg(feature = "train")]
pub mod train;

pub use burn::tensor::{DType, Device, Tensor};
pub use config::{JointConfig, NetsConfig, SitConfig, VaeConfig};
pub use device::{device, BackendKind};
pub use error::{KeyMismatch, NetsError, Result};
pub use host::{Ctx, HostTensor};
pub use info::{nets_info, NetsInfo};
pub use load::{Precision, SpecList, Weights, WeightsBuilder};
pub use parity::{run_parity, Fixtures, ParityReport};
