//! Standard normal numbers by the Box–Muller transform, so that seeded noise needs no
//! distribution crate: two uniform numbers give two independent normal ones.

use rand::Rng;

/// Two independent standard normal numbers.
pub fn standard_normal_pair(rng: &mut impl Rng) -> (f64, f64) {
    // 1 − U lies in (0, 1], so the logarithm is finite.
    let u = 1.0 - rng.gen::<f64>();
    let v = rng.gen::<f64>();
    let r = (-2.0 * u.ln()).sqrt();
    let a = std::f64::consts::TAU * v;
    (r * a.cos(), r * a.sin())
}

/// `n` standard normal numbers (both numbers of every pair used, in order).
pub fn standard_normals(rng: &mut impl Rng, n: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(n + 1);
    while out.len() < n {
        let (a, b) = standard_normal_pair(rng);
        out.extend([a as f32, b as f32]);
    }
    out.truncate(n);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, SeedableRng};

    #[test]
    fn seeded_with_unit_moments() {
        let a = standard_normals(&mut StdRng::seed_from_u64(3), 20_001);
        assert_eq!(a.len(), 20_001);
        assert_eq!(a, standard_normals(&mut StdRng::seed_from_u64(3), 20_001));
        assert_ne!(a, standard_normals(&mut StdRng::seed_from_u64(4), 20_001));
        let n = a.len() as f64;
        let mean = a.iter().map(|&v| v as f64).sum::<f64>() / n;
        let var = a.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n;
        let within_one = a.iter().filter(|v| v.abs() < 1.0).count() as f64 / n;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.03, "mean {mean} var {var}");
        // P(|Z| < 1) = 0.6827 for a standard normal.
        assert!((within_one - 0.6827).abs() < 0.01, "{within_one}");
    }

    #[test]
    fn pairs_are_uncorrelated() {
        let mut rng = StdRng::seed_from_u64(7);
        let pairs: Vec<(f64, f64)> = (0..20_000).map(|_| standard_normal_pair(&mut rng)).collect();
        let r = pairs.iter().map(|(a, b)| a * b).sum::<f64>() / pairs.len() as f64;
        assert!(r.abs() < 0.03, "{r}");
    }
}
