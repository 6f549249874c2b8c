// The compute worker as the page and bundled embedders load it: the wasm is a separate asset.
import { startWorker } from './worker-core.js';
import wasmUrl from 'squadgen-wasm/squadgen_bg.wasm?url';

startWorker(wasmUrl);
