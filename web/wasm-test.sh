#!/usr/bin/env bash
# The wasm API's own tests in headless Chromium (issue 8), as CI runs them: wasm-bindgen-test
# builds crate/tests/wasm_api.rs (mesh loading from bytes, metrics, recovery, CDF, typed errors)
# and crate/tests/wasm_webgpu.rs (a WebGPU adapter and one dense layer on it against the CPU)
# for wasm32, and wasm-bindgen-test-runner runs each in Debian's chromium through
# chromium-driver. web/webdriver.json starts the browser with --enable-unsafe-webgpu: without
# it headless Chromium has no WebGPU adapter (requestAdapter() gives null); with it, it has its
# SwiftShader fallback adapter, on a machine without a GPU as well.
#
# Installs what is missing (tests/install.sh): chromium and chromium-driver (apt, as root), the
# wasm32 target, and wasm-bindgen-cli at the version Cargo.lock pins (its test runner must match the crate's
# wasm-bindgen exactly). Exits non-zero when a test fails or nothing could be run.
#
# Environment:
#   SQUADGEN_WASM_TEST_TARGET_DIR  cargo target dir (default ~/.cache/squadgen/target-wasm-test)
#   WASM_BINDGEN_TEST_TIMEOUT      seconds for all tests of one test binary (default here 240)
set -euo pipefail
WEB="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$WEB/.." && pwd)"
export CARGO_TARGET_DIR="${SQUADGEN_WASM_TEST_TARGET_DIR:-$HOME/.cache/squadgen/target-wasm-test}"
step() { printf '\n--- web/wasm-test: %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"; }

# --no-default-features: the default `cli` feature only adds the native binary, which has no
# wasm32 build. `web/wasm-test.sh compile` builds the test binaries only (tests/run-all.sh runs
# that in the background, before chromium and wasm-bindgen-cli are there).
WASM_TESTS=(--locked --target wasm32-unknown-unknown -p squadgen --no-default-features --test wasm_api --test wasm_webgpu)
"$ROOT/tests/install.sh" wasm32
cd "$ROOT"
if [ "${1:-}" = compile ]; then
  step "cargo test --no-run (wasm32)"
  cargo test "${WASM_TESTS[@]}" --no-run
  exit 0
fi

step "tools"
"$ROOT/tests/install.sh" apt
# shellcheck source=web/wasm-bindgen-cli.sh
source "$WEB/wasm-bindgen-cli.sh"
ensure_wasm_bindgen_cli "$ROOT/Cargo.lock"
echo "$(chromium --version 2>/dev/null | head -1); $(chromedriver --version | head -1); wasm-bindgen-test-runner $WB_VERSION"

step "cargo test (wasm32, headless chromium)"
export CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner
export CHROMEDRIVER=/usr/bin/chromedriver
export WASM_BINDGEN_TEST_WEBDRIVER_JSON="$WEB/webdriver.json"
export WASM_BINDGEN_TEST_TIMEOUT="${WASM_BINDGEN_TEST_TIMEOUT:-240}"
# Headless is the runner's default; a NO_HEADLESS left in the environment would ask for a
# browser window that CI does not have.
unset NO_HEADLESS
# --no-fail-fast: both test binaries run, so one run shows every failure.
cargo test "${WASM_TESTS[@]}" --no-fail-fast
