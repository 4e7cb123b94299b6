#!/usr/bin/env bash
# The whole test suite, from a fresh clone: Rust unit, integration and CLI tests (release
# build), then the Python interop tests against a real rclpy (the venv is made by
# scripts/setup-ros-venv.sh; nothing here starts DDS yet, so no network namespace is needed).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

echo "== cargo test (release)"
cargo test --release --all-targets

echo "== cargo test --doc"
cargo test --release --doc

echo "== rclpy interop (flapwing_msgs built from msg/)"
scripts/setup-ros-venv.sh
ROS_PYTHON_CHECK_FIELDS=1 .venv/bin/python -m pytest tests/interop -q -p no:cacheprovider
