// The compute worker as the page and bundled embedders load it. It prefers the threaded wasm
// build (rayon on a pool of Web Workers over shared memory), which needs a cross-origin
// isolated page (COOP/COEP headers) for SharedArrayBuffer, and else takes the plain one.
//
// The threaded build is not bundled: wasm-bindgen-rayon's pool workers load themselves and the
// wasm-bindgen glue by relative URL, which bundlers mangle, so build.sh copies pkg/threads to
// dist/threads as plain ES modules and the worker imports it from there at run time. Where
// there is no such folder (the vite dev server, an embedding editor's own bundler) or the
// threaded build fails to start, the plain build, bundled here with its wasm as an asset, runs.
import { startWorker } from './worker-core.js';
import * as single from 'squadgen-wasm/squadgen.js';
import singleWasmUrl from 'squadgen-wasm/squadgen_bg.wasm?url';

/** Where build.sh puts the threaded build, relative to this worker's chunk in dist/assets/. */
const THREADS_DIR = '../threads/';

/** Pool size: every core, at least 2 (so a 1-core machine still exercises the pool), at most 16. */
const poolSize = () => Math.max(2, Math.min(navigator.hardwareConcurrency || 2, 16));

/**
 * Whether this bundle was built with dist/threads beside it: build.sh sets VITE_SQUADGEN_THREADS
 * for vite; the dev server and other bundlers leave it unset, and so never ask for a missing file.
 */
const threadsBuilt = import.meta.env?.VITE_SQUADGEN_THREADS === '1';

const threadsAvailable = threadsBuilt && self.crossOriginIsolated === true && typeof SharedArrayBuffer === 'function';

/**
 * The nets module (crate/nets-wasm), unbundled in dist/nets like the threaded build; imported only
 * when a Remesh is asked for. build.sh sets VITE_SQUADGEN_NETS=1 when it built it.
 */
const netsUrl = import.meta.env?.VITE_SQUADGEN_NETS === '1' ? new URL('../nets/squadgen_nets.js', import.meta.url).href : null;

startWorker([
  ...(threadsAvailable
    ? [{
        name: 'threads',
        load: async () => {
          const base = new URL(THREADS_DIR, import.meta.url);
          const module = await import(/* @vite-ignore */ new URL('squadgen.js', base).href);
          return { module, source: new URL('squadgen_bg.wasm', base).href, threads: poolSize() };
        },
      }]
    : []),
  { name: 'single', load: async () => ({ module: single, source: singleWasmUrl }) },
], { nets: netsUrl });
