#!/usr/bin/env bash
# A/B of the 4-joint loop's round trip: two hilo binaries, runs interleaved (A B A B …)
# so machine noise hits both alike; each run is `hilo run --lockstep --wait spin --pin`
# with its own session, and its summary's round_trip_ns.p50/p99 are collected.
#
#   scripts/ab-round-trip.sh BEFORE_BIN AFTER_BIN [RUNS] [DURATION_S]
#
# Prints one line per run and the medians (and min–max spreads) of p50 and p99.
set -euo pipefail
a=${1:?before binary}
b=${2:?after binary}
runs=${3:-5}
dur=${4:-3}
out=$(mktemp -d)
echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
for i in $(seq 1 "$runs"); do
  for side in A B; do
    bin=$a; [ "$side" = B ] && bin=$b
    s="ab-$side-$i-$$"
    "$bin" run --lockstep --wait spin --pin --duration "$dur" --headless \
      --session "$s" --summary "$out/$side-$i.json" ${AB_EXTRA:-} >/dev/null 2>&1
    "$bin" clean --session "$s" >/dev/null 2>&1 || true
    python3 -c "import json,sys; r=json.load(open(sys.argv[1]))['round_trip_ns']; print(sys.argv[2], sys.argv[3], r['p50'], r['p99'])" \
      "$out/$side-$i.json" "$side" "$i"
  done
done | tee "$out/runs.txt"
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$out/runs.txt" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
for side in "AB":
    p50 = [int(r[2]) for r in rows if r[0] == side]
    p99 = [int(r[3]) for r in rows if r[0] == side]
    print(f"{side}: p50 median {statistics.median(p50):.0f} ns ({min(p50)}–{max(p50)}), "
          f"p99 median {statistics.median(p99):.0f} ns ({min(p99)}–{max(p99)})")
a50 = statistics.median(int(r[2]) for r in rows if r[0] == "A")
b50 = statistics.median(int(r[2]) for r in rows if r[0] == "B")
a99 = statistics.median(int(r[3]) for r in rows if r[0] == "A")
b99 = statistics.median(int(r[3]) for r in rows if r[0] == "B")
print(f"B vs A: p50 {100 * (b50 / a50 - 1):+.1f} %, p99 {100 * (b99 / a99 - 1):+.1f} %")
PY
