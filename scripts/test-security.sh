#!/usr/bin/env bash
# The DDS Security tests (tests/security.rs): the node built with `--features security`, a
# keystore from scripts/make-keystore.sh, and RustDDS clients with the /tuner and /observer
# enclaves, none, or another CA's, and a Fast DDS client (the foreign implementation,
# scripts/build-fastdds-client.sh), all inside ONE private loopback-only network namespace
# (scripts/netns-run.sh). Arguments pass to the test harness (a test name filters).
#
#   scripts/test-security.sh
#   scripts/test-security.sh observer --nocapture
#
# Needs root (unshare); openssl, pkg-config, libssl-dev, g++ and libfastrtps-dev are
# apt-installed if missing.
# Bounded: killed after FLAPWING_SECURITY_TIMEOUT seconds (default 900).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# openssl for the keystore; libssl-dev and pkg-config for RustDDS's openssl-sys.
missing=()
command -v openssl >/dev/null 2>&1 || missing+=(openssl)
command -v pkg-config >/dev/null 2>&1 || missing+=(pkg-config)
pkg-config --exists openssl 2>/dev/null || missing+=(libssl-dev)
if [ ${#missing[@]} -gt 0 ]; then
  [ "$(id -u)" -eq 0 ] || { echo "$0: needs ${missing[*]}: apt-get install ${missing[*]}" >&2; exit 2; }
  echo "test-security: apt-get install ${missing[*]}" >&2
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}") >&2
fi
# Built outside the namespace (it has no network; --offline inside only runs what is built).
scripts/build-fastdds-client.sh >/dev/null
cargo test --release --features security --test security --no-run
echo "[test-security] in a private network namespace (scripts/netns-run.sh)"
exec timeout --kill-after=10 "${FLAPWING_SECURITY_TIMEOUT:-900}" \
  scripts/netns-run.sh cargo test --release --offline --features security --test security \
  -- --include-ignored "$@"
