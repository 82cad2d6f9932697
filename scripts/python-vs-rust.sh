#!/usr/bin/env bash
# Round trip and compute of the Python controller (examples/python/pd_gravity.py)
# against hilo's built-in Rust controller on the same plant scenario, lockstep, with
# both wait modes, in one run. The plant's report is the authority for both (the round
# trip is what the plant measured; compute is the controller's own stamps c1 − c0).
#
#   scripts/python-vs-rust.sh [--duration S] [--hilo PATH] [--python PATH]
#
# Needs the `hilo` Python package (scripts/test.sh sets up .venv; default python is
# .venv/bin/python) and a hilo binary (default target/release/hilo).
set -euo pipefail
cd "$(dirname "$0")/.."
duration=5 hilo=target/release/hilo py=.venv/bin/python
while [ $# -gt 0 ]; do
    case $1 in
        --duration) duration=$2; shift 2 ;;
        --hilo) hilo=$2; shift 2 ;;
        --python) py=$2; shift 2 ;;
        *) echo "usage: $0 [--duration S] [--hilo PATH] [--python PATH]" >&2; exit 2 ;;
    esac
done
[ -x "$hilo" ] || { echo "$0: $hilo: no such binary (cargo build --release)" >&2; exit 2; }
"$py" -c 'import hilo' || { echo "$0: $py has no hilo package (scripts/test.sh)" >&2; exit 2; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
# The plant's view of the scenario (the `command` line is for the launcher); without a
# [controller] kind the built-in controller runs its default law, fl-pd.
grep -v '^command' scenarios/python-pd.toml > "$dir/scenario.toml"

one() { # controller wait
    local ctl=$1 wait=$2 s="pyvs-$$-$RANDOM"
    "$hilo" plant "$dir/scenario.toml" --lockstep --wait "$wait" --session "$s" \
        --duration "$duration" --report "$dir/plant.json" 2>"$dir/plant.err" &
    local plant=$!
    if [ "$ctl" = python ]; then
        "$py" examples/python/pd_gravity.py --session "$s" --lockstep --wait "$wait" 2>"$dir/ctl.err"
    else
        "$hilo" controller "$dir/scenario.toml" --session "$s" --lockstep --wait "$wait" 2>"$dir/ctl.err"
    fi
    wait "$plant" || { cat "$dir/plant.err" "$dir/ctl.err" >&2; return 1; }
    rm -f /dev/shm/hilo_"$s"_*
    "$py" - "$dir/plant.json" "$ctl" "$wait" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
f = lambda h, k: f"{h[k] / 1e3:8.2f}"
rt, c = r["round_trip_ns"], r["compute_ns"]
print(f"{sys.argv[2]:7} {sys.argv[3]:6} {r['cycles']:6} {r['answered_cycles']:6} {r['cycles'] / r['loop_s']:9.0f}"
      f" {f(rt, 'p50')} {f(rt, 'p99')} {f(c, 'p50')} {f(c, 'p99')}")
PY
}

echo "lockstep, $duration s at 1 kHz sim time, $(nproc) cores; µs"
echo "ctl     wait   cycles answrd  cycles/s   rt p50   rt p99  cmp p50  cmp p99"
for wait in event spin; do
    for ctl in rust python; do
        one "$ctl" "$wait"
    done
done
