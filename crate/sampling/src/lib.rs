//! Sampling shared by the geometry crate (`squadgen`: CDF samples, noisy oracle fields) and the
//! networks crate (`squadgen-nets`: latent positions, initial noise), which cannot depend on each
//! other: farthest-point sampling as the published pipeline runs it ([`farthest_point_sampling`])
//! and standard normal numbers from a seeded generator ([`standard_normal_pair`]).

mod farthest;
mod normal;

pub use farthest::{farthest_point_sampling, farthest_point_sampling_reference, TooFewPoints};
pub use normal::{standard_normal_pair, standard_normals};
