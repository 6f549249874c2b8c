//! Reduced-config forward timings on ndarray (or `SQUADGEN_BENCH_BACKEND=wgpu`), with seeded
//! random weights of the fixture config (`$SQUADGEN_SHARED/parity/reduced_config.json`, else
//! `../../../shared` from this crate). `cargo bench -p squadgen-nets --bench forward`.
//! Prints a Markdown table; also the analytic FLOPs of one released-SiT velocity evaluation.

use std::collections::BTreeMap;
use std::time::Instant;

use squadgen_nets::kl_ae::{JointVae, PointSet};
use squadgen_nets::noise::gaussian;
use squadgen_nets::sampler::{dopri5, Sampler};
use squadgen_nets::sit::{Sit, SitCondition};
use squadgen_nets::{device, BackendKind, Ctx, NetsConfig, Tensor, Weights};

fn median_ms(reps: usize, mut f: impl FnMut()) -> f64 {
    f(); // warm-up
    let mut v: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn sync<const D: usize>(t: Tensor<D>) {
    let _ = t.into_data();
}

fn main() {
    let shared =
        std::env::var_os("SQUADGEN_SHARED").map(std::path::PathBuf::from).unwrap_or_else(|| {
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared")
        });
    let text = std::fs::read_to_string(shared.join("parity/reduced_config.json"))
        .expect("reduced_config.json");
    let cfg = NetsConfig::from_json("reduced", &text).expect("config");
    let kind: BackendKind = std::env::var("SQUADGEN_BENCH_BACKEND")
        .unwrap_or_else(|_| "ndarray".into())
        .parse()
        .expect("backend");
    let ctx = Ctx::new(device(kind).expect("device"));
    let vae = JointVae::from_weights(
        Weights::random(&JointVae::spec(&cfg.sqvae).unwrap(), 1, &ctx),
        &cfg.sqvae,
    )
    .unwrap();
    let sit =
        Sit::from_weights(Weights::random(&Sit::spec(&cfg.sit).unwrap(), 2, &ctx), &cfg.sit, &ctx)
            .unwrap();
    let lat = vae.latent.as_ref().unwrap();
    println!("| stage (reduced config, {kind}) | tokens | median ms |\n|---|---|---|");
    for &n in &[64usize, 1024] {
        let m = 4 * n;
        let up = |shape: &[usize], seed: u64| ctx.upload::<3>("x", &gaussian(shape, seed)).unwrap();
        let set = |k: usize, keys: &[String], seed: u64| PointSet {
            xyz: up(&[1, k, 3], seed),
            features: keys
                .iter()
                .enumerate()
                .map(|(i, key)| {
                    let d = squadgen_nets::config::feature_dim(key).unwrap();
                    (key.clone(), up(&[1, k, d], seed + 1 + i as u64))
                })
                .collect::<BTreeMap<_, _>>(),
        };
        let fps = set(n, &cfg.sqvae.cond.in_keys, 10);
        let kv = set(m, &cfg.sqvae.cond.in_keys, 20);
        let reps = if n > 256 { 3 } else { 10 };
        let t = median_ms(reps, || sync(vae.geometry_code(&fps, &kv).unwrap().1));
        println!("| Geom-AE encode + last features ({m} context pts) | {n} | {t:.1} |");
        let (_, code) = vae.geometry_code(&fps, &kv).unwrap();
        let sfps = set(n, &lat.cfg.in_keys, 30);
        let skv = set(m, &lat.cfg.in_keys, 40);
        let t = median_ms(reps, || sync(lat.encode(&sfps, &skv, Some(code.clone())).unwrap().mean));
        println!("| SQ-VAE encode ({m} context pts) | {n} | {t:.1} |");
        let z = lat.encode(&sfps, &skv, Some(code.clone())).unwrap().mode();
        let mut qs = BTreeMap::new();
        qs.insert("xyz_query".to_string(), up(&[1, 1000, 3], 50));
        let t = median_ms(reps, || {
            for (_, v) in lat.decode(z.clone(), &qs).unwrap() {
                sync(v);
            }
        });
        println!("| SQ-VAE decode, 1000 queries | {n} | {t:.1} |");
        let cond = SitCondition {
            code: code.clone(),
            xyz: fps.xyz.clone(),
            normal: fps.features["normal"].clone(),
        };
        let prep = sit.prepare(&cond).unwrap();
        let x = up(&[1, n, cfg.sit.in_channels], 60);
        let tt = ctx.tensor::<1>(vec![0.3], vec![1]);
        let t = median_ms(reps, || sync(sit.forward(x.clone(), tt.clone(), &prep).unwrap()));
        println!("| SiT velocity (1 evaluation) | {n} | {t:.1} |");
        let mut evals = 0;
        let t = median_ms(if n > 256 { 1 } else { 3 }, || {
            let mut v = |x: &Tensor<3>, t: f64| -> squadgen_nets::Result<Tensor<3>> {
                sit.forward(x.clone(), ctx.tensor(vec![t as f32], vec![1]), &prep)
            };
            let Sampler::Dopri5 { atol, rtol, max_steps } = Sampler::default() else {
                unreachable!()
            };
            let (y, st) = dopri5(&mut v, x.clone(), 0.0, 1.0, atol, rtol, max_steps).unwrap();
            evals = st.evaluations;
            sync(y);
        });
        println!("| dopri5 sample ({evals} evaluations, random weights) | {n} | {t:.1} |");
    }
    let rel = NetsConfig::released().sit;
    for n in [1024usize, 4096, 8192] {
        println!(
            "released SiT, {n} tokens: {:.2} TFLOP per velocity evaluation",
            rel.velocity_flops(n) / 1e12
        );
    }
    // The released SiT (802M parameters, random weights): meant for a GPU (wgpu) run.
    if std::env::var("SQUADGEN_BENCH_RELEASED").ok().as_deref() == Some("1") {
        let sit =
            Sit::from_weights(Weights::random(&Sit::spec(&rel).unwrap(), 3, &ctx), &rel, &ctx)
                .unwrap();
        println!(
            "| released SiT velocity ({kind}) | tokens | median ms | TFLOP/s |\n|---|---|---|---|"
        );
        for n in [1024usize, 4096] {
            let up =
                |shape: &[usize], seed: u64| ctx.upload::<3>("x", &gaussian(shape, seed)).unwrap();
            let cond = SitCondition {
                code: up(&[1, n, rel.cond_dim], 1),
                xyz: up(&[1, n, 3], 2),
                normal: up(&[1, n, 3], 3),
            };
            let prep = sit.prepare(&cond).unwrap();
            let x = up(&[1, n, rel.in_channels], 4);
            let tt = ctx.tensor::<1>(vec![0.3], vec![1]);
            let t = median_ms(5, || sync(sit.forward(x.clone(), tt.clone(), &prep).unwrap()));
            println!(
                "| 1 evaluation | {n} | {t:.1} | {:.1} |",
                rel.velocity_flops(n) / (t * 1e-3) / 1e12
            );
        }
    }
}
