#!/usr/bin/env bash
# Tests of the Python package (crates/dribble-py): a virtual environment filled from PyPI
# with pinned versions (crates/dribble-py/tests/requirements.txt), the package installed
# from this checkout with `pip install ./crates/dribble-py`, the `dribble` CLI and the
# Rust tile reference built with cargo, then pytest.
#
#   scripts/test-python.sh            # virtual environment .venv-ci in the checkout
#   DRIBBLE_VENV=/some/where scripts/test-python.sh
#   PYTHON=python3.11 scripts/test-python.sh
#
# Needs Rust (cargo) and CPython >= 3.9 with pip (the pins are for 3.11); the network only
# for crates.io and PyPI. Extra arguments go to pytest.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${DRIBBLE_VENV:-$root/.venv-ci}"
python="${PYTHON:-python3}"
cd "$root"

if [ ! -x "$venv/bin/python" ]; then
    echo "test-python: creating the virtual environment $venv"
    "$python" -m venv "$venv"
fi
printf '*\n' > "$venv/.gitignore"   # never committed
export PATH="$venv/bin:$PATH"        # maturin's build hook runs the maturin program
pip=("$venv/bin/python" -m pip --disable-pip-version-check)
"${pip[@]}" install --quiet -r crates/dribble-py/tests/requirements.txt

echo "test-python: building the dribble CLI and the tile reference"
cargo build --release --locked -p dribble-cli
cargo build --release --locked -p dribble-py --example tile_reference
target="${CARGO_TARGET_DIR:-$(cargo metadata --format-version 1 --no-deps \
    | "$venv/bin/python" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')}"
export DRIBBLE_CLI="$target/release/dribble"
export DRIBBLE_TILE_REFERENCE="$target/release/examples/tile_reference"

echo "test-python: pip install ./crates/dribble-py"
# --no-build-isolation: build with the pinned maturin of the environment.
"${pip[@]}" install --quiet --no-build-isolation --force-reinstall --no-deps ./crates/dribble-py

cd crates/dribble-py
"$venv/bin/python" -m pytest -q tests "$@"
