// The self-contained library build for embedding: dist/lib/squadgen.js, one ES module with the
// worker and the wasm inlined (src/squadgen-inline.js). Runs after the page build (build.sh),
// so it must not empty dist.
import { defineConfig, mergeConfig } from 'vite';
import base from './vite.config.js';

export default mergeConfig(
  base,
  defineConfig({
    publicDir: false,
    build: {
      outDir: 'dist/lib',
      emptyOutDir: false,
      lib: { entry: 'src/squadgen-inline.js', formats: ['es'], fileName: () => 'squadgen.js' },
    },
  }),
);
