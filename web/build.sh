#!/usr/bin/env bash
# Builds the browser tool: the core crate for wasm32 (profile wasm-release: opt-level s, lto),
# the JS bindings (wasm-bindgen, --target web) into ../pkg, a size pass with wasm-opt from the
# npm binaryen package, then the front-end (vite) into web/dist. Installs what is missing: the
# wasm32 target, wasm-bindgen-cli pinned to the wasm-bindgen version in Cargo.lock (the two must
# agree exactly), and the npm packages from package-lock.json.
#
#   web/build.sh            build everything
#   SQUADGEN_WASM_OPT=0     skip wasm-opt (faster local iterations)
#   SQUADGEN_CRATE_ROOT=DIR build the crate from another checkout of the workspace (a snapshot)
set -euo pipefail
WEB="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$WEB/.." && pwd)"
CRATE_ROOT="${SQUADGEN_CRATE_ROOT:-$ROOT}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/squadgen/target}"
PKG="$ROOT/pkg"
step() { printf '\n--- web/build: %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"; }

step "tools"
# Vite 8 needs Node 20.19 or later; say so plainly instead of failing inside the bundler.
if ! node -e 'const [a, b] = process.versions.node.split(".").map(Number); process.exit(a > 20 || (a === 20 && b >= 19) ? 0 : 1)' 2>/dev/null; then
  echo "web/build: needs Node.js >= 20.19 and npm (found: $(node --version 2>/dev/null || echo none))" >&2
  exit 1
fi
rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
# The CLI must match the wasm-bindgen crate exactly, or the generated glue refuses the module.
WB_VERSION="$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' "$CRATE_ROOT/Cargo.lock")"
if [ -z "$WB_VERSION" ]; then
  echo "web/build: no wasm-bindgen in $CRATE_ROOT/Cargo.lock" >&2
  exit 1
fi
if [ "$(wasm-bindgen --version 2>/dev/null | awk '{print $2}')" != "$WB_VERSION" ]; then
  echo "installing wasm-bindgen-cli $WB_VERSION (takes minutes once)"
  # Not --locked: the CLI's own lockfile can name crates newer than the registry mirror has.
  cargo install wasm-bindgen-cli --version "$WB_VERSION"
fi

step "cargo build (wasm32, wasm-release)"
(cd "$CRATE_ROOT" && cargo build --locked --target wasm32-unknown-unknown -p squadgen --lib \
  --profile wasm-release --no-default-features)
WASM="$CARGO_TARGET_DIR/wasm32-unknown-unknown/wasm-release/squadgen.wasm"

step "wasm-bindgen"
rm -rf "$PKG"
# No default wasm path in the glue: the workers pass it explicitly, and the library build would
# otherwise inline the wasm a second time through that path.
wasm-bindgen --target web --omit-default-module-path --out-dir "$PKG" --out-name squadgen "$WASM"
bindgen_size=$(stat -c %s "$PKG/squadgen_bg.wasm")

step "npm ci"
cd "$WEB"
# npm ci is the reproducible install; npm writes node_modules/.package-lock.json last, so when
# that is newer than the lockfile, node_modules is what the lockfile says and ci can be skipped.
if [ ! node_modules/.package-lock.json -nt package-lock.json ]; then
  npm ci --no-audit --no-fund
fi

if [ "${SQUADGEN_WASM_OPT:-1}" != 0 ]; then
  step "wasm-opt -Os"
  # Size pass over the bindgen output; the features match what rustc emits by default for
  # wasm32-unknown-unknown (bulk memory, sign-ext, non-trapping float-to-int, multivalue, ref types).
  npx --no-install wasm-opt -Os --enable-bulk-memory --enable-sign-ext --enable-nontrapping-float-to-int \
    --enable-mutable-globals --enable-multivalue --enable-reference-types \
    "$PKG/squadgen_bg.wasm" -o "$PKG/squadgen_bg.opt.wasm"
  mv "$PKG/squadgen_bg.opt.wasm" "$PKG/squadgen_bg.wasm"
fi

# The library build inlines the wasm in its worker; base64 in a JS module is the one form
# every bundler inlines without asset plugins.
node -e 'const fs = require("fs"); const [src, out] = process.argv.slice(1);
  fs.writeFileSync(out, `export default "${fs.readFileSync(src).toString("base64")}";\n`);' \
  "$PKG/squadgen_bg.wasm" "$PKG/squadgen_bg.wasm.base64.js"

step "vite build (page, then the self-contained library)"
npx --no-install vite build
npx --no-install vite build --config vite.lib.config.js
cp src/squadgen.d.ts dist/lib/squadgen.d.ts

step "sizes"
raw=$(stat -c %s "$WASM")
out=$(stat -c %s "$PKG/squadgen_bg.wasm")
gz=$(gzip -9c "$PKG/squadgen_bg.wasm" | wc -c)
printf 'squadgen.wasm: %d bytes from cargo, %d after wasm-bindgen, %d shipped (%d gzipped)\n' "$raw" "$bindgen_size" "$out" "$gz"
printf 'dist/lib/squadgen.js (worker and wasm inlined): %d bytes (%d gzipped)\n' \
  "$(stat -c %s dist/lib/squadgen.js)" "$(gzip -9c dist/lib/squadgen.js | wc -c)"
