//! Taubin smoothing of the initial ODE noise over the latent point set, as the published
//! `spatial_smoothing(..., use_taubin_smoothing=True)`: k nearest neighbours (self included) in the
//! 6-D space xyz ⊕ 0.1·normal found with kiddo, Gaussian weights with σ² = ring²·(squared distance
//! to the nearest non-self neighbour), normalised per point, then alternating λ/μ Jacobi updates
//! (λ = 0.4507499669, μ = −0.4720265626), no renormalisation afterwards.
//! Reference: official-architecture.md §4 (`sample_with_spatial_smoothing`).

use kiddo::float::kdtree::KdTree;
use kiddo::SquaredEuclidean;

use crate::error::{NetsError, Result};
use crate::host::HostTensor;

/// Taubin shrink factor (even iterations).
#[allow(clippy::excessive_precision)] // the published digits
pub const TAUBIN_LAMBDA: f32 = 0.4507499669;
/// Taubin inflate factor (odd iterations).
#[allow(clippy::excessive_precision)] // the published digits
pub const TAUBIN_MU: f32 = -0.4720265626;

/// Parameters of the smoothing (published defaults via [`Default`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaubinParams {
    /// Neighbours per point, self included.
    pub k: usize,
    /// σ = ring_size × distance to the nearest other point.
    pub ring_size: f32,
    /// Number of alternating λ/μ iterations.
    pub iterations: usize,
    /// Weight of the normal in the 6-D neighbour space.
    pub normal_weight: f32,
}

impl Default for TaubinParams {
    fn default() -> Self {
        Self { k: 32, ring_size: 2.0, iterations: 10, normal_weight: 0.1 }
    }
}

/// k-nearest-neighbour table: row-major [n, k] indices (self first) and squared distances.
#[derive(Debug, Clone, PartialEq)]
pub struct Knn {
    /// Neighbours per point.
    pub k: usize,
    /// Neighbour indices, sorted by distance.
    pub indices: Vec<usize>,
    /// Squared distances matching `indices`.
    pub sq_dist: Vec<f32>,
}

/// Concatenates xyz and `w`·normal into 6-D points.
pub fn points6(xyz: &[[f32; 3]], normal: &[[f32; 3]], w: f32) -> Vec<[f32; 6]> {
    xyz.iter().zip(normal).map(|(p, n)| [p[0], p[1], p[2], w * n[0], w * n[1], w * n[2]]).collect()
}

fn sq(a: &[f32; 6], b: &[f32; 6]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Exact k-NN by brute force (reference and fallback for degenerate inputs).
pub fn knn_brute(points: &[[f32; 6]], k: usize) -> Knn {
    let k = k.min(points.len());
    let mut indices = Vec::with_capacity(points.len() * k);
    let mut sq_dist = Vec::with_capacity(points.len() * k);
    let mut row: Vec<(f32, usize)> = Vec::with_capacity(points.len());
    for p in points {
        row.clear();
        row.extend(points.iter().enumerate().map(|(j, q)| (sq(p, q), j)));
        row.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(d, j) in &row[..k] {
            indices.push(j);
            sq_dist.push(d);
        }
    }
    Knn { k, indices, sq_dist }
}

const BUCKET: usize = 64;

/// k-NN through a kiddo k-d tree; falls back to brute force when many points share a coordinate
/// (kiddo's buckets cannot split such runs).
pub fn knn(points: &[[f32; 6]], k: usize) -> Knn {
    let n = points.len();
    let k = k.min(n);
    let degenerate = (0..6).any(|axis| {
        let mut v: Vec<u32> = points.iter().map(|p| p[axis].to_bits()).collect();
        v.sort_unstable();
        v.chunk_by(|a, b| a == b).any(|run| run.len() > BUCKET / 2)
    });
    if degenerate || n < 2 || u32::try_from(n).is_err() {
        return knn_brute(points, k);
    }
    let mut tree: KdTree<f32, u32, 6, BUCKET, u32> = KdTree::with_capacity(n);
    for (i, p) in points.iter().enumerate() {
        tree.add(p, i as u32);
    }
    let mut indices = Vec::with_capacity(n * k);
    let mut sq_dist = Vec::with_capacity(n * k);
    for (i, p) in points.iter().enumerate() {
        let mut nn: Vec<(f32, usize)> = tree
            .nearest_n::<SquaredEuclidean>(p, k)
            .into_iter()
            .map(|r| (r.distance, r.item as usize))
            .collect();
        // Put self first on distance ties with duplicates, as topk of a zero diagonal does.
        nn.sort_by(|a, b| {
            a.0.total_cmp(&b.0).then((a.1 != i).cmp(&(b.1 != i))).then(a.1.cmp(&b.1))
        });
        for (d, j) in nn {
            indices.push(j);
            sq_dist.push(d);
        }
    }
    Knn { k, indices, sq_dist }
}

/// Normalised Gaussian weights [n, k] of a k-NN table: w = exp(−d²/(2σ²)), σ² = ring²·d²[:, 1].
pub fn gaussian_weights(knn: &Knn, ring_size: f32) -> Vec<f32> {
    let k = knn.k;
    let mut w = vec![0.0f32; knn.sq_dist.len()];
    for (row, out) in knn.sq_dist.chunks(k).zip(w.chunks_mut(k)) {
        let nearest = if k > 1 { row[1] } else { 0.0 };
        // Coincident points would divide by zero (NaN in the reference); use the nearest
        // positive distance, or plain averaging when the whole neighbourhood coincides.
        let base = if nearest > 0.0 {
            nearest
        } else {
            row.iter().copied().find(|d| *d > 0.0).unwrap_or(1.0)
        };
        let s2 = ring_size * ring_size * base;
        let mut total = 0.0f32;
        for (o, d) in out.iter_mut().zip(row) {
            *o = (-d / (2.0 * s2)).exp();
            total += *o;
        }
        for o in out.iter_mut() {
            *o /= total;
        }
    }
    w
}

/// Applies `iterations` Taubin steps to `signal` ([n, c] row-major) over the weighted graph.
pub fn smooth_signal(
    knn: &Knn,
    weights: &[f32],
    signal: &[f32],
    c: usize,
    iterations: usize,
) -> Vec<f32> {
    let k = knn.k;
    let n = knn.indices.len() / k.max(1);
    let mut x = signal.to_vec();
    let mut avg = vec![0.0f32; n * c];
    for it in 0..iterations {
        let lam = if it % 2 == 0 { TAUBIN_LAMBDA } else { TAUBIN_MU };
        avg.iter_mut().for_each(|v| *v = 0.0);
        for p in 0..n {
            let a = &mut avg[p * c..(p + 1) * c];
            for j in 0..k {
                let q = knn.indices[p * k + j];
                let wq = weights[p * k + j];
                for (av, xv) in a.iter_mut().zip(&x[q * c..(q + 1) * c]) {
                    *av += wq * xv;
                }
            }
        }
        // Jacobi update: every point uses the previous iterate.
        for (xv, av) in x.iter_mut().zip(&avg) {
            *xv = lam * av + (1.0 - lam) * *xv;
        }
    }
    x
}

/// Smooths noise [B, N, C] (or [N, C]) over 6-D points [B, N, 6] (or [N, 6]).
pub fn taubin_smooth(
    points6: &HostTensor,
    noise: &HostTensor,
    p: &TaubinParams,
) -> Result<HostTensor> {
    let (b, n, c) = match noise.shape.as_slice() {
        [n, c] => (1, *n, *c),
        [b, n, c] => (*b, *n, *c),
        s => {
            return Err(NetsError::Shape {
                name: "noise".into(),
                got: s.to_vec(),
                expected: "[B, N, C]".into(),
            })
        }
    };
    if points6.len() != b * n * 6 {
        return Err(NetsError::Shape {
            name: "points6".into(),
            got: points6.shape.clone(),
            expected: format!("[{b}, {n}, 6]"),
        });
    }
    let mut out = Vec::with_capacity(noise.len());
    for bi in 0..b {
        let pts: Vec<[f32; 6]> = points6.data[bi * n * 6..(bi + 1) * n * 6]
            .chunks_exact(6)
            .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]])
            .collect();
        let sig = &noise.data[bi * n * c..(bi + 1) * n * c];
        if n < 2 {
            out.extend_from_slice(sig);
            continue;
        }
        let nn = knn(&pts, p.k);
        let w = gaussian_weights(&nn, p.ring_size);
        out.extend(smooth_signal(&nn, &w, sig, c, p.iterations));
    }
    HostTensor::new(noise.shape.clone(), out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::rand_host;

    fn cloud(n: usize, seed: u64) -> Vec<[f32; 6]> {
        let h = rand_host(&[n, 6], seed);
        h.data
            .chunks_exact(6)
            .map(|r| [r[0], r[1], r[2], r[3] * 0.1, r[4] * 0.1, r[5] * 0.1])
            .collect()
    }

    #[test]
    fn kiddo_matches_brute_force() {
        let pts = cloud(300, 1);
        let a = knn(&pts, 16);
        let b = knn_brute(&pts, 16);
        assert_eq!(a.indices, b.indices);
        for (x, y) in a.sq_dist.iter().zip(&b.sq_dist) {
            assert!((x - y).abs() <= 1e-6 * y.max(1.0));
        }
        assert!((0..300).all(|i| a.indices[i * 16] == i), "self must come first");
    }

    #[test]
    fn sparse_smoothing_equals_dense_matrix_iteration() {
        let n = 60;
        let c = 5;
        let pts = cloud(n, 2);
        let nn = knn(&pts, 8);
        let w = gaussian_weights(&nn, 2.0);
        let sig = rand_host(&[n, c], 3).data;
        let fast = smooth_signal(&nn, &w, &sig, c, 10);
        // dense W, then x ← λ W x + (1 − λ) x with f64 matrices
        let mut dense = vec![0.0f64; n * n];
        for p in 0..n {
            for j in 0..8 {
                dense[p * n + nn.indices[p * 8 + j]] += w[p * 8 + j] as f64;
            }
        }
        let mut x: Vec<f64> = sig.iter().map(|v| *v as f64).collect();
        for it in 0..10 {
            let lam = if it % 2 == 0 { TAUBIN_LAMBDA } else { TAUBIN_MU } as f64;
            let mut y = vec![0.0f64; n * c];
            for p in 0..n {
                for q in 0..n {
                    let wpq = dense[p * n + q];
                    if wpq != 0.0 {
                        for ch in 0..c {
                            y[p * c + ch] += wpq * x[q * c + ch];
                        }
                    }
                }
            }
            for i in 0..n * c {
                x[i] = lam * y[i] + (1.0 - lam) * x[i];
            }
        }
        let err = fast.iter().zip(&x).map(|(a, b)| (*a as f64 - b).abs()).fold(0.0, f64::max);
        assert!(err < 1e-5, "max err {err}");
        // rows of W sum to one, and the smoothing really changed the signal
        for p in 0..n {
            let s: f64 = dense[p * n..(p + 1) * n].iter().sum();
            assert!((s - 1.0).abs() < 1e-5);
        }
        assert!(fast.iter().zip(&sig).any(|(a, b)| (a - b).abs() > 1e-3));
    }

    #[test]
    fn coincident_points_do_not_produce_nan() {
        let pts = vec![[0.0f32; 6]; 40];
        let h = HostTensor::new(vec![40, 6], pts.iter().flatten().copied().collect()).unwrap();
        let noise = rand_host(&[1, 40, 3], 5);
        let out = taubin_smooth(&h, &noise, &TaubinParams::default()).unwrap();
        assert!(out.data.iter().all(|v| v.is_finite()));
        assert!(taubin_smooth(&h, &rand_host(&[1, 39, 3], 5), &TaubinParams::default()).is_err());
    }
}
