#!/usr/bin/env bash
# Same-run comparison of hilo-model and Pinocchio 4.1 C++ on the Panda (tip
# panda_hand_tcp, fingers locked): both sides timed by the same method (median over 51
# batches of 2000 calls at 64 random states), run alternately ROUNDS times each
# (default 2: hilo, Pinocchio, hilo, Pinocchio), one JSON line per run, then the
# load average. Pinocchio is built by scripts/bench_pinocchio.sh (needs the `pin`
# wheel: pip install pin cmeel-eigen cmeel-urdfdom-headers).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/.."
rounds="${ROUNDS:-2}"
cargo build --release -q -p hilo-model --example rbd_batches --manifest-path "$root/Cargo.toml"
hilo="$root/target/release/examples/rbd_batches"
for _ in $(seq "$rounds"); do
  "$hilo" "$root/models/panda.urdf" panda_hand_tcp
  "$here/bench_pinocchio.sh"
done
echo "{\"loadavg\":\"$(cut -d' ' -f1-3 /proc/loadavg)\"}"
