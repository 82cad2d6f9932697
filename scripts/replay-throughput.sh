#!/usr/bin/env bash
# Replay throughput next to the lockstep loop's (docs/monitor.md): one 10 s lockstep
# fl-pd recording (10 000 cycles), then N interleaved rounds (default 5) of
#   hilo replay                      cycles_per_s of its report (cycle 0's answer to the last)
#   hilo run --lockstep --no-monitor cycles / loop_s, with --wait event (what replay uses) and hybrid
# Release build: cargo build --release -p hilo first. Prints one line per round and the load.
set -euo pipefail
cd "$(dirname "$0")/.."
hilo=target/release/hilo
rounds=${1:-5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$hilo run scenarios/fl-pd.toml --lockstep --headless --session tput-rec --record "$tmp/run.mcap" >/dev/null 2>&1
for i in $(seq "$rounds"); do
    $hilo replay "$tmp/run.mcap" --report "$tmp/replay.json" >/dev/null 2>&1
    $hilo run scenarios/fl-pd.toml --lockstep --headless --no-monitor --wait event \
        --session "tput-ev$i" --summary "$tmp/event.json" >/dev/null 2>&1
    $hilo run scenarios/fl-pd.toml --lockstep --headless --no-monitor \
        --session "tput-hy$i" --summary "$tmp/hybrid.json" >/dev/null 2>&1
    python3 - "$tmp" <<'PY'
import json, sys
d = sys.argv[1]
r = json.load(open(f"{d}/replay.json"))
e = json.load(open(f"{d}/event.json"))
h = json.load(open(f"{d}/hybrid.json"))
print(f"replay {r['cycles_per_s']:.0f}  loop --wait event {e['cycles'] / e['loop_s']:.0f}"
      f"  loop --wait hybrid {h['cycles'] / h['loop_s']:.0f}  cycles/s")
PY
done
uptime
