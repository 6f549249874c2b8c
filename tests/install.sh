#!/usr/bin/env bash
# What the tests need beyond a Rust toolchain and Node, installed when missing (the one home of
# these steps; tests/run-all.sh and the web/ scripts call it):
#   tests/install.sh wasm32            the stable toolchain's wasm32 target
#   tests/install.sh toolchains        that, and nightly with rust-src and its wasm32 target
#   tests/install.sh apt               Debian's chromium, chromium-driver, software Vulkan (lavapipe)
#   tests/install.sh wasm-bindgen-cli  wasm-bindgen-cli at the version Cargo.lock pins
# SQUADGEN_NIGHTLY names the nightly toolchain (default: nightly). apt needs root.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
NIGHTLY="${SQUADGEN_NIGHTLY:-nightly}"

wasm32() {
  rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
}

toolchains() {
  wasm32
  # The lint and format stages (tests/native.sh build, fmt).
  for component in clippy rustfmt; do
    rustup component list --installed | grep -q "^$component" || rustup component add "$component"
  done
  # The threaded wasm build: wasm threads and build-std are unstable, so nightly with its std
  # sources (rust-src) and the wasm32 target.
  if ! rustup run "$NIGHTLY" rustc --version >/dev/null 2>&1; then
    rustup toolchain install "$NIGHTLY" --profile minimal
  fi
  rustup +"$NIGHTLY" component list --installed | grep -q '^rust-src' || rustup component add rust-src --toolchain "$NIGHTLY"
  rustup +"$NIGHTLY" target list --installed | grep -qx wasm32-unknown-unknown ||
    rustup target add wasm32-unknown-unknown --toolchain "$NIGHTLY"
}

apt_packages() {
  local missing=()
  [ -x /usr/bin/chromium ] || missing+=(chromium)
  [ -x /usr/bin/chromedriver ] || missing+=(chromium-driver)
  ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || missing+=(mesa-vulkan-drivers libvulkan1)
  [ ${#missing[@]} -gt 0 ] || { echo "apt: nothing missing"; return 0; }
  if ! command -v apt-get >/dev/null || [ "$(id -u)" != 0 ]; then
    echo "tests/install.sh: ${missing[*]} missing and cannot be installed (needs root and apt-get)" >&2
    return 1
  fi
  echo "apt: installing ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
}

case "${1:-}" in
  wasm32) wasm32 ;;
  toolchains) toolchains ;;
  apt) apt_packages ;;
  wasm-bindgen-cli)
    # shellcheck source=web/wasm-bindgen-cli.sh
    source "$ROOT/web/wasm-bindgen-cli.sh"
    ensure_wasm_bindgen_cli "$ROOT/Cargo.lock"
    ;;
  *) echo "usage: tests/install.sh wasm32|toolchains|apt|wasm-bindgen-cli" >&2; exit 2 ;;
esac
