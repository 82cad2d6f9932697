#!/usr/bin/env bash
# A/B of the 4-joint loop's round trip: two hilo binaries, runs interleaved (A B, B A, …)
# so machine noise hits both alike; each run is `hilo run --lockstep --wait spin --pin`
# with its own session, and its summary's round_trip_ns.p50/p99 are collected.
#
#   scripts/ab-round-trip.sh BEFORE_BIN AFTER_BIN [RUNS] [DURATION_S]
#
# DURATION_S is simulated time: lockstep runs 1000 cycles per second of it, so the
# default 100 is 100 000 cycles (a few seconds of a spinning loop) — long enough that
# start-up (first touches of shared memory) does not make the p99. Prints one line
# per run, the medians (and min–max spreads) of p50 and p99, and the medians of the
# per-round B/A ratios: this VM switches between a fast and a slow mode for tens of
# seconds at a time, which moves both sides of a round alike.
set -euo pipefail
a=${1:?before binary}
b=${2:?after binary}
runs=${3:-5}
dur=${4:-100}
out=$(mktemp -d)
echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
for i in $(seq 1 "$runs"); do
  # A B, then B A, alternately: the second run of a round has an edge (measured: the
  # same binary on both sides gave B/A 0.99 at p50 and 0.96–0.98 at p99 when A always
  # ran first), which this cancels in the medians.
  order="A B"; [ $((i % 2)) -eq 0 ] && order="B A"
  for side in $order; do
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
by = {(r[0], r[1]): r for r in rows}
pairs = [(by[("A", i)], by[("B", i)]) for (s, i) in by if s == "A" and ("B", i) in by]
r50 = [int(b[2]) / int(a[2]) for a, b in pairs]
r99 = [int(b[3]) / int(a[3]) for a, b in pairs]
print(f"per-round B/A: p50 {statistics.median(r50):.3f} ({min(r50):.2f}–{max(r50):.2f}), "
      f"p99 {statistics.median(r99):.3f} ({min(r99):.2f}–{max(r99):.2f})")
PY
