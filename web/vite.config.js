// Vite configuration of the browser tool. The wasm-bindgen output lives in ../pkg (git-ignored,
// written by build.sh) and is imported as `squadgen-wasm`; the sample meshes of ../www-assets are
// the public folder, so they are served at /samples/... and copied into dist. The dev and preview
// servers send the COOP/COEP headers that make the page cross-origin isolated, which the threaded
// build will need for SharedArrayBuffer (tests/server.mjs sends the same for the built page).
import { defineConfig } from 'vite';
import { fileURLToPath } from 'node:url';

const isolation = {
  'Cross-Origin-Opener-Policy': 'same-origin',
  'Cross-Origin-Embedder-Policy': 'require-corp',
};

export default defineConfig({
  base: './',
  publicDir: fileURLToPath(new URL('../www-assets', import.meta.url)),
  resolve: {
    alias: { 'squadgen-wasm': fileURLToPath(new URL('../pkg/single', import.meta.url)) },
  },
  build: { target: 'es2022', outDir: 'dist', emptyOutDir: true, chunkSizeWarningLimit: 1024 },
  worker: { format: 'es' },
  // dist/threads (the threaded build, unbundled) is only in the built page (build.sh sets
  // VITE_SQUADGEN_THREADS=1 for it): the dev server runs the plain build.
  server: { host: '127.0.0.1', port: 8080, headers: isolation, fs: { allow: ['..'] } },
  preview: { host: '127.0.0.1', port: 8080, headers: isolation },
});
