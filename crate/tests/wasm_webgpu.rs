//! WebGPU in the headless test browser (issue 8): the nets' browser module runs burn on wgpu
//! over WebGPU, so the page's tests need a WebGPU adapter in headless Chromium on a machine
//! without a GPU. Chromium gets one (its SwiftShader fallback adapter) only when started with
//! `--enable-unsafe-webgpu`, which `web/webdriver.json` passes; this test fails when that flag
//! or the adapter is missing, and checks that the adapter computes one dense layer with ReLU,
//! y = max(W x + b, 0), in a WGSL compute shader as the CPU does (the nets' own check of a burn
//! layer on WebGPU against ndarray builds on this). Compiled only for wasm32.
#![cfg(target_arch = "wasm32")]

use wasm_bindgen::prelude::*;
use wasm_bindgen_test::{console_log, wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

#[wasm_bindgen(inline_js = r#"
async function device() {
  if (!navigator.gpu) {
    throw new Error('navigator.gpu is undefined: start Chromium with --enable-unsafe-webgpu (web/webdriver.json)');
  }
  const adapter = await navigator.gpu.requestAdapter();
  if (!adapter) throw new Error('navigator.gpu.requestAdapter() gave no adapter');
  return { adapter, device: await adapter.requestDevice() };
}

export async function gpuAdapterInfo() {
  const { adapter } = await device();
  const i = adapter.info || {};
  return `vendor=${i.vendor} architecture=${i.architecture} fallback=${i.isFallbackAdapter}`;
}

const SHADER = `
struct Dims { n_in: u32, n_out: u32, batch: u32, pad: u32 }
@group(0) @binding(0) var<uniform> dims: Dims;
@group(0) @binding(1) var<storage, read> w: array<f32>;
@group(0) @binding(2) var<storage, read> x: array<f32>;
@group(0) @binding(3) var<storage, read> b: array<f32>;
@group(0) @binding(4) var<storage, read_write> y: array<f32>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
  let i = id.x;
  if (i >= dims.n_out * dims.batch) { return; }
  let row = i / dims.n_out;
  let o = i % dims.n_out;
  var s = b[o];
  for (var k = 0u; k < dims.n_in; k++) { s += w[o * dims.n_in + k] * x[row * dims.n_in + k]; }
  y[i] = max(s, 0.0);
}`;

export async function gpuDense(w, x, b, nIn, nOut, batch) {
  const { device: d } = await device();
  d.pushErrorScope('validation');
  const storage = (data) => {
    const buf = d.createBuffer({ size: data.byteLength, usage: GPUBufferUsage.STORAGE | GPUBufferUsage.COPY_DST });
    d.queue.writeBuffer(buf, 0, data);
    return buf;
  };
  const dims = d.createBuffer({ size: 16, usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST });
  d.queue.writeBuffer(dims, 0, new Uint32Array([nIn, nOut, batch, 0]));
  const size = nOut * batch * 4;
  const y = d.createBuffer({ size, usage: GPUBufferUsage.STORAGE | GPUBufferUsage.COPY_SRC });
  const readback = d.createBuffer({ size, usage: GPUBufferUsage.MAP_READ | GPUBufferUsage.COPY_DST });
  const pipeline = d.createComputePipeline({
    layout: 'auto',
    compute: { module: d.createShaderModule({ code: SHADER }), entryPoint: 'main' },
  });
  const resources = [dims, storage(w), storage(x), storage(b), y];
  const group = d.createBindGroup({
    layout: pipeline.getBindGroupLayout(0),
    entries: resources.map((buffer, binding) => ({ binding, resource: { buffer } })),
  });
  const enc = d.createCommandEncoder();
  const pass = enc.beginComputePass();
  pass.setPipeline(pipeline);
  pass.setBindGroup(0, group);
  pass.dispatchWorkgroups(Math.ceil((nOut * batch) / 64));
  pass.end();
  enc.copyBufferToBuffer(y, 0, readback, 0, size);
  d.queue.submit([enc.finish()]);
  const err = await d.popErrorScope();
  if (err) throw new Error('WebGPU validation: ' + err.message);
  await readback.mapAsync(GPUMapMode.READ);
  const out = new Float32Array(readback.getMappedRange().slice(0));
  readback.unmap();
  return out;
}
"#)]
extern "C" {
    #[wasm_bindgen(catch, js_name = gpuAdapterInfo)]
    async fn gpu_adapter_info() -> Result<JsValue, JsValue>;

    #[wasm_bindgen(catch, js_name = gpuDense)]
    async fn gpu_dense(
        w: &[f32],
        x: &[f32],
        b: &[f32],
        n_in: u32,
        n_out: u32,
        batch: u32,
    ) -> Result<JsValue, JsValue>;
}

/// Deterministic values in [-1, 1) (a 32-bit LCG), so a failure reproduces.
fn values(n: usize, seed: u32) -> Vec<f32> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1u32 << 23) as f32 - 1.0
        })
        .collect()
}

fn message(e: JsValue) -> String {
    e.dyn_ref::<js_sys::Error>().map_or_else(|| format!("{e:?}"), |e| String::from(e.message()))
}

#[wasm_bindgen_test]
async fn webgpu_adapter_computes_a_dense_layer() {
    let info = gpu_adapter_info().await.map_err(message).unwrap();
    console_log!("WebGPU adapter: {}", info.as_string().unwrap_or_default());

    let (n_in, n_out, batch) = (48usize, 20usize, 5usize);
    let w = values(n_out * n_in, 1);
    let x = values(batch * n_in, 2);
    let b = values(n_out, 3);
    let got = gpu_dense(&w, &x, &b, n_in as u32, n_out as u32, batch as u32)
        .await
        .map_err(message)
        .unwrap();
    let got = js_sys::Float32Array::new(&got).to_vec();
    assert_eq!(got.len(), batch * n_out);
    let mut positive = 0;
    for r in 0..batch {
        for o in 0..n_out {
            let terms = (0..n_in).map(|k| w[o * n_in + k] * x[r * n_in + k]);
            let scale: f32 = b[o].abs() + terms.clone().map(f32::abs).sum::<f32>();
            let expect = (b[o] + terms.sum::<f32>()).max(0.0);
            let y = got[r * n_out + o];
            // f32 sums in another order (and perhaps with fused multiply-adds) differ by a few
            // ulps of the sum of magnitudes, never more.
            assert!((y - expect).abs() <= 1e-5 * scale.max(1.0), "y[{r}][{o}] = {y}, CPU {expect}");
            positive += usize::from(expect > 0.0);
        }
    }
    // Both sides of the ReLU are exercised, so a shader that skipped it would fail.
    assert!(
        positive > 0 && positive < batch * n_out,
        "{positive} of {} outputs positive",
        batch * n_out
    );
}
