#!/usr/bin/env bash
# The browser tool's tests, as CI runs them: installs what is missing (Debian's chromium, the
# npm packages, wasm-bindgen-cli, the nightly rust-src and wasm32 target through build.sh),
# builds the page with its plain and threaded wasm modules and the nets module (web/build.sh),
# builds the native CLI the page is compared with (and, for Remesh, the CLI with the nets feature
# in ~/.cache/squadgen/target-nets), and runs the headless browser tests (web/tests/).
# SQUADGEN_WEB_NETS=0 leaves the nets module and its CLI out (the Remesh tests skip, saying so).
# Screenshots and the downloaded OBJ land in web/tests/out/.
set -euo pipefail
WEB="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$WEB/.." && pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/squadgen/target}"
export CHROMIUM="${CHROMIUM:-/usr/bin/chromium}"

if [ ! -x "$CHROMIUM" ]; then
  if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    echo "web/test.sh: $CHROMIUM is missing and cannot be installed (needs root and apt-get)" >&2
    exit 1
  fi
fi

"$WEB/build.sh"

# The native CLI whose `info --json` the page must reproduce (debug: shares cargo test's build).
(cd "${SQUADGEN_CRATE_ROOT:-$ROOT}" && cargo build --locked -p squadgen --bin squadgen)
export SQUADGEN_BIN="${SQUADGEN_BIN:-$CARGO_TARGET_DIR/debug/squadgen}"
# The CLI with the networks, for the Remesh comparison (its own target dir: burn is large).
if [ "${SQUADGEN_WEB_NETS:-1}" != 0 ]; then
  NETS_TARGET="${SQUADGEN_NETS_NATIVE_TARGET_DIR:-$HOME/.cache/squadgen/target-nets}"
  (cd "${SQUADGEN_CRATE_ROOT:-$ROOT}" && CARGO_TARGET_DIR="$NETS_TARGET" cargo build --locked -p squadgen --features nets --bin squadgen)
  export SQUADGEN_NETS_BIN="${SQUADGEN_NETS_BIN:-$NETS_TARGET/debug/squadgen}"
fi

cd "$WEB"
node --test --test-reporter=spec tests/
