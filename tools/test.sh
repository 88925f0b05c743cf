#!/usr/bin/env bash
# babble's test command (README, .ci/run): the Rust tests, then the Python package built as a
# wheel by maturin into a virtual environment (created if missing; packages from PyPI, pinned in
# crates/babble-py/requirements-test.txt) and its pytest suite.
#
#   tools/test.sh            # BABBLE_VENV=DIR picks the virtual environment (default .venv)
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --release --workspace

venv=${BABBLE_VENV:-.venv}
started=$(date +%s)
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet -r crates/babble-py/requirements-test.txt
rm -rf target/wheels
"$venv/bin/maturin" build --release --quiet -m crates/babble-py/Cargo.toml -o target/wheels
"$venv/bin/python" -m pip install --quiet --force-reinstall --no-deps target/wheels/babble-*.whl
BABBLE_CLI="$PWD/target/release/babble" "$venv/bin/python" -m pytest -q crates/babble-py/tests
echo "python part: $(( $(date +%s) - started )) s"
