// The compute worker of the self-contained library: inlined as a blob: worker, it has no base
// URL to fetch the wasm from, so its first message carries the wasm bytes (squadgen-inline.js
// sends them before any request; message order is kept). It runs the plain (single-threaded)
// build: the threaded one's pool workers load their script by URL, which a blob: worker has not.
import { startWorker } from './worker-core.js';
import * as single from 'squadgen-wasm/squadgen.js';

self.onmessage = ({ data }) => startWorker([{ name: 'single', load: async () => ({ module: single, source: data.wasm }) }]);
