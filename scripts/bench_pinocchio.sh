#!/usr/bin/env bash
# Builds scripts/bench_pinocchio.cpp against the headers and libraries of the `pin`
# wheel (pip install pin cmeel-eigen cmeel-urdfdom-headers) and runs it on the Panda (tip panda_hand_tcp,
# fingers locked), printing JSON medians (ns per call). scripts/bench_rbd_vs_pinocchio.sh
# alternates it with hilo-model's same-method timer (docs/performance.md). No -march=native:
# the Rust side is built for the default x86-64 target too.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# The Python whose site-packages hold the wheel: $PYTHON, else the repository's
# .venv-pin (python3 -m venv .venv-pin && .venv-pin/bin/pip install pin cmeel-eigen
# cmeel-urdfdom-headers; not committed), else python3 on PATH.
python="${PYTHON:-}"
if [ -z "$python" ]; then
  if [ -x "$here/../.venv-pin/bin/python3" ]; then python="$here/../.venv-pin/bin/python3"; else python=python3; fi
fi
prefix="$("$python" -c 'import site; print(site.getsitepackages()[0])')/cmeel.prefix"
[ -d "$prefix/include/pinocchio" ] || { echo "bench_pinocchio.sh: no Pinocchio headers under $prefix (pip install pin cmeel-eigen cmeel-urdfdom-headers)" >&2; exit 2; }
[ -d "$prefix/include/eigen3" ] || { echo "bench_pinocchio.sh: no Eigen headers under $prefix (pip install cmeel-eigen)" >&2; exit 2; }
out="${TMPDIR:-/tmp}/hilo-bench-pinocchio"
if [ ! -x "$out" ] || [ "$here/bench_pinocchio.cpp" -nt "$out" ]; then
  g++ -O3 -DNDEBUG -std=c++17 -DPINOCCHIO_URDFDOM_TYPEDEF_SHARED_PTR \
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DBOOST_FUSION_DONT_USE_PREPROCESSED_FILES \
    -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 \
    -I"$prefix/include" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom_headers" -I"$prefix/include/urdfdom" \
    "$here/bench_pinocchio.cpp" -o "$out" \
    -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lboost_filesystem
fi
"$out" "$here/../models/panda.urdf" panda_hand_tcp panda_finger_joint1 panda_finger_joint2
