// What the browser test files share: where things are, and driving the page through its test
// hooks (data-testid; `status` carries data-state, `result-json` the last result as JSON).
import assert from 'node:assert/strict';
import { homedir } from 'node:os';
import { join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

export const WEB = resolve(fileURLToPath(new URL('..', import.meta.url)));
export const SAMPLES = resolve(WEB, '../www-assets/samples');
export const OUT = join(WEB, 'tests/out');
export const DIST = process.env.SQUADGEN_WEB_DIST ?? join(WEB, 'dist');
const TARGET = process.env.CARGO_TARGET_DIR ?? join(homedir(), '.cache/squadgen/target');
/** The native CLI that web/test.sh builds (tests/native.sh), where no variable names another. */
export const NATIVE_BIN = join(TARGET, 'debug/squadgen');

/**
 * A new tab on the page at `url`, once its worker is ready; console errors and uncaught
 * exceptions go to `errors`.
 */
export async function openPage(context, url, errors) {
  const page = await context.newPage();
  page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.getByTestId('status').and(page.locator('[data-state=ready]')).waitFor({ timeout: 30_000 });
  return page;
}

/** Waits until the status line reaches `state` (or fails fast on an error state). */
export async function waitForState(page, state, timeout = 60_000) {
  await page.waitForFunction(
    (s) => ['error', s].includes(document.querySelector('[data-testid=status]').dataset.state),
    state,
    { timeout },
  );
  const status = page.getByTestId('status');
  assert.equal(await status.getAttribute('data-state'), state, `status: ${await status.textContent()}`);
}

/** The last result the page shows (`result-json`), parsed. */
export async function resultJson(page) {
  return JSON.parse(await page.getByTestId('result-json').textContent());
}

/** Loads the files through the file input and waits until the mesh is shown. */
export async function loadFiles(page, files) {
  await page.getByTestId('file-input').setInputFiles(files);
  await waitForState(page, 'loaded');
}

/** Clicks a stage's button (`run-metrics`, `run-recover`, ...) and resolves with its result. */
export async function runStage(page, button, state, timeout = 60_000) {
  await page.getByTestId(button).click();
  await waitForState(page, state, timeout);
  return resultJson(page);
}
