//! Training checks on a tiny configuration: each loss's gradient against central finite
//! differences, a seeded 50-step run whose loss falls, and a resumed run that continues the same
//! curve. Data: spheres with smooth synthetic fields (the real shards are tested in the main crate).

use std::collections::BTreeMap;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use squadgen_sampling::{farthest_point_sampling, standard_normals};

use super::data::{Dataset, Sample};
use super::params::Params;
use super::session::{pick_batch, Net, Session, TrainConfig};
use crate::config::{NetsConfig, SQVAE_IN_KEYS};
use crate::device::{device, BackendKind};
use crate::host::{Ctx, HostTensor};
use crate::kl_ae::JointVae;

fn autodiff_ctx() -> Ctx {
    Ctx::new(device(BackendKind::Ndarray).expect("ndarray").autodiff())
}

/// The released structure at toy sizes: D = 32, one layer, 16 latents.
fn tiny_nets() -> NetsConfig {
    let mut c = NetsConfig::compact();
    for v in [&mut c.geom_ae.cond, &mut c.sqvae.cond] {
        v.dim = 32;
        v.depth = 1;
        v.latent_dim = 8;
        v.heads = 2;
        v.dim_head = 16;
    }
    if let Some(l) = c.sqvae.latent.as_mut() {
        l.dim = 32;
        l.depth = 1;
        l.latent_dim = 8;
        l.heads = 2;
        l.dim_head = 16;
        l.geom_code_dim = Some(32);
    }
    c.sit.depth = 1;
    c.sit.heads = 2;
    c.sit.head_dim = 16;
    c.sit.in_channels = 8;
    c.sit.cond_dim = 32;
    c.sit.target_mu = vec![0.0; 8];
    c.sit.target_std = vec![1.0; 8];
    c.num_latents = 16;
    c
}

fn tiny_run(net: Net, steps: usize) -> TrainConfig {
    let mut cfg = TrainConfig::new(net, steps, 2, 16, 3);
    cfg.udf_queries = [48, 48, 16];
    cfg.field_queries = 64;
    cfg.optim.lr = 3e-3;
    cfg.optim.lr_min = 3e-4;
    cfg.optim.warmup_steps = 2;
    cfg
}

/// A sphere of radius `r` sampled at `p` points, with fields that vary smoothly over it.
fn sphere_sample(p: usize, r: f32, seed: u64) -> Sample {
    let mut rng = StdRng::seed_from_u64(seed);
    let dirs: Vec<[f32; 3]> = standard_normals(&mut rng, 3 * p)
        .chunks_exact(3)
        .map(|v| {
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-6);
            [v[0] / n, v[1] / n, v[2] / n]
        })
        .collect();
    let xyz: Vec<[f32; 3]> = dirs.iter().map(|d| d.map(|c| c * r)).collect();
    let mut surface = BTreeMap::new();
    surface.insert("xyz".to_string(), xyz.concat());
    surface.insert("normal".to_string(), dirs.concat());
    for (i, key) in SQVAE_IN_KEYS.iter().enumerate() {
        if *key == "normal" {
            continue;
        }
        let w = crate::config::feature_dim(key).unwrap_or(3);
        let phase = i as f32;
        let v: Vec<f32> = dirs
            .iter()
            .flat_map(|d| (0..w).map(move |c| 0.5 + 0.5 * (3.0 * d[c % 3] + phase).sin()))
            .collect();
        surface.insert(key.to_string(), v);
    }
    let fps = farthest_point_sampling(&xyz, p).expect("enough points");
    let q = p / 2;
    let mut near_x = Vec::new();
    let mut near_d = Vec::new();
    let mut box_x = Vec::new();
    let mut box_d = Vec::new();
    for i in 0..q {
        let d = dirs[i];
        // Near points 0.02 to 0.3 off the surface: a contrast the tiny net can learn in 50 steps.
        let t: f32 = rng.gen_range(0.02..0.3) * if i % 2 == 0 { 1.0 } else { -1.0 };
        near_x.extend(d.map(|c| c * (r + t)));
        near_d.push(t.abs());
        let b: [f32; 3] = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
        let len = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
        box_x.extend(b);
        box_d.push((len - r).abs());
    }
    Sample {
        source: format!("sphere:{seed}"),
        surface,
        points: p,
        fps,
        near: (near_x, near_d),
        bbox: (box_x, box_d),
        charts: 6,
    }
}

fn tiny_data() -> Dataset {
    Dataset { samples: (0..4).map(|i| sphere_sample(96, 0.5 + 0.1 * i as f32, i)).collect() }
}

/// Parameters drawn at random (the published init zeroes the output heads, which would make
/// most gradients zero and the check vacuous).
fn random_params(session: &mut Session, seed: u64, ctx: &Ctx) {
    let mut rng = StdRng::seed_from_u64(seed);
    let host: BTreeMap<String, HostTensor> = session
        .params()
        .to_host()
        .unwrap()
        .into_iter()
        .map(|(k, h)| {
            let fan_in = if h.shape.len() >= 2 { h.shape[1] } else { 4 };
            let scale = 1.0 / (fan_in as f32).sqrt();
            let data = standard_normals(&mut rng, h.len()).iter().map(|v| v * scale).collect();
            (k, HostTensor { shape: h.shape, data })
        })
        .collect();
    *session.params_mut() = Params::from_host(host, ctx);
}

/// Frozen nets for the SQ-VAE and SiT runs: the tiny joint VAE at random weights.
fn frozen_joint(nets: &NetsConfig) -> BTreeMap<String, HostTensor> {
    let specs = JointVae::spec(&nets.sqvae).unwrap();
    let mut rng = StdRng::seed_from_u64(11);
    specs
        .specs
        .iter()
        .map(|s| {
            let fan_in = if s.shape.len() >= 2 { s.shape[1] } else { 4 };
            let scale = 1.0 / (fan_in as f32).sqrt();
            let data = standard_normals(&mut rng, s.numel()).iter().map(|v| v * scale).collect();
            (s.key.clone(), HostTensor { shape: s.shape.clone(), data })
        })
        .collect()
}

fn session(net: Net, steps: usize, dir: &std::path::Path, ctx: &Ctx) -> Session {
    let nets = tiny_nets();
    let cond = (net != Net::GeomAe).then(|| frozen_joint(&nets));
    Session::start(tiny_run(net, steps), nets, cond, &tiny_data(), dir, ctx).unwrap()
}

/// Loss at the current parameters with a fixed batch and noise.
fn loss_at(s: &Session, data: &Dataset) -> (f64, burn::tensor::Gradients) {
    let mut rng = StdRng::seed_from_u64(99);
    let batch = pick_batch(data, 2, &mut rng).unwrap();
    let loss = s.loss(&batch, &mut rng).unwrap();
    let v = HostTensor::from_tensor(loss.total.clone().inner()).unwrap().data[0] as f64;
    (v, loss.total.backward())
}

fn gradient_check(net: Net) {
    let ctx = autodiff_ctx();
    let dir = tempdir(&format!("grad-{net:?}"));
    let mut s = session(net, 10, &dir, &ctx);
    random_params(&mut s, 5, &ctx);
    let data = tiny_data();
    let (_, grads) = loss_at(&s, &data);
    let mut checked = 0;
    let keys: Vec<String> = s.params().iter().map(|(k, _)| k.clone()).collect();
    // A spread of parameters: every fifth key, then the entries with the largest gradients.
    for key in keys.iter().step_by(5) {
        let p = s.params().iter().find(|(k, _)| *k == key).unwrap().1.clone();
        let Some(g) = p.value.grad(&grads) else { continue };
        let g = HostTensor::from_tensor(g).unwrap();
        let base = HostTensor::from_tensor(p.value.clone().inner()).unwrap();
        let mut order: Vec<usize> = (0..g.len()).collect();
        order.sort_by(|&a, &b| g.data[b].abs().total_cmp(&g.data[a].abs()));
        for &i in order.iter().take(2) {
            if g.data[i].abs() < 1e-4 {
                continue;
            }
            let h = 1e-2f32;
            let mut eval = |delta: f32| {
                let mut v = base.data.clone();
                v[i] += delta;
                let t = ctx.tensor::<1>(v, vec![base.len()]);
                s.params_mut().set(key, t);
                loss_at(&s, &data).0
            };
            let fd = (eval(h) - eval(-h)) / (2.0 * h as f64);
            eval(0.0);
            let ad = g.data[i] as f64;
            assert!(
                (fd - ad).abs() <= 0.05 * ad.abs().max(fd.abs()) + 2e-3,
                "{net:?} {key}[{i}]: autodiff {ad:.6}, finite differences {fd:.6}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 6, "{net:?}: only {checked} gradient entries were checked");
}

fn tempdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("squadgen-train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn geom_ae_gradient_matches_finite_differences() {
    gradient_check(Net::GeomAe);
}

#[test]
fn sq_vae_gradient_matches_finite_differences() {
    gradient_check(Net::SqVae);
}

#[test]
fn sit_gradient_matches_finite_differences() {
    gradient_check(Net::Sit);
}

#[test]
fn fifty_seeded_steps_lower_the_geom_ae_loss_and_resume_continues_the_curve() {
    let ctx = autodiff_ctx();
    let data = tiny_data();
    let dir = tempdir("fifty");
    let mut s = session(Net::GeomAe, 50, &dir, &ctx);
    // Measured on one fixed batch (shapes, queries and noise), before and after.
    let before = loss_at(&s, &data).0;
    let mut losses = Vec::new();
    for _ in 0..50 {
        losses.push(s.train_step(&data).unwrap().loss);
        if s.step_index() == 40 {
            s.save().unwrap();
        }
    }
    let after = loss_at(&s, &data).0;
    assert!(after < 0.8 * before, "the fixed-batch loss fell from {before:.4} to {after:.4} only");
    // Resumed at step 40, the run repeats steps 40..50 (same batches, noise and state).
    let mut r = Session::resume(&dir, None, &ctx).unwrap();
    assert_eq!(r.step_index(), 40);
    for step in 40..50 {
        let l = r.train_step(&data).unwrap().loss;
        assert!(
            (l - losses[step]).abs() <= 1e-5 * losses[step].abs(),
            "step {step}: {l} vs {}",
            losses[step]
        );
    }
    let csv = std::fs::read_to_string(dir.join("loss.csv")).unwrap();
    assert_eq!(csv.lines().count(), 51, "one header and 50 rows after the resume");
    let ckpt = super::checkpoint::read_safetensors(&dir.join("geom_ae.safetensors")).unwrap().0;
    assert!(ckpt.keys().all(|k| k.starts_with("cond_vae.")) && !ckpt.is_empty());
}
