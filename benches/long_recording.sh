#!/usr/bin/env bash
# Peak resident memory of the commands that read recordings, on a long one (issue #15: a
# recording of hours is gigabytes; each command must stay under 200 MB): a recording of the
# node's shape of SIZE_MB megabytes (default 2048) is written into a temporary directory by
# examples/long_recording.rs, then `inspect`, `inspect --verify`, `export --csv`, `repair` and
# `replay` (in the private network namespace, --rate 1000) run under /usr/bin/time, whose
# "maximum resident set size" is printed for each, with the wall time.
#
#   benches/long_recording.sh [SIZE_MB [COMMAND...]]
#
# COMMANDs (default all): inspect verify repair export-state export replay rerun. `rerun` needs a
# recording of the node itself (the written one cannot be rerun: its samples repeat): the node
# records for RERUN_S seconds (default 180; ~30 MB a minute at the default rates) in the private
# network namespace, then `replay --to-node` of that recording is measured the same way.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
MB=${1:-2048}
shift || true
WANT=" ${*:-inspect verify repair export-state export replay rerun} "
want() { [[ $WANT == *" $1 "* ]]; }
DIR=$(mktemp -d "${TMPDIR:-/tmp}/flapwing-long.XXXXXX")
trap 'rm -rf "$DIR"' EXIT
cargo build --release --quiet --bin flapwing --example long_recording
target/release/examples/long_recording "$DIR/long.mcap" "$MB"
# A copy, so that a rebuild while the benchmark runs does not swap the binary under it.
cp target/release/flapwing "$DIR/flapwing"
F="$DIR/flapwing"
peak() {
  if /usr/bin/time -f "%M %e" -o "$DIR/time" "$@" >"$DIR/out" 2>&1; then
    read -r kb secs <"$DIR/time"
    printf '%8.1f MB peak  %7.1f s  %s\n' "$(echo "$kb / 1024" | bc -l)" "$secs" "$*"
  else
    echo "FAILED: $*"
    tail -5 "$DIR/out"
  fi
}
want inspect && peak "$F" inspect "$DIR/long.mcap"
want verify && peak "$F" inspect --verify "$DIR/long.mcap"
if want repair; then
  peak "$F" repair "$DIR/long.mcap" "$DIR/repaired.mcap"
  rm -f "$DIR/repaired.mcap"
fi
if want export-state; then
  peak "$F" export "$DIR/long.mcap" --csv "$DIR/csv" --topics /flapwing/state
  rm -rf "$DIR/csv"
fi
if want export; then
  peak "$F" export "$DIR/long.mcap" --csv "$DIR/csv"
  rm -rf "$DIR/csv"
fi
want replay && peak scripts/netns-run.sh "$F" replay "$DIR/long.mcap" --rate 1000 --delay 0.2
if want rerun; then
  scripts/netns-run.sh "$F" node --rate 1.0 --record "$DIR/node.mcap" --duration "${RERUN_S:-180}" \
    >"$DIR/node.log" 2>&1
  printf '(node recording: %s bytes)\n' "$(stat -c %s "$DIR/node.mcap")"
  peak "$F" replay --to-node "$DIR/node.mcap"
fi
true
