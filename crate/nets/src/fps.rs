//! Farthest-point sampling of the latent positions, as torch_cluster `fps(random_start=False)`:
//! start at index 0, repeatedly take the point with the largest squared distance to the chosen set
//! (first index on ties; the sampler's home is `squadgen-sampling`, shared with the CDF stage).
//! When more samples than points are asked for, the published pipeline pads with random unused
//! points; here that padding is seeded. Reference: official-architecture.md §5.3.

use rand::{rngs::StdRng, seq::SliceRandom, SeedableRng};
use squadgen_sampling::farthest_point_sampling;

/// Indices of `n` farthest points (at most `points.len()`), first index 0.
pub fn farthest_points(points: &[[f32; 3]], n: usize) -> Vec<usize> {
    let n = n.min(points.len());
    // n ≤ points.len(), so the sampler cannot refuse.
    farthest_point_sampling(points, n)
        .map_or_else(|_| Vec::new(), |idx| idx.into_iter().map(|i| i as usize).collect())
}

/// Exactly `n` indices: FPS, then (if there are fewer points) seeded random repeats.
pub fn farthest_points_padded(points: &[[f32; 3]], n: usize, seed: u64) -> Vec<usize> {
    let mut idx = farthest_points(points, n);
    if idx.len() < n && !points.is_empty() {
        let mut rng = StdRng::seed_from_u64(seed);
        let pool: Vec<usize> = (0..points.len()).collect();
        while idx.len() < n {
            let mut p = pool.clone();
            p.shuffle(&mut rng);
            idx.extend(p.into_iter().take(n - idx.len()));
        }
    }
    idx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fps_on_a_line_picks_the_extremes_first() {
        let pts: Vec<[f32; 3]> = (0..11).map(|i| [i as f32, 0.0, 0.0]).collect();
        assert_eq!(farthest_points(&pts, 3), vec![0, 10, 5]);
        assert_eq!(farthest_points(&pts, 50).len(), 11);
        let padded = farthest_points_padded(&pts, 15, 1);
        assert_eq!(padded.len(), 15);
        assert_eq!(padded, farthest_points_padded(&pts, 15, 1), "padding must follow the seed");
    }
}
