// End-to-end test of the page's Remesh (the networks in the browser) with the fixture-size
// weights of shared/parity (reduced config, seeded random weights): one Remesh of spot.obj with
// the checkpoints picked as files on burn's ndarray backend, compared number for number with the
// native `squadgen remesh --json` on the same inputs and seed (Euler, 2 steps, 64 latents); then
// the same checkpoints from URLs on the `auto` backend (WebGPU where headless chromium gives an
// adapter: SwiftShader with --enable-unsafe-webgpu; else the CPU with the notice shown), and once
// more after a reload, when they must come from the browser's store (OPFS, src/download.js).
//
//   SQUADGEN_NETS_BIN=path/to/squadgen (built with --features nets) node --test tests/remesh.test.mjs
// SQUADGEN_NETS_BIN defaults to $CARGO_TARGET_DIR/debug/squadgen, CARGO_TARGET_DIR to
// ~/.cache/squadgen/target (what web/test.sh builds through tests/native.sh); SQUADGEN_SHARED
// (default ../../shared from web/) holds parity/.
import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import { copyFileSync, existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { serve } from './server.mjs';
import { launchChromium } from './chromium.mjs';
import { assertDeclared } from './declared.mjs';
import { DIST, NATIVE_BIN, OUT, SAMPLES, WEB, loadFiles, openPage, runStage } from './page.mjs';

const NETS_BIN = process.env.SQUADGEN_NETS_BIN ?? NATIVE_BIN;
const PARITY = join(process.env.SQUADGEN_SHARED ?? resolve(WEB, '../../shared'), 'parity');
const NO_NETS = existsSync(join(DIST, 'nets/squadgen_nets_bg.wasm')) ? false : 'no nets module in dist (built with SQUADGEN_WEB_NETS=0)';

const MESH = 'spot.obj';
const VAE = 'sqvae_weights.safetensors';
const SIT = 'sqdiffuse_weights.safetensors';
/**
 * The run both sides make: fixture-size networks, few samples, a coarse remesh, Euler, and a
 * face-count refinement target. (At the default deviation target the random weights' layout
 * of about 80 charts, 13 % from the surface, refines to the 20k-face cap: 8 s of extraction in
 * the page, and 50-60 s beside SwiftShader, whose GPU process keeps both cores busy after a
 * WebGPU generation.)
 */
const RUN = { latents: 64, sampler: 'euler', steps: 2, seed: 3, samples: 4000, edgePercent: 5, faces: 2000 };

let server, context, closeBrowser, native, nativeBestOf2;

/** `squadgen remesh --json` of the run, plus `extra`, writing into `dir`. */
function nativeRemesh(dir, extra) {
  const r = spawnSync(NETS_BIN, [
    'remesh', join(SAMPLES, MESH), '--vae', join(PARITY, VAE), '--sit', join(PARITY, SIT), '--config', PARITY,
    '--backend', 'ndarray', '--latents', String(RUN.latents), '--sampler', RUN.sampler, '--steps', String(RUN.steps),
    '--seed', String(RUN.seed), '--samples', String(RUN.samples), '--target-fraction', String(RUN.edgePercent / 100),
    '--faces', String(RUN.faces),
    '-o', join(dir, 'out.obj'), '--fields-out', join(dir, 'extract_mesh.safetensors'), '--json', ...extra,
  ], { encoding: 'utf8' });
  // Exit 2 with the report printed: the fields came out but no layout (random weights).
  assert.ok(r.status === 0 || (r.status === 2 && r.stdout.trim()), `squadgen remesh: ${r.status}\n${r.stderr}`);
  return JSON.parse(r.stdout);
}
const consoleErrors = [];

before(async () => {
  if (NO_NETS) return;
  assert.ok(existsSync(join(PARITY, VAE)), `no fixture weights at ${PARITY}: set SQUADGEN_SHARED`);
  assert.ok(existsSync(NETS_BIN), `no native squadgen with the nets feature at ${NETS_BIN}: set SQUADGEN_NETS_BIN or run web/test.sh`);
  mkdirSync(OUT, { recursive: true });
  const dir = mkdtempSync(join(tmpdir(), 'squadgen-remesh-'));
  native = nativeRemesh(dir, []);
  nativeBestOf2 = nativeRemesh(dir, ['--candidates', '2']);
  rmSync(dir, { recursive: true, force: true });
  // The URL runs fetch the checkpoints from the page's own server.
  mkdirSync(join(DIST, 'test-ckpt'), { recursive: true });
  for (const f of [VAE, SIT]) copyFileSync(join(PARITY, f), join(DIST, 'test-ckpt', f));
  server = await serve(DIST);
  ({ context, close: closeBrowser } = await launchChromium({ webgpu: true }));
});

after(async () => {
  await closeBrowser?.();
  await server?.close();
  rmSync(join(DIST, 'test-ckpt'), { recursive: true, force: true });
});

/** Runs `use(page)` on a fresh tab of the page, closed afterwards. */
async function withPage(use) {
  const page = await openPage(context, server.url, consoleErrors);
  try {
    return await use(page);
  } finally {
    await page.close();
  }
}

/**
 * Loads the mesh, sets the run's settings, and runs one Remesh; resolves with the report (of the
 * declared type) and the run's wall time.
 */
async function remesh(page, { backend, files, candidates = 1 }) {
  await loadFiles(page, join(SAMPLES, MESH));
  if (files) {
    await page.getByTestId('vae-input').setInputFiles(join(PARITY, VAE));
    await page.getByTestId('sit-input').setInputFiles(join(PARITY, SIT));
  } else {
    await page.getByTestId('vae-url').fill(`test-ckpt/${VAE}`);
    await page.getByTestId('sit-url').fill(`test-ckpt/${SIT}`);
  }
  await page.getByTestId('config-input').setInputFiles(join(PARITY, 'reduced_config.json'));
  await page.waitForFunction(() => document.querySelector('[data-testid=config-name]').textContent === 'reduced_config.json');
  await page.getByTestId('nets-backend').selectOption(backend);
  await page.getByTestId('nets-latents').fill(String(RUN.latents));
  await page.getByTestId('nets-sampler').selectOption(RUN.sampler);
  await page.getByTestId('nets-steps').fill(String(RUN.steps));
  await page.getByTestId('nets-seed').fill(String(RUN.seed));
  await page.getByTestId('nets-candidates').fill(String(candidates));
  await page.getByTestId('nets-samples').fill(String(RUN.samples));
  await page.getByTestId('nets-edge').fill(String(RUN.edgePercent));
  await page.getByTestId('refine-kind').selectOption('faces');
  await page.getByTestId('refine-value').fill(String(RUN.faces));
  const t0 = Date.now();
  const report = await runStage(page, 'run-remesh', 'remeshed', 600_000);
  const wall_s = (Date.now() - t0) / 1000;
  assertDeclared("RemeshResult['report']", report);
  return { ...report, wall_s };
}

/**
 * Every field summary agrees with the native one within `tol` (relative to max(1, |value|));
 * logs the worst error. Both sides run the same f32 arithmetic in different orders (native
 * ndarray's matrix products use SIMD, wasm's do not; WebGPU is another order again): measured
 * 3.5e-6 for ndarray in the browser, 4.5e-4 for WebGPU on SwiftShader.
 */
function assertFieldsMatch(got, want, tol, label) {
  assert.deepEqual(Object.keys(got).sort(), Object.keys(want).sort(), `${label}: field names`);
  let worst = [0, ''];
  for (const [name, w] of Object.entries(want)) {
    const g = got[name];
    assert.equal(g.count, w.count, `${label}: ${name}.count`);
    for (const k of ['mean', 'mean_abs', 'min', 'max', 'weighted']) {
      const err = Math.abs(g[k] - w[k]) / Math.max(1, Math.abs(w[k]));
      if (err > worst[0]) worst = [err, `${name}.${k}`];
      assert.ok(err <= tol, `${label}: ${name}.${k} = ${g[k]}, native ${w[k]} (error ${err.toExponential(2)} > ${tol})`);
    }
  }
  console.log(`# ${label}: worst field-summary difference ${worst[0].toExponential(2)} (${worst[1]})`);
}

test('one Remesh with the fixture weights (files, ndarray) gives the native fields', { skip: NO_NETS }, () =>
  withPage(async (page) => {
    const r = await remesh(page, { backend: 'ndarray', files: true });
    console.log(`# browser ndarray remesh: ${r.wall_s.toFixed(1)} s, ${r.queries} queries, native generate ${native.seconds.generate.toFixed(2)} s`);
    assert.equal(r.backend, 'ndarray');
    assert.equal(r.notice, null);
    assert.deepEqual(r.sampler, { name: RUN.sampler, steps: RUN.steps, published: false, notice: null });
    assert.equal(r.precision, 'f32', 'ndarray has no f16');
    assert.equal(await page.getByTestId('nets-notice').isVisible(), false);
    assert.deepEqual(r.checkpoints.vae, { from: 'file', bytes: 4270984, sha256: null, verified: false, tensors: 198 });
    assert.equal(r.checkpoints.sit.tensors, 50);
    assert.equal(r.queries, native.queries);
    assert.equal(r.stats.evaluations, native.evaluations);
    assert.ok(Math.abs(r.frame.scale - native.frame.scale) < 1e-9 * native.frame.scale, `${r.frame.scale} vs ${native.frame.scale}`);
    assertFieldsMatch(r.fields, native.fields, 1e-4, 'ndarray');
    // Random weights: extraction may refuse the fields, but the page and the CLI agree on that.
    assert.equal(r.extraction === null, native.extraction === null, `browser: ${JSON.stringify(r.extract_error)}, native: ${native.extract_error}`);
    if (r.extraction) {
      assert.deepEqual(r.extraction.target, { kind: 'faces', value: RUN.faces });
      assert.deepEqual(r.extraction.target, native.extraction.target);
      assert.equal(r.extraction.output.faces, native.extraction.output.faces);
      assert.match(await page.locator('[data-testid=remesh-panel] tr[data-key="refinement target"] td:last-child').textContent(), /^about 2000 faces: /);
    }
    else assert.ok(r.extract_error.message.length > 0);
    assert.equal(await page.getByTestId('download-fields').getAttribute('class'), '');
    await page.screenshot({ path: join(OUT, 'remesh_ndarray.png') });
  }));

test('best of two candidates (ndarray) keeps the one `squadgen remesh --candidates 2` keeps, and each one can be viewed', { skip: NO_NETS }, () =>
  withPage(async (page) => {
    const r = await remesh(page, { backend: 'ndarray', files: true, candidates: 2 });
    const want = nativeBestOf2.candidates;
    assert.deepEqual(r.candidates.map((c) => c.seed), [RUN.seed, RUN.seed + 1]);
    assert.equal(r.chosen, nativeBestOf2.chosen);
    r.candidates.forEach((c, i) => {
      for (const k of ['charts', 'irregular_vertices', 'faces']) assert.equal(c[k], want[i][k], `candidate ${i} ${k}`);
      assert.equal(c.s_l === null, want[i].s_l === null, `candidate ${i}: ${c.error} / ${want[i].error}`);
      if (c.s_l !== null) assert.ok(Math.abs(c.s_l - want[i].s_l) < 1e-6, `candidate ${i} S_l ${c.s_l} vs ${want[i].s_l}`);
    });
    assertFieldsMatch(r.fields, nativeBestOf2.fields, 1e-4, 'best of 2');
    const buttons = page.getByTestId('candidate');
    assert.equal(await buttons.count(), 2);
    assert.equal(await buttons.nth(r.chosen).getAttribute('aria-pressed'), 'true');
    // The other candidate, when it has a layout, is shown on pressing its button.
    const other = 1 - r.chosen;
    if (r.candidates[other].meshId !== null) {
      await buttons.nth(other).click();
      await page.waitForFunction(() => document.querySelector('[data-testid=status]').textContent.startsWith('Showing candidate'));
      assert.equal(await buttons.nth(other).getAttribute('aria-pressed'), 'true');
      const faces = await page.locator('[data-testid=info-panel] tr[data-key="faces"] td:last-child').textContent();
      assert.equal(Number(faces), r.candidates[other].faces);
    }
  }));

test('Remesh from URLs on the auto backend, then again from the browser\'s store', { skip: NO_NETS }, async () => {
  const r = await withPage(async (page) => {
    const [hasAdapter, hasF16] = await page.evaluate(async () => {
      const a = await navigator.gpu?.requestAdapter();
      return [Boolean(a), Boolean(a?.features.has('shader-f16'))];
    });
    const r = await remesh(page, { backend: 'auto', files: false });
    console.log(`# browser auto remesh: backend ${r.backend} (adapter: ${hasAdapter}, shader-f16: ${hasF16}), precision ${r.precision}, ${r.wall_s.toFixed(1)} s`);
    assert.equal(r.backend, hasAdapter ? 'wgpu' : 'ndarray');
    // f16 weight matrices exactly where the adapter has shader-f16.
    assert.equal(r.precision, r.backend === 'wgpu' && hasF16 ? 'f16-weights' : 'f32');
    // The notice shows exactly when the networks fell back to the CPU.
    assert.equal(await page.getByTestId('nets-notice').isVisible(), r.backend === 'ndarray');
    if (r.backend === 'ndarray') assert.match(r.notice, /No WebGPU adapter/);
    assert.deepEqual(r.sampler, { name: RUN.sampler, steps: RUN.steps, published: false, notice: null });
    assert.equal(r.checkpoints.vae.from, 'network');
    assert.equal(r.checkpoints.sit.from, 'network');
    // Not a hub URL: no published digest to check against, but the SHA-256 is computed and kept.
    assert.equal(r.checkpoints.vae.verified, false);
    assert.equal(r.checkpoints.vae.sha256, createHash('sha256').update(readFileSync(join(PARITY, VAE))).digest('hex'));
    // WebGPU (SwiftShader) computes in f32 in another order than ndarray (5e-3); f16 weights
    // add the f16 parity tolerance (1e-2, crate/nets/src/parity.rs).
    const tol = r.backend !== 'wgpu' ? 1e-4 : r.precision === 'f16-weights' ? 1.5e-2 : 5e-3;
    assertFieldsMatch(r.fields, native.fields, tol, `${r.backend} ${r.precision}`);
    await page.screenshot({ path: join(OUT, `remesh_${r.backend}.png`) });
    return r;
  });
  // A new tab: the session is gone, the checkpoints come from the browser's store.
  const again = await withPage((page) => remesh(page, { backend: 'auto', files: false }));
  assert.equal(again.checkpoints.vae.from, 'cache');
  assert.equal(again.checkpoints.sit.from, 'cache');
  assertFieldsMatch(again.fields, r.fields, 1e-6, 'cached');
});

test('one network layer (the transformer MLP) on WebGPU agrees with ndarray', { skip: NO_NETS }, () =>
  withPage(async (page) => {
    const hasAdapter = await page.evaluate(async () => Boolean(await navigator.gpu?.requestAdapter()));
    const r = await page.evaluate(async () => {
      const m = await import('./nets/squadgen_nets.js');
      await m.default({ module_or_path: new URL('./nets/squadgen_nets_bg.wasm', location.href).href });
      try {
        return await m.checkLayerWebgpu(64, 256, 7);
      } catch (e) {
        return { error: String(e?.message ?? e) };
      }
    });
    console.log(`# layer on WebGPU vs ndarray: ${JSON.stringify(r)}`);
    if (!hasAdapter) {
      assert.match(r.error, /WebGPU/);
      return;
    }
    assert.equal(r.error, undefined, r.error);
    assert.equal(r.count, 256 * 64);
    assert.equal(r.finite, true);
    assert.ok(r.maxRel < 1e-4, `max relative difference ${r.maxRel}`);
  }));

test('the released-model button points both checkpoints at the hub and the config at released', { skip: NO_NETS }, () =>
  withPage(async (page) => {
    await page.getByTestId('config-input').setInputFiles(join(PARITY, 'reduced_config.json'));
    await page.waitForFunction(() => document.querySelector('[data-testid=config-name]').textContent === 'reduced_config.json');
    await page.getByTestId('released-model').click();
    const hub = 'https://huggingface.co/microsoft/SQuadGen/resolve/main/ckpts/';
    assert.equal(await page.getByTestId('vae-url').inputValue(), `${hub}sqvae_geomae.safetensors`);
    assert.equal(await page.getByTestId('sit-url').inputValue(), `${hub}sqdiffuse.safetensors`);
    assert.equal(await page.getByTestId('config-name').textContent(), 'released');
  }));

test('no uncaught errors in the Remesh pages', { skip: NO_NETS }, () => {
  assert.deepEqual(consoleErrors, []);
});
