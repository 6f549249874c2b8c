// The page: drop zone and file picker, sample meshes, the 3D view, the info and metrics panels,
// downloads, status and progress, and the networks' Remesh (checkpoint pickers or URLs, the
// WebGPU/CPU notice). All computation goes through the same worker client that editors embed
// (squadgen.js); this file only moves data between it and the DOM.
import { createSquadGen, readFiles, releasedCheckpoints, SquadGenError } from './squadgen.js';
import { createViewer } from './viewer.js';

/** Samples from www-assets/samples (CC0; see CREDITS.md there). */
const SAMPLES = [
  { label: 'Spot, quad control mesh (OBJ)', files: ['spot_control_mesh.obj'] },
  { label: 'Blub, quad control mesh (OBJ)', files: ['blub_fish_control_mesh.obj'] },
  { label: 'Spot, triangulated (OBJ)', files: ['spot.obj'] },
  { label: 'Avocado (glTF + .bin)', files: ['Avocado/Avocado.gltf', 'Avocado/Avocado.bin'] },
];

/**
 * An element of index.html by id (`any`: the TypeScript check does not know which kind of element
 * each id is).
 * @returns {any}
 */
const $ = (id) => document.getElementById(id);
const ui = {
  fileInput: $('file-input'),
  sample: $('sample-select'),
  recover: $('run-recover'),
  cdf: $('run-cdf'),
  extract: $('run-extract'),
  fieldsInput: $('fields-input'),
  fieldsName: $('fields-name'),
  extractSection: $('extract-section'),
  extractPanel: $('extract-panel'),
  cdfRepair: $('cdf-repair'),
  cdfSection: $('cdf-section'),
  cdfPanel: $('cdf-panel'),
  metrics: $('run-metrics'),
  remesh: $('run-remesh'),
  vaeInput: $('vae-input'),
  sitInput: $('sit-input'),
  vaeName: $('vae-name'),
  sitName: $('sit-name'),
  vaeUrl: $('vae-url'),
  releasedModel: $('released-model'),
  fetchCheckpoints: $('fetch-checkpoints'),
  sitUrl: $('sit-url'),
  configInput: $('config-input'),
  configName: $('config-name'),
  netsBackend: $('nets-backend'),
  netsLatents: $('nets-latents'),
  netsSampler: $('nets-sampler'),
  netsSteps: $('nets-steps'),
  netsSeed: $('nets-seed'),
  netsSamples: $('nets-samples'),
  netsEdge: $('nets-edge'),
  refineKind: $('refine-kind'),
  refineValue: $('refine-value'),
  netsNotice: $('nets-notice'),
  downloadFields: $('download-fields'),
  remeshSection: $('remesh-section'),
  remeshPanel: $('remesh-panel'),
  remeshCandidates: $('remesh-candidates'),
  netsCandidates: $('nets-candidates'),
  cancel: $('cancel'),
  wireframe: $('wireframe-toggle'),
  charts: $('charts-toggle'),
  status: $('status'),
  progress: $('progress'),
  error: $('error'),
  info: $('info-panel'),
  recoverSection: $('recover-section'),
  recoverPanel: $('recover-panel'),
  metricsSection: $('metrics-section'),
  metricsPanel: $('metrics-panel'),
  resultJson: $('result-json'),
  version: $('version'),
  threads: $('threads'),
  downloads: { obj: $('download-obj'), ply: $('download-ply'), glb: $('download-glb') },
};

const squadgen = createSquadGen();
const viewer = createViewer($('view'));
if (!viewer) $('no-webgl').hidden = false;

/**
 * What is loaded: the source file (to reload after a cancel), the worker id of the mesh shown
 * (the file's, or the quads recovered from it), the name downloads get, and the last results.
 */
const state = {
  source: null, meshId: null, stem: '', render: null, charts: null, fields: null, busy: false, objectUrls: {},
  // Remesh: the picked checkpoints (Files) and config text (null: the released config).
  vae: null, sit: null, config: null, fieldsUrl: null,
};

function setStatus(text, kind) {
  ui.status.textContent = text;
  ui.status.dataset.state = kind;
}

function showError(e) {
  if (e.name === 'CancelledError') {
    setStatus('Cancelled', 'cancelled');
    return;
  }
  const kind = e.kind ? `${e.name} (${e.kind})` : e.name || 'Error';
  ui.error.replaceChildren(Object.assign(document.createElement('span'), { className: 'kind', textContent: kind }), e.message);
  ui.error.hidden = false;
  setStatus(`Error: ${e.message}`, 'error');
}

/** Megabytes with one decimal, as the download line shows them. */
const mb = (bytes) => (bytes / 1e6).toFixed(1);

function onProgress({ stage, fraction, download }) {
  ui.progress.hidden = false;
  ui.progress.value = fraction;
  const d = download;
  const detail = d ? ` ${d.file}: ${mb(d.bytes)}${d.total ? ` of ${mb(d.total)}` : ''} MB, ${mb(d.bytesPerSecond)} MB/s` : '';
  ui.status.textContent = `${ui.status.dataset.label}: ${stage}${detail}…`;
}

/**
 * Runs one request with the busy state, progress and error display around it; resolves with its
 * result, or null when it failed (the error is shown).
 * @template T
 * @param {string} label
 * @param {() => Promise<T>} run
 * @returns {Promise<T | null>}
 */
async function busy(label, run) {
  state.busy = true;
  ui.error.hidden = true;
  ui.status.dataset.label = label;
  setStatus(`${label}…`, 'busy');
  ui.progress.hidden = false;
  ui.progress.value = 0;
  updateControls();
  try {
    return await run();
  } catch (e) {
    showError(e);
    return null;
  } finally {
    state.busy = false;
    ui.progress.hidden = true;
    updateControls();
  }
}

function updateControls() {
  const loaded = state.meshId !== null;
  ui.metrics.disabled = !loaded || state.busy;
  ui.recover.disabled = !loaded || state.busy;
  ui.cdf.disabled = !loaded || state.busy;
  ui.extract.disabled = !loaded || !state.fields || state.busy;
  const checkpoints = (state.vae || ui.vaeUrl.value.trim()) && (state.sit || ui.sitUrl.value.trim());
  ui.remesh.disabled = !loaded || !checkpoints || state.busy;
  ui.fetchCheckpoints.disabled = !(ui.vaeUrl.value.trim() || ui.sitUrl.value.trim()) || state.busy;
  ui.cancel.disabled = !state.busy;
  ui.charts.disabled = !state.charts;
  for (const a of Object.values(ui.downloads)) a.classList.toggle('disabled', !loaded);
}

function table(el, rows) {
  el.tBodies[0].replaceChildren(
    ...rows.map(([k, v]) => {
      const tr = document.createElement('tr');
      tr.dataset.key = k;
      const value = Object.assign(document.createElement('td'), { textContent: v });
      if (typeof v === 'number') value.className = 'num';
      tr.append(Object.assign(document.createElement('td'), { textContent: k }), value);
      return tr;
    }),
  );
}

const fmt = (x, digits = 4) => (typeof x === 'number' && !Number.isInteger(x) ? Number(x.toFixed(digits)) : x);
const ms = (t) => `${t.toFixed(1)} ms`;

function showInfo(info, timings) {
  const genus = info.genus === null ? 'undefined' : Array.isArray(info.genus) ? info.genus.map((g) => g ?? '–').join(', ') : info.genus;
  const size = info.bbox ? info.bbox[1].map((hi, i) => fmt(hi - info.bbox[0][i], 3)).join(' × ') : '–';
  table(ui.info, [
    ['file', info.file],
    ['vertices', info.vertices],
    ['faces', info.faces],
    ['triangles', info.triangles],
    ['quads', info.quads],
    ['polygons', info.polygons],
    ['edges', info.edges],
    ['boundary loops', info.boundary_loops],
    ['non-manifold edges', info.non_manifold_edges],
    ['components', info.components],
    ['genus', genus],
    ['size', size],
    ...(timings.read_ms === undefined ? [] : [['read', ms(timings.read_ms)]]),
  ]);
}

function showMetrics(result) {
  const m = result.metrics;
  table(ui.metricsPanel, [
    ['S_l (loop simplicity)', fmt(m.s_l)],
    ['S_fl / S_el', `${fmt(m.s_fl)} / ${fmt(m.s_el)}`],
    ['N_c (charts)', m.charts],
    ['N_I (irregular vertices)', m.irregular_vertices],
    ['SJ mean / min', `${fmt(m.sj_mean)} / ${fmt(m.sj_min)}`],
    ['quads / non-quads', `${m.quads} / ${m.non_quads}`],
    ['components', m.components.length],
    ['repairs', m.repairs.length ? `measured after repair: ${m.repairs.join('; ')}` : 'none'],
    ['time', ms(result.timings.metrics_ms)],
  ]);
  ui.metricsSection.hidden = false;
}

function redraw(keepView) {
  if (!viewer || !state.render) return;
  const useCharts = state.charts && ui.charts.checked;
  viewer.show(useCharts ? state.charts : state.render, { keepView });
}

function revokeDownloads() {
  for (const [format, url] of Object.entries(state.objectUrls)) {
    URL.revokeObjectURL(url);
    ui.downloads[format].href = '#';
    ui.downloads[format].removeAttribute('download');
  }
  state.objectUrls = {};
}

/** Loads a mesh; the one shown before stays (and stays usable) unless this one loads. */
async function load(source) {
  const result = await busy(`Loading ${source.name}`, () => squadgen.loadMesh(source, { onProgress }));
  if (!result) return;
  if (state.meshId !== null) squadgen.freeMesh(state.meshId).catch(() => {});
  // Kept to reload after a cancel; loadMesh sent the worker a copy.
  state.source = source;
  state.stem = source.name.replace(/\.[^.]*$/, '');
  showMesh(result);
  ui.recoverSection.hidden = true;
  ui.cdfSection.hidden = true;
  ui.extractSection.hidden = true;
  ui.remeshSection.hidden = true;
  ui.resultJson.textContent = JSON.stringify(result.info, null, 2);
  setStatus(`Loaded ${result.info.file}: ${result.info.vertices} vertices, ${result.info.faces} faces`, 'loaded');
  updateControls();
}

/** Makes a mesh from the worker the one shown, measured and downloaded. */
function showMesh(result) {
  state.charts = null;
  revokeDownloads();
  ui.metricsSection.hidden = true;
  state.meshId = result.meshId;
  state.render = result.render;
  showInfo(result.info, result.timings);
  redraw(false);
}

/**
 * Shows a mesh that a stage made from the one shown (recover, CDF, extract, Remesh) in its place:
 * the source mesh is freed, and downloads are named after it with `_SUFFIX`.
 */
function replaceMesh(source, result, suffix) {
  squadgen.freeMesh(source).catch(() => {});
  state.stem = `${state.stem.replace(new RegExp(`_${suffix}$`), '')}_${suffix}`;
  showMesh(result);
}

/** Shows a stage's panel section and its report as the result JSON, then the status line. */
function showReport(section, report, status, kind) {
  section.hidden = false;
  ui.resultJson.textContent = JSON.stringify(report, null, 2);
  setStatus(status, kind);
  updateControls();
}

async function runCdf() {
  const source = state.meshId;
  const repair = ui.cdfRepair.checked;
  const result = await busy('CDF', () => squadgen.cdf(source, { repair, onProgress }));
  if (!result) return;
  replaceMesh(source, result, 'cdf');
  const r = result.report;
  table(ui.cdfPanel, [
    ['charts', r.charts],
    ['vertices / faces', `${r.vertices} / ${r.faces}`],
    ['repairs', r.repairs.length ? r.repairs.join('; ') : 'none'],
    ['time', ms(result.timings.cdf_ms)],
  ]);
  showReport(ui.cdfSection, r, `CDF of ${r.charts} charts (blue 0 → red 1); the PLY download carries cdf and dcdf`, 'cdf');
}

async function runExtract() {
  const source = state.meshId;
  const fields = state.fields;
  const result = await busy(`Extracting with ${fields.name}`, () => squadgen.extract(source, fields, { target: refineTarget(), onProgress }));
  if (!result) return;
  replaceMesh(source, result, 'quads');
  const r = result.report;
  const o = r.output;
  const s = r.seconds;
  table(ui.extractPanel, [
    ['fields', fields.name],
    ['triangles', r.triangles],
    ['clusters / layout faces', `${r.clusters} / ${r.layout_faces}`],
    ['refinement levels (folded charts re-placed)', `${r.levels} (${r.unfolded_charts})`],
    ['faces (quads / non-quads)', `${o.faces} (${o.quads} / ${o.non_quads})`],
    ['N_c (charts)', o.charts],
    ['N_I (irregular vertices)', o.irregular_vertices],
    ['S_l', fmt(o.s_l)],
    ['Hausdorff (bbox diagonals)', fmt(o.hausdorff, 6)],
    targetRow(r),
    ['stages (s)', `fields ${fmt(s.fields, 3)}, cluster ${fmt(s.cluster, 3)}, layout ${fmt(s.layout, 3)}, refine ${fmt(s.refine, 3)}`],
    ['time', ms(result.timings.extract_ms)],
  ]);
  showReport(ui.extractSection, r, `Extracted ${o.faces} faces in ${o.charts} charts from ${r.clusters} clusters`, 'extracted');
}

/** A number input's value, or undefined when empty or not a number. */
function num(input) {
  const v = Number(input.value);
  return input.value.trim() === '' || !Number.isFinite(v) ? undefined : v;
}

/** Each refinement target's value when it is picked: the default deviation, and round figures. */
const TARGET_DEFAULTS = { maxDeviation: 0.5, faces: 5000, edge: 1, levels: 3 };

/**
 * The refinement target the controls ask for (the JS API's `RefineTarget`; percentages of the
 * diagonal as the CLI takes them), or undefined for the default; out-of-range values reach the
 * wasm module, whose error says which rule they break.
 */
function refineTarget() {
  const v = num(ui.refineValue);
  if (v === undefined) return undefined;
  switch (ui.refineKind.value) {
    case 'maxDeviation': return { maxDeviation: v / 100 };
    case 'edge': return { edge: `${v}%` };
    case 'faces': return { faces: v };
    default: return { levels: v };
  }
}

/** The target and what the refinement reached, for a panel row. */
function targetRow(r) {
  const t = r.target;
  const x = r.reached;
  const pct = (d) => `${fmt(d * 100, 3)} %`;
  const asked = {
    max_deviation: `Hausdorff ≤ ${pct(t.value)}`,
    faces: `about ${t.value} faces`,
    edge_length: `mean edge ≤ ${fmt(t.value, 5)}`,
    levels: `${t.value} levels`,
  }[t.kind];
  const verdict = t.kind === 'levels' ? '' : x.met ? ', met' : x.capped ? ', stopped at the 20k-face cap'
    : x.below_layout ? ', not met: the layout alone has more faces' : ', not met';
  return ['refinement target', `${asked}: ${x.faces} faces, mean edge ${fmt(x.edge_length, 5)}, Hausdorff ${pct(x.hausdorff)}${verdict}`];
}

/**
 * The page's settings from its query: `hf-endpoint` (the hub, as HF_ENDPOINT names it for the
 * CLI: a mirror, or the tests' fake hub), `download-stall` and `download-tries` (DownloadOptions).
 */
const query = new URLSearchParams(location.search);
const hubEndpoint = query.get('hf-endpoint') ?? undefined;
const downloadOptions = {
  stallSeconds: Number(query.get('download-stall')) || undefined,
  tries: Number(query.get('download-tries')) || undefined,
};

/** The checkpoints the Remesh box names: the picked files, else the URLs (relative to the page, not to the worker's script). */
function checkpointSources() {
  const url = (input) => ({ url: new URL(input.value.trim(), document.baseURI).href });
  return { vae: state.vae ?? url(ui.vaeUrl), sit: state.sit ?? url(ui.sitUrl) };
}

/** How the page names where the two checkpoints came from (a CheckpointsResult, or a Remesh report's). */
function checkpointsLine(c) {
  const one = (w) => `${w} ${c[w].from}${c[w].verified ? ' (SHA-256 checked)' : ''}`;
  return `${one('vae')}, ${one('sit')}`;
}

/** Downloads the URL checkpoints into the browser's storage without running the networks. */
async function runFetchCheckpoints() {
  const { vae, sit } = checkpointSources();
  const result = await busy('Downloading checkpoints', () => squadgen.fetchCheckpoints({ vae, sit, download: downloadOptions, onProgress }));
  if (!result) return;
  ui.resultJson.textContent = JSON.stringify(result, null, 2);
  setStatus(`Checkpoints ready: ${checkpointsLine(result)}`, 'fetched');
}

async function runRemesh() {
  const source = state.meshId;
  const edge = num(ui.netsEdge);
  const request = {
    ...checkpointSources(),
    download: downloadOptions,
    backend: ui.netsBackend.value,
    config: state.config ?? 'released',
    prepare: { samples: num(ui.netsSamples), targetFraction: edge === undefined ? undefined : edge / 100 },
    options: { numLatents: num(ui.netsLatents), seed: num(ui.netsSeed), steps: num(ui.netsSteps), sampler: ui.netsSampler.value || undefined },
    target: refineTarget(),
    candidates: num(ui.netsCandidates),
    onProgress,
  };
  const result = await busy('Remeshing', () => squadgen.remesh(source, request));
  if (!result) return;
  freeCandidates();
  const r = result.report;
  // The backend's notice (no WebGPU) and the sampler's (no dopri5 on WebGPU), as they apply.
  const notices = [r.notice, r.sampler?.notice].filter(Boolean);
  ui.netsNotice.hidden = notices.length === 0;
  ui.netsNotice.textContent = notices.join(' ');
  replaceMesh(source, result, 'remeshed');
  if (state.fieldsUrl) URL.revokeObjectURL(state.fieldsUrl);
  state.fieldsUrl = URL.createObjectURL(new Blob([result.fields], { type: 'application/octet-stream' }));
  ui.downloadFields.href = state.fieldsUrl;
  ui.downloadFields.download = `${state.stem}_extract_mesh.safetensors`;
  ui.downloadFields.classList.remove('disabled');
  const o = r.extraction?.output;
  const t = result.timings;
  table(ui.remeshPanel, [
    ['backend', r.backend === 'wgpu' ? 'WebGPU' : 'CPU (ndarray)'],
    ['precision', r.precision === 'f16-weights' ? 'f16 weights, f32 activations' : 'f32'],
    ['queries (remeshed triangles)', r.queries],
    ['velocity evaluations', r.stats.evaluations],
    ['checkpoints', checkpointsLine(r.checkpoints)],
    ...(o
      ? [['faces (quads / non-quads)', `${o.faces} (${o.quads} / ${o.non_quads})`], ['N_c (charts)', o.charts], ['N_I (irregular vertices)', o.irregular_vertices], ['S_l', fmt(o.s_l)], targetRow(r.extraction)]
      : [['extraction', r.extract_error?.message ?? 'failed']]),
    ['time', `prepare ${ms(t.prepare_ms)}, nets ${ms(t.nets_ms)}, extract ${ms(t.extract_ms)}`],
  ]);
  showCandidates(r.candidates, r.chosen);
  showReport(
    ui.remeshSection,
    r,
    o ? `Remeshed: ${o.faces} faces in ${o.charts} charts (${r.backend})`
      : `Remeshed fields on ${r.queries} triangles; no layout came out of them (${r.extract_error?.message ?? 'extraction failed'})`,
    'remeshed',
  );
}

/** The meshes of the last Remesh's candidates (freed when the next Remesh comes). */
let candidateMeshes = [];

function freeCandidates() {
  for (const id of candidateMeshes) if (id !== state.meshId) squadgen.freeMesh(id).catch(() => {});
  candidateMeshes = [];
  ui.remeshCandidates.replaceChildren();
}

/**
 * One button per candidate of a Remesh (seed, S_l, N_c, N_I, or its error); pressing one shows
 * that candidate's layout, which downloads and later stages then take.
 */
function showCandidates(candidates, chosen) {
  candidateMeshes = candidates.map((c) => c.meshId).filter((id) => id !== null);
  if (candidates.length < 2) return;
  const buttons = candidates.map((c, i) => {
    const b = document.createElement('button');
    b.dataset.testid = 'candidate';
    b.dataset.meshId = String(c.meshId ?? '');
    b.textContent = c.s_l === null
      ? `seed ${c.seed}: no layout (${c.error})`
      : `seed ${c.seed}: S_l ${fmt(c.s_l)}, N_c ${c.charts}, N_I ${c.irregular_vertices}, ${c.faces} faces${i === chosen ? ' (kept)' : ''}`;
    b.disabled = c.meshId === null;
    b.setAttribute('aria-pressed', String(i === chosen));
    b.addEventListener('click', async () => {
      const result = await busy(`Showing seed ${c.seed}`, () => squadgen.view(c.meshId));
      if (!result) return;
      showMesh(result);
      for (const other of buttons) other.setAttribute('aria-pressed', String(other === b));
      setStatus(`Showing candidate seed ${c.seed}`, 'remeshed');
      updateControls();
    });
    return b;
  });
  ui.remeshCandidates.replaceChildren(...buttons);
}

async function runRecover() {
  const source = state.meshId;
  const result = await busy('Recovering quads', () => squadgen.recover(source, { onProgress }));
  if (!result) return;
  replaceMesh(source, result, 'quads');
  const r = result.report;
  table(ui.recoverPanel, [
    ['triangles in', r.triangles_in],
    ['quads out', r.quads_out],
    ['triangles left', r.triangles_left],
    ['components (all quad)', `${r.components} (${r.components_all_quad})`],
    ['dropped submeshes', r.dropped_components],
    ['invalid faces', r.invalid_faces],
    ['welded vertices', r.welded_vertices],
    ['repairs', r.repairs.length ? r.repairs.join('; ') : 'none'],
    ['time', ms(result.timings.recover_ms)],
  ]);
  showReport(ui.recoverSection, r, `Recovered ${r.quads_out} quads, ${r.triangles_left} triangles left`, 'recovered');
}

async function loadFiles(files) {
  // Busy at once, before the first await, so a watcher never sees the previous load's state.
  setStatus('Reading files…', 'busy');
  try {
    await load(await readFiles(files));
  } catch (e) {
    showError(e);
  }
}

async function loadSample(index) {
  const sample = SAMPLES[index];
  setStatus(`Fetching ${sample.label}…`, 'busy');
  try {
    const files = await Promise.all(
      sample.files.map(async (path) => {
        const r = await fetch(`samples/${path}`);
        if (!r.ok) throw new SquadGenError({ name: 'FetchError', message: `samples/${path}: HTTP ${r.status}` });
        return new File([await r.arrayBuffer()], path.split('/').pop());
      }),
    );
    await loadFiles(files);
  } catch (e) {
    showError(e);
  }
}

async function runMetrics() {
  const result = await busy('Metrics', () => squadgen.metrics(state.meshId, { onProgress }));
  if (!result) return;
  state.charts = result.charts;
  ui.resultJson.textContent = JSON.stringify(result.metrics, null, 2);
  showMetrics(result);
  ui.charts.checked = true;
  redraw(true);
  const m = result.metrics;
  const repaired = m.repairs.length ? ` (of the repaired mesh: ${m.repairs.length} kinds of defect fixed)` : '';
  setStatus(`Metrics: S_l ${fmt(m.s_l, 3)}, ${m.charts} charts, ${m.irregular_vertices} irregular vertices${repaired}`, 'metrics');
  updateControls();
}

async function download(format, event) {
  const a = ui.downloads[format];
  if (state.objectUrls[format]) return; // the href is set: let the click download it
  event.preventDefault();
  const bytes = await busy(`Exporting ${format.toUpperCase()}`, () => squadgen.exportMesh(state.meshId, format));
  if (!bytes) return;
  state.objectUrls[format] = URL.createObjectURL(new Blob([bytes], { type: 'application/octet-stream' }));
  a.href = state.objectUrls[format];
  a.download = `${state.stem}.${format}`;
  setStatus(`Exported ${a.download} (${bytes.length} bytes)`, 'loaded');
  a.click();
}

// Controls.
ui.fileInput.addEventListener('change', () => {
  ui.sample.value = ''; // the list names the sample shown, and this is not one
  if (ui.fileInput.files.length) loadFiles(ui.fileInput.files);
  ui.fileInput.value = ''; // so choosing the same file again fires change
});
SAMPLES.forEach((s, i) => ui.sample.append(new Option(s.label, String(i))));
ui.sample.addEventListener('change', () => {
  if (ui.sample.value !== '') loadSample(Number(ui.sample.value));
});
ui.metrics.addEventListener('click', runMetrics);
ui.recover.addEventListener('click', runRecover);
ui.cdf.addEventListener('click', runCdf);
ui.extract.addEventListener('click', runExtract);
ui.refineKind.addEventListener('change', () => {
  ui.refineValue.value = String(TARGET_DEFAULTS[ui.refineKind.value]);
});
ui.remesh.addEventListener('click', runRemesh);
ui.fetchCheckpoints.addEventListener('click', runFetchCheckpoints);
for (const [input, key, label, name] of [[ui.vaeInput, 'vae', ui.vaeName, 'sqvae_geomae.safetensors'], [ui.sitInput, 'sit', ui.sitName, 'sqdiffuse.safetensors']]) {
  input.addEventListener('change', () => {
    // Kept as the File: the worker reads it tensor by tensor through Blob slices.
    state[key] = input.files[0] ?? state[key];
    label.textContent = `${name}: ${state[key] ? state[key].name : 'none'}`;
    input.value = '';
    updateControls();
  });
}
for (const input of [ui.vaeUrl, ui.sitUrl]) input.addEventListener('input', updateControls);
ui.releasedModel.addEventListener('click', () => {
  // Where the authors' released checkpoints are (`squadgen weights pull` fetches the same files).
  const released = releasedCheckpoints(hubEndpoint);
  ui.vaeUrl.value = released.vae.url;
  ui.sitUrl.value = released.sit.url;
  // The URLs are used only when no file is picked, with the released config.
  state.vae = null;
  state.sit = null;
  ui.vaeName.textContent = 'sqvae_geomae.safetensors: none';
  ui.sitName.textContent = 'sqdiffuse.safetensors: none';
  state.config = null;
  ui.configName.textContent = 'released';
  updateControls();
});
ui.configInput.addEventListener('change', async () => {
  const file = ui.configInput.files[0];
  ui.configInput.value = '';
  if (!file) return;
  state.config = await file.text();
  ui.configName.textContent = file.name;
});
ui.fieldsInput.addEventListener('change', () => {
  // Kept as the File: each extraction reads it again, so the same file can run on another mesh.
  state.fields = ui.fieldsInput.files[0] ?? state.fields;
  ui.fieldsName.textContent = state.fields ? state.fields.name : 'none';
  ui.fieldsInput.value = '';
  updateControls();
});
ui.cancel.addEventListener('click', async () => {
  squadgen.cancel();
  // The worker and its meshes are gone: load the same file again, once the cancelled
  // request's handlers have run (they reject on the next microtasks).
  const source = state.source;
  state.meshId = null;
  state.charts = null;
  await new Promise((resolve) => setTimeout(resolve));
  if (source) {
    await load(source);
    setStatus('Cancelled; mesh reloaded', 'cancelled');
  }
});
ui.wireframe.addEventListener('change', () => viewer?.setWireframe(ui.wireframe.checked));
ui.charts.addEventListener('change', () => redraw(true));
for (const [format, a] of Object.entries(ui.downloads)) a.addEventListener('click', (e) => download(format, e));

// Drop zone over the whole window, as in the three.js editor: dragover must be cancelled for
// drop to fire; a dragged folder's files are gathered so a glTF finds its .bin.
const overlay = $('drop-overlay');
let dragDepth = 0;
document.addEventListener('dragenter', (e) => {
  e.preventDefault();
  dragDepth++;
  overlay.hidden = false;
});
document.addEventListener('dragleave', () => {
  if (--dragDepth <= 0) {
    dragDepth = 0;
    overlay.hidden = true;
  }
});
document.addEventListener('dragover', (e) => {
  e.preventDefault();
  e.dataTransfer.dropEffect = 'copy';
});
document.addEventListener('drop', async (e) => {
  e.preventDefault();
  dragDepth = 0;
  overlay.hidden = true;
  const entries = [...e.dataTransfer.items].map((i) => i.webkitGetAsEntry?.()).filter(Boolean);
  const files = entries.length ? (await Promise.all(entries.map(filesOfEntry))).flat() : [...e.dataTransfer.files];
  ui.sample.value = '';
  if (files.length) loadFiles(files);
});

/** All files under a dropped file or folder entry, with their relative paths. */
async function filesOfEntry(entry) {
  if (entry.isFile) {
    const file = await new Promise((resolve, reject) => entry.file(resolve, reject));
    file.relativePath = entry.fullPath;
    return [file];
  }
  const reader = entry.createReader();
  const children = [];
  // readEntries returns the entries in batches until an empty one.
  for (;;) {
    const batch = await new Promise((resolve, reject) => reader.readEntries(resolve, reject));
    if (!batch.length) break;
    children.push(...batch);
  }
  return (await Promise.all(children.map(filesOfEntry))).flat();
}

// Start the worker at once so the first file loads without waiting for wasm.
squadgen.ready.then(
  ({ version, formats, build, threads, crossOriginIsolated: isolated, fallback }) => {
    Object.assign(ui.threads.dataset, { build, threads: String(threads), isolated: String(isolated) });
    ui.threads.textContent =
      build === 'threads'
        ? `Compute: ${threads} threads (wasm threads, rayon)`
        : `Compute: 1 thread (${fallback ? `threaded build failed: ${fallback}` : isolated ? 'plain build' : 'not cross-origin isolated, so no SharedArrayBuffer'})`;
    ui.version.textContent = `squadgen ${version} · formats ${formats.join(', ')} · ${crossOriginIsolated ? 'cross-origin isolated' : 'not cross-origin isolated'}`;
    if (ui.status.dataset.state === 'starting') setStatus('Ready: drop a mesh, open one, or pick a sample', 'ready');
  },
  (e) => showError(e),
);
