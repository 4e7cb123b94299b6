#!/usr/bin/env bash
# Two node binaries side by side, interleaved run by run so that both see the same host load:
# free-running RTF (`node --rate max`, no subscriber) and command -> CommandStatus latency from
# rclpy (tests/interop's test_command_latency, --rate max and 1.0). Prints one line per run and
# the medians. Needs the interop venv (scripts/setup-ros-venv.sh) and root (network namespace).
#   benches/node_ab.sh OLD_BIN NEW_BIN [ROUNDS] [RTF_SECONDS]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
[ $# -ge 2 ] || { echo "usage: $0 OLD_BIN NEW_BIN [ROUNDS] [RTF_SECONDS]" >&2; exit 2; }
OLD=$(realpath "$1"); NEW=$(realpath "$2"); ROUNDS="${3:-3}"; D="${4:-8}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 50 + RANDOM % 50 ))}"
OUT=$(mktemp -d); trap 'rm -rf "$OUT"' EXIT

rtf() { { scripts/netns-run.sh "$1" node --rate max --duration "$D" 2>&1 || true; } | sed -nE '/RTF [0-9]/{s/.*RTF ([0-9.]+).*/\1/p;q}'; }
lat() {
  # A failed assertion (a lost answer) still prints its figures; it is reported, not fatal.
  { FLAPWING_BIN="$1" scripts/test-interop.sh -k test_command_latency -s 2>&1 || echo "[latency] run failed" >&2; } \
    | sed -nE 's/^\[latency --rate ([a-z0-9.]+)\] command -> CommandStatus: median ([0-9.]+) ms.*/\1 \2/p'
}
for r in $(seq "$ROUNDS"); do
  for which in old new; do
    bin=$OLD; [ "$which" = new ] && bin=$NEW
    x=$(rtf "$bin"); echo "$which rtf $x" | tee -a "$OUT/all"
    lat "$bin" | while read -r rate ms; do echo "$which lat$rate $ms" | tee -a "$OUT/all"; done
  done
  echo "round $r done, load $(cut -d' ' -f1 /proc/loadavg)"
done
med() { sort -g | awk '{a[NR]=$1} END {if (NR==0) print "none"; else if (NR%2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2}'; }
echo "== medians over $ROUNDS rounds (old | new | new/old)"
for k in rtf latmax lat1.0; do
  o=$(awk -v k=$k '$1=="old" && $2==k {print $3}' "$OUT/all" | med)
  n=$(awk -v k=$k '$1=="new" && $2==k {print $3}' "$OUT/all" | med)
  echo "$k: $o | $n | $(awk -v o="$o" -v n="$n" 'BEGIN { if (o+0 > 0) printf "%.3f", n/o; else print "-" }')"
done
