#!/usr/bin/env bash
# The whole test suite, from a fresh clone: Rust unit, integration and CLI tests (release
# build), then the Python interop tests against a real rclpy (the venv is made by
# scripts/setup-ros-venv.sh): serialization round-trips and, over DDS, the `flapwing node`
# binary. The DDS tests run inside a private loopback-only network namespace
# (scripts/test-interop.sh -> scripts/netns-run.sh; needs root, as CI has); last, the DDS
# Security tests, built with --features security (scripts/test-security.sh, also in a netns).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

echo "== gates: cargo fmt, clippy, rust-version, vendored rustdds, ros2-client and foxglove, layers"
cargo fmt --check
cargo clippy --release --all-targets -- -D warnings
scripts/check-msrv.sh
scripts/check-vendor.sh
scripts/check-layers.sh

echo "== cargo test (release)"
cargo test --release --all-targets

echo "== cargo test --doc"
cargo test --release --doc

echo "== vendored rustdds and ros2-client: their unit tests, with our patches' (in a netns)"
scripts/test-vendor.sh

echo "== rclpy interop (flapwing_msgs + tf2_msgs built into .venv; node over DDS in a netns)"
cargo build --release --example hostile_commands  # a raw RustDDS writer test_hostile.py runs
cargo build --release --example soak_injector  # the bad-command injector of test_soak.py's soak
scripts/setup-ros-venv.sh
tests/foxglove/run.sh --install-only  # node + Foxglove's npm decoders, before the offline netns
scripts/test-interop.sh

echo "== DDS Security (--features security; node and RustDDS clients with SROS2 enclaves, in a netns)"
scripts/test-security.sh
