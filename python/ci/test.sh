#!/usr/bin/env bash
# Tests the Python package on a fresh machine: a new virtual environment,
# maturin, pytest, hypothesis, numpy and matplotlib from the package
# registry, `pip install ./python` (a release build of the binding), the
# pytest suite (which also drives the release `cnmp` binary), and the
# examples headless with short budgets. Exit code 5 of pytest (no test ran)
# fails the run. Run from anywhere; extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$(pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="$target/py-ci-venv"
python="${PYTHON:-python3}"

echo "python-test: fresh virtual environment in $venv"
rm -rf "$venv"
"$python" -m venv "$venv"
# shellcheck disable=SC1091
source "$venv/bin/activate"
python -m pip install -q --upgrade pip
python -m pip install -q "maturin>=1.7,<2" pytest hypothesis numpy matplotlib

echo "python-test: building the cnmp binary and the package (release)"
cargo build --release --quiet -p cnmp-cli
python -m pip install -q ./python
export CNMP_BIN="$target/release/cnmp"
export MPLBACKEND=Agg

set +e
python -m pytest -q python/tests "$@"
status=$?
set -e
if [ "$status" -eq 5 ]; then
    echo "python-test: pytest ran no test" >&2
    exit 1
fi
[ "$status" -eq 0 ] || exit "$status"

echo "python-test: examples"
out="$(mktemp -d)"
python python/examples/updown_blend.py "$out/updown_blend.png" 3
test -s "$out/updown_blend.png"
python python/examples/lasa_via_points.py data/lasa/Leaf_1 1 2
python python/examples/two_arms_plan.py 15
rm -rf "$out"
echo "python-test: ok"
