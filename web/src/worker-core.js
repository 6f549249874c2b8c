// The compute worker's body, started by worker.js or worker-inline.js with the wasm builds to
// try: owns the wasm module and the meshes loaded into it, so parsing, analysis and export never
// block the page. With the threaded build, the module starts rayon's pool (`initThreadPool`:
// that many more workers on the same shared memory) before the first request; the layout
// stages' rayon calls then block this worker (Atomics.wait, allowed off the main thread) while
// the pool works. It speaks the small protocol of burn's mnist-inference-web worker, with request ids so
// several requests can be in flight:
//
//   page -> worker  { id, op: 'load', name, bytes, extraFiles }      bytes: ArrayBuffer (transferred)
//                   { id, op: 'metrics', meshId, mode }
//                   { id, op: 'recover', meshId }                      result: a new mesh
//                   { id, op: 'cdf', meshId, repair, densify, color }  result: a new mesh
//                   { id, op: 'extract', meshId, fieldsName, fields, target }  result: a new mesh
//                   { id, op: 'remesh', meshId, vae, sit, backend, config, prepare, options, target, candidates, download }
//                                       result: a new mesh (the quads, or the remeshed surface
//                                       when extraction refuses the fields) and the fields file
//                   { id, op: 'checkpoints', vae, sit, download }  result: { vae, sit } reports,
//                                       the URLs fetched into the browser's store (download.js)
//                   { id, op: 'view', meshId }                       result: its info and render buffers
//                   { id, op: 'export', meshId, format }
//                   { id, op: 'free', meshId }
//   worker -> page  { type: 'ready', version, formats, build, threads, crossOriginIsolated, fallback }
//                                                                    once, after wasm init
//                   { type: 'progress', id, stage, fraction, download? }  at each stage boundary,
//                                       and while a checkpoint downloads (bytes, total, rate)
//                   { type: 'result', id, result }
//                   { type: 'error', id, error: { name, kind, message } }  id null: init failed
//
// Cancellation is the page terminating this worker (wasm cannot be interrupted mid-call); the
// page then starts a fresh one.

import { checkpointBlob } from './download.js';
import { generateFields, pickBackend } from './nets.js';
import { errorInfo, SquadGenError } from './errors.js';

/** @import * as D from './squadgen.js' the declared results (squadgen.d.ts) */
/** @typedef {(stage: string, fraction: number, extra?: { download?: D.DownloadProgress }) => void} ProgressFn */

/** The wasm-bindgen module in use (the threaded or the plain build), set once it is ready. */
let wasm = null;
/** URL of the nets module's glue (dist/nets/squadgen_nets.js), or null where it is not built. */
let netsUrl = null;
/** Meshes (and their last layout) by id; wasm objects must be freed explicitly. */
const meshes = new Map();
let nextMeshId = 1;

/**
 * Typed arrays for three.js, plus the list of their buffers to transfer instead of copy.
 * @returns {[D.RenderBuffers, ArrayBufferLike[]]}
 */
function renderBuffers(mesh) {
  const render = {
    positions: mesh.positions(),
    triangles: mesh.triangles(),
    triangleFaces: mesh.triangleFaces(),
    edges: mesh.edges(),
  };
  return [render, Object.values(render).map((a) => a.buffer)];
}

function entry(meshId) {
  const e = meshes.get(meshId);
  if (!e) throw new SquadGenError({ name: 'ArgumentError', kind: 'UnknownMesh', message: `no mesh with id ${meshId} (it was freed or the worker restarted)` });
  return e;
}

/** Keeps a mesh (a wasm `Mesh`) for later requests; returns its id. */
function addMesh(mesh) {
  const meshId = nextMeshId++;
  meshes.set(meshId, { mesh, layout: null });
  return meshId;
}

/**
 * The report and the new mesh of a wasm stage result (`Recovered`, `CdfResult`, `Extracted`),
 * which is freed.
 */
function takeResult(result) {
  try {
    return { report: result.report(), mesh: result.takeMesh() };
  } finally {
    result.free();
  }
}

/**
 * What the page shows of a mesh: its info and render buffers, with the buffers to transfer.
 * @returns {{ info: D.MeshInfo, render: D.RenderBuffers, transfer: ArrayBufferLike[] }}
 */
function meshView(mesh) {
  const [render, transfer] = renderBuffers(mesh);
  return { info: mesh.info(), render, transfer };
}

/**
 * A new mesh made by a stage, kept, with its info and render buffers (plus per-vertex colours
 * when asked) and the buffers to transfer.
 * @returns {{ meshId: number, info: D.MeshInfo, render: D.RenderBuffers & { vertexColors?: Uint8Array }, transfer: ArrayBufferLike[] }}
 */
function newMesh(mesh, { vertexColors = false } = {}) {
  const { info, render: buffers, transfer } = meshView(mesh);
  /** @type {D.RenderBuffers & { vertexColors?: Uint8Array }} */
  const render = buffers;
  if (vertexColors) {
    render.vertexColors = mesh.vertexColors();
    transfer.push(render.vertexColors.buffer);
  }
  return { meshId: addMesh(mesh), info, render, transfer };
}

/**
 * Runs a stage that makes a new mesh from `meshId` (recover, cdf, extract): `run(mesh)` returns
 * the wasm result holding a report and the new mesh; the new mesh is registered and sent back
 * with its info and render buffers (plus per-vertex colours when asked).
 * @param {number} meshId
 * @param {string} stage
 * @param {ProgressFn} progress
 * @param {(mesh: any) => any} run
 * @returns {[D.RecoverResult | D.CdfResult | D.ExtractResult, ArrayBufferLike[]]}
 */
function derived(meshId, stage, progress, run, { vertexColors = false } = {}) {
  const e = entry(meshId);
  progress(stage, 0);
  const t0 = performance.now();
  const { report, mesh } = takeResult(run(e.mesh));
  const t1 = performance.now();
  progress('summary', 0.8);
  const { meshId: newId, info, render, transfer } = newMesh(mesh, { vertexColors });
  const timings = { [`${stage}_ms`]: t1 - t0, info_ms: performance.now() - t1 };
  return [{ meshId: newId, sourceMeshId: meshId, report, info, render, timings }, transfer];
}

/** The CLI's flag names of the refinement targets, by the JS API's key (D.RefineTarget). */
const TARGET_FLAGS = { levels: 'levels', faces: 'faces', edge: 'edge', maxDeviation: 'max-deviation' };

/**
 * A refinement target of the JS API as the wasm extraction takes it: the CLI's flag name and
 * its value as text (the wasm side parses and range-checks both, as the CLI does); no target,
 * the default one.
 * @param {D.RefineTarget | null | undefined} target
 * @returns {[string | undefined, string | undefined]}
 */
function targetArgs(target) {
  if (target === undefined || target === null) return [undefined, undefined];
  const keys = typeof target === 'object' ? Object.keys(target) : [];
  if (keys.length !== 1 || !(keys[0] in TARGET_FLAGS)) {
    throw new SquadGenError({
      name: 'ArgumentError',
      kind: 'InvalidArgument',
      message: `a refinement target is one of { levels }, { faces }, { edge }, { maxDeviation }, not ${JSON.stringify(target)}`,
    });
  }
  return [TARGET_FLAGS[keys[0]], String(target[keys[0]])];
}

/** The operations by name; each resolves with `[result, buffers to transfer]`. */
const ops = {
  /** @returns {[D.LoadResult, ArrayBufferLike[]]} */
  load({ name, bytes, extraFiles }, progress) {
    progress('read', 0);
    const t0 = performance.now();
    const mesh = wasm.loadMesh(name, new Uint8Array(bytes), extraFiles ?? undefined);
    const t1 = performance.now();
    progress('summary', 0.5);
    const info = mesh.info();
    const t2 = performance.now();
    progress('buffers', 0.8);
    const [render, transfer] = renderBuffers(mesh);
    const meshId = addMesh(mesh);
    const timings = { read_ms: t1 - t0, info_ms: t2 - t1, buffers_ms: performance.now() - t2 };
    return [{ meshId, info, render, timings }, transfer];
  },

  /** @returns {[D.MetricsResult, ArrayBufferLike[]]} */
  metrics({ meshId, mode }, progress) {
    const e = entry(meshId);
    progress('analyze', 0);
    const t0 = performance.now();
    const layout = e.mesh.analyzeLayout(mode ?? undefined);
    e.layout?.free();
    e.layout = layout;
    const metrics = layout.metrics();
    const t1 = performance.now();
    progress('charts', 0.8);
    const chartMesh = layout.chartMesh();
    let buffers, transfer;
    try {
      [buffers, transfer] = renderBuffers(chartMesh);
    } finally {
      chartMesh.free();
    }
    /** @type {D.ChartBuffers} */
    const charts = { ...buffers, faceCharts: layout.faceCharts(), irregularVertices: layout.irregularVertices() };
    transfer.push(charts.faceCharts.buffer, charts.irregularVertices.buffer);
    const timings = { metrics_ms: t1 - t0, charts_ms: performance.now() - t1 };
    return [{ meshId, metrics, numCharts: layout.numCharts, charts, timings }, transfer];
  },

  recover({ meshId }, progress) {
    return derived(meshId, 'recover', progress, (mesh) => mesh.recoverQuads());
  },

  cdf({ meshId, repair, densify, color }, progress) {
    return derived(meshId, 'cdf', progress,
      (mesh) => mesh.cdf(Boolean(repair), densify ?? 0, color ?? undefined), { vertexColors: true });
  },

  extract({ meshId, fieldsName, fields, target }, progress) {
    const [kind, value] = targetArgs(target);
    return derived(meshId, 'extract', progress,
      (mesh) => mesh.extract(fieldsName, new Uint8Array(fields), kind, value));
  },

  /**
   * The networks' remeshing (paper §6): the geometry module prepares the inputs (surface samples,
   * normalisation, PCA, the isotropic remesh whose triangle centres are the queries), the nets
   * module generates the fields, the geometry module maps them back into a field file and
   * extracts the quad mesh from it. Random or untrained weights can give fields no layout comes
   * out of: then the remeshed surface is the new mesh and `report.extract_error` says why.
   * With `candidates` > 1 (paper §8: four), that many seeds (`options.seed` and the ones after
   * it) are generated and extracted and the layout with the highest S_l is kept, by the CLI's
   * rule (`bestCandidate`); every candidate is listed in `report.candidates` and its mesh stays
   * loaded under its `meshId`, to be viewed (`view`).
   * @param {{ meshId: number, vae: D.Checkpoint, sit: D.Checkpoint, backend: D.RemeshOptions['backend'], config: string,
   *   prepare?: D.RemeshOptions['prepare'], options?: D.RemeshOptions['options'], target?: D.RefineTarget, candidates?: number,
   *   download?: D.DownloadOptions }} request
   * @param {ProgressFn} progress
   * @returns {Promise<[D.RemeshResult, ArrayBufferLike[]]>}
   */
  async remesh({ meshId, vae, sit, backend = 'auto', config = 'released', prepare = {}, options = {}, target, candidates = 1, download = {} }, progress) {
    const e = entry(meshId);
    const [kind, value] = targetArgs(target);
    const count = Number(candidates);
    if (!Number.isInteger(count) || count < 1 || count > 16) {
      throw new SquadGenError({ name: 'ArgumentError', kind: 'InvalidArgument', message: `candidates: ${candidates} is not in 1..=16` });
    }
    // The backend first: networks this device cannot hold are refused before any work.
    const picked = await pickBackend(backend, config);
    progress('prepare', 0);
    const t0 = performance.now();
    const inputs = e.mesh.netInputs(prepare.samples ?? undefined, prepare.targetFraction ?? undefined);
    const t1 = performance.now();
    const runs = [];
    /** The best candidate so far (by the CLI's rule): its index, generation and field file. */
    let best = null;
    let surface, frame;
    let netsMs = 0;
    let extractMs = 0;
    try {
      const arrays = { points: inputs.points, normals: inputs.normals, queries: inputs.queries };
      frame = inputs.frame();
      surface = inputs.surface();
      for (let i = 0; i < count; i++) {
        const seed = (options.seed ?? 0) + i;
        const ta = performance.now();
        const gen = await generateFields(netsUrl, { backend, config, vae, sit, options: { ...options, seed }, download, picked }, arrays, progress);
        progress('fields', 0.8);
        const fields = inputs.fieldFile(gen.generated);
        const summary = inputs.summarizeFields(gen.generated);
        const tb = performance.now();
        progress('extract', 0.85);
        let extraction = null;
        let extractError = null;
        let mesh = null;
        try {
          ({ report: extraction, mesh } = takeResult(surface.extract('extract_mesh.safetensors', fields, kind, value)));
        } catch (err) {
          extractError = errorInfo(err);
        }
        netsMs += tb - ta;
        extractMs += performance.now() - tb;
        const candidate = {
          seed,
          s_l: extraction?.output.s_l ?? null,
          charts: extraction?.output.charts ?? null,
          irregular_vertices: extraction?.output.irregular_vertices ?? null,
          faces: extraction?.output.faces ?? null,
          error: extractError?.message ?? null,
        };
        runs.push({ candidate, mesh });
        // Only the best so far keeps its fields: one candidate's field file at a time beside it.
        if (!best || wasm.bestCandidate([runs[best.index].candidate, candidate]) === 1) {
          const { backend: b, notice, checkpoints, sampler, precision } = gen;
          best = { index: i, extraction, extractError, summary, fields, gen: { backend: b, notice, checkpoints, sampler, precision, count: gen.generated.count, stats: gen.generated.stats } };
        }
      }
    } finally {
      inputs.free();
    }
    const chosen = best.index;
    const kept = runs[chosen];
    // The kept layout (or, when no candidate gave one, the remeshed surface) is the new mesh;
    // the other candidates' layouts stay loaded to be viewed.
    const listed = runs.map((r, i) => ({ ...r.candidate, meshId: i !== chosen && r.mesh ? addMesh(r.mesh) : null }));
    if (kept.mesh) surface.free();
    const { meshId: newId, info, render, transfer } = newMesh(kept.mesh ?? surface);
    listed[chosen].meshId = newId;
    const report = {
      backend: best.gen.backend,
      notice: best.gen.notice,
      sampler: best.gen.sampler,
      precision: best.gen.precision,
      checkpoints: best.gen.checkpoints,
      queries: best.gen.count,
      stats: best.gen.stats,
      frame: { centre: frame.centre, scale: frame.scale },
      fields: best.summary,
      extraction: best.extraction,
      extract_error: best.extractError,
      candidates: listed,
      chosen,
    };
    const timings = { prepare_ms: t1 - t0, nets_ms: netsMs, extract_ms: extractMs };
    transfer.push(best.fields.buffer);
    return [{ meshId: newId, sourceMeshId: meshId, report, info, render, timings, fields: best.fields }, transfer];
  },

  /**
   * The checkpoints in the browser's store ahead of a Remesh: each URL fetched unless a complete,
   * checked copy is there (a picked File is only reported).
   * @param {{ vae: D.Checkpoint, sit: D.Checkpoint, download?: D.DownloadOptions }} request
   * @param {ProgressFn} progress
   * @returns {Promise<[D.CheckpointsResult, ArrayBufferLike[]]>}
   */
  async checkpoints({ vae, sit, download = {} }, progress) {
    const result = {};
    /** @type {['vae' | 'sit', D.Checkpoint][]} */
    const sources = [['vae', vae], ['sit', sit]];
    for (const [which, source] of sources) {
      result[which] = (await checkpointBlob(source, which, progress, download)).report;
    }
    return [/** @type {D.CheckpointsResult} */ (result), []];
  },

  /**
   * The info and render buffers of a loaded mesh, to show it again (a Remesh candidate).
   * @returns {[D.LoadResult, ArrayBufferLike[]]}
   */
  view({ meshId }) {
    const { info, render, transfer } = meshView(entry(meshId).mesh);
    return [{ meshId, info, render, timings: {} }, transfer];
  },

  export({ meshId, format }) {
    const bytes = entry(meshId).mesh.exportMesh(format);
    return [{ meshId, format, bytes }, [bytes.buffer]];
  },

  free({ meshId }) {
    const e = meshes.get(meshId);
    if (e) {
      e.layout?.free();
      e.mesh.free();
      meshes.delete(meshId);
    }
    return [{ meshId }, []];
  },
};

/**
 * Instantiates the first wasm build that starts and serves requests; those that arrive first
 * wait. `builds` are tried in order: `{ name, load }`, where `load()` resolves with
 * `{ module, source, threads }`: the wasm-bindgen module, the wasm (URL, bytes or
 * WebAssembly.Module) and, for the threaded build, the pool size. A build that fails to start
 * (a browser without nested workers, say) falls through to the next, and `fallback` in the
 * ready message says why. `nets` is the URL of the nets module's glue, or null where it is not
 * built (Remesh then fails with a NetsError saying so).
 */
export function startWorker(builds, { nets = null } = {}) {
  netsUrl = nets;
  const ready = (async () => {
    const failures = [];
    for (const { name, load } of builds) {
      try {
        const { module, source, threads } = await load();
        await module.default({ module_or_path: source });
        if (threads) await module.initThreadPool(threads);
        wasm = module;
        return {
          version: wasm.version(),
          formats: wasm.supportedFormats(),
          build: name,
          threads: wasm.numThreads(),
          crossOriginIsolated: self.crossOriginIsolated === true,
          fallback: failures.length ? failures.join('; ') : null,
        };
      } catch (e) {
        failures.push(`${name}: ${e?.message ?? e}`);
        if (failures.length === builds.length) throw e;
      }
    }
    throw new Error('no wasm build to start');
  })().then(
    (info) => postMessage({ type: 'ready', ...info }),
    (e) => {
      postMessage({ type: 'error', id: null, error: errorInfo(e) });
      throw e;
    },
  );
  ready.catch(() => {}); // reported above; requests see the rejection through `await ready`
  self.onmessage = ({ data }) => serve(ready, data);
}

async function serve(ready, data) {
  const { id, op } = data;
  /** @type {ProgressFn} */
  const progress = (stage, fraction, extra = {}) => postMessage({ type: 'progress', id, stage, fraction, ...extra });
  try {
    await ready;
    const run = ops[op];
    if (!run) throw new SquadGenError({ name: 'ArgumentError', kind: 'UnknownOperation', message: `unknown operation ${JSON.stringify(op)}` });
    const [result, transfer] = await run(data, progress);
    postMessage({ type: 'result', id, result }, transfer);
  } catch (e) {
    postMessage({ type: 'error', id, error: errorInfo(e) });
  }
}
