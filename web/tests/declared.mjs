// Checks a value the page got from the wasm module (a report, a mesh's info, the metrics) against
// the type src/squadgen.d.ts declares for it: the value is written as an object literal
// annotated with that type and compiled with tsc (strict), so a key the Rust side returns that the
// declarations lack (object literals admit no excess property), a declared non-optional key it
// does not return, or a value of another type fails, at any depth. The declarations are
// hand-written; this is what keeps them the shape of what the serde structs serialize.
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { WEB } from './page.mjs';

const TSC = join(WEB, 'node_modules/.bin/tsc');
/** Resolves to src/squadgen.d.ts, as the page's own imports of it do. */
const DECLARATIONS = join(WEB, 'src/squadgen.js');

/**
 * Fails unless `value` (JSON data) has the declared type `type`, a type expression over the
 * declarations' exports: `ExtractReport`, `RemeshResult['report']`.
 */
export function assertDeclared(type, value) {
  const dir = mkdtempSync(join(tmpdir(), 'squadgen-declared-'));
  try {
    writeFileSync(
      join(dir, 'value.ts'),
      `import type * as D from ${JSON.stringify(DECLARATIONS)};\n` +
        `export const value: D.${type} = ${JSON.stringify(value, null, 1)};\n`,
    );
    // Run in the temporary folder: no tsconfig.json there to be passed over.
    const r = spawnSync(
      TSC,
      ['--noEmit', '--strict', '--target', 'es2022', '--module', 'esnext', '--moduleResolution', 'bundler', '--lib', 'es2022,dom', 'value.ts'],
      { cwd: dir, encoding: 'utf8' },
    );
    assert.ok(!r.error, `tsc: ${r.error}`);
    assert.equal(r.status, 0, `not the declared ${type} (src/squadgen.d.ts):\n${r.stdout}${r.stderr}\n${JSON.stringify(value)}`);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
}
