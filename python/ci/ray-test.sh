#!/usr/bin/env bash
# Tests cnmp.bench and cnmp.tune on a real Ray cluster: after
# python/ci/test.sh, in the virtual environment and with the package it
# staged (the extension and the `cnmp` binary of CI's one cargo build: no
# crate is built again here), with Ray from the package registry (the
# `ray` extra of python/pyproject.toml, pinned to the version the results
# were measured with). The tests start a head node and a second node on
# 127.0.0.1 (`ray start`, one CPU each) and stop both at the end, also on
# failure; on exit this script stops any Ray process still left (cleanup
# of the machine, not a second try: nothing is run again).
# CNMP_REQUIRE_RAY makes a missing Ray a failure, not a skip. Exit code 5
# of pytest (no test ran) fails the run. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$(pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="$target/py-ci-venv"
stage="$target/py-ci-stage"
if [ ! -x "$venv/bin/python" ] || [ ! -e "$stage/cnmp/_cnmp.abi3.so" ] || [ ! -x "$target/debug/cnmp" ]; then
    echo "ray-test: run python/ci/test.sh first (it builds the environment and stages the package)" >&2
    exit 1
fi
# shellcheck disable=SC1091
source "$venv/bin/activate"
echo "ray-test: installing Ray"
python -m pip install -q "ray[default,tune]==2.60.0"
export CNMP_BIN="$target/debug/cnmp"
export CNMP_REQUIRE_RAY=1
export RAY_USAGE_STATS_ENABLED=0
trap 'ray stop --force >/dev/null 2>&1 || true' EXIT
set +e
python -m pytest -q python/tests/test_ray_cluster.py "$@"
status=$?
set -e
if [ "$status" -eq 5 ]; then
    echo "ray-test: pytest ran no test" >&2
    exit 1
fi
[ "$status" -eq 0 ] || exit "$status"
echo "ray-test: ok"
