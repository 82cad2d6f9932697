#!/usr/bin/env bash
# Issue 5's benchmark: the loop's round-trip p99 with 0, 1, 4 and 16 monitors attached
# (the goal: < 10 % change, because the loop never waits for a monitor), plus the
# same-run baseline of 16 monitors subscribed to the loop's own services
# (`monitor --feed direct`, what the plant's monitor tap saves).
#
# It runs `hilo bench` (fl-pd; lockstep, 1 kHz, 10 kHz; spin and event; pinned+FIFO and
# not) REPEATS times, because one p99 of a few thousand cycles on a shared 2-core VM
# moves by ±50 % from run to run, and writes the medians over the repeats (and every
# run's figure) to docs/bench/monitors.md and docs/bench/monitors.json. Each repeat's
# own report stays in target/bench/monitors-<i>/.
#
#   scripts/bench-monitors.sh [REPEATS]      (default 3; about 4 minutes each)
set -euo pipefail
cd "$(dirname "$0")/.."
R=${1:-3}
HILO=target/release/hilo
cargo build --release --bin hilo
jsons=()
for i in $(seq 1 "$R"); do
    out=target/bench/monitors-$i
    echo "== repeat $i of $R: $out"
    "$HILO" bench --scenarios scenarios/fl-pd.toml --modes lockstep,1k,10k --soak 0 \
        --out "$out" > "$out.log" 2>&1 || { tail -5 "$out.log"; exit 1; }
    jsons+=("$out/bench.json")
done
python3 - docs/bench/monitors.md docs/bench/monitors.json "${jsons[@]}" <<'PY'
import json, statistics, sys, datetime, subprocess
md_path, json_path, *runs = sys.argv[1:]
docs = [json.load(open(p)) for p in runs]
med = statistics.median

def group(c):  # the cell id without its monitor count
    return c["id"].replace(f"-mon{c['monitors']}{'direct' if c.get('monitor_feed') == 'direct' else ''}-", "-")

def variant(c):
    return f"{c['monitors']}{'d' if c.get('monitor_feed') == 'direct' else ''}"

table = {}  # group -> variant -> list of cells (one per run)
for d in docs:
    for c in d["cells"]:
        if c.get("failure"):
            continue
        table.setdefault(group(c), {}).setdefault(variant(c), []).append(c)

variants = ["0", "1", "4", "16", "16d"]
rows = []
for g, vs in table.items():
    if "0" not in vs:
        continue
    p99 = {v: [c["round_trip_ns"]["p99"] for c in vs[v]] for v in variants if v in vs}
    m = {v: med(x) for v, x in p99.items()}
    base = m["0"]
    row = {"cell": g, "runs": len(p99["0"]),
           "p99_median_ns": m, "p99_runs_ns": p99,
           "change_vs_0": {v: (m[v] / base - 1.0) if base else None for v in m if v != "0"},
           "tap_dropped_16": [c.get("monitor_feed_dropped", 0) for c in vs.get("16", [])],
           "messages_16": [2 * c["cycles"] for c in vs.get("16", [])],
           "monitor_lost_16": [c["monitor_lost_samples"] for c in vs.get("16", [])],
           "monitor_lost_16_direct": [c["monitor_lost_samples"] for c in vs.get("16d", [])]}
    rows.append(row)

us = lambda ns: f"{ns / 1000:.2f}"
pct = lambda x: "—" if x is None else f"{x * 100:+.0f} %"
git = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
lines = [
    "# Monitors and the loop: round-trip p99 with 0, 1, 4, 16 monitors",
    "",
    f"`scripts/bench-monitors.sh {len(runs)}` — {datetime.datetime.utcnow():%Y-%m-%d %H:%M} UTC, git {git}, "
    f"{len(runs)} repeats of `hilo bench --scenarios scenarios/fl-pd.toml --modes lockstep,1k,10k --soak 0`; "
    "load average before each: " + "; ".join(d["meta"].get("load_before", "?") for d in docs)
    + "; steal per repeat: " + ", ".join(f"{d['meta'].get('steal_total_ns', 0) / 1e9:.2f} s" for d in docs) + ".",
    "",
    "Plant-measured round trip, p99 in µs: the **median over the repeats** (each repeat's figure in "
    "monitors.json). Monitors read the plant's tap (the default); `16 direct` = 16 monitors on the loop's "
    "own `state`/`torque`/`telemetry` services, the same-run baseline. `tap dropped` = messages of the "
    "16-monitor cell the tap could not take because its thread got no CPU (then the monitors saw, and "
    "cost, that much less). `rt` = plant and controller pinned, SCHED_FIFO, mlockall.",
    "",
    "| cell | 0 | 1 | 4 | 16 | change 16 | 16 direct | change 16 direct | tap dropped (16) |",
    "|---|---|---|---|---|---|---|---|---|",
]
for r in rows:
    m, ch = r["p99_median_ns"], r["change_vs_0"]
    drop = r["tap_dropped_16"]
    lines.append(
        f"| {r['cell']} | " + " | ".join(us(m[v]) if v in m else "—" for v in ["0", "1", "4", "16"])
        + f" | {pct(ch.get('16'))} | {us(m['16d']) if '16d' in m else '—'} | {pct(ch.get('16d'))} | "
        + (f"{med(drop):.0f} of {med(r['messages_16']):.0f}" if drop and med(drop) > 0 else "0") + " |")
lines.append("")
open(md_path, "w").write("\n".join(lines))
json.dump({"runs": runs, "rows": rows}, open(json_path, "w"), indent=1)
print("\n".join(lines))
PY
