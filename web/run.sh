#!/usr/bin/env bash
# Builds the browser tool (web/build.sh installs its tools when missing) and serves it at
# http://127.0.0.1:8080 (PORT overrides), cross-origin isolated, with the right MIME types.
set -euo pipefail
WEB="$(cd "$(dirname "$0")" && pwd)"
"$WEB/build.sh"
cd "$WEB"
exec node tests/server.mjs dist "${PORT:-8080}"
