#!/usr/bin/env bash
# The whole test suite, as CI runs it (.ci/run calls this and nothing else).
# Installs what it needs on a fresh machine (the wasm32 target, software Vulkan for the wgpu
# backend), builds into cargo target directories outside the clone so a fresh clone reuses what an
# earlier run built, and stops at the first failing stage.
set -euo pipefail
cd "$(dirname "$0")/.."

CACHE="${SQUADGEN_CACHE:-$HOME/.cache/squadgen}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$CACHE/target}"
NETS_TARGET_DIR="${SQUADGEN_NETS_TARGET_DIR:-$CACHE/target-nets}"
FUZZ_TARGET_DIR="${SQUADGEN_FUZZ_TARGET_DIR:-$CACHE/target-fuzz}"
export CARGO_TERM_COLOR=never
stage() { printf '\n=== %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"; }

stage "install: rust targets and system packages"
rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
  if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq mesa-vulkan-drivers libvulkan1 >/dev/null
  else
    echo "warning: cannot install mesa-vulkan-drivers (not root or no apt-get); the wgpu parity stage needs a Vulkan adapter"
  fi
fi

stage "geometry core: unit and integration tests (no burn)"
cargo test --locked -p squadgen

stage "wasm32: the core library compiles for the browser"
cargo check --locked --target wasm32-unknown-unknown -p squadgen --lib

stage "browser: wasm build, page, headless chromium tests"
bash web/test.sh

stage "browser: wasm API tests in headless chromium (wasm-bindgen-test)"
bash web/wasm-test.sh

stage "fuzz targets build"
if [ -f crate/fuzz/Cargo.toml ]; then
  CARGO_TARGET_DIR="$FUZZ_TARGET_DIR" cargo build --manifest-path crate/fuzz/Cargo.toml --bins
fi

stage "nets: unit tests, released keys, parity on ndarray and on wgpu (software Vulkan)"
# One feature set (ndarray + wgpu) for the tests and the CLI so burn builds once. lavapipe spends
# about two minutes compiling shaders on the first wgpu forward.
CARGO_TARGET_DIR="$NETS_TARGET_DIR" SQUADGEN_WGPU=1 cargo test --locked -p squadgen-nets --features wgpu

stage "nets: the CLI check against ../shared/parity, on ndarray and on wgpu (software Vulkan)"
# The CLI with both backends. `--features wgpu` on the squadgen package unifies shared dependency
# features differently from the nets crate's own test build above, so this is a second burn/cubecl
# build in the same target dir (59 min cold on 2 cores under load; cached afterwards).
CARGO_TARGET_DIR="$NETS_TARGET_DIR" cargo build --locked -p squadgen --features wgpu
SHARED="${SQUADGEN_SHARED:-../shared}"
"$NETS_TARGET_DIR/debug/squadgen" nets check "$SHARED/parity" --backend ndarray
"$NETS_TARGET_DIR/debug/squadgen" nets check "$SHARED/parity" --backend wgpu

stage "all stages passed"
