// Debian's chromium under Playwright (playwright-core, no browser download), headless, in a
// fresh profile, for the browser tests. WebGL runs on SwiftShader, which chromium only enables
// when asked to; `webgpu` adds `--enable-unsafe-webgpu`, which on a machine without a GPU gives
// chromium's SwiftShader WebGPU adapter (without it requestAdapter() resolves to null), and
// leaves out `--disable-gpu`, which would remove that adapter.
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

export const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';

/** Starts chromium; `close()` ends it and removes its profile. */
export async function launchChromium({ webgpu = false } = {}) {
  const profile = mkdtempSync(join(tmpdir(), 'squadgen-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1280, height: 800 },
    acceptDownloads: true,
    args: [
      '--headless', '--no-sandbox', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      ...(webgpu ? ['--enable-unsafe-webgpu'] : ['--disable-gpu']),
    ],
  });
  const close = async () => {
    await context.close();
    rmSync(profile, { recursive: true, force: true });
  };
  return { context, close };
}
