#!/usr/bin/env bash
# Run a command in a private network namespace that has only loopback (with multicast routed
# to it), so that DDS discovery (the flapwing node, rclpy) can never leave this machine.
#
#   scripts/netns-run.sh <command> [args...]
#   scripts/netns-run.sh sh -c 'target/release/flapwing node --rate max & .venv/bin/python examples/tune_stiffness.py'
#
# Needs root (CI and the sessions are root). A private mount namespace is made too, only to
# remount /sys so that /sys/class/net shows the new namespace's interfaces (just `lo`); the
# host's mounts are untouched (unshare makes mount propagation private).
# Environment is passed through (ROS_DOMAIN_ID etc.). Exit status is the command's.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 <command> [args...]" >&2; exit 2; }
[ "$(id -u)" -eq 0 ] || { echo "$0: needs root (unshare -n)" >&2; exit 2; }
# A fresh machine may lack `ip` (iproute2) or `unshare` (util-linux).
if ! command -v ip >/dev/null 2>&1 || ! command -v unshare >/dev/null 2>&1; then
  echo "netns-run: installing iproute2 util-linux" >&2
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq iproute2 util-linux) >&2 \
    || { echo "$0: cannot install iproute2/util-linux" >&2; exit 2; }
fi
exec unshare -n -m sh -c '
  set -e
  mount -t sysfs sysfs /sys 2>/dev/null || echo "netns-run: warning: could not remount /sys" >&2
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo
  exec "$@"' _ "$@"
