//! Helpers for the unit tests (CPU context, seeded random host tensors, row permutations).

use rand::{rngs::StdRng, Rng, SeedableRng};

use crate::device::{device, BackendKind};
use crate::host::{Ctx, HostTensor};

/// An f32 context on the ndarray backend.
pub fn cpu_ctx() -> Ctx {
    Ctx::new(device(BackendKind::Ndarray).expect("tests need the ndarray feature"))
}

/// Uniform [-1, 1) values.
pub fn rand_host(shape: &[usize], seed: u64) -> HostTensor {
    let mut rng = StdRng::seed_from_u64(seed);
    let n = shape.iter().product();
    HostTensor { shape: shape.to_vec(), data: (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect() }
}

/// Reorders the token axis ([1, N, C] or [N, C]): out[i] = in[perm[i]].
pub fn permute_rows(h: &HostTensor, perm: &[usize]) -> HostTensor {
    let c = *h.shape.last().unwrap_or(&1);
    let mut data = Vec::with_capacity(h.len());
    for &p in perm {
        data.extend_from_slice(&h.data[p * c..(p + 1) * c]);
    }
    HostTensor { shape: h.shape.clone(), data }
}

/// Largest absolute difference.
pub fn max_abs_diff(a: &HostTensor, b: &HostTensor) -> f32 {
    assert_eq!(a.shape, b.shape);
    a.data.iter().zip(&b.data).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}
