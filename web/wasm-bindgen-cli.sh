# Sourced by web/build.sh and web/wasm-test.sh: `ensure_wasm_bindgen_cli LOCKFILE` installs
# wasm-bindgen-cli (wasm-bindgen and wasm-bindgen-test-runner) at exactly the version of the
# wasm-bindgen crate in LOCKFILE, unless both binaries already have it, and sets WB_VERSION.
# The CLI must match the crate exactly, or the generated glue refuses the module.
ensure_wasm_bindgen_cli() {
  WB_VERSION="$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' "$1")"
  if [ -z "$WB_VERSION" ]; then
    echo "no wasm-bindgen in $1" >&2
    return 1
  fi
  if [ "$(wasm-bindgen --version 2>/dev/null | awk '{print $2}')" != "$WB_VERSION" ] ||
    [ "$(wasm-bindgen-test-runner --version 2>/dev/null | awk '{print $2}')" != "$WB_VERSION" ]; then
    echo "installing wasm-bindgen-cli $WB_VERSION (takes minutes once)"
    # Not --locked: the CLI's own lockfile can name crates newer than the registry mirror has.
    # opt-level 1 without LTO: the tools run for seconds, their cold build is what costs (the
    # test command's largest install step on a new machine). --no-default-features drops the
    # HTTPS client's TLS stack (rustls with aws-lc, a C build): the test runner only speaks plain
    # HTTP to the chromedriver on this machine.
    CARGO_PROFILE_RELEASE_OPT_LEVEL=1 CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_DEBUG=false \
      cargo install wasm-bindgen-cli --version "$WB_VERSION" --no-default-features
  fi
}
