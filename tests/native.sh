#!/usr/bin/env bash
# The native build and its tests in one cargo configuration: both packages selected, the CLI with
# the networks on both backends. Every native cargo call of the test command goes through here so
# that they all resolve dependency features alike and burn/cubecl build once (selecting one
# package alone, or `cargo build` without the nets crate beside it, resolved differently and
# rebuilt them).
#   tests/native.sh build       compile the tests and the CLI ($CARGO_TARGET_DIR/debug/squadgen);
#                               fails on any rustc or clippy warning in our crates
#   tests/native.sh fmt         rustfmt check of the workspace and the fuzz crate
#   tests/native.sh test        geometry and nets tests; nets parity on ndarray and on wgpu
#   tests/native.sh nets-check  `squadgen nets check` against $SQUADGEN_SHARED/parity, both backends
#   tests/native.sh bin         print the CLI's path
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/squadgen/target}"
SHARED="${SQUADGEN_SHARED:-$(cd "$ROOT/.." && pwd)/shared}"
SELECTION=(--locked -p squadgen -p squadgen-sampling -p squadgen-nets --features squadgen/wgpu,squadgen/train)
BIN="$CARGO_TARGET_DIR/debug/squadgen"
cd "$ROOT"

# Clippy lints our crates while they are compiled for the tests: clippy-driver as the workspace's
# rustc wrapper compiles as rustc does and lints workspace members only, so linting costs no
# second (check-mode) build of burn, cubecl and wgpu. Every call here sets it, so the crates'
# fingerprints agree between calls. Lint levels: [workspace.lints] in Cargo.toml.
CLIPPY_DRIVER="$(rustc --print sysroot)/bin/clippy-driver"
if [ ! -x "$CLIPPY_DRIVER" ]; then
  echo "tests/native.sh: clippy-driver not found at $CLIPPY_DRIVER (rustup component add clippy)" >&2
  exit 1
fi
export RUSTC_WORKSPACE_WRAPPER="$CLIPPY_DRIVER"

# The test build; fails when our crates warned. Cargo replays a crate's warnings when it is
# fresh, so a warm build still fails on them.
build() {
  local log
  log="$(mktemp)"
  cargo test "${SELECTION[@]}" --all-targets --no-run 2>&1 | tee "$log"
  local status=${PIPESTATUS[0]}
  if [ "$status" -ne 0 ]; then rm -f "$log"; return "$status"; fi
  if grep -E '^warning: `squadgen[a-z-]*` \(.*\) generated [0-9]+ warnings?' "$log"; then
    rm -f "$log"
    echo "tests/native.sh: our crates have compiler or clippy warnings (above); fix them" >&2
    return 1
  fi
  rm -f "$log"
}

# The CLI alone; its units are a subset of the test build's, so after `build` this only links.
cli() { cargo build "${SELECTION[@]}" --bin squadgen; }

case "${1:-}" in
  build) build ;;
  fmt)
    cargo fmt --all --check
    cargo fmt --check --manifest-path crate/fuzz/Cargo.toml
    ;;
  # SQUADGEN_WGPU=1: the wgpu parity tests run (on lavapipe in CI, whose first forward compiles
  # the shaders). --no-fail-fast: one run shows every failing binary.
  test) SQUADGEN_WGPU=1 cargo test "${SELECTION[@]}" --no-fail-fast ;;
  nets-check)
    cli
    "$BIN" nets check "$SHARED/parity" --backend ndarray
    "$BIN" nets check "$SHARED/parity" --backend wgpu
    ;;
  bin)
    cli >&2
    echo "$BIN"
    ;;
  *) echo "usage: tests/native.sh build|fmt|test|nets-check|bin" >&2; exit 2 ;;
esac
