#!/usr/bin/env bash
# The test command (README, .ci/run): sets up what the tests need on a fresh machine,
# then runs the workspace's tests. Arguments are passed to `cargo test`.
#
#   .venv/          python3 -m venv, with ./python (the `hilo` package), iceoryx2 0.10.0
#                   and numpy installed; re-installed when python/ changed since
#   HILO_PYTHON     that venv's python, for tests/python_controller.rs
#   own-controller  the Rust SDK example that scenarios/own-controller-pd.toml runs from
#                   target/debug: `cargo test --workspace` builds it (the example has
#                   integration tests of its own), before any test runs
#   PATH            .venv/bin first, so a scenario's `command` that runs a Python
#                   controller (`#!/usr/bin/env python3`) finds the package
#   tests/foxglove/node_modules
#                   the official Foxglove client for tests/foxglove_live.rs:
#                   `npm ci` when missing or when package-lock.json changed (only
#                   where node and npm exist; without node that test is skipped)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
venv=$root/.venv

if [ ! -x "$venv/bin/python" ]; then
    echo "scripts/test.sh: creating $venv (python3 -m venv)" >&2
    python3 -m venv "$venv"
fi
# The installed package is stale when any file of python/ changed.
stamp=$(cd python && find . -path ./build -prune -o -name '*.egg-info' -prune -o -type f \( -name '*.py' -o -name '*.toml' \) -print \
    | LC_ALL=C sort | xargs sha256sum | sha256sum | cut -d' ' -f1)
if [ "$(cat "$venv/.hilo-python-stamp" 2>/dev/null)" != "$stamp" ] \
    || ! "$venv/bin/python" -c 'import hilo, iceoryx2, numpy' 2>/dev/null; then
    echo "scripts/test.sh: installing ./python, iceoryx2==0.10.0 and numpy into $venv" >&2
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "iceoryx2==0.10.0" numpy
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps ./python
    rm -rf python/build python/*.egg-info
    echo "$stamp" > "$venv/.hilo-python-stamp"
fi

fox=tests/foxglove
if command -v node >/dev/null && command -v npm >/dev/null; then
    lock=$(sha256sum "$fox/package-lock.json" | cut -d' ' -f1)
    if [ "$(cat "$fox/node_modules/.hilo-lock-stamp" 2>/dev/null)" != "$lock" ]; then
        echo "scripts/test.sh: npm ci --prefix $fox" >&2
        npm ci --prefix "$fox" --no-audit --no-fund --loglevel=error >/dev/null
        echo "$lock" > "$fox/node_modules/.hilo-lock-stamp"
    fi
fi

export HILO_PYTHON=$venv/bin/python
export PATH=$venv/bin:$PATH
exec cargo test --workspace "$@"
