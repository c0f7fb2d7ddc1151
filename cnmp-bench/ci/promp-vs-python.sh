#!/bin/sh
# The Rust ProMP baseline of `cnmp bench lasa` against the Python package it
# reproduces, fold by fold (issue 15: agree to 1e-3 mm on every fold).
#
#   cnmp-bench/ci/promp-vs-python.sh [DATA_DIR] [REFERENCE_PY]
#
# Defaults: ../shared/data/lasa and ../shared/reference/lasa_promp.py.
# PYTHON names an interpreter with numpy and movement_primitives (default
# python3); for example
#   python3 -m venv /tmp/promp-venv && /tmp/promp-venv/bin/pip install movement_primitives numpy
#   PYTHON=/tmp/promp-venv/bin/python cnmp-bench/ci/promp-vs-python.sh
# NICE (default `nice -n 19`) prefixes every command; CARGO_FLAGS (default
# `-j 1`) goes to cargo.
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
data=${1:-$root/../shared/data/lasa}
reference=${2:-$root/../shared/reference/lasa_promp.py}
python=${PYTHON:-python3}
nice=${NICE-nice -n 19}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
$nice "$python" "$root/cnmp-bench/ci/lasa_promp_folds.py" "$reference" "$data" > "$out/python.json"
(cd "$root" && $nice cargo run -q ${CARGO_FLAGS--j 1} -p cnmp-bench --example lasa_promp -- "$data") > "$out/rust.json"
$nice "$python" "$root/cnmp-bench/ci/compare_promp.py" "$out/python.json" "$out/rust.json"
