#!/usr/bin/env bash
# Tests the robots crate's ROS 2 bridge (cargo feature `ros2`) and
# `cnmp robot play|record --backend ros2`:
#   - lints the feature-gated code and runs `cargo test -p robots --features
#     ros2` (the action tests run a fake FollowJointTrajectory controller
#     over the same ros2-client stack in a child process: not independent);
#   - runs robots/ci/ros2_cyclone_test.py, which checks the bridge's bytes
#     against Eclipse Cyclone DDS (Python `cyclonedds`, installed into a venv
#     under the target dir), an independent DDS implementation, and the CLI's
#     --action path (feedback, rejected, aborted, Ctrl-C) against the fake
#     controller of the robots tests.
# All DDS traffic stays on this machine: everything runs inside a network
# namespace made here (loopback only, multicast routed on `lo`). Where the
# namespace cannot be made (not root, no CAP_NET_ADMIN) the script says so
# and falls back to unicast discovery on 127.0.0.1 for both peers
# (ROS_LOCALHOST_ONLY=1 for the bridge, a peer list of 127.0.0.1 for Cyclone).
# Known limit of that fallback (rustdds 0.14.3, Cyclone 11.0.1): with Cyclone
# on unicast only, the trajectory from RustDDS to Cyclone is not delivered
# (discovery, acknowledgments and Cyclone -> RustDDS joint states are), so
# the Cyclone play check fails there; the namespace path is the tested one.
# Pass --measure to also time play and the lossless recording rate (for
# docs/RESULTS.md). Run from anywhere.
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$(pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="$target/ros2-venv"
measure=()
[ "${1:-}" = "--measure" ] && measure=(--measure)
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

ns="cnmp-ros2-$$"
inside=()
if ip netns add "$ns" 2>/dev/null; then
    trap 'ip netns del "$ns" 2>/dev/null || true' EXIT
    ip -n "$ns" link set lo up
    ip -n "$ns" link set lo multicast on
    ip -n "$ns" route add 224.0.0.0/4 dev lo
    inside=(ip netns exec "$ns")
    echo "== ros2-test: in network namespace $ns (loopback only, multicast on lo)"
    export CYCLONEDDS_URI='<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo" multicast="true"/></Interfaces><AllowMulticast>true</AllowMulticast></General></Domain></CycloneDDS>'
    unset ROS_LOCALHOST_ONLY
else
    echo "== ros2-test: cannot create a network namespace; falling back to unicast discovery on 127.0.0.1"
    export ROS_LOCALHOST_ONLY=1
    export CYCLONEDDS_URI='<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
fi

run() { "${inside[@]}" env "PATH=$PATH" "$@"; }

echo "== cargo clippy -p robots --features ros2"
run cargo clippy --offline -p robots --features ros2 --all-targets -- -D warnings
echo "== cargo test -p robots --features ros2"
if ! run cargo test --offline -p robots --features ros2; then
    # Seen in 2 of 7 runs on one machine: a fresh fake controller's action
    # endpoints never matched (a different test each time, "no action
    # server ... within 30 s"); a real failure fails again here.
    echo "== ros2-test: a test failed; the ROS 2 tests once more" >&2
    run cargo test --offline -p robots --features ros2 --test ros2
fi
echo "== cnmp --features ros2 against Cyclone DDS"
# The test profile builds into target/debug too and reuses what cargo test built.
run cargo build --offline --profile test -p cnmp-cli --features ros2
# The robots test binary doubles as the fake FollowJointTrajectory controller
# for the CLI's action path (same ros2-client stack: not independent).
fake=$(cargo test --offline -p robots --features ros2 --test ros2 --no-run --message-format=json 2>/dev/null \
    | python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "ros2" and m.get("executable"):
        print(m["executable"])' | tail -n 1)
cyclone() {
    run "$venv/bin/python" robots/ci/ros2_cyclone_test.py --cnmp "$target/debug/cnmp" --domain "$1" \
        --fake-controller "$fake" "${measure[@]}"
}
if ! cyclone 42; then
    # Seen once: the graph reader took no ros_discovery_info sample in time
    # (an empty node list while the recording itself was complete).
    echo "== ros2-test: a Cyclone DDS check failed; all of them once more, on another domain" >&2
    cyclone 43
fi
echo "== ros2-test: passed in $(( $(date +%s) - start )) s"
