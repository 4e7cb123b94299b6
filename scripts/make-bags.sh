#!/usr/bin/env bash
# Regenerates the sample recordings in bags/ with the current code (bags/README.md says what
# each holds). The two node recordings start DDS: they run in a private loopback-only network
# namespace (scripts/netns-run.sh, needs root) and the second needs the rclpy venv
# (scripts/setup-ros-venv.sh). Run after a change to the physics or the messages, then commit
# the new files: tests/bags.rs reruns them (`replay --to-node`) and demands identical bytes.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
BIN=target/release/flapwing
[ -x "$BIN" ] || cargo build --release
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 50 + RANDOM % 50 ))}"

# 1. Offline: B3 (thesis Table 4.5 optimum) from rest, 8 wingbeats, simulated time.
"$BIN" simulate --params params/b3.yaml --beats 8 --eval-beats 2 --mcap bags/simulate-b3.mcap

# 2. The node hovering at B3 for 3 s of wall time at the insect's real 240 Hz.
rm -f bags/hover-b3.mcap
scripts/netns-run.sh "$BIN" node --params params/b3.yaml --duration 3 --publish-rate 100 \
  --record bags/hover-b3.mcap

# 3. A live-tuning session: the node at R3, examples/tune_stiffness.py searching k_psi from
#    rclpy (commands, then the best put in force), a parameter change (k_theta = 1500) and a
#    reset through ~/reset, all recorded.
rm -f bags/live-tuning.mcap
scripts/netns-run.sh sh -c '
  "$1" node --duration 12 --publish-rate 100 --record bags/live-tuning.mcap & n=$!
  sleep 1
  .venv/bin/python examples/tune_stiffness.py --iterations 5 --round 5 --settle 20 --average 5
  .venv/bin/python scripts/bag-session-extras.py
  wait $n' _ "$BIN"
ls -la bags/*.mcap
