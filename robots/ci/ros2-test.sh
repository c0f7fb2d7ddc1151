#!/usr/bin/env bash
# Tests the robots crate's ROS 2 bridge (cargo feature `ros2`) and
# `cnmp robot play|record --backend ros2`:
#   - runs `cargo test --workspace --all-features --test ros2` (the action
#     tests run a fake FollowJointTrajectory controller over the same
#     ros2-client stack in a child process: not independent); CI runs every
#     test in that environment at once and passes --cyclone-only;
#   - runs robots/ci/ros2_cyclone_test.py, which checks the bridge's bytes
#     against Eclipse Cyclone DDS (Python `cyclonedds`, installed into a venv
#     under the target dir), an independent DDS implementation, and the CLI's
#     --action path (feedback, rejected, aborted, Ctrl-C) against the fake
#     controller of the robots tests;
#   - runs robots/ci/ros2_run_test.py: `cnmp robot run --backend ros2`
#     (closed-loop execution) against a fake UR10 in Cyclone DDS that tracks
#     the setpoints, is pushed, and sends a NaN, freezes or jumps.
# All DDS traffic stays on this machine: everything runs inside the private
# network namespace of robots/ci/ros-env.sh (loopback only, multicast routed
# on `lo`; its header says what happens where none can be made).
# Pass --measure to also time play and the lossless recording rate (for
# docs/RESULTS.md). Run from anywhere.
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$(pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="$target/ros2-venv"
measure=()
cargo_tests=1
for a in "$@"; do
    case "$a" in
    --measure) measure=(--measure) ;;
    # CI ran `cargo test --workspace --all-features` in ros-env.sh already.
    --cyclone-only) cargo_tests=0 ;;
    *) echo "usage: ros2-test.sh [--measure] [--cyclone-only]" >&2; exit 2 ;;
    esac
done
start=$(date +%s)

# What needs the network first: crates and the Python package.
cargo fetch --quiet
if ! "$venv/bin/python" -c "import cyclonedds" 2>/dev/null; then
    if ! python3 -m venv "$venv" 2>/dev/null; then
        echo "ros2-test: installing python3-venv" >&2
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq --no-install-recommends python3-venv >/dev/null
        python3 -m venv "$venv"
    fi
    "$venv/bin/pip" install -q "cyclonedds==11.0.1"
fi

# Everything below runs in robots/ci/ros-env.sh's private network namespace.
if [ -z "${CNMP_ROS_ENV:-}" ]; then
    exec bash robots/ci/ros-env.sh bash robots/ci/ros2-test.sh "$@"
fi

# Every cargo command of CI builds the workspace with `--all-features` (one
# feature set, so the stages share one build; `.ci/run` lints it).
if [ "$cargo_tests" = 1 ]; then
echo "== cargo test --test ros2 (the robots crate's ROS 2 tests)"
cargo test --offline --workspace --all-features --test ros2
fi
echo "== cnmp --features ros1,ros2 against Cyclone DDS"
# The test profile builds into target/debug and reuses what cargo test built.
cargo build --offline --workspace --all-features --profile test --test ros2 --bin cnmp
# The robots test binary doubles as the fake FollowJointTrajectory controller
# for the CLI's action path (same ros2-client stack: not independent).
fake=$(cargo test --offline --workspace --all-features --test ros2 --no-run --message-format=json 2>/dev/null \
    | python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "ros2" and m.get("executable"):
        print(m["executable"])' | tail -n 1)
cyclone() {
    "$venv/bin/python" robots/ci/ros2_cyclone_test.py --cnmp "$target/debug/cnmp" --domain "$1" \
        --fake-controller "$fake" "${measure[@]}"
}
cyclone 42
echo "== cnmp robot run --backend ros2 against a Cyclone DDS fake arm"
"$venv/bin/python" robots/ci/ros2_run_test.py --cnmp "$target/debug/cnmp" --domain 44
echo "== ros2-test: passed in $(( $(date +%s) - start )) s"
