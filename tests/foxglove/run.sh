#!/usr/bin/env bash
# Reads the recordings with Foxglove's own decoders (@mcap/core + @foxglove/rosmsg2-serialization,
# what Foxglove Studio uses) and checks every message: see decode_bags.mjs.
#
#   tests/foxglove/run.sh                          # all of bags/*.mcap, one summary line per file
#   tests/foxglove/run.sh --dump out.jsonl a.mcap  # arguments pass through to decode_bags.mjs
#   tests/foxglove/run.sh --install-only           # only make sure node + node_modules are there
#
# Needs Node.js (>= 20 advised) and npm. If they are missing and this runs as root on a machine with
# apt-get, it installs Debian's `nodejs npm`. The npm packages (exact versions in package-lock.json)
# are installed with `npm ci` only when node_modules is missing or the lock file changed since the
# last install, so a run after `--install-only` needs no network (scripts/test.sh does that before
# the interop tests, which run in a network namespace with only loopback).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

install_only=0
if [ "${1:-}" = "--install-only" ]; then install_only=1; shift; fi

if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "foxglove: node/npm missing: installing Debian's nodejs npm" >&2
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq nodejs npm) >&2 || true
  fi
  if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    echo "foxglove: FAILED: Node.js and npm are needed (node: $(command -v node || echo missing), npm: $(command -v npm || echo missing))." >&2
    echo "foxglove: install them, e.g. on Debian/Ubuntu: apt-get install -y nodejs npm" >&2
    exit 3
  fi
fi

node_major=$(node -p 'process.versions.node.split(".")[0]')
if [ "$node_major" -lt 18 ]; then
  echo "foxglove: FAILED: Node.js $(node --version) is too old (the Foxglove packages need >= 18, declare >= 20)" >&2
  exit 3
elif [ "$node_major" -lt 20 ]; then
  echo "foxglove: warning: Node.js $(node --version): @foxglove/rosmsg2-serialization declares node >= 20" >&2
fi

# Install exactly what package-lock.json pins, unless that very lock file is already installed.
# (npm runs in this folder; node runs from the caller's folder, so relative paths work as given.)
stamp="$here/node_modules/.flapwing-installed-lock"
if [ ! -d "$here/node_modules" ] || ! cmp -s "$here/package-lock.json" "$stamp"; then
  echo "foxglove: npm ci (node $(node --version), npm $(npm --version))" >&2
  if ! (cd "$here" && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error) >&2; then
    echo "foxglove: FAILED: npm ci in $here did not complete (the npm registry must be reachable for the" >&2
    echo "foxglove: first install; run 'tests/foxglove/run.sh --install-only' outside any network namespace)" >&2
    exit 4
  fi
  cp "$here/package-lock.json" "$stamp"
fi

if [ "$install_only" -eq 1 ]; then
  echo "foxglove: node $(node --version) and the npm packages of tests/foxglove/package-lock.json are installed"
  exit 0
fi
exec node "$here/decode_bags.mjs" "$@"
