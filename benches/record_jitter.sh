#!/usr/bin/env bash
# The node's loop jitter without and with recording (the recorder must not disturb the loop),
# and the size of a recording at the default rates: two runs of `flapwing node` at real time
# (--rate 1.0, publish rate 1000 Hz) for DURATION seconds (default 60) each, in a private
# loopback-only network namespace, no subscriber. Prints both exit summaries and a table.
#   benches/record_jitter.sh [DURATION] [OUT.mcap]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
D="${1:-60}"
OUT="${2:-/tmp/flapwing-jitter-$$.mcap}"
BIN=target/release/flapwing
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 50 + RANDOM % 50 ))}"
run() { scripts/netns-run.sh "$BIN" node --duration "$D" "$@" | grep -E "stopped after|recorded"; }
echo "== without recording"; A=$(run); echo "$A"
echo "== with --record $OUT"; B=$(run --record "$OUT"); echo "$B"
j() { sed -E 's/.*jitter p50 ([0-9]+) us p99 ([0-9]+) us max ([0-9]+) us.*/p50 \1 us, p99 \2 us, max \3 us/' <<<"$1" | head -1; }
echo "== jitter: without $(j "$A"); with $(j "$B")"
SIZE=$(stat -c %s "$OUT")
echo "== recording: $SIZE bytes in $D s = $(awk -v s="$SIZE" -v d="$D" 'BEGIN { printf "%.1f", s / d * 60 / 1e6 }') MB per minute"
