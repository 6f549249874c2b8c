#!/usr/bin/env bash
# Builds the browser tool in two forms from the same crate: the plain wasm32 module (stable
# toolchain) and the threaded one (nightly, atomics + shared memory, std rebuilt with
# -Z build-std, the crate's `threads` feature: rayon on Web Workers through wasm-bindgen-rayon).
# Both use the profile wasm-release (opt-level s, fat LTO, one codegen unit), go through
# wasm-bindgen (--target web) into ../pkg/single and ../pkg/threads and a size pass with wasm-opt
# from the npm binaryen package; then the front-end (vite) into web/dist, with the threaded
# module copied unbundled to web/dist/threads. The page's worker picks the threaded module when
# the page is cross-origin isolated and has SharedArrayBuffer, else the plain one.
#
# Installs what is missing: the wasm32 target (stable and nightly), the nightly toolchain and
# its rust-src component (build-std), wasm-bindgen-cli pinned to the wasm-bindgen version in
# Cargo.lock (the two must agree exactly), and the npm packages from package-lock.json.
#
#   web/build.sh                 build everything
#   web/build.sh compile [B...]  the cargo builds only (B: plain, threads, nets; default all);
#                                no wasm-bindgen-cli or npm needed
#   web/build.sh npm             the npm packages only (what `npm run typecheck` needs)
#   SQUADGEN_WASM_OPT=0          skip wasm-opt (faster local iterations)
#   SQUADGEN_CRATE_ROOT=DIR      build the crate from another checkout of the workspace (a snapshot)
#   SQUADGEN_NIGHTLY=NAME        toolchain of the threaded build (default: nightly)
#   SQUADGEN_THREADS_TARGET_DIR  its cargo target dir (default ~/.cache/squadgen/target-wasm-threads)
#   SQUADGEN_WEB_THREADS=0       plain build only (no nightly needed; the page then always runs it,
#                                and the browser tests skip the threaded checks, saying so)
#   SQUADGEN_WEB_NETS=0          no nets module (Remesh then reports that it is not built, and the
#                                browser tests skip the Remesh checks, saying so)
#   SQUADGEN_NETS_TARGET_DIR     the nets module's cargo target dir (default
#                                ~/.cache/squadgen/target-wasm-nets)
#
# The nets module (crate/nets-wasm: burn on WebGPU, ndarray fallback, no threads) is a wasm of its
# own, built with the profile wasm-nets (opt-level s, no fat LTO, 16 codegen units: a cold burn +
# wgpu build stays bounded on a small machine), copied unbundled to web/dist/nets and imported by
# the worker only when a Remesh is asked for.
#
# The threaded build's flags live here, in the environment of its one cargo call, and not in a
# .cargo/config: they must never reach the native or the plain wasm build.
set -euo pipefail
WEB="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$WEB/.." && pwd)"
CRATE_ROOT="${SQUADGEN_CRATE_ROOT:-$ROOT}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/squadgen/target}"
THREADS="${SQUADGEN_WEB_THREADS:-1}"
THREADS_TARGET_DIR="${SQUADGEN_THREADS_TARGET_DIR:-$HOME/.cache/squadgen/target-wasm-threads}"
NETS="${SQUADGEN_WEB_NETS:-1}"
NETS_TARGET_DIR="${SQUADGEN_NETS_TARGET_DIR:-$HOME/.cache/squadgen/target-wasm-nets}"
NIGHTLY="${SQUADGEN_NIGHTLY:-nightly}"
PKG="$ROOT/pkg"
step() { printf '\n--- web/build: %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"; }

step "tools"
# Vite 8 needs Node 20.19 or later; say so plainly instead of failing inside the bundler.
if ! node -e 'const [a, b] = process.versions.node.split(".").map(Number); process.exit(a > 20 || (a === 20 && b >= 19) ? 0 : 1)' 2>/dev/null; then
  echo "web/build: needs Node.js >= 20.19 and npm (found: $(node --version 2>/dev/null || echo none))" >&2
  exit 1
fi
MODE="${1:-all}"

# npm ci is the reproducible install; npm writes node_modules/.package-lock.json last, so when
# that is newer than the lockfile, node_modules is what the lockfile says and ci can be skipped.
npm_ci() {
  if [ ! "$WEB/node_modules/.package-lock.json" -nt "$WEB/package-lock.json" ]; then
    (cd "$WEB" && npm ci --no-audit --no-fund)
  fi
}
if [ "$MODE" = npm ]; then
  npm_ci
  exit 0
fi

# The wasm32 targets, and for the threaded build the nightly toolchain with rust-src.
if [ "$THREADS" != 0 ]; then
  SQUADGEN_NIGHTLY="$NIGHTLY" "$ROOT/tests/install.sh" toolchains || {
    echo "web/build: cannot install the $NIGHTLY toolchain for the threaded build (SQUADGEN_WEB_THREADS=0 builds the plain one only)" >&2
    exit 1
  }
else
  "$ROOT/tests/install.sh" wasm32
fi

# The three cargo builds. `web/build.sh compile [plain|threads|nets]...` runs them (all enabled
# ones when none is named) and stops: tests/run-all.sh runs them in the background beside the
# native tests, before wasm-bindgen-cli is installed.
PLAIN_WASM="$CARGO_TARGET_DIR/wasm32-unknown-unknown/wasm-release/squadgen.wasm"
THREADS_WASM="$THREADS_TARGET_DIR/wasm32-unknown-unknown/wasm-release/squadgen.wasm"
NETS_WASM="$NETS_TARGET_DIR/wasm32-unknown-unknown/wasm-nets/squadgen_nets_wasm.wasm"

build_plain() {
  step "cargo build (wasm32, wasm-release, plain)"
  (cd "$CRATE_ROOT" && cargo build --locked --target wasm32-unknown-unknown -p squadgen --lib \
    --profile wasm-release --no-default-features)
}

build_threads() {
  step "cargo build (wasm32, wasm-release, threads: $NIGHTLY, build-std)"
  # Shared memory needs all of these: +atomics alone no longer makes rustc's linker emit a shared,
  # imported memory. --max-memory is required for a shared memory (4 GiB, what wasm32 addresses);
  # the TLS exports are what wasm-bindgen's thread transform uses to set up each new thread.
  local threads_rustflags="-C target-feature=+atomics,+bulk-memory,+mutable-globals
    -C link-arg=--shared-memory -C link-arg=--import-memory -C link-arg=--max-memory=4294967296
    -C link-arg=--export=__wasm_init_tls -C link-arg=--export=__tls_size
    -C link-arg=--export=__tls_align -C link-arg=--export=__tls_base"
  (cd "$CRATE_ROOT" && CARGO_TARGET_DIR="$THREADS_TARGET_DIR" RUSTFLAGS="$(echo $threads_rustflags)" \
    cargo +"$NIGHTLY" build --locked --target wasm32-unknown-unknown -p squadgen --lib \
    --profile wasm-release --no-default-features --features threads -Z build-std=panic_abort,std)
}

build_nets() {
  step "cargo build (wasm32, wasm-nets: the nets module, burn wgpu + ndarray)"
  (cd "$CRATE_ROOT" && CARGO_TARGET_DIR="$NETS_TARGET_DIR" cargo build --locked --target wasm32-unknown-unknown \
    -p squadgen-nets-wasm --lib --profile wasm-nets)
}

BUILDS=(plain)
[ "$THREADS" = 0 ] || BUILDS+=(threads)
[ "$NETS" = 0 ] || BUILDS+=(nets)
if [ "$MODE" = compile ]; then
  shift
  [ $# = 0 ] || BUILDS=("$@")
fi
for b in "${BUILDS[@]}"; do
  case "$b" in
    plain | threads | nets) "build_$b" ;;
    *) echo "web/build: unknown build '$b' (plain, threads, nets)" >&2; exit 2 ;;
  esac
done
[ "$MODE" = compile ] && exit 0

step "wasm-bindgen-cli, npm ci"
# shellcheck source=web/wasm-bindgen-cli.sh
source "$WEB/wasm-bindgen-cli.sh"
ensure_wasm_bindgen_cli "$CRATE_ROOT/Cargo.lock"
npm_ci
cd "$WEB"

# wasm-opt must accept what rustc emits for wasm32-unknown-unknown (bulk memory, sign-ext,
# non-trapping float-to-int, multivalue, reference types; and atomics in the threaded module).
WASM_OPT_FEATURES=(--enable-bulk-memory --enable-sign-ext --enable-nontrapping-float-to-int
  --enable-mutable-globals --enable-multivalue --enable-reference-types)
# wasm-opt is deterministic and takes minutes on these modules, so its output is kept by the
# hash of its input, its flags and its version: a rebuild that changed nothing reuses it.
WASM_OPT_CACHE="${SQUADGEN_WASM_OPT_CACHE:-$HOME/.cache/squadgen/wasm-opt}"
declare -A SIZES

# wasm_opt IN OUT [FLAG...]: wasm-opt -Os, or the cached result of the same call.
wasm_opt() {
  local in="$1" out="$2" key
  shift 2
  key="$( { sha256sum <"$in"; echo "-Os ${WASM_OPT_FEATURES[*]} $*"; npx --no-install wasm-opt --version; } | sha256sum | cut -c1-32)"
  if [ -f "$WASM_OPT_CACHE/$key.wasm" ]; then
    echo "wasm-opt: input unchanged, reusing $WASM_OPT_CACHE/$key.wasm"
  else
    mkdir -p "$WASM_OPT_CACHE"
    npx --no-install wasm-opt -Os "${WASM_OPT_FEATURES[@]}" "$@" "$in" -o "$WASM_OPT_CACHE/$key.tmp"
    mv "$WASM_OPT_CACHE/$key.tmp" "$WASM_OPT_CACHE/$key.wasm"
    # Keep the newest few results only (three modules, a few revisions each).
    ls -t "$WASM_OPT_CACHE"/*.wasm | tail -n +13 | xargs -r rm -f
  fi
  cp "$WASM_OPT_CACHE/$key.wasm" "$out"
}

# bindgen NAME CARGO_WASM [WASM_OPT_FLAG...]: wasm-bindgen into $PKG/NAME, then wasm-opt -Os.
# The glue is named $OUT_NAME.js (default squadgen).
bindgen() {
  local name="$1" wasm="$2" out="$PKG/$1" stem="${OUT_NAME:-squadgen}"
  shift 2
  step "wasm-bindgen ($name)"
  rm -rf "$out"
  # No default wasm path in the glue: the workers pass it explicitly, and the library build would
  # otherwise inline the wasm a second time through that path.
  wasm-bindgen --target web --omit-default-module-path --out-dir "$out" --out-name "$stem" "$wasm"
  SIZES[$name.raw]=$(stat -c %s "$wasm")
  SIZES[$name.bindgen]=$(stat -c %s "$out/${stem}_bg.wasm")
  if [ "${SQUADGEN_WASM_OPT:-1}" != 0 ]; then
    step "wasm-opt -Os ($name)"
    wasm_opt "$out/${stem}_bg.wasm" "$out/${stem}_bg.opt.wasm" "$@"
    mv "$out/${stem}_bg.opt.wasm" "$out/${stem}_bg.wasm"
  fi
  SIZES[$name.out]=$(stat -c %s "$out/${stem}_bg.wasm")
  SIZES[$name.gz]=$(gzip -9c "$out/${stem}_bg.wasm" | wc -c)
}

# pkg/ held the plain module's files directly before the threaded build existed.
find "$PKG" -maxdepth 1 -type f -delete 2>/dev/null || true
mkdir -p "$PKG"

bindgen single "$PLAIN_WASM"

rm -rf "$PKG/threads"
if [ "$THREADS" != 0 ]; then
  bindgen threads "$THREADS_WASM" --enable-threads
  # wasm-bindgen-rayon's pool workers import the glue as `../../..` (the folder, which bundlers
  # resolve through a package.json); the page loads this build unbundled, so name the file.
  helpers=("$PKG"/threads/snippets/wasm-bindgen-rayon-*/src/workerHelpers.js)
  if [ ! -f "${helpers[0]}" ] || ! grep -q "import('../../..')" "${helpers[0]}"; then
    echo "web/build: no import('../../..') in ${helpers[0]} to point at squadgen.js (wasm-bindgen-rayon changed?)" >&2
    exit 1
  fi
  sed -i "s#import('../../..')#import('../../../squadgen.js')#" "${helpers[0]}"
fi

rm -rf "$PKG/nets"
if [ "$NETS" != 0 ]; then
  OUT_NAME=squadgen_nets bindgen nets "$NETS_WASM"
fi

# The library build inlines the plain wasm in its worker; base64 in a JS module is the one form
# every bundler inlines without asset plugins.
node -e 'const fs = require("fs"); const [src, out] = process.argv.slice(1);
  fs.writeFileSync(out, `export default "${fs.readFileSync(src).toString("base64")}";\n`);' \
  "$PKG/single/squadgen_bg.wasm" "$PKG/single/squadgen_bg.wasm.base64.js"

step "vite build (page, then the self-contained library)"
# Tells src/worker.js whether dist/threads exists (import.meta.env.VITE_SQUADGEN_THREADS).
export VITE_SQUADGEN_THREADS="$([ "$THREADS" = 0 ] && echo 0 || echo 1)"
export VITE_SQUADGEN_NETS="$([ "$NETS" = 0 ] && echo 0 || echo 1)"
npx --no-install vite build
npx --no-install vite build --config vite.lib.config.js
cp src/squadgen.d.ts dist/lib/squadgen.d.ts
# The threaded build, unbundled beside the page's assets (src/worker.js imports it at run time).
if [ "$THREADS" != 0 ]; then
  mkdir -p dist/threads
  cp "$PKG/threads/squadgen.js" "$PKG/threads/squadgen_bg.wasm" dist/threads/
  cp -r "$PKG/threads/snippets" dist/threads/
fi

# The nets module, unbundled beside the page's assets (src/nets.js imports it on the first Remesh).
if [ "$NETS" != 0 ]; then
  mkdir -p dist/nets
  cp "$PKG/nets/squadgen_nets.js" "$PKG/nets/squadgen_nets_bg.wasm" dist/nets/
  if [ -d "$PKG/nets/snippets" ]; then cp -r "$PKG/nets/snippets" dist/nets/; fi
fi

step "sizes"
for name in single $([ "$THREADS" = 0 ] || echo threads) $([ "$NETS" = 0 ] || echo nets); do
  printf '%s wasm: %d bytes from cargo, %d after wasm-bindgen, %d shipped (%d gzipped)\n' "$name" \
    "${SIZES[$name.raw]}" "${SIZES[$name.bindgen]}" "${SIZES[$name.out]}" "${SIZES[$name.gz]}"
done
printf 'dist/lib/squadgen.js (worker and plain wasm inlined): %d bytes (%d gzipped)\n' \
  "$(stat -c %s dist/lib/squadgen.js)" "$(gzip -9c dist/lib/squadgen.js | wc -c)"
