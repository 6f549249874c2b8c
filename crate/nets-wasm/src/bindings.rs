//! wasm-bindgen surface: `NetsSession.create(backend, config)`, the tensor-by-tensor checkpoint
//! loader, and `generate(points, normals, queries, options)`. The session's state sits behind an
//! `Rc` so the async methods can hold it across awaits (wasm-bindgen futures must be `'static`).

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::rc::Rc;

use js_sys::{Float32Array, Object, Reflect};
use squadgen_nets::kl_ae::JointVae;
use squadgen_nets::pipeline::{generate_on_device, DeviceGeneration};
use squadgen_nets::sit::Sit;
use squadgen_nets::{
    BackendKind, Ctx, DType, Device, HostTensor, NetsConfig, Precision, WeightsBuilder,
};
use wasm_bindgen::prelude::*;

use crate::Options;

fn err(context: &str) -> impl Fn(squadgen_nets::NetsError) -> JsError + '_ {
    move |e| JsError::new(&format!("{context}: {e}"))
}

#[wasm_bindgen(start)]
fn start() {
    console_error_panic_hook::set_once();
}

thread_local! {
    /// burn's wgpu runtime can be initialised once per module instance; later sessions reuse it.
    static WGPU: RefCell<Option<Device>> = const { RefCell::new(None) };
}

/// The WebGPU device, acquired asynchronously the first time.
async fn wgpu_device() -> Result<Device, JsError> {
    if let Some(d) = WGPU.with(|w| w.borrow().clone()) {
        return Ok(d);
    }
    let d = Device::wgpu_options()
        .init_async()
        .await
        .map_err(|e| JsError::new(&format!("WebGPU: no usable adapter ({e})")))?;
    WGPU.with(|w| *w.borrow_mut() = Some(d.clone()));
    Ok(d)
}

async fn read_back(t: squadgen_nets::Tensor<3>) -> Result<Vec<f32>, JsError> {
    t.into_data_async()
        .await
        .map_err(|e| JsError::new(&format!("reading back: {e:?}")))?
        .convert::<f32>()
        .try_into_vec::<f32>()
        .map_err(|e| JsError::new(&format!("reading back: {e:?}")))
}

/// One network layer on WebGPU against the CPU: LayerNorm → Linear (dim → 4·dim) → GELU →
/// Linear (4·dim → dim), the MLP of every transformer block, with the same seeded weights and
/// input on burn's wgpu and ndarray backends. Resolves to `{maxAbs, maxRel, count, adapter}`;
/// rejects when WebGPU gives no adapter.
#[wasm_bindgen(js_name = checkLayerWebgpu)]
pub async fn check_layer_webgpu(dim: usize, tokens: usize, seed: u32) -> Result<JsValue, JsError> {
    use squadgen_nets::layers::{gelu, LayerNorm, Linear};
    use squadgen_nets::load::SpecList;
    if dim == 0 || tokens == 0 {
        return Err(JsError::new("dim and tokens must be at least 1"));
    }
    let mut specs = SpecList::default();
    LayerNorm::spec(&mut specs, "norm", dim);
    Linear::spec(&mut specs, "fc1", dim, 4 * dim, true);
    Linear::spec(&mut specs, "fc2", 4 * dim, dim, true);
    let seed = seed as u64;
    let x = squadgen_nets::noise::gaussian(&[1, tokens, dim], seed);
    let mut outs = Vec::new();
    for device in
        [squadgen_nets::device(BackendKind::Ndarray).map_err(err("ndarray"))?, wgpu_device().await?]
    {
        let ctx = Ctx::new(device);
        let mut w = squadgen_nets::Weights::random(&specs, seed, &ctx);
        let norm = LayerNorm::take(&mut w, "norm", 1e-6).map_err(err("layer"))?;
        let fc1 = Linear::take(&mut w, "fc1", true).map_err(err("layer"))?;
        let fc2 = Linear::take(&mut w, "fc2", true).map_err(err("layer"))?;
        let y = fc2
            .forward(gelu(fc1.forward(norm.forward(ctx.upload("x", &x).map_err(err("input"))?))));
        outs.push(read_back(y).await?);
    }
    let (cpu, gpu) = (&outs[0], &outs[1]);
    let max_abs = cpu.iter().zip(gpu).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    let scale = cpu.iter().map(|a| a.abs()).fold(0.0f32, f32::max).max(1e-12);
    let o = Object::new();
    Reflect::set(&o, &"maxAbs".into(), &JsValue::from_f64(max_abs as f64))
        .map_err(|_| JsError::new("result"))?;
    Reflect::set(&o, &"maxRel".into(), &JsValue::from_f64((max_abs / scale) as f64))
        .map_err(|_| JsError::new("result"))?;
    Reflect::set(&o, &"count".into(), &JsValue::from_f64(cpu.len() as f64))
        .map_err(|_| JsError::new("result"))?;
    Reflect::set(&o, &"finite".into(), &JsValue::from_bool(gpu.iter().all(|v| v.is_finite())))
        .map_err(|_| JsError::new("result"))?;
    Ok(o.into())
}

#[derive(Default)]
struct Inner {
    vae_loader: Option<WeightsBuilder>,
    sit_loader: Option<WeightsBuilder>,
    vae: Option<Rc<JointVae>>,
    sit: Option<Rc<Sit>>,
}

/// Networks on one backend with their checkpoints.
#[wasm_bindgen]
pub struct NetsSession {
    ctx: Ctx,
    backend: BackendKind,
    cfg: NetsConfig,
    inner: Rc<RefCell<Inner>>,
}

/// Which checkpoint a loader call is about.
fn which(name: &str) -> Result<bool, JsError> {
    match name {
        "vae" => Ok(true),
        "sit" => Ok(false),
        other => Err(JsError::new(&format!(
            "unknown checkpoint `{other}` (vae: sqvae_geomae.safetensors, sit: sqdiffuse.safetensors)"
        ))),
    }
}

#[wasm_bindgen]
impl NetsSession {
    /// Opens a session. `backend`: `wgpu` (WebGPU; rejects when the browser gives no adapter) or
    /// `ndarray` (CPU). `config`: `released`, `small`, or the text of a reduced_config.json.
    pub async fn create(backend: String, config: String) -> Result<NetsSession, JsError> {
        let kind: BackendKind = backend.parse().map_err(err("backend"))?;
        let cfg = match NetsConfig::preset(&config) {
            Ok(c) => c,
            Err(_) => NetsConfig::from_json("custom", &config).map_err(err("config"))?,
        };
        let device = match kind {
            BackendKind::Ndarray => squadgen_nets::device(kind).map_err(err("ndarray"))?,
            BackendKind::Wgpu => wgpu_device().await?,
        };
        // f16 weight matrices where the adapter has f16 (WebGPU's shader-f16): half the weights'
        // memory, within 1e-2 of f32 (crate/nets/BENCHMARKS.md); activations stay f32.
        let precision = if kind == BackendKind::Wgpu && device.supports_dtype(DType::F16) {
            Precision::F16Weights
        } else {
            Precision::F32
        };
        Ok(NetsSession {
            ctx: Ctx::with_precision(device, precision),
            backend: kind,
            cfg,
            inner: Rc::new(RefCell::new(Inner::default())),
        })
    }

    /// The backend in use (`wgpu` or `ndarray`).
    #[wasm_bindgen(getter)]
    pub fn backend(&self) -> String {
        self.backend.to_string()
    }

    /// The float types of the networks: `f16-weights` (weight matrices in f16, on a WebGPU
    /// adapter with shader-f16) or `f32`.
    #[wasm_bindgen(getter)]
    pub fn precision(&self) -> String {
        self.ctx.precision.to_string()
    }

    /// Starts loading a checkpoint (`vae` or `sit`) from its header: the file's first bytes,
    /// at least `8 + header length`. Checks every key and shape against the config and returns
    /// the tensors to supply as `[[name, begin, end], ...]` (absolute byte offsets, file order).
    pub fn begin(&self, checkpoint: &str, header: &[u8]) -> Result<JsValue, JsError> {
        let vae = which(checkpoint)?;
        let specs = if vae { JointVae::spec(&self.cfg.sqvae) } else { Sit::spec(&self.cfg.sit) }
            .map_err(err(checkpoint))?;
        let b = WeightsBuilder::new(header, &specs, self.ctx.precision, &self.ctx)
            .map_err(err(checkpoint))?;
        let pending = js_sys::Array::new();
        for (k, [lo, hi]) in b.pending() {
            let row = js_sys::Array::new();
            row.push(&JsValue::from_str(&k));
            row.push(&JsValue::from_f64(lo as f64));
            row.push(&JsValue::from_f64(hi as f64));
            pending.push(&row);
        }
        let mut inner = self.inner.borrow_mut();
        if vae {
            inner.vae_loader = Some(b);
            inner.vae = None;
        } else {
            inner.sit_loader = Some(b);
            inner.sit = None;
        }
        Ok(pending.into())
    }

    /// Uploads one tensor (exactly its byte range of the file); the bytes are not kept.
    pub fn put(&self, checkpoint: &str, name: &str, bytes: &[u8]) -> Result<(), JsError> {
        let vae = which(checkpoint)?;
        let mut inner = self.inner.borrow_mut();
        let loader = if vae { &mut inner.vae_loader } else { &mut inner.sit_loader };
        loader
            .as_mut()
            .ok_or_else(|| JsError::new(&format!("{checkpoint}: put before begin")))?
            .put(name, bytes)
            .map_err(err(checkpoint))
    }

    /// Builds the model once every tensor has arrived.
    pub fn finish(&self, checkpoint: &str) -> Result<(), JsError> {
        let vae = which(checkpoint)?;
        let mut inner = self.inner.borrow_mut();
        let loader = if vae { inner.vae_loader.take() } else { inner.sit_loader.take() }
            .ok_or_else(|| JsError::new(&format!("{checkpoint}: finish before begin")))?;
        let w = loader.finish().map_err(err(checkpoint))?;
        if vae {
            inner.vae =
                Some(Rc::new(JointVae::from_weights(w, &self.cfg.sqvae).map_err(err(checkpoint))?));
        } else {
            inner.sit = Some(Rc::new(
                Sit::from_weights(w, &self.cfg.sit, &self.ctx).map_err(err(checkpoint))?,
            ));
        }
        Ok(())
    }

    /// True once both checkpoints are loaded.
    #[wasm_bindgen(getter)]
    pub fn ready(&self) -> bool {
        let inner = self.inner.borrow();
        inner.vae.is_some() && inner.sit.is_some()
    }

    /// Generates fields at `queries` from a surface sample (flat xyz arrays, network frame).
    /// `options`: `{numLatents, seed, sampler, steps, taubin, queryChunk}` (see `Options`).
    /// Resolves to `{fields: {name: Float32Array [Q·dim]}, dims: {name: dim}, count: Q,
    /// stats: {evaluations, accepted, rejected}, backend}`.
    pub fn generate(
        &self,
        points: Vec<f32>,
        normals: Vec<f32>,
        queries: Vec<f32>,
        options: JsValue,
    ) -> Result<js_sys::Promise, JsError> {
        let opt: Options = if options.is_undefined() || options.is_null() {
            Options::default()
        } else {
            serde_wasm_bindgen::from_value(options)
                .map_err(|e| JsError::new(&format!("options: {e}")))?
        };
        let opt = opt
            .resolve(self.backend == BackendKind::Wgpu)
            .map_err(|e| JsError::new(&format!("options: {e}")))?;
        let rows = |name: &str, v: &[f32]| -> Result<Vec<[f32; 3]>, JsError> {
            if v.len() % 3 != 0 {
                return Err(JsError::new(&format!(
                    "{name}: {} values is not a multiple of 3",
                    v.len()
                )));
            }
            Ok(v.chunks_exact(3).map(|r| [r[0], r[1], r[2]]).collect())
        };
        let (p, n, q) =
            (rows("points", &points)?, rows("normals", &normals)?, rows("queries", &queries)?);
        let (vae, sit) = {
            let inner = self.inner.borrow();
            match (&inner.vae, &inner.sit) {
                (Some(v), Some(s)) => (v.clone(), s.clone()),
                _ => {
                    return Err(JsError::new("load both checkpoints (vae and sit) before generate"))
                }
            }
        };
        let ctx = self.ctx.clone();
        let backend = self.backend.to_string();
        Ok(wasm_bindgen_futures::future_to_promise(async move {
            let g = generate_on_device(&ctx, &vae, &sit, &p, &n, &q, &opt)
                .map_err(|e| JsValue::from(JsError::new(&format!("generate: {e}"))))?;
            let stats = g.stats;
            let mut chunks = Vec::with_capacity(g.chunks.len());
            for c in g.chunks {
                let mut host = BTreeMap::new();
                for (k, t) in c {
                    // WebGPU allows no blocking read-back; ndarray resolves at once.
                    let shape = t.dims().to_vec();
                    let data = read_back(t).await.map_err(|e| JsValue::from(e))?;
                    host.insert(k, HostTensor { shape, data });
                }
                chunks.push(host);
            }
            let fields = DeviceGeneration::assemble(chunks)
                .map_err(|e| JsValue::from(JsError::new(&format!("generate: {e}"))))?;
            let out = Object::new();
            let f = Object::new();
            let d = Object::new();
            for (k, h) in &fields {
                Reflect::set(&f, &k.into(), &Float32Array::from(h.data.as_slice()))?;
                Reflect::set(&d, &k.into(), &JsValue::from_f64(h.shape[1] as f64))?;
            }
            let s = Object::new();
            Reflect::set(&s, &"evaluations".into(), &JsValue::from_f64(stats.evaluations as f64))?;
            Reflect::set(&s, &"accepted".into(), &JsValue::from_f64(stats.accepted as f64))?;
            Reflect::set(&s, &"rejected".into(), &JsValue::from_f64(stats.rejected as f64))?;
            Reflect::set(&out, &"fields".into(), &f)?;
            Reflect::set(&out, &"dims".into(), &d)?;
            Reflect::set(&out, &"count".into(), &JsValue::from_f64(q.len() as f64))?;
            Reflect::set(&out, &"stats".into(), &s)?;
            Reflect::set(&out, &"backend".into(), &JsValue::from_str(&backend))?;
            Ok(out.into())
        }))
    }
}
