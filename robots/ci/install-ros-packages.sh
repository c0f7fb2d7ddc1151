#!/usr/bin/env bash
# Installs, when missing, the Debian packages the ROS 1 bridge needs: the
# message files rosrust reads at build time (so any build with the `ros`
# feature, `--all-features` included, needs them first) and rosmaster for
# its tests. Needs root (CI) unless they are installed already.
set -euo pipefail
pkgs=(python3-rosmaster ros-std-msgs ros-sensor-msgs ros-trajectory-msgs)
missing=()
for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "install-ros-packages: installing ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
