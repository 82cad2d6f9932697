#!/usr/bin/env bash
# What live tuning costs the loop: one paced 1 kHz fl-pd run (release hilo, event
# waits, recorded), in which 1 s windows with a `hilo param set kp=100` every 10 ms
# alternate with 1 s windows without any (same run, interleaved, so machine noise hits
# both alike). From the recording: the round trip of every cycle (the next state's
# prev_round_trip_ns) and the telemetry's param_rev, which tells which window a cycle
# was in. Prints p50/p99/p99.9/max of both kinds of window.
#
#   scripts/param-cost.sh [PAIRS] [HILO_BIN]      (PAIRS of windows, default 8)
set -euo pipefail
pairs=${1:-8}
bin=${2:-target/release/hilo}
dur=$((2 * pairs + 3))
out=$(mktemp -d)
s="pcost-$$"
trap 'kill $run 2>/dev/null || true; "$bin" clean --session "$s" >/dev/null 2>&1 || true; rm -rf "$out"' EXIT
echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
"$bin" run --headless --wait event --duration "$dur" --session "$s" \
  --record "$out/run.mcap" >"$out/run.log" 2>&1 &
run=$!
# Wait until the controller answers (and a second more of settling).
until "$bin" param list --session "$s" >/dev/null 2>&1; do sleep 0.1; done
sleep 1
for _ in $(seq 1 "$pairs"); do
  "$bin" param set --session "$s" --repeat 100 --interval-ms 10 kp=100 >/dev/null
  sleep 1
done
wait $run || { cat "$out/run.log"; exit 1; }
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
"$bin" monitor export "$out/run.mcap" --csv "$out/csv" >/dev/null 2>&1
python3 - "$out/csv" <<'PY'
import csv, sys
d = sys.argv[1]
rtt = {}
for r in csv.DictReader(open(f"{d}/state.csv")):
    k, v = int(r["seq"]), int(r["prev_round_trip_ns"])
    if v > 0:
        rtt[k - 1] = v
rev = {int(r["seq"]): int(r["param_rev"]) for r in csv.DictReader(open(f"{d}/telemetry.csv"))}
# A cycle is in a "changes" window if a change took effect within 20 ms either side
# of it; "none" if none did within 100 ms (the edges of the windows are left out).
seqs = sorted(rev)
changed = [k for k in seqs if k - 1 in rev and rev[k] > rev[k - 1]]
import bisect
def nearest(k):
    i = bisect.bisect_left(changed, k)
    c = [abs(changed[j] - k) for j in (i - 1, i) if 0 <= j < len(changed)]
    return min(c) if c else 10**9
first = changed[0] if changed else 0
groups = {"changes": [], "none": []}
for k, v in rtt.items():
    if k < first:
        continue
    n = nearest(k)
    if n <= 20:
        groups["changes"].append(v)
    elif n >= 100:
        groups["none"].append(v)
def q(a, p):
    a = sorted(a)
    return a[min(len(a) - 1, int(p * len(a)))]
print(f"{len(changed)} changes applied")
for g, a in groups.items():
    print(f"{g:8}: n={len(a):6}  round trip p50 {q(a, .5)/1e3:8.2f} µs  p99 {q(a, .99)/1e3:8.2f} µs  "
          f"p99.9 {q(a, .999)/1e3:8.2f} µs  max {max(a)/1e3:8.2f} µs")
PY
