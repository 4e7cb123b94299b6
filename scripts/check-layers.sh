#!/usr/bin/env bash
# Checks that the layers point down (the project's guide): the physics, the loop, the messages
# and the configuration (and the wing's 3D scene) know neither files nor DDS; `bag` knows files
# and never names `ros`, ros2-client or RustDDS; `ros` knows DDS and never names `bag`;
# `foxglove` (the WebSocket server) knows no DDS, and neither `bag` nor `ros` names it; `hil`
# (sockets and ttys) knows none of them; only `app` (and the CLI) join them. Comments are not
# code: `//` lines are left out.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

status=0
# check DIR PATTERN WHY: no line of code under src/DIR matches PATTERN.
check() {
  local dir=$1 pattern=$2 why=$3 hits
  hits=$(grep -rnE "$pattern" "src/$dir" --include='*.rs' | grep -vE '^[^:]+:[0-9]+:\s*//' || true)
  if [ -n "$hits" ]; then
    echo "check-layers: src/$dir $why:" >&2
    echo "$hits" >&2
    status=1
  fi
}
# names MOD: a path to the crate's module MOD, alone (`crate::bag`) or in a group (`crate::{bag, x}`).
names() { echo "crate::$1\b|crate::\{[^}]*\b$1\b"; }
DDS="$(names ros)|ros2_client|rustdds"
BAG=$(names bag)
ABOVE="$(names app)|$(names cli)"
FOX=$(names foxglove)
for pure in model solver analysis realtime msgs config study plot scene; do
  check "$pure" "$DDS|$BAG|$FOX|$ABOVE" "must not reach files, DDS, the assembly or the CLI"
done
check bag "$DDS|$FOX|$ABOVE" "must not reach DDS (no ROS here), the Foxglove server or the assembly"
check ros "$BAG|$FOX|$ABOVE" "must not reach files (no bag here), the Foxglove server or the assembly"
check foxglove "$DDS|$ABOVE" "must not reach DDS (no ROS here) or the assembly"
check hil "$DDS|$BAG|$FOX|$ABOVE" "must not reach DDS, files, the Foxglove server or the assembly (its ROS link is in ros)"
check app "$(names cli)" "must not reach the CLI"
[ "$status" -eq 0 ] && echo "check-layers: model, solver, analysis, realtime, msgs, config, study, plot, scene below bag, foxglove and ros; hil below bag, foxglove and ros; bag and ros independent, neither names foxglove; app above all"
exit "$status"
