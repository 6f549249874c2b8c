//! Farthest-point sampling as the published pipeline runs it (torch_cluster `fps` with
//! `random_start=False`, `sample_points_on_mesh` in squadgen/util/util.py): start at index 0,
//! then repeatedly take the point farthest from those taken, keeping a running array of each
//! point's squared distance to the taken set. Ties go to the lowest index (argmax order).

use super::CdfError;

/// Indices of `k` farthest-point samples of `points`, the first being 0.
pub fn farthest_point_sampling(points: &[[f32; 3]], k: usize) -> Result<Vec<u32>, CdfError> {
    if k > points.len() {
        return Err(CdfError::TooFewSamples { requested: k, available: points.len() });
    }
    let mut taken = Vec::with_capacity(k);
    if k == 0 {
        return Ok(taken);
    }
    let mut min_d2 = vec![f32::INFINITY; points.len()];
    let mut cur = 0usize;
    for _ in 0..k {
        taken.push(cur as u32);
        let c = points[cur];
        let (mut best, mut best_d) = (0usize, -1.0f32);
        for (i, (p, d)) in points.iter().zip(min_d2.iter_mut()).enumerate() {
            let (dx, dy, dz) = (p[0] - c[0], p[1] - c[1], p[2] - c[2]);
            let d2 = dx * dx + dy * dy + dz * dz;
            if d2 < *d {
                *d = d2;
            }
            if *d > best_d {
                best_d = *d;
                best = i;
            }
        }
        cur = best;
    }
    Ok(taken)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_the_extremes_of_a_line_first() {
        let pts: Vec<[f32; 3]> = (0..11).map(|i| [i as f32, 0.0, 0.0]).collect();
        let idx = farthest_point_sampling(&pts, 4).unwrap();
        // Start 0, farthest 10, then the middle 5; then 2, 3, 7 and 8 are all 2 away from the
        // taken set, and the lowest index wins.
        assert_eq!(idx, vec![0, 10, 5, 2]);
        assert!(farthest_point_sampling(&pts, 12).is_err());
    }

    #[test]
    fn matches_brute_force_definition() {
        let mut s = 12345u32;
        let mut r = || {
            s = s.wrapping_mul(1664525).wrapping_add(1013904223);
            (s >> 8) as f32 / (1u32 << 24) as f32
        };
        let pts: Vec<[f32; 3]> = (0..300).map(|_| [r(), r(), r()]).collect();
        let idx = farthest_point_sampling(&pts, 40).unwrap();
        let d2 = |a: [f32; 3], b: [f32; 3]| (0..3).map(|k| (a[k] - b[k]) * (a[k] - b[k])).sum::<f32>();
        for s in 1..idx.len() {
            let dist = |i: usize| idx[..s].iter().map(|&j| d2(pts[i], pts[j as usize])).fold(f32::INFINITY, f32::min);
            let best = (0..pts.len()).map(dist).fold(0.0, f32::max);
            assert_eq!(dist(idx[s] as usize), best);
        }
    }
}
