#!/usr/bin/env bash
# The browser tool's tests, as CI runs them: installs what is missing (Debian's chromium, the
# npm packages, wasm-bindgen-cli, the nightly rust-src and wasm32 target through build.sh),
# builds the page with its plain and threaded wasm modules and the nets module (web/build.sh),
# builds the native CLI the page is compared with (tests/native.sh: the CLI with the networks,
# the test command's one native build), and runs the headless browser tests (web/tests/); before
# all that, the TypeScript check (npm run typecheck).
# SQUADGEN_WEB_NETS=0 leaves the nets module and its CLI out (the Remesh tests skip, saying so).
# Screenshots and the downloaded OBJ land in web/tests/out/.
set -euo pipefail
WEB="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$WEB/.." && pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/squadgen/target}"
export CHROMIUM="${CHROMIUM:-/usr/bin/chromium}"

[ -x "$CHROMIUM" ] || "$ROOT/tests/install.sh" apt

# The TypeScript check first (seconds): the JS sources against src/squadgen.d.ts. The browser
# tests check what the wasm module returns against the same declarations (tests/declared.mjs).
"$WEB/build.sh" npm
(cd "$WEB" && npm run --silent typecheck)

"$WEB/build.sh"

# The native CLI whose `info --json` the page must reproduce and whose `remesh --json` the
# page's Remesh must match: the test command's one native build (tests/native.sh), with the nets.
if [ -z "${SQUADGEN_BIN:-}" ] || [ -z "${SQUADGEN_NETS_BIN:-}" ]; then
  native_bin="$(CARGO_TARGET_DIR="$CARGO_TARGET_DIR" "${SQUADGEN_CRATE_ROOT:-$ROOT}/tests/native.sh" bin)"
  export SQUADGEN_BIN="${SQUADGEN_BIN:-$native_bin}"
  export SQUADGEN_NETS_BIN="${SQUADGEN_NETS_BIN:-$native_bin}"
fi

cd "$WEB"
# One test file at a time: after a WebGPU run, SwiftShader's GPU process keeps the cores busy
# until its browser closes, and the page tests beside it slowed from 30 s to 265 s (the
# threaded build's workers starve); in sequence the files take less than they did in parallel.
node --test --test-concurrency=1 --test-reporter=spec tests/
