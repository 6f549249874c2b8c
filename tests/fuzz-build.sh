#!/usr/bin/env bash
# Builds every fuzz target (crate/fuzz, its own workspace and lockfile) on the stable toolchain,
# so a parser change that breaks a target fails the test command; running them is
# crate/fuzz/README.md's job.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
CARGO_TARGET_DIR="${SQUADGEN_FUZZ_TARGET_DIR:-$HOME/.cache/squadgen/target-fuzz}" \
  cargo build --manifest-path "$ROOT/crate/fuzz/Cargo.toml" --bins
