// The networks in the compute worker: loads the nets module (crate/nets-wasm, built by build.sh
// into dist/nets, unbundled) only when a Remesh is asked for, opens a session on WebGPU when the
// browser gives an adapter and on burn's ndarray CPU backend otherwise (the page shows a notice),
// and streams checkpoints into it tensor by tensor: the safetensors header first, then each
// tensor's byte range as a `Blob` slice, so the file is never held whole in wasm memory. A
// checkpoint comes from a picked `File` or from a URL (download.js: fetched once, SHA-256
// checked, kept in the origin-private file system, whose files read back as disk-backed blobs).
// Before anything is fetched for the released networks, the device is asked whether it can hold
// them (`deviceFit`, `cpuFit`): WebGPU's buffer limits and memory, or wasm32's 4 GiB on the CPU.

import { checkpointBlob } from './download.js';
import { SquadGenError } from './errors.js';
import { formatBytes } from './hub.js';

/**
 * What the released networks hold, from the released configs' state dicts
 * (shared/parity/official-full-keys.tsv, all f32): sqvae_geomae 889,361,248 bytes in 726
 * tensors, sqdiffuse 3,208,138,112 in 570; the largest tensor is a SiT block's adaLN projection
 * (1152 x 6912).
 */
export const RELEASED_NEEDS = { weights: 889_361_248 + 3_208_138_112, largestTensor: 31_850_496 };
/**
 * The same with the weight matrices in f16 (the session's precision on an adapter with
 * shader-f16; crate/nets/src/info.rs asserts the figure); each matrix is widened to f32 where it
 * is used, so the largest buffer is the same f32 tensor.
 */
export const RELEASED_NEEDS_F16_WEIGHTS = { weights: 2_050_698_976, largestTensor: 31_850_496 };
/**
 * Working memory of one evaluation beside the weights at the published 4096 latents: at most
 * 0.6 GiB measured (crate/nets/BENCHMARKS.md, SQ-VAE decode of a 100k-query chunk), rounded up.
 */
export const WORKING_BYTES = 2 ** 30;
/** What a wasm32 module can address: the ndarray backend keeps every weight in it. */
export const WASM32_BYTES = 2 ** 32;

let modulePromise = null;
/** The open session and what it holds: `{ key, session, loaded: { vae, sit } }`. */
let current = null;

/** Imports the nets module from `url` (its wasm-bindgen glue) once. */
async function netsModule(url) {
  if (!url) {
    throw new SquadGenError({ name: 'NetsError', kind: 'NotBuilt', message: 'this build has no nets module (web/build.sh builds it into dist/nets)' });
  }
  modulePromise ??= (async () => {
    const m = await import(/* @vite-ignore */ url);
    await m.default({ module_or_path: new URL('squadgen_nets_bg.wasm', url).href });
    return m;
  })();
  try {
    return await modulePromise;
  } catch (e) {
    modulePromise = null;
    throw e;
  }
}

/** A WebGPU adapter, or why there is none: `{ adapter, missing }`. */
async function webgpuAdapter() {
  if (!self.navigator?.gpu) return { adapter: null, missing: 'navigator.gpu is missing' };
  try {
    const adapter = await navigator.gpu.requestAdapter();
    return { adapter, missing: adapter ? null : 'navigator.gpu.requestAdapter() gave no adapter' };
  } catch (e) {
    return { adapter: null, missing: `requestAdapter failed: ${e?.message ?? e}` };
  }
}

/**
 * Why a WebGPU device with `limits` and `deviceMemoryGiB` (navigator.deviceMemory: the RAM,
 * which an integrated GPU shares; browsers round it and Chrome caps it at 8; undefined where
 * not told) cannot hold networks of `needs`, or null when it can as far as it says. WebGPU
 * tells no memory size, so the weights plus WORKING_BYTES are weighed against the RAM only.
 * @param {{ weights: number, largestTensor: number }} needs
 * @param {{ maxBufferSize: number, maxStorageBufferBindingSize: number }} limits
 * @param {number | undefined} deviceMemoryGiB
 */
export function deviceFit(needs, limits, deviceMemoryGiB) {
  const tensor = formatBytes(needs.largestTensor);
  for (const limit of ['maxStorageBufferBindingSize', 'maxBufferSize']) {
    if (needs.largestTensor > limits[limit]) return `the largest tensor (${tensor}) exceeds this adapter's ${limit} (${formatBytes(limits[limit])})`;
  }
  if (deviceMemoryGiB && needs.weights + WORKING_BYTES > deviceMemoryGiB * 2 ** 30) {
    return `${formatBytes(needs.weights)} of weights and about ${formatBytes(WORKING_BYTES)} of working memory exceed this device's ${deviceMemoryGiB} GiB of memory (navigator.deviceMemory)`;
  }
  return null;
}

/** Why the CPU backend (ndarray in wasm32) cannot hold networks of `needs`, or null. */
export function cpuFit(needs) {
  if (needs.weights + WORKING_BYTES <= WASM32_BYTES) return null;
  return `${formatBytes(needs.weights)} of weights and about ${formatBytes(WORKING_BYTES)} of working memory exceed the 4 GiB a wasm32 module can address`;
}

/** The error for networks no backend here can hold, with each backend's reason. */
function doesNotFit(reasons) {
  return new SquadGenError({ name: 'NetsError', kind: 'DoesNotFit', message: `the released networks do not fit here: ${reasons.join('; ')}` });
}

/**
 * The backend to open for `backend` (`auto`: WebGPU, else ndarray with a notice) and `config`,
 * refusing before any download when the released networks cannot be held there (`auto` falls
 * back to the CPU only where that can hold them). Resolves with `{ kind, notice }`.
 */
export async function pickBackend(backend, config) {
  const cpu = config === 'released' ? cpuFit(RELEASED_NEEDS) : null;
  if (backend === 'ndarray') {
    if (cpu) throw doesNotFit([`on the CPU, ${cpu}`]);
    return { kind: 'ndarray', notice: null };
  }
  if (backend !== 'auto' && backend !== 'wgpu') return { kind: backend, notice: null }; // the nets module names it
  const { adapter, missing } = await webgpuAdapter();
  const deviceMemory = /** @type {{ deviceMemory?: number }} */ (self.navigator).deviceMemory;
  // The session stores f16 weight matrices where the adapter has shader-f16.
  const needs = adapter?.features?.has('shader-f16') ? RELEASED_NEEDS_F16_WEIGHTS : RELEASED_NEEDS;
  const gpu = missing ?? (config === 'released' ? deviceFit(needs, adapter.limits, deviceMemory) : null);
  if (!gpu) return { kind: 'wgpu', notice: null };
  if (backend === 'wgpu') {
    if (missing) return { kind: 'wgpu', notice: null }; // NetsSession.create rejects, saying so
    throw doesNotFit([`on WebGPU, ${gpu}`]);
  }
  if (cpu) throw doesNotFit([`on WebGPU, ${gpu}`, `on the CPU, ${cpu}`]);
  const why = missing ? `No WebGPU adapter (${missing})` : `WebGPU cannot hold the networks (${gpu})`;
  return { kind: 'ndarray', notice: `${why}: the networks run on the CPU (ndarray in wasm), which is much slower.` };
}

/**
 * A session on the `picked` backend (pickBackend's answer for `backend` and `config`; `config`:
 * `released` or the text of a reduced_config.json), reused while neither changes. Resolves with
 * `{ session, notice, loaded }`.
 */
async function session(url, backend, config, picked) {
  let { kind, notice } = picked;
  const m = await netsModule(url);
  const key = `${kind}\n${config}`;
  if (current?.key !== key) {
    current?.session.free();
    current = null;
    let s;
    try {
      s = await m.NetsSession.create(kind, config);
    } catch (e) {
      if (backend !== 'auto' || kind !== 'wgpu') throw e;
      // An adapter that then fails to give a device: fall back as if there were none, where
      // the CPU can hold the networks.
      const failed = `WebGPU failed (${e?.message ?? e})`;
      const cpu = config === 'released' ? cpuFit(RELEASED_NEEDS) : null;
      if (cpu) throw doesNotFit([failed, `on the CPU, ${cpu}`]);
      notice = `${failed}: the networks run on the CPU (ndarray in wasm), which is much slower.`;
      kind = 'ndarray';
      s = await m.NetsSession.create(kind, config);
    }
    current = { key: `${kind}\n${config}`, session: s, loaded: {} };
  }
  return { session: current.session, notice, loaded: current.loaded };
}

/** Streams one checkpoint into the session, tensor by tensor. */
async function loadCheckpoint(s, which, blob, progress) {
  const len8 = new DataView(await blob.slice(0, 8).arrayBuffer());
  const headerLen = Number(len8.getBigUint64(0, true));
  if (!(headerLen > 0 && 8 + headerLen <= blob.size)) {
    throw new SquadGenError({ name: 'NetsError', kind: 'Format', message: `${which}: not a safetensors file (header length ${headerLen})` });
  }
  const header = new Uint8Array(await blob.slice(0, 8 + headerLen).arrayBuffer());
  const pending = s.begin(which, header);
  let done = 0;
  for (const [name, lo, hi] of pending) {
    s.put(which, name, new Uint8Array(await blob.slice(lo, hi).arrayBuffer()));
    done++;
    if (done % 16 === 0 || done === pending.length) progress(`load ${which}`, done / pending.length);
  }
  s.finish(which);
  return pending.length;
}

/** The fixed-step sampler WebGPU runs in dopri5's place, and its steps, when none is asked for. */
const WEBGPU_SAMPLER = { name: 'heun', steps: 25 };

/**
 * The ODE sampler a generation on `backend` runs with `options` (`{ sampler, steps }`, either
 * unset): the published dopri5, except on WebGPU, where its step control would need a blocking
 * read-back that WebGPU does not allow; there Heun with 25 steps runs, and `notice` says so.
 */
export function samplerFor(backend, options = {}) {
  const steps = (name) => (name === 'dopri5' ? null : options.steps ?? WEBGPU_SAMPLER.steps);
  if (options.sampler) return { name: options.sampler, steps: steps(options.sampler), published: options.sampler === 'dopri5', notice: null };
  if (backend !== 'wgpu') return { name: 'dopri5', steps: null, published: true, notice: null };
  const { name } = WEBGPU_SAMPLER;
  return {
    name,
    steps: steps(name),
    published: false,
    notice: `The published sampler, dopri5 (adaptive steps), needs blocking read-backs that WebGPU does not allow: ${name} with ${steps(name)} fixed steps runs instead (the CPU backend runs dopri5).`,
  };
}

/**
 * Runs the networks on prepared inputs: `inputs` has `points`, `normals`, `queries` (flat
 * Float32Arrays, network frame); `vae`/`sit` are checkpoints (File or { url }), `download` the
 * download settings (download.js), `picked` pickBackend's answer when the caller asked already.
 * Resolves with `{ generated, backend, notice, checkpoints, sampler }` (`sampler`: samplerFor's).
 */
export async function generateFields(url, { backend = 'auto', config = 'released', vae, sit, options = {}, download = {}, picked }, inputs, progress) {
  progress('nets module', 0.1);
  const { session: s, notice, loaded } = await session(url, backend, config, picked ?? (await pickBackend(backend, config)));
  const checkpoints = {};
  for (const [which, source] of [['vae', vae], ['sit', sit]]) {
    const { blob, id, report } = await checkpointBlob(source, which, progress, download);
    if (loaded[which] !== id) {
      loaded[which] = null;
      const tensors = await loadCheckpoint(s, which, blob, progress);
      loaded[which] = id;
      checkpoints[which] = { ...report, tensors };
    } else {
      checkpoints[which] = { ...report, from: 'session', tensors: null };
    }
  }
  progress('generate', 0.5);
  const sampler = samplerFor(s.backend, options);
  const generated = await s.generate(inputs.points, inputs.normals, inputs.queries, { ...options, sampler: sampler.name, steps: sampler.steps ?? undefined });
  return { generated, backend: s.backend, precision: s.precision, notice, checkpoints, sampler };
}
