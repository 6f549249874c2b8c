//! Training of the three nets (paper §6 and §8; official-architecture.md for the losses and
//! settings): burn's autodiff over the same model code inference runs, parameters under the
//! official keys ([`params`]), the published losses ([`loss`]), AdamW with warm-up, cosine decay,
//! global-norm clipping and EMA ([`optim`]), dataset shards and seeded batches ([`data`]), and a
//! resumable run that writes checkpoints the inference loaders read ([`session`]).
//!
//! Order of a full training: `geom-ae` on surfaces, then `sq-vae` on layouts with the frozen
//! Geom-AE, then `sit` on the frozen SQ-VAE's latents.

pub mod checkpoint;
pub mod data;
pub mod loss;
pub mod optim;
pub mod params;
pub mod session;
#[cfg(test)]
mod tests;

pub use data::{Dataset, Sample};
pub use optim::OptimConfig;
pub use session::{Net, Session, StepRecord, TrainConfig};
