#!/usr/bin/env bash
# The native build and its tests in one cargo configuration: both packages selected, the CLI with
# the networks on both backends. Every native cargo call of the test command goes through here so
# that they all resolve dependency features alike and burn/cubecl build once (selecting one
# package alone, or `cargo build` without the nets crate beside it, resolved differently and
# rebuilt them).
#   tests/native.sh build       compile the tests and the CLI ($CARGO_TARGET_DIR/debug/squadgen)
#   tests/native.sh test        geometry and nets tests; nets parity on ndarray and on wgpu
#   tests/native.sh nets-check  `squadgen nets check` against $SQUADGEN_SHARED/parity, both backends
#   tests/native.sh bin         print the CLI's path
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/squadgen/target}"
SHARED="${SQUADGEN_SHARED:-$(cd "$ROOT/.." && pwd)/shared}"
SELECTION=(--locked -p squadgen -p squadgen-sampling -p squadgen-nets --features squadgen/wgpu)
BIN="$CARGO_TARGET_DIR/debug/squadgen"
cd "$ROOT"

# The CLI alone; its units are a subset of the test build's, so after `build` this only links.
cli() { cargo build "${SELECTION[@]}" --bin squadgen; }

case "${1:-}" in
  build) cargo test "${SELECTION[@]}" --no-run ;;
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
  *) echo "usage: tests/native.sh build|test|nets-check|bin" >&2; exit 2 ;;
esac
