#!/usr/bin/env bash
# Tests the robots crate's ROS 1 bridge (cargo feature `ros`) against a real
# ROS master from Debian's packages. Installs what it needs, starts
# `rosmaster --core -p 11311` on 127.0.0.1, lints and runs
# `cargo test -p robots --features ros`, and stops the master.
# Extra arguments go to cargo test. Run from anywhere, as root (CI) or with
# the packages already installed.
set -euo pipefail
cd "$(dirname "$0")/../.."

pkgs=(python3-rosmaster ros-std-msgs ros-sensor-msgs ros-trajectory-msgs)
missing=()
for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "ros-test: installing ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

export ROS_IP=127.0.0.1
export ROS_HOSTNAME=127.0.0.1
export ROS_MASTER_URI=http://127.0.0.1:11311/
log="$(mktemp -t rosmaster.XXXXXX.log)"
rosmaster --core -p 11311 >"$log" 2>&1 &
master=$!
stop_master() {
    kill "$master" 2>/dev/null || true
    wait "$master" 2>/dev/null || true
}
trap stop_master EXIT

up=0
for _ in $(seq 1 100); do
    if python3 -c "import xmlrpc.client as x; x.ServerProxy('$ROS_MASTER_URI').getSystemState('/ros_test')" 2>/dev/null; then
        up=1
        break
    fi
    kill -0 "$master" 2>/dev/null || { cat "$log" >&2; echo "ros-test: rosmaster exited" >&2; exit 1; }
    sleep 0.1
done
[ "$up" = 1 ] || { cat "$log" >&2; echo "ros-test: rosmaster did not answer" >&2; exit 1; }

# Lint the feature-gated code too (the workspace clippy builds without it).
cargo clippy -p robots --all-targets --features ros -- -D warnings
cargo test -p robots --features ros "$@"
