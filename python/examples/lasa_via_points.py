"""LASA via-points from NumPy arrays, one fold per worker process.

Reads a LASA shape folder (`demo_<k>.csv` with t,x,y; the repository ships
data/lasa/Leaf_1) into arrays, then for each held-out demo trains a model
on the others in its own process (`ProcessPoolExecutor`: the dataset goes
in and the trained Model comes back pickled) and conditions it on the
held-out demo's start, start and middle, and three points. Prints the RMSE
per protocol against the mean of the training demos.

    python python/examples/lasa_via_points.py [SHAPE_DIR] [SECONDS_PER_FOLD] [WORKERS]
"""

import pathlib
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import cnmp

ROOT = pathlib.Path(__file__).resolve().parents[2]
shape = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "data" / "lasa" / "Leaf_1"
seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
workers = int(sys.argv[3]) if len(sys.argv) > 3 else 2

PROTOCOLS = {"start": [0.0], "start_mid": [0.0, 0.5], "three": [0.0, 0.33, 0.66]}


def load(folder):
    files = sorted(folder.glob("demo_*.csv"), key=lambda p: int(p.stem.split("_")[1]))
    demos = [np.loadtxt(f, delimiter=",", skiprows=1) for f in files]
    return [d[:, 0] for d in demos], [d[:, 1:] for d in demos]


def train_fold(args):
    times, values, held, seconds = args
    keep = [i for i in range(len(values)) if i != held]
    ds = cnmp.Dataset.from_arrays(
        [values[i] for i in keep], times=[times[i] for i in keep], names=["x", "y"]
    )
    return held, cnmp.train(ds, time_budget=seconds, seed=held, progress=False)


def main():
    times, values = load(shape)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        models = dict(pool.map(train_fold, [(times, values, k, seconds) for k in range(len(values))]))
    rows = []
    for k, model in sorted(models.items()):
        t = (times[k] - times[k][0]) / (times[k][-1] - times[k][0])
        truth = values[k]
        others = [np.array([np.interp(t, (times[i] - times[i][0]) / (times[i][-1] - times[i][0]), values[i][:, j])
                            for j in range(2)]).T for i in range(len(values)) if i != k]
        mean_demo = np.mean(others, axis=0)
        row = {"fold": k, "mean_demo": float(np.sqrt(np.mean(np.sum((mean_demo - truth) ** 2, axis=1))))}
        for name, phases in PROTOCOLS.items():
            idx = [int(np.argmin(np.abs(t - p))) for p in phases]
            obs = np.column_stack([t[idx], truth[idx]])
            pred, _ = model.predict(obs, phases=t, pass_through=0.1)
            row[name] = float(np.sqrt(np.mean(np.sum((pred - truth) ** 2, axis=1))))
        rows.append(row)
    print(f"{shape.name}: {len(rows)} folds, {seconds:g} s of training each, RMSE in data units (mm)")
    for r in rows:
        print("  fold {fold}: start {start:.3f}  start_mid {start_mid:.3f}  three {three:.3f}  mean demo {mean_demo:.3f}".format(**r))
    for key in ["start", "start_mid", "three", "mean_demo"]:
        print(f"  mean {key}: {np.mean([r[key] for r in rows]):.3f}")


if __name__ == "__main__":
    main()
