//! Seeded Gaussian noise for the sampler's initial state. The published code draws from torch's
//! generator (`StackedRandomGenerator`, seed = generation index); that stream cannot be reproduced
//! bit for bit outside torch, so squadgen uses its own seeded generator (same distribution).

use rand::{rngs::StdRng, SeedableRng};

use crate::host::HostTensor;
use squadgen_sampling::standard_normals;

/// Standard normal noise of the given shape from `seed`.
pub fn gaussian(shape: &[usize], seed: u64) -> HostTensor {
    let mut rng = StdRng::seed_from_u64(seed);
    let n = shape.iter().product();
    HostTensor { shape: shape.to_vec(), data: standard_normals(&mut rng, n) }
}

#[cfg(test)]
mod tests {
    #[test]
    fn seeded_and_standard() {
        let a = super::gaussian(&[1, 1000, 8], 3);
        assert_eq!(a, super::gaussian(&[1, 1000, 8], 3));
        assert_ne!(a, super::gaussian(&[1, 1000, 8], 4));
        let m: f64 = a.data.iter().map(|v| *v as f64).sum::<f64>() / a.len() as f64;
        let v: f64 = a.data.iter().map(|x| (*x as f64 - m).powi(2)).sum::<f64>() / a.len() as f64;
        assert!(m.abs() < 0.05 && (v - 1.0).abs() < 0.05, "mean {m} var {v}");
    }
}
