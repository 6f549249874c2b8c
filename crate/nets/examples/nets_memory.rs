//! Peak memory of one released-width SiT velocity evaluation or one SQ-VAE decode (random
//! weights, `NetsConfig::released()`), with the attention kernel `attention::choose` picks
//! (`--kernel auto`, blockwise at these sizes) or the plain one forced (`--kernel plain`).
//!
//! ```text
//! nets_memory --backend ndarray|wgpu --stage sit|decode|attn --tokens N
//!             [--kernel auto|plain|QxK] [--queries Q] [--depth L]
//! ```
//!
//! `--stage attn` times one SiT-shaped attention alone (16 heads × 72, N queries onto N keys);
//! `--kernel QxK` forces the blockwise kernel with Q queries × K keys per block (block-size
//! measurements).
//!
//! Host memory is counted by a global allocator (current and peak bytes); on wgpu the device
//! allocator's pools report their peak pages (`Device::memory_pool_report`). One measurement per
//! process: `crate/nets/bench/memory.sh` runs the table under `/usr/bin/time -v` (peak RSS).

use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

use squadgen_nets::attention::{with_kernel, Blocks, Kernel};
use squadgen_nets::kl_ae::KlAutoEncoder;
use squadgen_nets::noise::gaussian;
use squadgen_nets::sit::{Sit, SitCondition};
use squadgen_nets::{device, BackendKind, Ctx, NetsConfig, SpecList, Tensor, Weights};

/// The system allocator, counting the bytes live now and at most.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(bytes: usize) {
    let now = LIVE.fetch_add(bytes, Relaxed) + bytes;
    PEAK.fetch_max(now, Relaxed);
}

// SAFETY: every call is forwarded to `System` unchanged; the counters only observe sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Relaxed);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            LIVE.fetch_sub(layout.size(), Relaxed);
            grew(new_size);
        }
        p
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

const GIB: f64 = (1u64 << 30) as f64;

/// Command-line options.
struct Opts {
    backend: BackendKind,
    stage: String,
    tokens: usize,
    kernel: String,
    queries: usize,
    depth: Option<usize>,
}

fn parse() -> Opts {
    let mut o = Opts {
        backend: BackendKind::Ndarray,
        stage: "sit".into(),
        tokens: 1024,
        kernel: "auto".into(),
        queries: 100_000,
        depth: None,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    for pair in args.chunks(2) {
        let v = pair.get(1).unwrap_or_else(|| panic!("{} needs a value", pair[0]));
        match pair[0].as_str() {
            "--backend" => o.backend = v.parse().expect("backend"),
            "--stage" => o.stage = v.clone(),
            "--tokens" => o.tokens = v.parse().expect("tokens"),
            "--kernel" => o.kernel = v.clone(),
            "--queries" => o.queries = v.parse().expect("queries"),
            "--depth" => o.depth = Some(v.parse().expect("depth")),
            other => panic!("unknown option {other}"),
        }
    }
    o
}

/// Device bytes: (in use now, sum of the pools' peak pages).
fn device_bytes(ctx: &Ctx) -> (u64, u64) {
    let now = ctx.device.memory_pool_usage().map_or(0, |u| u.bytes_in_use);
    let peak = ctx
        .device
        .memory_pool_report()
        .map_or(0, |r| r.iter().map(|p| p.page_size * p.pages_peak).sum());
    (now, peak)
}

/// Builds the stage's model and inputs, returning the evaluation to measure.
fn stage(o: &Opts, ctx: &Ctx) -> Box<dyn Fn() -> Vec<Tensor<3>>> {
    let n = o.tokens;
    let up = |shape: &[usize], seed: u64| ctx.upload::<3>("x", &gaussian(shape, seed)).unwrap();
    let mut cfg = NetsConfig::released();
    if o.stage == "attn" {
        let (h, d) = (cfg.sit.heads, cfg.sit.head_dim);
        let qkv: Vec<Tensor<4>> =
            (0..3).map(|i| ctx.upload("qkv", &gaussian(&[1, h, n, d], 10 + i)).unwrap()).collect();
        let scale = (d as f64).powf(-0.5);
        return Box::new(move || {
            let (q, k, v) = (qkv[0].clone(), qkv[1].clone(), qkv[2].clone());
            vec![squadgen_nets::attention::attend(q, k, v, scale).sum_dim(3).squeeze_dim(3)]
        });
    }
    if o.stage == "sit" {
        if let Some(d) = o.depth {
            cfg.sit.depth = d;
        }
        let c = cfg.sit;
        let sit = Sit::from_weights(Weights::random(&Sit::spec(&c).unwrap(), 3, ctx), &c, ctx)
            .expect("SiT");
        let (cond, x, t) = SitCondition::random_velocity_inputs(ctx, &c, n).expect("inputs");
        let prep = sit.prepare(&cond).expect("prepare");
        Box::new(move || vec![sit.forward(x.clone(), t.clone(), &prep).expect("velocity")])
    } else {
        let mut c = cfg.sqvae.latent.expect("released SQ-VAE");
        if let Some(d) = o.depth {
            c.depth = d;
        }
        let mut spec = SpecList::default();
        KlAutoEncoder::spec(&mut spec, "latent_vae", &c).unwrap();
        let mut w = Weights::random(&spec, 5, ctx);
        let vae = KlAutoEncoder::take(&mut w, "latent_vae", &c).expect("SQ-VAE");
        let z = up(&[1, n, c.latent_dim], 6);
        let mut qs = BTreeMap::new();
        qs.insert("xyz_query".to_string(), up(&[1, o.queries, 3], 7));
        Box::new(move || vae.decode(z.clone(), &qs).expect("decode").into_values().collect())
    }
}

fn main() {
    let o = parse();
    let ctx = Ctx::new(device(o.backend).expect("device"));
    let t0 = Instant::now();
    let eval = stage(&o, &ctx);
    let setup_s = t0.elapsed().as_secs_f64();
    let kernel = match o.kernel.as_str() {
        "plain" => Some(Kernel::Plain),
        "auto" => None,
        blocks => {
            let (q, k) = blocks.split_once('x').expect("--kernel auto|plain|QxK");
            let (queries, keys) = (q.parse().expect("Q"), k.parse().expect("K"));
            Some(Kernel::Blockwise(Blocks { queries, keys }))
        }
    };
    let (host_before, (dev_before, _)) = (LIVE.load(Relaxed), device_bytes(&ctx));
    PEAK.store(host_before, Relaxed);
    let t1 = Instant::now();
    let run = || {
        for t in eval() {
            let _ = t.into_data(); // read back: the whole evaluation has run
        }
    };
    match kernel {
        Some(k) => with_kernel(k, run),
        None => run(),
    }
    let eval_s = t1.elapsed().as_secs_f64();
    let host_peak = PEAK.load(Relaxed);
    let (_, dev_peak) = device_bytes(&ctx);
    let queries = if o.stage != "decode" { "-".to_string() } else { o.queries.to_string() };
    println!(
        "| {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2} |",
        o.stage,
        o.backend,
        o.kernel,
        o.tokens,
        queries,
        host_before as f64 / GIB,
        (host_peak - host_before) as f64 / GIB,
        dev_before as f64 / GIB,
        dev_peak.saturating_sub(dev_before) as f64 / GIB,
        setup_s,
        eval_s
    );
}
