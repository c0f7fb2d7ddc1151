#!/usr/bin/env bash
# Runs the ros2 test binary N times back to back with K busy loops beside
# it (K = cores: every core busy), RustDDS's log on, and counts the runs
# that failed and the endpoint announcements RustDDS dropped ("Failed to
# inform Discovery"). The logs of failed runs stay in OUT/RUN/. Run it
# inside robots/ci/ros-env.sh:
#
#   bash robots/ci/ros-env.sh robots/ci/ros2-stress.sh BIN N K OUT [TEST-ARGS...]
#
# BIN: target/debug/deps/ros2-HASH (cargo test -p robots --all-features
# --test ros2 --no-run prints it). Exit code 1 if any run failed or any
# announcement was dropped.
set -uo pipefail
[ $# -ge 4 ] || { echo "usage: ros2-stress.sh BIN N K OUT [TEST-ARGS...]" >&2; exit 2; }
bin=$1; n=$2; load=$3; out=$4; shift 4
pids=()
for _ in $(seq 1 "$load"); do ( while :; do :; done ) & pids+=($!); done
trap 'kill "${pids[@]}" 2>/dev/null' EXIT
fails=0; drops=0
for i in $(seq 1 "$n"); do
    d="$out/$i"; rm -rf "$d"; mkdir -p "$d"
    t0=$(date +%s%N)
    if CNMP_ROS2_LOG="$d" "$bin" "$@" >"$d/out" 2>&1; then r=ok; else r=FAIL; fails=$((fails + 1)); fi
    k=$(cat "$d"/*.log 2>/dev/null | grep -c "Failed to inform Discovery")
    drops=$((drops + k))
    [ "$r" = ok ] && [ "$k" = 0 ] && rm -rf "$d"
    echo "$i $r dropped=$k $(( ($(date +%s%N) - t0) / 1000000 )) ms"
done
echo "failed $fails of $n; announcements dropped: $drops"
[ "$fails" = 0 ] && [ "$drops" = 0 ]
