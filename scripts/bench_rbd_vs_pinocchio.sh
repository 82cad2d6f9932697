#!/usr/bin/env bash
# Same-run comparison of hilo-model and Pinocchio 4.1 C++ on the Panda (tip
# panda_hand_tcp, fingers locked): both sides timed by the same method (median over 51
# batches of 2000 calls at 64 random states), run alternately ROUNDS times each
# (default 2: hilo, Pinocchio, hilo, Pinocchio), one JSON line per run, then the
# load average. Pinocchio is built by scripts/bench_pinocchio.sh (needs the `pin`
# wheel: pip install pin cmeel-eigen cmeel-urdfdom-headers). The release build goes to
# $CARGO_TARGET_DIR (default target/). BASELINE=PATH adds a saved rbd_batches binary
# (e.g. one built from an earlier commit) to every round, run just before this tree's,
# so that a change is timed against its baseline in the same run.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/.."
rounds="${ROUNDS:-2}"
cargo build --release -q -p hilo-model --example rbd_batches --manifest-path "$root/Cargo.toml"
hilo="${CARGO_TARGET_DIR:-$root/target}/release/examples/rbd_batches"
baseline="${BASELINE:-}"
[ -z "$baseline" ] || [ -x "$baseline" ] || { echo "bench_rbd_vs_pinocchio.sh: BASELINE=$baseline is not an executable" >&2; exit 2; }
for _ in $(seq "$rounds"); do
  [ -z "$baseline" ] || "$baseline" "$root/models/panda.urdf" panda_hand_tcp | sed 's/"tool":"hilo-model"/"tool":"hilo-model-baseline"/'
  "$hilo" "$root/models/panda.urdf" panda_hand_tcp
  "$here/bench_pinocchio.sh"
done
echo "{\"loadavg\":\"$(cut -d' ' -f1-3 /proc/loadavg)\"}"
