//! Seeded Gaussian noise on the fields, between the field source and face clustering (paper
//! section 6.4): the round trip ([`super::roundtrip`](mod@super::roundtrip), `squadgen roundtrip
//! --noise`) adds it to the oracle's exact CDF and DCDF to check that extraction tolerates
//! fields that are not exact.

use super::{ExtractError, FieldSource, FieldValue};
use glam::DVec3;
use rand::rngs::StdRng;
use rand::SeedableRng;
use squadgen_sampling::standard_normal_pair;

/// A field source with seeded Gaussian noise of standard deviation `sigma` added to CDF and
/// DCDF, clamped to [0, 1] as QuadExtraction clamps file values; offsets are passed through.
pub struct NoisySource<'a> {
    /// The exact fields.
    pub inner: &'a dyn FieldSource,
    /// Standard deviation of the noise.
    pub sigma: f64,
    /// Seed of the generator (the same seed and queries give the same values).
    pub seed: u64,
}

impl FieldSource for NoisySource<'_> {
    fn fields(&self, points: &[DVec3]) -> Result<Vec<FieldValue>, ExtractError> {
        let mut values = self.inner.fields(points)?;
        if self.sigma > 0.0 {
            let mut rng = StdRng::seed_from_u64(self.seed);
            for v in &mut values {
                let (a, b) = standard_normal_pair(&mut rng);
                v.cdf = (v.cdf + self.sigma * a).clamp(0.0, 1.0);
                v.dcdf = (v.dcdf + self.sigma * b).clamp(0.0, 1.0);
            }
        }
        Ok(values)
    }
}
