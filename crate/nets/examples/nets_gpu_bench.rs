//! GPU timings of the released SiT (802M parameters, seeded random weights): one velocity
//! evaluation and one full generation (FPS → Geom-AE → Taubin noise → dopri5 over the SiT →
//! SQ-VAE decode) at 4096 and 8192 tokens, in f32 or f16, with the achieved TFLOP/s of the SiT
//! work. Meant for a machine with a GPU (`crate/nets/bench/gpu.sh` runs f32 and f16).
//!
//! ```text
//! nets_gpu_bench [--backend wgpu|ndarray] [--precision f32|f16-weights|f16] [--tokens 4096,8192]
//!                [--reps 5] [--generate 1] [--queries 200000] [--steps 0]
//! ```
//!
//! `--steps 0` samples with the published dopri5 (random weights make its step count arbitrary,
//! so the generation's TFLOP/s counts the evaluations it made); `--steps K` uses K Heun steps,
//! and all-f16 runs take 25 Heun steps by default (dopri5 does not run in f16 activations).

use std::time::Instant;

use squadgen_nets::kl_ae::JointVae;
use squadgen_nets::pipeline::{generate, GenerateOptions};
use squadgen_nets::sampler::Sampler;
use squadgen_nets::sit::{Sit, SitCondition};
use squadgen_nets::{device, BackendKind, Ctx, NetsConfig, Precision, Tensor, Weights};

/// Command-line options.
struct Opts {
    backend: BackendKind,
    precision: Precision,
    tokens: Vec<usize>,
    reps: usize,
    generate: bool,
    queries: usize,
    steps: usize,
}

fn parse() -> Opts {
    let mut o = Opts {
        backend: BackendKind::Wgpu,
        precision: Precision::F32,
        tokens: vec![4096, 8192],
        reps: 5,
        generate: true,
        queries: 200_000,
        steps: 0,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    for pair in args.chunks(2) {
        let v = pair.get(1).unwrap_or_else(|| panic!("{} needs a value", pair[0]));
        match pair[0].as_str() {
            "--backend" => o.backend = v.parse().expect("backend"),
            "--precision" => o.precision = v.parse().expect("precision"),
            "--tokens" => o.tokens = v.split(',').map(|t| t.parse().expect("tokens")).collect(),
            "--reps" => o.reps = v.parse().expect("reps"),
            "--generate" => o.generate = v != "0",
            "--queries" => o.queries = v.parse().expect("queries"),
            "--steps" => o.steps = v.parse().expect("steps"),
            other => panic!("unknown option {other}"),
        }
    }
    o
}

/// Median seconds of `reps` runs after one warm-up (shader compilation, autotuning).
fn median_s(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut v: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `count` points on the unit sphere (golden-angle spiral) with their outward normals.
fn sphere(count: usize) -> Vec<[f32; 3]> {
    (0..count)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / count as f64;
            let r = (1.0 - z * z).sqrt();
            let a = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
            [(r * a.cos()) as f32, (r * a.sin()) as f32, z as f32]
        })
        .collect()
}

fn velocity_row(o: &Opts, ctx: &Ctx, sit: &Sit, n: usize) {
    let c = &sit.cfg;
    let (cond, x, t) = SitCondition::random_velocity_inputs(ctx, c, n).expect("inputs");
    let prep = sit.prepare(&cond).expect("prepare");
    let sync = |y: Tensor<3>| {
        let _ = y.into_data();
    };
    let s = median_s(o.reps, || sync(sit.forward(x.clone(), t.clone(), &prep).unwrap()));
    let flops = c.velocity_flops(n);
    println!(
        "| velocity, 1 evaluation | {:?} | {n} | {:.1} | {:.2} | {:.2} |",
        o.precision,
        s * 1e3,
        flops / 1e12,
        flops / s / 1e12
    );
}

fn generation_row(o: &Opts, ctx: &Ctx, vae: &JointVae, sit: &Sit, n: usize) {
    let pts = sphere(8 * n);
    let queries: Vec<[f32; 3]> = sphere(o.queries).iter().map(|p| p.map(|v| 0.9 * v)).collect();
    // dopri5 cannot control its error in f16 activations (crate/nets/BENCHMARKS.md), so the
    // all-f16 generation takes 25 Heun steps unless --steps says otherwise.
    let steps = if o.steps == 0 && o.precision == Precision::F16 { 25 } else { o.steps };
    let sampler = if steps == 0 { Sampler::default() } else { Sampler::Heun { steps } };
    let opt = GenerateOptions { num_latents: n, sampler, ..GenerateOptions::default() };
    let t = Instant::now();
    let g = generate(ctx, vae, sit, &pts, &pts, &queries, &opt).expect("generate");
    let s = t.elapsed().as_secs_f64();
    let flops = g.stats.evaluations as f64 * sit.cfg.velocity_flops(n);
    println!(
        "| generation ({} evaluations, {} queries; first run, compiles included) | {:?} | {n} | {:.1} | {:.2} | {:.2} |",
        g.stats.evaluations,
        o.queries,
        o.precision,
        s * 1e3,
        flops / 1e12,
        flops / s / 1e12
    );
}

fn main() {
    let o = parse();
    let ctx = Ctx::with_precision(device(o.backend).expect("device"), o.precision);
    let cfg = NetsConfig::released();
    let sit =
        Sit::from_weights(Weights::random(&Sit::spec(&cfg.sit).unwrap(), 3, &ctx), &cfg.sit, &ctx)
            .expect("SiT");
    let vae = o.generate.then(|| {
        let spec = JointVae::spec(&cfg.sqvae).unwrap();
        JointVae::from_weights(Weights::random(&spec, 1, &ctx), &cfg.sqvae).expect("VAE")
    });
    println!("released SiT on {} ({:?})", o.backend, o.precision);
    println!("| stage | precision | tokens | ms | TFLOP | TFLOP/s |\n|---|---|---|---|---|---|");
    for &n in &o.tokens {
        velocity_row(&o, &ctx, &sit, n);
        if let Some(vae) = &vae {
            generation_row(&o, &ctx, vae, &sit, n);
        }
    }
}
