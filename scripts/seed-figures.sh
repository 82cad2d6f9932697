#!/usr/bin/env bash
# Re-create the seed's Figures 2.1-2.11 (seed 001, chapter 2) in docs/figures/ from
# fresh lockstep runs of the seed scenarios, each recorded by the monitor (MCAP).
#
#   scripts/seed-figures.sh            # builds target/release/hilo if needed
#   HILO=path/to/hilo scripts/seed-figures.sh
#   KEEP=dir scripts/seed-figures.sh   # keep the recordings in dir
#
# A scenario file that does not exist is skipped (and its figures with it).
set -euo pipefail
cd "$(dirname "$0")/.."

HILO=${HILO:-target/release/hilo}
if [ ! -x "$HILO" ]; then
    cargo build --release --bin hilo
fi
if [ -n "${KEEP:-}" ]; then
    RUNS=$KEEP
    mkdir -p "$RUNS"
else
    RUNS=$(mktemp -d)
    trap 'rm -rf "$RUNS"' EXIT
fi

N=0
record() { # scenario output-name [extra hilo run options...]
    local name=$1 out=$2
    shift 2
    local scen=scenarios/$name.toml
    if [ ! -f "$scen" ]; then
        echo "seed-figures: no $scen: skipped"
        return 0
    fi
    echo "seed-figures: running $scen -> $out.mcap $*"
    # A scenario's [expect] miss (exit 3) still leaves a recording worth plotting.
    N=$((N + 1))
    "$HILO" run "$scen" --lockstep --headless --session "fig$$-$N" \
        --record "$RUNS/$out.mcap" "$@" > "$RUNS/$out.txt" 2>&1 \
        || echo "seed-figures: $name exited with $? (see $RUNS/$out.txt)"
}

for s in adaptive-task-type1 adaptive-task-type2 manipulability adaptive-joint impedance fl-pd; do
    record "$s" "$s"
done
# Figure 2.5 compares the manipulability run with the same run without the sub-task.
record manipulability manipulability-nosubtask --no-subtask

mkdir -p docs/figures
"$HILO" monitor seed-figures --runs "$RUNS" --out docs/figures
# The redundancy experiment animated (`monitor plot` draws the arm): with and without
# the sub-task.
for run in manipulability:with-subtask manipulability-nosubtask:without-subtask; do
    rec=$RUNS/${run%%:*}.mcap
    if [ -f "$rec" ]; then
        "$HILO" monitor plot "$rec" --out "$RUNS/plot-${run%%:*}" > /dev/null
        cp "$RUNS/plot-${run%%:*}/arm.gif" "docs/figures/arm-manipulability-${run##*:}.gif"
        echo "seed-figures: wrote docs/figures/arm-manipulability-${run##*:}.gif"
    fi
done
# A clean run leaves nothing in /dev/shm; a failed or killed one may leave its
# session's files (and its `-nosub` comparison session's): remove this script's.
rm -f /dev/shm/hilo_fig$$-*
