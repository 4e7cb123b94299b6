#!/usr/bin/env bash
# The rclpy interop tests (tests/interop) in ONE private loopback-only network namespace:
# the pytest process, the rclpy context and every `flapwing node` it starts share it, so DDS
# discovery cannot leave the machine. A random ROS_DOMAIN_ID (50-99) is exported unless set.
#
#   scripts/test-interop.sh                     # everything (needs target/release/flapwing)
#   scripts/test-interop.sh -k latency -s       # pytest arguments pass through
#
# Needs root (unshare) and the venv of scripts/setup-ros-venv.sh. Bounded: the whole run is
# killed after FLAPWING_INTEROP_TIMEOUT seconds (default 2400: a quiet 2-core machine takes
# about 680 s, a loaded one twice that or more).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
VENV="${FLAPWING_VENV:-.venv}"
[ -x "$VENV/bin/python" ] || { echo "no venv at $VENV: run scripts/setup-ros-venv.sh" >&2; exit 2; }
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 50 + RANDOM % 50 ))}"
export ROS_PYTHON_CHECK_FIELDS=1
export PYTHONUNBUFFERED=1
echo "[test-interop] ROS_DOMAIN_ID=$ROS_DOMAIN_ID, in a private network namespace (scripts/netns-run.sh)"
exec timeout --kill-after=10 "${FLAPWING_INTEROP_TIMEOUT:-2400}" \
  scripts/netns-run.sh "$VENV/bin/python" -m pytest tests/interop -q -p no:cacheprovider "$@"
