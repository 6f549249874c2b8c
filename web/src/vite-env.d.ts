// For the TypeScript check (tsconfig.json): vite's `squadgen-wasm` alias is the wasm-bindgen
// output in ../pkg that build.sh writes, not there before a build, so its modules are untyped.
declare module 'squadgen-wasm/*';
