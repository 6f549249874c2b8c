// End-to-end test of the built page in Debian's chromium, driven by playwright-core (no browser
// download): serves web/dist cross-origin isolated on 127.0.0.1, loads sample meshes through
// the file input, checks the info panel against `squadgen info --json` of the native CLI for
// the same file, checks metrics and downloads, shows an invalid file's typed error, checks that
// the isolated page runs the threaded build on more than one thread and that the plain build (the
// same page served without COOP/COEP) gives the same results, checks that the info, metrics and
// reports have the types src/squadgen.d.ts declares (declared.mjs), and saves screenshots to
// web/tests/out/.
//
//   SQUADGEN_BIN=path/to/squadgen node --test tests/
// SQUADGEN_BIN defaults to $CARGO_TARGET_DIR/debug/squadgen (what web/test.sh builds).
import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { serve } from './server.mjs';
import { launchChromium } from './chromium.mjs';
import { assertDeclared } from './declared.mjs';
import { DIST, NATIVE_BIN, OUT, SAMPLES, WEB, loadFiles, openPage, resultJson, runStage, waitForState } from './page.mjs';

const BIN = process.env.SQUADGEN_BIN ?? NATIVE_BIN;
// build.sh with SQUADGEN_WEB_THREADS=0 builds the plain module only: the threaded checks skip.
const THREADED = existsSync(join(DIST, 'threads/squadgen_bg.wasm'));
const NO_THREADS = THREADED ? false : 'no threaded build in dist (built with SQUADGEN_WEB_THREADS=0)';

let server, context, page, closeBrowser;
const consoleErrors = [];

before(async () => {
  assert.ok(existsSync(join(DIST, 'index.html')), `no built page at ${DIST}: run web/build.sh`);
  assert.ok(existsSync(BIN), `no native squadgen at ${BIN}: set SQUADGEN_BIN or run web/test.sh`);
  mkdirSync(OUT, { recursive: true });
  server = await serve(DIST);
  ({ context, close: closeBrowser } = await launchChromium());
  page = await openPage(context, server.url, consoleErrors);
});

after(async () => {
  await closeBrowser?.();
  await server?.close();
});

/** `squadgen info --json FILE` run natively, from FILE's folder so `file` names match. */
function nativeInfo(dir, file) {
  return JSON.parse(execFileSync(BIN, ['info', '--json', file], { cwd: dir, encoding: 'utf8' }));
}

/** The compute line's data: which wasm build runs and on how many rayon threads. */
async function compute(p = page) {
  const el = p.getByTestId('threads');
  return { build: await el.getAttribute('data-build'), threads: Number(await el.getAttribute('data-threads')), isolated: await el.getAttribute('data-isolated') };
}

test('the page is cross-origin isolated and its worker has the wasm module', async () => {
  assert.equal(await page.evaluate(() => crossOriginIsolated && typeof SharedArrayBuffer === 'function'), true);
  assert.match(await page.locator('#version').textContent(), /^squadgen \d+\.\d+\.\d+ · formats obj, ply, stl, off, gltf, glb/);
});

test('the isolated page runs the threaded build on more than one thread', { skip: NO_THREADS }, async () => {
  const c = await compute();
  assert.equal(c.build, 'threads', await page.getByTestId('threads').textContent());
  assert.equal(c.isolated, 'true');
  assert.ok(c.threads > 1, `rayon threads: ${c.threads}`);
  assert.match(await page.getByTestId('threads').textContent(), new RegExp(`^Compute: ${c.threads} threads`));
});

for (const file of ['spot_control_mesh.obj', 'spot.obj']) {
  test(`info of ${file} matches the native CLI`, async () => {
    await loadFiles(page, join(SAMPLES, file));
    const info = await resultJson(page);
    assert.deepEqual(info, nativeInfo(SAMPLES, file));
    assertDeclared('MeshInfo', info);
    const row = (key) => page.locator(`[data-testid=info-panel] tr[data-key="${key}"] td:last-child`).textContent();
    assert.equal(Number(await row('faces')), info.faces);
    assert.equal(Number(await row('vertices')), info.vertices);
    await page.waitForTimeout(300); // a few frames so the view shows the new mesh
    await page.screenshot({ path: join(OUT, `${file.replace(/\W/g, '_')}.png`) });
  });
}

test('a glTF with its separate .bin loads through the file input', async () => {
  const dir = join(SAMPLES, 'Avocado');
  await loadFiles(page, [join(dir, 'Avocado.gltf'), join(dir, 'Avocado.bin')]);
  assert.deepEqual(await resultJson(page), nativeInfo(dir, 'Avocado.gltf'));
});

test('a file dropped on the page loads', async () => {
  const text = readFileSync(join(SAMPLES, 'spot_control_mesh.obj'), 'utf8');
  // A synthetic drop, as a drag from the desktop delivers it: DataTransfer with one File.
  await page.evaluate((obj) => {
    const dt = new DataTransfer();
    dt.items.add(new File([obj], 'dropped.obj', { type: 'text/plain' }));
    for (const type of ['dragenter', 'dragover', 'drop']) {
      document.querySelector('#view').dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, text);
  await waitForState(page, 'loaded');
  const info = await resultJson(page);
  assert.equal(info.file, 'dropped.obj');
  assert.deepEqual({ ...info, file: '' }, { ...nativeInfo(SAMPLES, 'spot_control_mesh.obj'), file: '' });
  assert.equal(await page.locator('#drop-overlay').isVisible(), false);
});

test('a sample from the list loads', async () => {
  await page.getByTestId('sample-select').selectOption({ label: 'Blub, quad control mesh (OBJ)' });
  await waitForState(page, 'loaded');
  assert.deepEqual(await resultJson(page), nativeInfo(SAMPLES, 'blub_fish_control_mesh.obj'));
});

test('metrics of the quad control mesh, with chart colours', async () => {
  await loadFiles(page, join(SAMPLES, 'spot_control_mesh.obj'));
  const m = await runStage(page, 'run-metrics', 'metrics');
  assertDeclared('LayoutMetrics', m);
  // The browser runs the same code as `squadgen metrics`, so it must agree exactly.
  const native = spawnSync(BIN, ['metrics', '--json', 'spot_control_mesh.obj'], { cwd: SAMPLES, encoding: 'utf8' });
  assert.equal(native.status, 0, native.stderr);
  const expected = JSON.parse(native.stdout);
  for (const key of ['faces', 'quads', 'non_quads', 'irregular_vertices', 'charts', 's_fl', 's_el', 's_l', 's_fl_si', 's_el_si', 'f_spiral', 'e_spiral', 'sj_mean', 'sj_min']) {
    assert.deepEqual(m[key], expected[key], key);
  }
  assert.equal(m.components.length, expected.components.length);
  assert.equal(m.faces, nativeInfo(SAMPLES, 'spot_control_mesh.obj').faces);
  assert.equal(m.quads + m.non_quads, m.faces);
  assert.ok(m.charts >= 1 && m.irregular_vertices > 0, JSON.stringify(m));
  assert.ok(m.s_l >= 0 && m.s_l <= 1 && m.sj_min <= m.sj_mean, JSON.stringify(m));
  await page.waitForTimeout(300);
  await page.screenshot({ path: join(OUT, 'spot_control_mesh_charts.png') });
});

/**
 * Writes a glTF (`NAME.gltf` + its `.bin`, or the buffer at `uri`) of two tetrahedra that share
 * one vertex, as artist meshes often do: a pinched, non-manifold vertex.
 */
function writeBowTieGltf(dir, name, uri = `${name}.bin`) {
  const positions = [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0, 0, 0, -1];
  const indices = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3, 0, 4, 5, 0, 6, 4, 0, 5, 6, 4, 6, 5];
  const bin = Buffer.alloc(positions.length * 4 + indices.length * 2);
  positions.forEach((v, i) => bin.writeFloatLE(v, 4 * i));
  indices.forEach((v, i) => bin.writeUInt16LE(v, positions.length * 4 + 2 * i));
  const gltf = {
    asset: { version: '2.0' },
    scene: 0,
    scenes: [{ nodes: [0] }],
    nodes: [{ mesh: 0 }],
    meshes: [{ primitives: [{ attributes: { POSITION: 0 }, indices: 1 }] }],
    buffers: [{ byteLength: bin.length, uri }],
    bufferViews: [
      { buffer: 0, byteOffset: 0, byteLength: positions.length * 4 },
      { buffer: 0, byteOffset: positions.length * 4, byteLength: indices.length * 2 },
    ],
    accessors: [
      { bufferView: 0, componentType: 5126, count: 7, type: 'VEC3', min: [-1, -1, -1], max: [1, 1, 1] },
      { bufferView: 1, componentType: 5123, count: indices.length, type: 'SCALAR' },
    ],
  };
  writeFileSync(join(dir, `${name}.gltf`), JSON.stringify(gltf));
  writeFileSync(join(dir, `${name}.bin`), bin);
  return [join(dir, `${name}.gltf`), join(dir, `${name}.bin`)];
}

test('Metrics on an artist glTF with a pinched vertex: the metrics of the repaired mesh, a repair notice, as `squadgen metrics`', async () => {
  const dir = mkdtempSync(join(tmpdir(), 'squadgen-pinched-'));
  try {
    await loadFiles(page, writeBowTieGltf(dir, 'pinched'));
    const m = await runStage(page, 'run-metrics', 'metrics');
    assertDeclared('LayoutMetrics', m);
    assert.ok(m.repairs.some((line) => line.includes('non-manifold vertices')), JSON.stringify(m.repairs));
    const native = spawnSync(BIN, ['metrics', '--json', 'pinched.gltf'], { cwd: dir, encoding: 'utf8' });
    assert.equal(native.status, 0, native.stderr);
    assert.match(native.stderr, /pinched\.gltf: repaired: .*non-manifold vertices/);
    const expected = JSON.parse(native.stdout);
    for (const key of ['faces', 'charts', 'irregular_vertices', 's_l', 'sj_mean', 'sj_min', 'repairs']) {
      assert.deepEqual(m[key], expected[key], key);
    }
    assert.equal(m.components.length, 2, 'the pinch split: two tetrahedra');
    assert.match(await page.getByTestId('status').textContent(), /of the repaired mesh/);
    const notice = await page.locator('[data-testid=metrics-panel] tr[data-key="repairs"] td:last-child').textContent();
    assert.match(notice, /^measured after repair: .*non-manifold vertices/);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('a glTF whose buffer URI leaves its folder is refused, though the file was dropped with it', async () => {
  const dir = mkdtempSync(join(tmpdir(), 'squadgen-escape-'));
  try {
    const [gltf, bin] = writeBowTieGltf(dir, 'escape', '../escape.bin');
    const native = spawnSync(BIN, ['info', 'escape.gltf'], { cwd: dir, encoding: 'utf8' });
    assert.equal(native.status, 2, native.stderr);
    const message = native.stderr.trim().replace(/^squadgen: error: /, '');
    assert.match(message, /^escape\.gltf: resource "\.\.\/escape\.bin" is outside the folder of the glTF file/);
    await page.getByTestId('file-input').setInputFiles([gltf, bin]);
    await page.waitForFunction(() => document.querySelector('[data-testid=status]').dataset.state === 'error');
    const error = page.getByTestId('error');
    assert.match(await error.locator('.kind').textContent(), /^MeshIoError \(\w+\)$/);
    assert.ok((await error.textContent()).endsWith(message), await error.textContent());
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('recovering quads of the triangulated Spot agrees with `squadgen recover`, panel and OBJ download too', async () => {
  await loadFiles(page, join(SAMPLES, 'spot.obj'));
  const report = await runStage(page, 'run-recover', 'recovered');
  assertDeclared('RecoverReport', report);
  const strip = (info) => ({ ...info, file: '' });
  const dir = mkdtempSync(join(tmpdir(), 'squadgen-recover-'));
  try {
    const input = nativeInfo(SAMPLES, 'spot.obj');
    assert.equal(report.triangles_in, input.triangles);
    assert.ok(report.quads_out > input.triangles / 4, JSON.stringify(report));
    assert.equal(report.triangles_in, 2 * report.quads_out + report.triangles_left + report.invalid_faces);
    const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('download-obj').click()]);
    assert.equal(download.suggestedFilename(), 'spot_quads.obj');
    await download.saveAs(join(dir, 'browser.obj'));
    const downloaded = nativeInfo(dir, 'browser.obj');
    assert.equal(downloaded.quads, report.quads_out);
    assert.equal(downloaded.triangles, report.triangles_left);
    const cell = (key) => page.locator(`[data-testid=info-panel] tr[data-key="${key}"] td:last-child`).textContent();
    assert.equal(Number(await cell('quads')), report.quads_out);
    assert.equal(Number(await cell('faces')), downloaded.faces);
    await page.waitForTimeout(300);
    await page.screenshot({ path: join(OUT, 'spot_recovered.png') });
    // The browser runs the same code as `squadgen recover`, so it must agree exactly.
    const native = spawnSync(BIN, ['recover', join(SAMPLES, 'spot.obj'), '-o', join(dir, 'native.obj'), '--json'], { encoding: 'utf8' });
    assert.equal(native.status, 0, native.stderr);
    const expected = JSON.parse(native.stdout);
    // Timings differ by nature; the page reports its own total.
    delete expected.seconds;
    delete expected.phase_seconds;
    for (const [key, value] of Object.entries(expected)) assert.deepEqual(report[key], value, key);
    assert.deepEqual(strip(downloaded), strip(nativeInfo(dir, 'native.obj')));
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('CDF: a typed refusal without repair, then the PLY equals `squadgen cdf --repair` byte for byte', async () => {
  await loadFiles(page, join(SAMPLES, 'spot_control_mesh.obj'));
  // The control mesh has triangles and n-gons: without repair the stage refuses it.
  await page.getByTestId('cdf-repair').setChecked(false);
  await page.getByTestId('run-cdf').click();
  await waitForState(page, 'error');
  assert.match(await page.getByTestId('error').locator('.kind').textContent(), /^CdfError \(\w+\)$/);
  await page.getByTestId('cdf-repair').setChecked(true);
  const report = await runStage(page, 'run-cdf', 'cdf');
  assertDeclared('CdfReport', report);
  const dir = mkdtempSync(join(tmpdir(), 'squadgen-cdf-'));
  try {
    const native = spawnSync(BIN, ['cdf', 'spot_control_mesh.obj', '--repair', '-o', join(dir, 'native.ply')], { cwd: SAMPLES, encoding: 'utf8' });
    assert.equal(native.status, 0, native.stderr);
    assert.match(native.stdout, new RegExp(`: ${report.charts} charts; ${report.vertices} vertices`));
    const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('download-ply').click()]);
    assert.equal(download.suggestedFilename(), 'spot_control_mesh_cdf.ply');
    await download.saveAs(join(dir, 'browser.ply'));
    assert.ok(readFileSync(join(dir, 'browser.ply')).equals(readFileSync(join(dir, 'native.ply'))), 'PLY bytes differ');
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
  await page.getByTestId('cdf-repair').setChecked(false);
  await page.waitForTimeout(300);
  await page.screenshot({ path: join(OUT, 'spot_control_mesh_cdf.png') });
});

/**
 * Asserts that the page's extraction report equals `squadgen extract --json` with `flags` on the
 * same files (in `dir`), the Hausdorff distances up to rounding (random surface samples).
 */
function assertSameExtraction(report, dir, flags) {
  assertDeclared('ExtractReport', report);
  const native = spawnSync(BIN, ['extract', 'cube_tri.obj', '--fields', 'cube_fields.safetensors', '-o', join(OUT, 'extract_native.obj'), '--json', ...flags], { cwd: dir, encoding: 'utf8' });
  assert.equal(native.status, 0, native.stderr);
  const expected = JSON.parse(native.stdout);
  const got = structuredClone(report);
  for (const r of [expected, got]) delete r.seconds;
  for (const key of ['output', 'reached']) {
    assert.ok(Math.abs(got[key].hausdorff - expected[key].hausdorff) < 1e-9, JSON.stringify([got[key], expected[key]]));
    delete expected[key].hausdorff;
    delete got[key].hausdorff;
  }
  assert.deepEqual(got, expected);
}

test('extraction from a field file agrees with `squadgen extract --json`, at the default target and at the ones picked', async () => {
  // A remeshed cube (web/tests/fixtures) and its layout's exact fields per triangle, as
  // crate/tests/extract_roundtrip.rs builds them: the extractor must give back the cube.
  const dir = join(WEB, 'tests/fixtures');
  await loadFiles(page, join(dir, 'cube_tri.obj'));
  assert.equal(await page.getByTestId('run-extract').isEnabled(), false); // no field file yet
  await page.getByTestId('fields-input').setInputFiles(join(dir, 'cube_fields.safetensors'));
  assert.equal(await page.getByTestId('fields-name').textContent(), 'cube_fields.safetensors');
  const report = await runStage(page, 'run-extract', 'extracted', 180_000);
  assertSameExtraction(report, dir, []);
  assert.deepEqual(report.target, { kind: 'max_deviation', value: 0.005 });
  assert.equal(report.output.charts, 6);
  assert.equal(Number(await page.locator('[data-testid=info-panel] tr[data-key="quads"] td:last-child').textContent()), report.output.quads);
  // The refinement targets of the controls are the CLI's flags; picking a kind sets its default.
  const targetRow = page.locator('[data-testid=extract-panel] tr[data-key="refinement target"] td:last-child');
  assert.match(await targetRow.textContent(), /^Hausdorff ≤ 0\.5 %: \d+ faces, .*, met$/);
  await page.getByTestId('refine-kind').selectOption('faces');
  assert.equal(await page.getByTestId('refine-value').inputValue(), '5000');
  await page.getByTestId('refine-value').fill('600');
  // Each extraction replaces the page's mesh with its quads: the triangles again, same fields.
  await loadFiles(page, join(dir, 'cube_tri.obj'));
  const faces = await runStage(page, 'run-extract', 'extracted', 180_000);
  assertSameExtraction(faces, dir, ['--faces', '600']);
  assert.deepEqual(faces.target, { kind: 'faces', value: 600 });
  assert.ok(faces.reached.met && Math.abs(faces.output.faces - 600) <= 60, JSON.stringify(faces.reached));
  assert.equal(faces.output.charts, 6);
  assert.match(await targetRow.textContent(), /^about 600 faces: \d+ faces, .*, met$/);
  await page.getByTestId('refine-kind').selectOption('edge');
  await page.getByTestId('refine-value').fill('4');
  await loadFiles(page, join(dir, 'cube_tri.obj'));
  const edge = await runStage(page, 'run-extract', 'extracted', 180_000);
  assertSameExtraction(edge, dir, ['--edge', '4%']);
  assert.equal(edge.target.kind, 'edge_length');
  assert.ok(edge.reached.met && edge.reached.edge_length <= edge.target.value, JSON.stringify(edge.reached));
  // Out of range: the CLI's rule, as a typed error.
  await page.getByTestId('refine-kind').selectOption('faces');
  await page.getByTestId('refine-value').fill('0');
  await loadFiles(page, join(dir, 'cube_tri.obj'));
  await page.getByTestId('run-extract').click();
  await waitForState(page, 'error');
  assert.match(await page.getByTestId('error').textContent(), /refinement target faces: 0 is not in 1\.\.=10000000/);
  await page.getByTestId('refine-kind').selectOption('maxDeviation');
  assert.equal(await page.getByTestId('refine-value').inputValue(), '0.5');
  // A field file for another mesh is refused with the CLI's typed error.
  await loadFiles(page, join(SAMPLES, 'spot.obj'));
  await page.getByTestId('run-extract').click();
  await waitForState(page, 'error');
  assert.match(await page.getByTestId('error').locator('.kind').textContent(), /^ExtractError \(RowCount\)$/);
  assert.match(await page.getByTestId('error').textContent(), /cube_fields\.safetensors: field file: `cdf` has \d+ rows/);
});

test('cancel stops a running computation and the page recovers', async () => {
  await loadFiles(page, join(SAMPLES, 'spot.obj'));
  // Both clicks in one task, so the cancel lands while the worker is busy with the metrics.
  await page.evaluate(() => {
    document.querySelector('[data-testid=run-metrics]').click();
    document.querySelector('[data-testid=cancel]').click();
  });
  await page.waitForFunction(() => document.querySelector('[data-testid=status]').textContent === 'Cancelled; mesh reloaded');
  assert.equal(await page.getByTestId('error').isVisible(), false);
  // A fresh worker holds the reloaded mesh: metrics run to the end now.
  assert.equal((await runStage(page, 'run-metrics', 'metrics')).faces, nativeInfo(SAMPLES, 'spot.obj').faces);
});

test('the OBJ download parses back to the same faces', async () => {
  await loadFiles(page, join(SAMPLES, 'spot_control_mesh.obj'));
  const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('download-obj').click()]);
  assert.equal(download.suggestedFilename(), 'spot_control_mesh.obj');
  const path = join(OUT, 'download.obj');
  await download.saveAs(path);
  const faces = readFileSync(path, 'utf8').split('\n').filter((l) => l.startsWith('f ')).length;
  assert.equal(faces, nativeInfo(SAMPLES, 'spot_control_mesh.obj').faces);
  // And the native reader agrees on everything but the name.
  const again = nativeInfo(OUT, 'download.obj');
  const original = nativeInfo(SAMPLES, 'spot_control_mesh.obj');
  assert.deepEqual({ ...again, file: '' }, { ...original, file: '' });
});

test('an invalid file shows the typed error the CLI prints', async () => {
  const dir = mkdtempSync(join(tmpdir(), 'squadgen-bad-'));
  const bad = 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n';
  writeFileSync(join(dir, 'broken.obj'), bad);
  const native = spawnSync(BIN, ['info', 'broken.obj'], { cwd: dir, encoding: 'utf8' });
  rmSync(dir, { recursive: true, force: true });
  assert.notEqual(native.status, 0);
  const message = native.stderr.trim().replace(/^squadgen: error: /, '');
  assert.match(message, /^broken\.obj:4: face index 9 out of range/);
  await page.getByTestId('file-input').setInputFiles({ name: 'broken.obj', mimeType: 'text/plain', buffer: Buffer.from(bad) });
  await page.waitForFunction(() => document.querySelector('[data-testid=status]').dataset.state === 'error');
  const error = page.getByTestId('error');
  assert.equal(await error.isVisible(), true);
  assert.equal(await error.locator('.kind').textContent(), 'MeshIoError (IndexOutOfRange)');
  assert.ok((await error.textContent()).endsWith(message), await error.textContent());
  // The mesh shown before stays loaded and usable.
  assert.equal(await page.getByTestId('run-metrics').isEnabled(), true);
  await page.screenshot({ path: join(OUT, 'invalid_file.png') });
  // An unknown format is refused the same way, before reaching the worker.
  await page.getByTestId('file-input').setInputFiles({ name: 'notes.txt', mimeType: 'text/plain', buffer: Buffer.from('hello') });
  await page.waitForFunction(() => document.querySelector('[data-testid=error]').textContent.includes('unknown mesh format'));
});

test('the self-contained library (dist/lib/squadgen.js) loads, measures, exports and throws typed errors', async () => {
  const text = readFileSync(join(SAMPLES, 'spot_control_mesh.obj'), 'utf8');
  const r = await page.evaluate(async (obj) => {
    const sg = await import('./lib/squadgen.js');
    const bytes = new TextEncoder().encode(obj);
    const { version } = await sg.init();
    const { meshId, info, render } = await sg.loadMesh({ name: 'spot_control_mesh.obj', bytes });
    // A File alone (a File has a bytes() method: it must not pass for a { name, bytes } source).
    const fromFile = await sg.loadMesh(new File([obj], 'spot_control_mesh.obj'));
    const { metrics } = await sg.metrics(meshId);
    const glb = await sg.exportMesh(meshId, 'glb');
    let error = null;
    try {
      await sg.loadMesh({ name: 'x.obj', bytes: new TextEncoder().encode('v 0 0 0\nf 1 2 3\n') });
    } catch (e) {
      error = { name: e.name, kind: e.kind, message: e.message, typed: e instanceof sg.SquadGenError };
    }
    return {
      supported: sg.supported,
      version,
      info,
      fileInfo: fromFile.info,
      callerBytesKept: bytes.byteLength === obj.length,
      positions: render.positions.length,
      charts: metrics.charts,
      glbMagic: String.fromCharCode(...glb.slice(0, 4)),
      error,
    };
  }, text);
  assert.equal(r.supported, true);
  assert.match(r.version, /^\d+\.\d+\.\d+$/);
  assert.deepEqual(r.info, nativeInfo(SAMPLES, 'spot_control_mesh.obj'));
  assert.deepEqual(r.fileInfo, r.info);
  assert.equal(r.callerBytesKept, true);
  assert.equal(r.positions, 3 * r.info.vertices);
  assert.ok(r.charts >= 1);
  assert.equal(r.glbMagic, 'glTF');
  assert.deepEqual(r.error, { name: 'MeshIoError', kind: 'IndexOutOfRange', message: 'x.obj:2: face index 2 out of range (mesh has 1 vertices)', typed: true });
});

test('served without cross-origin isolation, the page runs the plain build, with the same metrics and recovery', { skip: NO_THREADS }, async () => {
  const plainServer = await serve(DIST, 0, { isolated: false });
  const plainErrors = [];
  const plain = await openPage(context, plainServer.url, plainErrors);
  try {
    assert.equal(await plain.evaluate(() => crossOriginIsolated), false);
    assert.deepEqual(await compute(plain), { build: 'single', threads: 1, isolated: 'false' });
    assert.equal((await compute()).build, 'threads');
    const runs = [
      ['spot_control_mesh.obj', 'run-metrics', 'metrics'],
      ['spot.obj', 'run-metrics', 'metrics'],
      ['spot.obj', 'run-recover', 'recovered'],
    ];
    for (const [file, button, state] of runs) {
      const results = [];
      for (const p of [page, plain]) {
        await loadFiles(p, join(SAMPLES, file));
        const r = await runStage(p, button, state, 120_000);
        delete r.seconds; // recovery reports its own wall time
        results.push(r);
      }
      assert.deepEqual(results[0], results[1], `${file} ${button}: threaded and plain builds differ`);
    }
  } finally {
    await plain.close();
    await plainServer.close();
  }
  assert.deepEqual(plainErrors, []);
});

test('no uncaught errors in the page', () => {
  // Downloads and errors above are expected to be handled, never thrown.
  assert.deepEqual(consoleErrors, []);
});
