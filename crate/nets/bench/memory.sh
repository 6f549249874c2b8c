#!/usr/bin/env bash
# Peak memory of one released-width SiT velocity evaluation and one SQ-VAE decode at 1024, 4096
# and 8192 tokens, blockwise attention (`auto`) and the plain kernel forced (`plain`), one process
# per measurement under /usr/bin/time -v. Prints a Markdown table (crate/nets/BENCHMARKS.md).
#   crate/nets/bench/memory.sh [ndarray|wgpu] ...   backends (default: ndarray)
# Environment: MEM_DEPTH (blocks/layers per model, default 2: the released widths, fewer layers,
# since layers run one after another and the transient peak is one layer's), MEM_QUERIES (decode
# query points, default 100000 = the pipeline's chunk), MEM_TOKENS, MEM_KERNELS, MEM_STAGES, MEM_TIMEOUT
# (seconds per measurement, default 1800).
set -uo pipefail
ROOT="$(cd "$(dirname "$0")/../../.." && pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/squadgen/target}"
cd "$ROOT"
# The same cargo configuration as tests/native.sh (so burn/cubecl are not rebuilt).
RUSTC_WORKSPACE_WRAPPER="$(rustc --print sysroot)/bin/clippy-driver" \
  cargo build --locked -p squadgen -p squadgen-sampling -p squadgen-nets \
  --features squadgen/wgpu,squadgen/train --example nets_memory >&2 || exit 1
BIN="$CARGO_TARGET_DIR/debug/examples/nets_memory"
DEPTH="${MEM_DEPTH:-2}"
QUERIES="${MEM_QUERIES:-100000}"
BACKENDS=("${@:-ndarray}")
echo "depth $DEPTH, decode queries $QUERIES, $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, $(date -u +%F)"
echo "| stage | backend | kernel | tokens | queries | host before GiB | host eval peak GiB | device before GiB | device eval peak GiB | setup s | eval s | peak RSS GiB |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
for backend in "${BACKENDS[@]}"; do
  for stage in ${MEM_STAGES:-sit decode}; do
    for tokens in ${MEM_TOKENS:-1024 4096 8192}; do
      for kernel in ${MEM_KERNELS:-auto plain}; do
        log="$(mktemp)"
        row="$(timeout "${MEM_TIMEOUT:-1800}" /usr/bin/time -v -o "$log" "$BIN" --backend "$backend" --stage "$stage" \
          --tokens "$tokens" --kernel "$kernel" --queries "$QUERIES" --depth "$DEPTH" 2>/dev/null)"
        status=$?
        rss_kb="$(awk -F': ' '/Maximum resident set size/{print $2}' "$log")"
        rss="$(awk -v k="${rss_kb:-0}" 'BEGIN{printf "%.2f", k / 1048576}')"
        if [ "$status" -ne 0 ] || [ -z "$row" ]; then
          row="| $stage | $backend | $kernel | $tokens | - | failed (exit $status) | | | | | |"
        fi
        echo "$row $rss |"
        rm -f "$log"
      done
    done
  done
done
