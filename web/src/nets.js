// The networks in the compute worker: loads the nets module (crate/nets-wasm, built by build.sh
// into dist/nets, unbundled) only when a Remesh is asked for, opens a session on WebGPU when the
// browser gives an adapter and on burn's ndarray CPU backend otherwise (the page shows a notice),
// and streams checkpoints into it tensor by tensor: the safetensors header first, then each
// tensor's byte range as a `Blob` slice, so the file is never held whole in wasm memory. A
// checkpoint comes from a picked `File` or from a URL; fetched files are kept in the Cache API
// (`squadgen-checkpoints`), whose responses read back as disk-backed blobs.

import { SquadGenError } from './errors.js';

const CACHE = 'squadgen-checkpoints';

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

/** Whether WebGPU gives an adapter here (what burn's init_async will ask for). */
async function webgpuAdapter() {
  if (!self.navigator?.gpu) return 'navigator.gpu is missing';
  try {
    return (await navigator.gpu.requestAdapter()) ? null : 'navigator.gpu.requestAdapter() gave no adapter';
  } catch (e) {
    return `requestAdapter failed: ${e?.message ?? e}`;
  }
}

/**
 * A session on `backend` (`auto`: WebGPU, else ndarray) for `config` (`released` or the text of
 * a reduced_config.json), reused while neither changes. Resolves with `{ session, notice }`.
 */
async function session(url, backend, config) {
  const m = await netsModule(url);
  let notice = null;
  let kind = backend;
  if (backend === 'auto') {
    const missing = await webgpuAdapter();
    kind = missing ? 'ndarray' : 'wgpu';
    if (missing) notice = `No WebGPU adapter (${missing}): the networks run on the CPU (ndarray in wasm), which is much slower.`;
  }
  const key = `${kind}\n${config}`;
  if (current?.key !== key) {
    current?.session.free();
    current = null;
    let s;
    try {
      s = await m.NetsSession.create(kind, config);
    } catch (e) {
      if (backend !== 'auto' || kind !== 'wgpu') throw e;
      // An adapter that then fails to give a device: fall back as if there were none.
      notice = `WebGPU failed (${e?.message ?? e}): the networks run on the CPU (ndarray in wasm), which is much slower.`;
      kind = 'ndarray';
      s = await m.NetsSession.create(kind, config);
    }
    current = { key: `${kind}\n${config}`, session: s, loaded: {} };
  }
  return { session: current.session, notice, loaded: current.loaded };
}

/** A checkpoint as a Blob, and how it was had: a picked File, or a URL through the cache. */
async function checkpointBlob(source) {
  if (source instanceof Blob) {
    const file = /** @type {Partial<File>} */ (source); // a File, or a Blob without name and date
    return { blob: source, id: `file:${file.name}:${source.size}:${file.lastModified ?? ''}`, from: 'file' };
  }
  if (!source?.url) throw new SquadGenError({ name: 'ArgumentError', kind: 'BadCheckpoint', message: 'a checkpoint is a File or { url }' });
  const url = new URL(source.url, self.location.href).href;
  const cache = self.caches ? await caches.open(CACHE) : null;
  let response = await cache?.match(url);
  let from = 'cache';
  if (!response) {
    from = 'network';
    response = await fetch(url);
    if (!response.ok) throw new SquadGenError({ name: 'FetchError', kind: 'Http', message: `${url}: HTTP ${response.status}` });
    if (cache) {
      await cache.put(url, response);
      response = await cache.match(url);
    }
  }
  return { blob: await response.blob(), id: `url:${url}`, from };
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

/**
 * Runs the networks on prepared inputs: `inputs` has `points`, `normals`, `queries` (flat
 * Float32Arrays, network frame); `vae`/`sit` are checkpoints (File or { url }). Resolves with
 * `{ generated, backend, notice, checkpoints }`.
 */
export async function generateFields(url, { backend = 'auto', config = 'released', vae, sit, options = {} }, inputs, progress) {
  progress('nets module', 0.1);
  const { session: s, notice, loaded } = await session(url, backend, config);
  const checkpoints = {};
  for (const [which, source] of [['vae', vae], ['sit', sit]]) {
    const { blob, id, from } = await checkpointBlob(source);
    if (loaded[which] !== id) {
      loaded[which] = null;
      const tensors = await loadCheckpoint(s, which, blob, progress);
      loaded[which] = id;
      checkpoints[which] = { from, bytes: blob.size, tensors };
    } else {
      checkpoints[which] = { from: 'session', bytes: blob.size, tensors: null };
    }
  }
  progress('generate', 0.5);
  const generated = await s.generate(inputs.points, inputs.normals, inputs.queries, options);
  return { generated, backend: s.backend, notice, checkpoints };
}
