#!/usr/bin/env bash
# Runs a command where the ROS bridges' tests find their peers, and nothing
# else: inside a private network namespace (loopback only, multicast routed
# on `lo`, which DDS discovery needs) with a ROS 1 master
# (`rosmaster --core`) on 127.0.0.1:11311 in it and the environment both
# bridges and Cyclone DDS read (ROS_MASTER_URI, ROS_IP, CYCLONEDDS_URI).
# Where the namespace cannot be made (not root, no CAP_NET_ADMIN) it says so
# and falls back to unicast discovery on 127.0.0.1 for both DDS peers
# (ROS_LOCALHOST_ONLY=1 for the bridge, a peer list of 127.0.0.1 for
# Cyclone). Known limit of that fallback (rustdds 0.14.3, Cyclone 11.0.1):
# with Cyclone on unicast only, the trajectory from RustDDS to Cyclone is not
# delivered (discovery, acknowledgments and Cyclone -> RustDDS joint states
# are), so the Cyclone play check fails there; the namespace is the tested
# path. Nothing inside reaches the network: fetch crates and packages first.
#
#   ros-env.sh CMD [ARGS...]     (CMD's exit code is this script's)
set -euo pipefail
cd "$(dirname "$0")/../.."
[ $# -gt 0 ] || { echo "usage: ros-env.sh CMD [ARGS...]" >&2; exit 2; }
bash robots/ci/install-ros-packages.sh

ns="cnmp-ros-$$"
inside=()
master=""
cleanup() {
    if [ -n "$master" ]; then
        kill "$master" 2>/dev/null || true
        wait "$master" 2>/dev/null || true
    fi
    [ ${#inside[@]} -eq 0 ] || ip netns del "$ns" 2>/dev/null || true
}
trap cleanup EXIT
if ip netns add "$ns" 2>/dev/null; then
    inside=(ip netns exec "$ns")
    ip -n "$ns" link set lo up
    ip -n "$ns" link set lo multicast on
    ip -n "$ns" route add 224.0.0.0/4 dev lo
    echo "ros-env: in network namespace $ns (loopback only, multicast on lo)" >&2
    export CYCLONEDDS_URI='<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo" multicast="true"/></Interfaces><AllowMulticast>true</AllowMulticast></General></Domain></CycloneDDS>'
    unset ROS_LOCALHOST_ONLY
else
    echo "ros-env: cannot create a network namespace; falling back to unicast discovery on 127.0.0.1" >&2
    export ROS_LOCALHOST_ONLY=1
    export CYCLONEDDS_URI='<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
fi
export ROS_IP=127.0.0.1
export ROS_HOSTNAME=127.0.0.1
export ROS_MASTER_URI=http://127.0.0.1:11311/
export CNMP_ROS_ENV=1

run() { "${inside[@]}" env "PATH=$PATH" "$@"; }

log="$(mktemp -t rosmaster.XXXXXX.log)"
# Not through `run`: a function in the background is a subshell, and
# killing it left rosmaster running after every call.
"${inside[@]}" env "PATH=$PATH" rosmaster --core -p 11311 >"$log" 2>&1 &
master=$!
up=0
for _ in $(seq 1 100); do
    if run python3 -c "import xmlrpc.client as x; x.ServerProxy('$ROS_MASTER_URI').getSystemState('/ros_env')" 2>/dev/null; then
        up=1
        break
    fi
    kill -0 "$master" 2>/dev/null || { cat "$log" >&2; echo "ros-env: rosmaster exited" >&2; exit 1; }
    sleep 0.1
done
[ "$up" = 1 ] || { cat "$log" >&2; echo "ros-env: rosmaster did not answer" >&2; exit 1; }

set +e
run "$@"
status=$?
set -e
exit "$status"
