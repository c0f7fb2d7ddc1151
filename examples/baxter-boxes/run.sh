#!/usr/bin/env bash
# The thesis's Cartesian Baxter experiment (section 6.2.2), end to end:
# train one CNMP on three pick-and-place skills demonstrated separately
# (data/baxter-boxes: position and unit quaternion of Baxter's left
# gripper), let the planner find the sequence that takes the box from the
# table to its new place, turn the planned poses into joints by IK, check
# them and play them on the simulated arm.
#
#   examples/baxter-boxes/run.sh [OUT_DIR]      (default: a temporary folder)
#
# Needs `cargo`; uses the release build of `cnmp`. STEPS (default 20000)
# sets the training length.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="${1:-$(mktemp -d)}"
mkdir -p "$out"
steps="${STEPS:-20000}"
cargo build --release -q -p cnmp-cli --manifest-path "$root/Cargo.toml"
cnmp="$root/target/release/cnmp"

# The box on the table (start) and at its new place (goal): x, y, z (m),
# then the gripper's quaternion x, y, z, w (pointing down, turned about the
# vertical), as the skills' demonstrations start and end.
start="0.60,0.70,-0.15,0.3153224,0.9489846,0,0"
goal="0.72,0.02,-0.15,0.1699671,0.9854497,0,0"

"$cnmp" train --data "$root/data/baxter-boxes" --steps "$steps" --seed 0 \
    --out "$out/boxes.cnmp" -q
"$cnmp" plan --model "$out/boxes.cnmp" --start "$start" --goal "$goal" \
    --depth 3 --out "$out/plan.csv"
"$cnmp" robot ik --robot baxter-left --traj "$out/plan.csv" \
    --seconds-per-phase 8 --out "$out/joints.csv"
"$cnmp" robot check --robot baxter-left --traj "$out/joints.csv"
"$cnmp" robot play --robot baxter-left --traj "$out/joints.csv" \
    --out "$out/played.csv"
echo "plan, joints and the simulated run are in $out"
