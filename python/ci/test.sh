#!/usr/bin/env bash
# Tests the Python package on a fresh machine: a new virtual environment with
# pytest, hypothesis, numpy, matplotlib, mypy (its stubtest checks the type
# stubs against the compiled module), pin (Pinocchio, the independent
# reference the arms' forward kinematics are checked against; about a minute
# to install) and ikpy (the reference their inverse kinematics is compared
# with) from the package registry, the
# extension module built by cargo into the workspace's target dir (the test
# profile and the feature set of `cargo test --workspace`, so that CI builds
# the crates once: only pyo3, numpy and the binding itself are compiled
# here), the package staged from python/py_src plus that module and put on
# the environment's path by a .pth file (what an editable install does), the
# pytest suite (which also drives the `cnmp` binary of the same build), and
# the examples headless with short budgets. `pip install ./python` builds the
# same sources with maturin in release (a second build of every crate, which
# CI does not pay for). Exit code 5 of pytest (no test ran) fails the run.
# Run from anywhere; extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$(pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="$target/py-ci-venv"
stage="$target/py-ci-stage"
python="${PYTHON:-python3}"

echo "python-test: fresh virtual environment in $venv"
rm -rf "$venv"
"$python" -m venv "$venv"
# shellcheck disable=SC1091
source "$venv/bin/activate"
python -m pip install -q --upgrade pip
python -m pip install -q pytest hypothesis numpy matplotlib pin ikpy mypy
# CNMP_TORCH=1 (CI): PyTorch too, for the model files' check against the
# thesis's PyTorch reference (python/tests/test_torch_interop.py, which then
# fails rather than skips without it). About 3 GB from PyPI (its CUDA
# libraries come with it; it runs on the CPU), some 3 minutes.
if [ "${CNMP_TORCH:-0}" = 1 ]; then
    echo "python-test: installing PyTorch (the reference interop test)"
    python -m pip install -q torch
    export CNMP_REQUIRE_TORCH=1
fi

echo "python-test: building the extension and the cnmp binary (cargo, test profile)"
# --tests keeps the features of `cargo test --workspace` (dev-dependencies
# unified), so nothing that build made is compiled again; --lib adds the
# binding's cdylib. CNMP_CARGO_FEATURES: the features of that test build
# (CI: --all-features).
cargo build --quiet --workspace ${CNMP_CARGO_FEATURES:-} --tests --lib --profile test
rm -rf "$stage"
mkdir -p "$stage"
cp -r python/py_src/cnmp "$stage/cnmp"
cp "$target/debug/libcnmp_py.so" "$stage/cnmp/_cnmp.abi3.so"
site="$(python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
echo "$stage" >"$site/cnmp-ci.pth"
python -c 'import cnmp, sys; print("python-test: cnmp from", cnmp.__file__, file=sys.stderr)'
export CNMP_BIN="$target/debug/cnmp"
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

echo "python-test: the type stubs against the compiled module (mypy stubtest)"
# Disjoint bases (PEP 800) are a marker of very new typing tools, not of
# the package's types.
python -m mypy.stubtest cnmp --mypy-config-file python/ci/stubtest.ini --ignore-disjoint-bases

echo "python-test: examples"
out="$(mktemp -d)"
python python/examples/updown_blend.py "$out/updown_blend.png" 3
test -s "$out/updown_blend.png"
python python/examples/lasa_via_points.py data/lasa/Leaf_1 1 2
python python/examples/two_arms_plan.py 15
rm -rf "$out"
echo "python-test: ok"
