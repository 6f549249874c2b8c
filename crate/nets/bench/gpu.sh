#!/usr/bin/env bash
# GPU timings of the released SiT (random weights) on wgpu: one velocity evaluation and one full
# generation at 4096 and 8192 tokens, f32, f16 weights, then all f16, with TFLOP/s (examples/nets_gpu_bench.rs).
# Needs a machine with a GPU and a Vulkan/Metal/DX12 driver; not run on the CPU build machine.
#   crate/nets/bench/gpu.sh [extra nets_gpu_bench options, e.g. --tokens 4096 --steps 20]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../../.." && pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/squadgen/target}"
cd "$ROOT"
# The same cargo configuration as tests/native.sh (one build of burn/cubecl for both).
RUSTC_WORKSPACE_WRAPPER="$(rustc --print sysroot)/bin/clippy-driver" \
  cargo build --locked -p squadgen -p squadgen-sampling -p squadgen-nets \
  --features squadgen/wgpu,squadgen/train --example nets_gpu_bench >&2
BIN="$CARGO_TARGET_DIR/debug/examples/nets_gpu_bench"
command -v nvidia-smi > /dev/null && nvidia-smi --query-gpu=name,memory.total --format=csv,noheader
for precision in f32 f16-weights f16; do
  "$BIN" --backend wgpu --precision "$precision" "$@"
done
