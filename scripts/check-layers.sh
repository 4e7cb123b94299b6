#!/usr/bin/env bash
# Checks that the layers point down (the project's guide): the physics, the loop, the messages
# and the configuration (and the wing's 3D scene) know neither files nor DDS; `bag` knows files
# and never names `ros`, ros2-client or RustDDS; `foxglove` (the WebSocket server) knows no DDS
# either: the node uses it, not the other way. Comments are not code: `//` lines are left out.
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
DDS='crate::ros\b|ros2_client|rustdds'
for pure in model solver analysis realtime msgs config study plot scene; do
  check "$pure" "$DDS|crate::bag\b|crate::cli\b" "must not reach files, DDS or the CLI"
done
check bag "$DDS|crate::cli\b|crate::foxglove\b" "must not reach DDS or the Foxglove server (files only)"
check foxglove "$DDS|crate::cli\b" "must not reach DDS (the node uses the server, not the other way)"
[ "$status" -eq 0 ] && echo "check-layers: model, solver, analysis, realtime, msgs, config, study, plot, scene below bag, foxglove and ros; bag and foxglove below ros"
exit "$status"
