#!/usr/bin/env bash
# Loop round trip with 0, 1, 4 and 16 monitors attached (issue 5): the loop never
# waits for a monitor, so the round trip should not change by more than ~10 %.
# Each case: N headless monitors subscribe first, then plant and controller run the
# default scenario by hand (paced 1 kHz, event wait; then lockstep for throughput).
# Prints one line per case from the plant's report (the authoritative round trip).
#
#   scripts/bench-monitors.sh [DURATION_S]      (default 10)
set -euo pipefail
cd "$(dirname "$0")/.."
HILO=${HILO:-target/release/hilo}
[ -x "$HILO" ] || cargo build --release --bin hilo
D=${1:-10}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

case_run() { # n mode
    local n=$1 mode=$2 s="bench-mon-$$-$1-$2" pids=() extra=()
    [ "$mode" = lockstep ] && extra=(--lockstep)
    for i in $(seq 1 "$n"); do
        "$HILO" monitor --session "$s" --headless --quiet "${extra[@]}" \
            --report "$TMP/m$i.json" 2> /dev/null &
        pids+=($!)
    done
    sleep 1
    "$HILO" controller --session "$s" "${extra[@]}" --report "$TMP/c.json" 2> /dev/null &
    local cpid=$!
    "$HILO" plant --session "$s" --duration "$D" "${extra[@]}" --report "$TMP/p.json" 2> /dev/null
    wait "$cpid"
    for p in "${pids[@]}"; do wait "$p" || true; done
    rm -f /dev/shm/hilo_"$s"_*
    python3 - "$TMP/p.json" "$n" "$mode" "$TMP" <<'PY'
import json, sys, glob
p = json.load(open(sys.argv[1])); n = sys.argv[2]; mode = sys.argv[3]
rt = p["round_trip_ns"]
lost = sum(json.load(open(f))["lost_samples"] for f in glob.glob(sys.argv[4] + "/m*.json"))
rate = p["cycles"] / p["wall_s"] if p.get("wall_s") else 0
print(f"{mode:8} monitors={n:>2}  round trip p50 {rt['p50']/1e3:7.1f} us  p99 {rt['p99']/1e3:7.1f} us  "
      f"p99.9 {rt['p999']/1e3:8.1f} us  misses {p['deadline_misses']}  cycles/s {rate:8.0f}  monitors lost {lost}")
PY
    rm -f "$TMP"/m*.json
}

for mode in paced lockstep; do
    for n in 0 1 4 16; do
        case_run "$n" "$mode"
    done
done
