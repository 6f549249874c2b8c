//! The blockwise (online-softmax) attention kernel equals the plain one on seeded random inputs:
//! self- and cross-attention (M ≠ N), block sizes that leave ragged last blocks in the query and
//! the key dimension, one-block and one-row extremes, peaked scores that exercise the rescaling.
//! On ndarray always; on wgpu too with `SQUADGEN_WGPU=1` (CI sets it).

use squadgen_nets::attention::{self, blockwise, choose, plain, Blocks, Kernel};
use squadgen_nets::noise::gaussian;
use squadgen_nets::{Ctx, HostTensor, Tensor};

/// Relative tolerance of the acceptance criterion (f32).
const TOL: f32 = 1e-5;

/// max |a − b| / max |b|.
fn rel_diff(a: Tensor<4>, b: Tensor<4>) -> f32 {
    let a = HostTensor::from_tensor(a).unwrap();
    let b = HostTensor::from_tensor(b).unwrap();
    assert_eq!(a.shape, b.shape);
    let scale = b.data.iter().fold(0.0f32, |m, x| m.max(x.abs()));
    let diff = a.data.iter().zip(&b.data).fold(0.0f32, |m, (x, y)| m.max((x - y).abs()));
    diff / scale
}

/// (B, heads, N, M, d, blocks to try).
type Case = (usize, usize, usize, usize, usize, &'static [(usize, usize)]);

const CASES: [Case; 4] = [
    // self-attention, N = M = 37: ragged in both dimensions, one block, one row, blocks > N
    (2, 3, 37, 37, 16, &[(8, 16), (16, 7), (37, 37), (1, 1), (64, 64), (5, 36)]),
    // cross-attention, fewer queries than keys
    (1, 2, 29, 75, 8, &[(8, 16), (29, 75), (30, 10), (7, 100)]),
    // cross-attention, more queries than keys, one head as in the autoencoders' decoder
    (1, 1, 130, 24, 32, &[(64, 5), (128, 24), (13, 23)]),
    // exact multiples (no ragged block)
    (1, 4, 64, 128, 16, &[(16, 32), (32, 64)]),
];

fn check_backend(ctx: &Ctx, label: &str) {
    for (i, &(b, h, n, m, d, blocks)) in CASES.iter().enumerate() {
        let seed = 100 * i as u64;
        let q: Tensor<4> = ctx.upload("q", &gaussian(&[b, h, n, d], seed)).unwrap();
        let k: Tensor<4> = ctx.upload("k", &gaussian(&[b, h, m, d], seed + 1)).unwrap();
        let v: Tensor<4> = ctx.upload("v", &gaussian(&[b, h, m, d], seed + 2)).unwrap();
        // scale 1 with d ≥ 8: scores of std √d, so softmax rows are peaked and the running max
        // changes between key blocks; scale d^-1/2 is the models' softer case.
        for scale in [1.0, (d as f64).powf(-0.5)] {
            let oracle = plain(q.clone(), k.clone(), v.clone(), scale);
            for &(queries, keys) in blocks {
                let got =
                    blockwise(q.clone(), k.clone(), v.clone(), scale, Blocks { queries, keys });
                let rel = rel_diff(got, oracle.clone());
                println!("{label} B{b} h{h} N{n} M{m} d{d} scale {scale:.3} blocks {queries}×{keys}: rel {rel:.2e}");
                assert!(
                    rel <= TOL,
                    "{label}: case {i} blocks {queries}×{keys} scale {scale}: rel {rel:e}"
                );
            }
        }
    }
}

fn check_layer_path(ctx: &Ctx, label: &str) {
    // scaled_dot_product (the layers' entry point) under a forced blockwise kernel equals the
    // plain one, heads split and merged alike.
    let (b, n, m, heads, d) = (2, 45, 70, 4, 8);
    let q: Tensor<3> = ctx.upload("q", &gaussian(&[b, n, heads * d], 7)).unwrap();
    let k: Tensor<3> = ctx.upload("k", &gaussian(&[b, m, heads * d], 8)).unwrap();
    let v: Tensor<3> = ctx.upload("v", &gaussian(&[b, m, heads * d], 9)).unwrap();
    let run = |kernel| {
        attention::with_kernel(kernel, || {
            attention::scaled_dot_product(q.clone(), k.clone(), v.clone(), heads, 0.5)
        })
        .unsqueeze::<4>()
    };
    let blocked = run(Kernel::Blockwise(Blocks { queries: 16, keys: 32 }));
    let rel = rel_diff(blocked, run(Kernel::Plain));
    assert!(rel <= TOL, "{label}: scaled_dot_product blockwise vs plain: rel {rel:e}");
}

#[test]
fn blockwise_attention_equals_plain_on_ndarray() {
    let ctx = Ctx::new(squadgen_nets::device(squadgen_nets::BackendKind::Ndarray).unwrap());
    check_backend(&ctx, "ndarray");
    check_layer_path(&ctx, "ndarray");
}

#[test]
fn blockwise_attention_equals_plain_on_wgpu() {
    if std::env::var("SQUADGEN_WGPU").ok().as_deref() != Some("1") {
        eprintln!("SKIPPED: wgpu attention runs only with SQUADGEN_WGPU=1 (CI sets it)");
        return;
    }
    let dev = squadgen_nets::device(squadgen_nets::BackendKind::Wgpu)
        .expect("SQUADGEN_WGPU=1 but no wgpu adapter (or no `wgpu` feature)");
    let ctx = Ctx::new(dev);
    check_backend(&ctx, "wgpu");
    check_layer_path(&ctx, "wgpu");
}

#[test]
fn the_kernel_choice_bounds_the_score_block() {
    // Small attentions (fixtures, the compact model) stay plain.
    assert_eq!(choose(1, 2, 64, 64), Kernel::Plain);
    assert_eq!(choose(1, 4, 256, 256), Kernel::Plain);
    // Released sizes: SiT 16 heads, SQ-VAE decoder 8 heads, the 1-head query cross-attention of a
    // 100k-point chunk; every block holds at most SCORE_BLOCK scores and KEY_BLOCK keys.
    for (b, h, n, m) in
        [(1, 16, 8192, 8192), (1, 8, 4096, 4096), (1, 1, 100_000, 8192), (2, 16, 3000, 1000)]
    {
        let Kernel::Blockwise(bl) = choose(b, h, n, m) else {
            panic!("{b}×{h}×{n}×{m} should be blockwise");
        };
        assert!(bl.keys <= attention::KEY_BLOCK.min(m) && bl.queries <= n, "{bl:?}");
        assert!(b * h * bl.queries * bl.keys <= attention::SCORE_BLOCK, "{bl:?}");
        assert!(bl.queries >= 64, "{bl:?}: query blocks this small waste launches");
    }
    // A forced kernel wins on this thread and is restored afterwards.
    let forced = Kernel::Blockwise(Blocks { queries: 3, keys: 5 });
    assert_eq!(attention::with_kernel(forced, || choose(1, 1, 2, 2)), forced);
    assert_eq!(choose(1, 1, 2, 2), Kernel::Plain);
}
