"""The thesis's two-arm plan from Python: train on the built-in two-arms
world, then move the object from the left table to the right one with
both arms never in the centre at once.

    python python/examples/two_arms_plan.py [SECONDS]
"""

import sys

import numpy as np

import cnmp

seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
ds = cnmp.Dataset.builtin("two-arms")
model = cnmp.train(ds, time_budget=seconds, seed=0)
print(model)
result = cnmp.plan(
    model,
    start=[0.0, 0.0, 2.0],
    goal_dims={"object": 2},
    tol=0.1,
    depth=6,
    strategy="bfs",
    constraints=["left_arm=1 & right_arm=1"],
    prune=["junction:0.2"],
    world_jump=0.2,
)
print("plan:", " -> ".join(result["plan"]) if result["found"] else "(none)")
print(f"expanded {result['expanded']}, pruned {result['pruned']}: {result['prune_counts']}")
if result["found"]:
    end = result["trajectory"][-1]
    print("final state:", {n: round(float(v), 3) for n, v in zip(result["names"], end)})
