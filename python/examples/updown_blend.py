"""The thesis's updown blend from Python: train on the built-in set, blend
from an ascending demo at t=0 to a descending one at t=1 with every
schedule, and draw the blends with matplotlib.

    MPLBACKEND=Agg python python/examples/updown_blend.py [OUT.png] [SECONDS]
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cnmp  # noqa: E402

out = sys.argv[1] if len(sys.argv) > 1 else "updown_blend.png"
seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0

ds = cnmp.Dataset.builtin("updown")
model = cnmp.train(ds, time_budget=seconds, seed=0)
conditions = [dict(t=0.0, tp="up", y=[-0.05]), dict(t=1.0, tp="down", y=[0.05])]

fig, ax = plt.subplots(figsize=(8, 4.5))
for d in ds.demos():
    if not d["validation"]:
        ax.plot(d["phase"], d["values"][:, 0], color="0.8", lw=1)
for schedule in ["linear", "sigmoid:10", "step:0.5", "log", "minjerk"]:
    r = cnmp.blend(model, conditions, schedule=schedule)
    ax.plot(r["t"], r["mean"][:, 0], label=f"{schedule} (max step {r['max_step'][0]:.4f})")
    assert max(r["condition_errors"]) < 1e-6, r["condition_errors"]
for c in conditions:
    ax.plot(c["t"], c["y"][0], "ko")
up, _ = model.predict(np.array([[0.0, -0.05]]), tp="up")
ax.plot(np.linspace(0, 1, 200), up[:, 0], "k--", lw=1, label="up from the first condition")
ax.set_xlabel("phase")
ax.set_ylabel("y")
ax.set_title("updown blend: up at t=0, down at t=1")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(out, dpi=110)
print(f"wrote {out}")
