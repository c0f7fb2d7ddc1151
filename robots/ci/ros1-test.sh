#!/usr/bin/env bash
# Tests the robots crate's ROS 1 bridge (cargo feature `ros1`) against a real
# ROS master from Debian's packages: `cargo test --workspace --all-features
# --test ros1` inside robots/ci/ros-env.sh (which installs the packages and
# runs a master on 127.0.0.1). CI runs the whole workspace's tests in that
# environment at once (.ci/run); this script is the ROS 1 part alone.
# Extra arguments go to cargo test. Run from anywhere, as root (CI) or with
# the packages already installed.
set -euo pipefail
cd "$(dirname "$0")/../.."
bash robots/ci/install-ros-packages.sh
cargo fetch --quiet
exec bash robots/ci/ros-env.sh cargo test --offline --workspace --all-features --test ros1 "$@"
