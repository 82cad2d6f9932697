#!/usr/bin/env bash
# What attached viewers cost the loop: the round trip p50/p99 of the same loop with only
# the default monitor attached (A) and with, in addition, a Foxglove client on a
# `hilo monitor --foxglove` and a Zenoh bridge with a remote monitor (B), for a lockstep
# and a 1 kHz paced run (the default scenario, hybrid wait), A and B interleaved.
#
#   scripts/ab-attached.sh [ROUNDS] [DURATION_S]      (default 3 rounds of 5 s)
#
# Release build in CARGO_TARGET_DIR (default target/). The roles are
# started by hand (`hilo run` claims its session) so everything attaches before the
# first cycle; the figures are the plant's report (round_trip_ns). Needs node and
# tests/foxglove/node_modules (`npm ci` there; scripts/test.sh does it).
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-3}
dur=${2:-5}
# AB_BIN_DIR: use the hilo and hilo-zenoh already there instead (a check of this script
# with a debug build; its numbers are not the loop's).
if [ -n "${AB_BIN_DIR:-}" ]; then
  hilo=$AB_BIN_DIR/hilo
else
  export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$PWD/target}
  cargo build --release -q -p hilo -p hilo-zenoh
  hilo=$CARGO_TARGET_DIR/release/hilo
fi
[ -d tests/foxglove/node_modules ] || (cd tests/foxglove && npm ci --silent)
out=$(mktemp -d)
pids=()
stop_all() {
  for p in "${pids[@]}"; do kill -TERM -- "-$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 -- "-$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL -- "-$p" 2>/dev/null || true
  done
  pids=()
}
trap stop_all EXIT
# Start a command in its own process group, remember the group.
bg() { setsid "$@" >/dev/null 2>&1 & pids+=($!); }
wait_file() { for _ in $(seq 300); do [ -e "$1" ] && return 0; sleep 0.1; done; echo "timeout: $1" >&2; exit 1; }
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

one_run() { # side mode round
  local side=$1 mode=$2 i=$3 s="abat-$1-$2-$3-$$" d="$out/$1-$2-$3"
  mkdir -p "$d"
  local opts=(--duration "$dur"); [ "$mode" = lockstep ] && opts+=(--lockstep)
  bg "$hilo" monitor --session "$s" --headless --quiet --ready-file "$d/mon.ready"
  wait_file "$d/mon.ready"
  if [ "$side" = B ]; then
    local fport zport; fport=$(free_port); zport=$(free_port)
    bg "$hilo" monitor --session "$s" --headless --quiet --foxglove "127.0.0.1:$fport" --ready-file "$d/fox.ready"
    wait_file "$d/fox.ready"
    setsid node tests/foxglove/client.js "ws://127.0.0.1:$fport" $((dur + 30)) /state,/torque,/telemetry,/tf,/scene > "$d/client.out" 2>&1 &
    pids+=($!)
    bg "$hilo" bridge zenoh --session "$s" --listen "tcp/127.0.0.1:$zport" --ready-file "$d/bridge.ready"
    wait_file "$d/bridge.ready"
    bg "$hilo" monitor --zenoh "tcp/127.0.0.1:$zport" --headless --quiet --ready-file "$d/remote.ready"
    wait_file "$d/remote.ready"
    for _ in $(seq 100); do grep -q subscribed "$d/client.out" 2>/dev/null && break; sleep 0.1; done
  fi
  bg "$hilo" controller --session "$s" "${opts[@]}"
  "$hilo" plant --session "$s" "${opts[@]}" --report "$d/plant.json" >/dev/null 2>&1
  stop_all
  "$hilo" clean --session "$s" >/dev/null 2>&1 || true
  python3 -c "import json,sys; r=json.load(open(sys.argv[1])); t=r['round_trip_ns']; print(sys.argv[2], sys.argv[3], sys.argv[4], t['p50'], t['p99'], r['cycles'], r['answered_cycles'])" \
    "$d/plant.json" "$side" "$mode" "$i"
}

echo "uptime at start: $(uptime)"
for mode in lockstep paced; do
  for i in $(seq 1 "$rounds"); do
    for side in A B; do one_run "$side" "$mode" "$i"; done
  done
done | tee "$out/runs.txt"
echo "uptime at end: $(uptime)"
python3 - "$out/runs.txt" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
for mode in ("lockstep", "paced"):
    med = {}
    for side in "AB":
        r = [x for x in rows if x[0] == side and x[1] == mode]
        p50 = [int(x[3]) for x in r]; p99 = [int(x[4]) for x in r]
        med[side] = (statistics.median(p50), statistics.median(p99))
        print(f"{mode} {side}: p50 median {med[side][0]/1e3:.1f} µs ({min(p50)/1e3:.1f}–{max(p50)/1e3:.1f}), "
              f"p99 median {med[side][1]/1e3:.1f} µs ({min(p99)/1e3:.1f}–{max(p99)/1e3:.1f}), n={len(r)}")
    print(f"{mode} B vs A: p50 {100*(med['B'][0]/med['A'][0]-1):+.1f} %, p99 {100*(med['B'][1]/med['A'][1]-1):+.1f} %")
PY
