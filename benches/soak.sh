#!/usr/bin/env bash
# A soak of the node (issue #15 §4): `flapwing node --rate 1.0 --record` (a bag folder split
# into files, in a temporary directory) for MINUTES, while, all at once, in a private
# loopback-only network namespace (scripts/netns-run.sh):
#   - a tuning client alternates WingCommands and SetParameters at SOAK_TUNE_HZ (default 4),
#     each waiting for its answer on ~/command_status;
#   - an injector publishes well-formed commands with bad values (NaN, inf, negative stiffness,
#     out of range) at SOAK_INJECT_HZ (default 1000): examples/soak_injector.rs (built by
#     `cargo build --release --example soak_injector`; SOAK_INJECTOR picks another binary, or
#     SOAK_INJECTOR=python the rclpy one of soak_clients.py, which cannot hold 1 kHz at load);
#   - subscribers of every topic are made and destroyed in a loop, and every 20 s a fresh
#     participant reads the state for a few seconds (every other one is SIGKILLed: it leaves
#     without a goodbye);
#   - the node's VmRSS (/proc/PID/status) is sampled every SOAK_SAMPLE_S seconds (default 10),
#     and with SOAK_SMAPS_S=N its memory by mapping (/proc/PID/smaps) every N seconds into
#     OUT/smaps/ (which mappings grow: the main heap, glibc's thread arenas, stacks, files).
# SOAK_BIN picks the binary (default target/release/flapwing; target/profiling/flapwing has line
# tables for a profiler), SOAK_NODE_WRAP a command the node runs under (split on spaces, e.g.
# "heaptrack -o OUT/heaptrack.node" or "env MALLOC_ARENA_MAX=2"): the RSS and the stop signal
# go to the node itself, the wrapper's child if the wrapper does not exec it.
# Then the recording is checked (`inspect --verify`, whole and finished), rerun
# (`replay --to-node`: identical bytes), and its commands and answers counted (`export`); the
# figures go to OUT/summary.json and OUT/summary.md (benches/soak_summary.py), which exits 1
# if a command went unanswered, the recording is damaged or the rerun differs, or (with
# SOAK_MAX_GROWTH_MB) the node's peak RSS after warm-up exceeds its RSS at warm-up by more.
#
#   benches/soak.sh MINUTES [OUT]        # OUT (default a temporary directory) keeps the logs;
#                                        # the recording itself is deleted unless SOAK_KEEP=1
#
# Needs root, the interop venv (scripts/setup-ros-venv.sh) and target/release/flapwing (or
# SOAK_BIN; copied, so that a rebuild during the soak does not swap the binary under it). Warm-up: the first
# max(1, MINUTES/6) minutes (SOAK_WARMUP_MIN).
set -euo pipefail
cd "${FLAPWING_SOAK_REPO:-$(dirname "${BASH_SOURCE[0]}")/..}"
REPO=$(pwd)
[ $# -ge 1 ] || { echo "usage: $0 MINUTES [OUT]" >&2; exit 2; }
MIN=$1
OUT=${2:-$(mktemp -d "${TMPDIR:-/tmp}/flapwing-soak.XXXXXX")}
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
VENV="${FLAPWING_VENV:-.venv}"
PY="$REPO/$VENV/bin/python"
[ -x "$PY" ] || { echo "no venv at $VENV: run scripts/setup-ros-venv.sh" >&2; exit 2; }

# The script and its Python parts run from copies: an edit of the worktree during an hour's
# soak must not change them under the running one (bash reads its script as it goes).
if [ -z "${FLAPWING_SOAK_STAGE:-}" ]; then
  export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 50 + RANDOM % 50 ))}"
  export PYTHONUNBUFFERED=1 FLAPWING_SOAK_REPO="$REPO"
  FLAPWING_SOAK_STAGE=$(mktemp -d "${TMPDIR:-/tmp}/flapwing-soak-stage.XXXXXX")
  export FLAPWING_SOAK_STAGE
  cp benches/soak.sh benches/soak_summary.py tests/interop/support/soak_clients.py "$FLAPWING_SOAK_STAGE/"
  exec scripts/netns-run.sh bash "$FLAPWING_SOAK_STAGE/soak.sh" "$MIN" "$OUT"
fi
STAGE=$FLAPWING_SOAK_STAGE
# The checkout's commit when the binaries are copied (a commit made during the soak is not it).
COMMIT=$(git describe --always --dirty 2>/dev/null || echo unknown)

SECS=$(awk -v m="$MIN" 'BEGIN { printf "%d", m * 60 }')
WARMUP_MIN=${SOAK_WARMUP_MIN:-$(awk -v m="$MIN" 'BEGIN { w = m / 6; if (w < 1) w = 1; print w }')}
SAMPLE_S=${SOAK_SAMPLE_S:-10}
SPLIT_S=$(( SECS / 6 > 60 ? SECS / 6 : 60 ))
CLIENTS="$STAGE/soak_clients.py"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/flapwing-soak-bag.XXXXXX")
BAG="$WORK/soak"
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  [ "${SOAK_KEEP:-0}" = 1 ] || rm -rf "$WORK"
  rm -rf "$STAGE"
}
trap cleanup EXIT
cp "${SOAK_BIN:-target/release/flapwing}" "$WORK/flapwing"
F="$WORK/flapwing"
INJECTOR=${SOAK_INJECTOR:-target/release/examples/soak_injector}
if [ "$INJECTOR" != python ]; then
  [ -x "$INJECTOR" ] || { echo "soak: no injector $INJECTOR: cargo build --release --example soak_injector (or SOAK_INJECTOR=python)" >&2; exit 1; }
  cp "$INJECTOR" "$WORK/soak_injector"
  INJECTOR="$WORK/soak_injector"
fi
log() { printf '[soak %s] %s\n' "$(date -u +%H:%M:%S)" "$*"; }

log "$MIN min, ROS_DOMAIN_ID=$ROS_DOMAIN_ID, warm-up $WARMUP_MIN min, RSS every $SAMPLE_S s, split every $SPLIT_S s, out $OUT"
# Bounded even if the script is killed: --duration well past the end.
# shellcheck disable=SC2086 # SOAK_NODE_WRAP: a command and its arguments, split on spaces
${SOAK_NODE_WRAP:-} "$F" node --rate 1.0 --record "$BAG" --record-split-duration "$SPLIT_S" \
  --duration $(( SECS + 600 )) >"$OUT/node.log" 2>&1 &
WRAP=$!
PIDS+=("$WRAP")
NODE=$WRAP
# Under a wrapper that does not exec the node (heaptrack runs it as its child), find the node.
for _ in $(seq 100); do
  [ "$(cat "/proc/$NODE/comm" 2>/dev/null)" = flapwing ] && break
  NODE=$(pgrep -P "$WRAP" -x flapwing || echo "$WRAP")
  sleep 0.1
done
[ "$(cat "/proc/$NODE/comm" 2>/dev/null)" = flapwing ] || { log "no node process under $WRAP"; exit 1; }
PIDS+=("$NODE")

# The node's resident memory, until it exits: "seconds_since_start kB load_1min".
{
  t0=$(date +%s.%N)
  while [ -r "/proc/$NODE/status" ]; do
    kb=$(awk '/^VmRSS:/ { print $2 }' "/proc/$NODE/status" 2>/dev/null || true)
    [ -n "$kb" ] && echo "$(awk -v a="$(date +%s.%N)" -v b="$t0" 'BEGIN { printf "%.1f", a - b }') $kb $(cut -d' ' -f1 /proc/loadavg)"
    sleep "$SAMPLE_S"
  done
} >"$OUT/rss.txt" &
PIDS+=($!)
if [ -n "${SOAK_SMAPS_S:-}" ]; then
  mkdir -p "$OUT/smaps"
  {
    t0=$(date +%s)
    while [ -r "/proc/$NODE/smaps" ]; do
      cat "/proc/$NODE/smaps" >"$OUT/smaps/$(( $(date +%s) - t0 )).txt" 2>/dev/null || true
      sleep "$SOAK_SMAPS_S"
    done
  } &
  PIDS+=($!)
fi

# SOAK_LOADS picks some of them (to tell which one memory grows with); default all.
LOADS=" ${SOAK_LOADS:-tune inject churn observe} "
on() { [[ $LOADS == *" $1 "* ]]; }
sleep "$SECS" &
TIMER=$!
PIDS+=("$TIMER")
WAIT=()
if on tune; then
  "$PY" "$CLIENTS" tune "$SECS" "${SOAK_TUNE_HZ:-4}" >"$OUT/tune.log" 2>&1 &
  WAIT+=("tuner:$!")
fi
if on inject; then
  if [ "$INJECTOR" = python ]; then
    "$PY" "$CLIENTS" inject "$SECS" "${SOAK_INJECT_HZ:-1000}" >"$OUT/inject.log" 2>&1 &
  else
    "$INJECTOR" "$SECS" "${SOAK_INJECT_HZ:-1000}" >"$OUT/inject.log" 2>&1 &
  fi
  WAIT+=("injector:$!")
fi
if on churn; then
  # shellcheck disable=SC2086 # SOAK_CHURN_TOPICS: topic names, split on spaces
  "$PY" "$CLIENTS" churn "$SECS" ${SOAK_CHURN_TOPICS:-} >"$OUT/churn.log" 2>&1 &
  WAIT+=("churn:$!")
fi
# Participants that come and go: every 20 s one reads for 6 s; every other one is killed after 4 s.
if on observe; then
  {
    i=0
    end=$(( $(date +%s) + SECS ))
    while [ "$(date +%s)" -lt "$end" ]; do
      "$PY" "$CLIENTS" observe 6 >>"$OUT/observe.log" 2>&1 &
      p=$!
      if [ $(( i % 2 )) -eq 1 ]; then sleep 4; kill -KILL "$p" 2>/dev/null || true; echo "KILLED" >>"$OUT/observe.log"; fi
      wait "$p" 2>/dev/null || true
      i=$(( i + 1 ))
      sleep 14
    done
  } &
  WAIT+=("observers:$!")
fi
for w in "${WAIT[@]}"; do PIDS+=("${w#*:}"); done

rc=0
wait "$TIMER" || true
for w in "${WAIT[@]}"; do
  wait "${w#*:}" || { rc=$?; log "${w%%:*} exited with $rc"; }
done
kill -INT "$NODE" 2>/dev/null || true
wait "$WRAP" || { rc=$?; log "node exited with $rc"; }
log "node stopped; load $(cut -d' ' -f1-3 /proc/loadavg)"

set +e
"$F" inspect --json "$BAG" >"$OUT/inspect.json" 2>"$OUT/inspect.err"
/usr/bin/time -f "%M %e" -o "$OUT/verify.time" "$F" inspect --verify "$BAG" >"$OUT/verify.log" 2>&1
echo $? >"$OUT/verify.rc"
log "verified (exit $(cat "$OUT/verify.rc"))"
/usr/bin/time -f "%M %e" -o "$OUT/rerun.time" "$F" replay --to-node --json "$BAG" >"$OUT/rerun.json" 2>"$OUT/rerun.err"
echo $? >"$OUT/rerun.rc"
log "rerun (exit $(cat "$OUT/rerun.rc"))"
"$F" export "$BAG" --csv "$WORK/csv" --topics /flapwing/command,/flapwing/command_status,/diagnostics >"$OUT/export.log" 2>&1
echo $? >"$OUT/export.rc"
set -e
du -sb "$BAG" | cut -f1 >"$OUT/bag_bytes"
ls "$BAG" >"$OUT/bag_files"
"$PY" "$STAGE/soak_summary.py" "$OUT" --csv "$WORK/csv" --minutes "$MIN" --warmup-min "$WARMUP_MIN" \
  --commit "$COMMIT" \
  ${SOAK_MAX_GROWTH_MB:+--max-growth-mb "$SOAK_MAX_GROWTH_MB"} || rc=1
exit "$rc"
