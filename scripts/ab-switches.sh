#!/usr/bin/env bash
# A/B of one part of the 4-joint cycle switched off, against another hilo binary:
# builds this tree with scripts/ab-switches.patch applied (run-time switches for
# measuring only, never part of hilo), then runs scripts/ab-round-trip.sh with
# HILO_AB_SWITCH=SWITCH set for every process of the loop.
#
#   scripts/ab-switches.sh BEFORE_BIN SWITCH [RUNS] [DURATION_S]
#
# SWITCH: none | no-telemetry | telemetry-no-send | telemetry-no-fill | no-param-poll |
# tap-drop (see the patch). AB_EXTRA passes run flags to both sides (e.g. --no-monitor).
# The patched tree is built in $AB_SWITCH_DIR (default: a worktree under /tmp), with
# CARGO_TARGET_DIR if set.
set -euo pipefail
before=${1:?before binary}
switch=${2:?switch}
runs=${3:-21}
dur=${4:-100}
root=$(cd "$(dirname "$0")/.." && pwd)
dir=${AB_SWITCH_DIR:-/tmp/hilo-ab-switches}
if [ ! -d "$dir" ]; then
  git -C "$root" worktree add --detach "$dir" HEAD >/dev/null
  git -C "$dir" apply "$root/scripts/ab-switches.patch"
fi
(cd "$dir" && cargo build --release --bin hilo >&2)
bin=${CARGO_TARGET_DIR:-$dir/target}/release/hilo
wrap=$(mktemp)
trap 'rm -f "$wrap"' EXIT
printf '#!/bin/sh\nHILO_AB_SWITCH=%s exec %s "$@"\n' "$switch" "$bin" >"$wrap"
chmod +x "$wrap"
"$root/scripts/ab-round-trip.sh" "$before" "$wrap" "$runs" "$dur"
