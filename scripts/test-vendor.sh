#!/usr/bin/env bash
# The unit tests of the vendored rustdds and ros2-client, where the tests of our patches live
# (vendor/README.md). Cargo tests only this package's workspace members, and building a
# vendored crate where it lies would write a lockfile and a target/ into vendor/ (which
# scripts/check-vendor.sh must find pristine + patches), so each is tested from a copy in
# target/vendor-tests, with this project's Cargo.lock as the start of its own (the same
# versions) and ros2-client built against the vendored rustdds. In a private loopback-only
# network namespace: some tests open DDS sockets.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
work=target/vendor-tests
mkdir -p "$work"
for crate in rustdds ros2-client; do
  rm -rf "${work:?}/$crate"
  cp -r "vendor/$crate" "$work/$crate"
  cp Cargo.lock "$work/$crate/Cargo.lock"
done
printf '\n[patch.crates-io]\nrustdds = { path = "../rustdds" }\n' >>"$work/ros2-client/Cargo.toml"
export CARGO_TARGET_DIR="$work/target"
for crate in rustdds ros2-client; do
  echo "== $crate (vendored, patched): unit tests"
  cargo test --release --manifest-path "$work/$crate/Cargo.toml" --lib --no-run
  scripts/netns-run.sh cargo test --release --offline --manifest-path "$work/$crate/Cargo.toml" --lib
done
