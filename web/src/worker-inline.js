// The compute worker of the self-contained library: inlined as a blob: worker, it has no base
// URL to fetch the wasm from, so its first message carries the wasm bytes (squadgen-inline.js
// sends them before any request; message order is kept).
import { startWorker } from './worker-core.js';

self.onmessage = ({ data }) => startWorker(data.wasm);
