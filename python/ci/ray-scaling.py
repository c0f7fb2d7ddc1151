"""Scaling of cnmp.bench.lasa on a local Ray cluster against this process's
threads (`--jobs`): the same folds at a fixed step count on 1 and 2 Ray
workers (nodes of one CPU each on 127.0.0.1) and on 1 and 2 threads; the
wall time of each and Ray's added seconds per fold. Prints one JSON line.

    python python/ci/ray-scaling.py [DATA] [STEPS]

(run in the environment python/ci/ray-test.sh makes; DATA defaults to
data/lasa, STEPS to 3000). The numbers are the machine's: measure on an
idle one."""

import json
import os
import pathlib
import sys
import time

here = pathlib.Path(__file__).resolve()
sys.path.insert(0, str(here.parents[1] / "tests"))
import ray_cluster  # noqa: E402  (before ray: the token mode)
import ray  # noqa: E402

import cnmp.bench  # noqa: E402


def timed(f):
    t = time.perf_counter()
    out = f()
    return time.perf_counter() - t, out


def main():
    data = cnmp.bench.load_lasa(sys.argv[1] if len(sys.argv) > 1 else here.parents[2] / "data" / "lasa")
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 3000
    run = dict(steps=steps, progress=False)
    rows = {}
    for jobs in (1, 2):
        wall, out = timed(lambda: cnmp.bench.lasa(data, jobs=jobs, **run))
        rows[f"threads_{jobs}"] = dict(wall=wall, fold_seconds=sum(f["seconds"] for f in out["per_fold"]))
        folds = out["folds"]
        want = out
    with ray_cluster.cluster(ray, nodes=1) as address:
        # One warm-up fold: the workers' start is paid once per cluster.
        cnmp.bench.lasa(data, folds=[0], steps=10, executor="ray", progress=False)
        for workers in (1, 2):
            if workers == 2:
                ray_cluster.add_node(address)
                ray_cluster.wait_for_nodes(ray, 2)
                cnmp.bench.lasa(data, folds=[0, 1], steps=10, executor="ray", progress=False)
            wall, out = timed(lambda: cnmp.bench.lasa(data, executor="ray", **run))
            same = [f["start"] for f in out["per_fold"]] == [f["start"] for f in want["per_fold"]]
            threads = rows[f"threads_{workers}"]
            rows[f"ray_{workers}"] = dict(
                wall=wall,
                fold_seconds=sum(f["seconds"] for f in out["per_fold"]),
                same_rmses=same,
                added_seconds_per_fold=(wall - threads["wall"]) * workers / folds,
            )
    print(json.dumps(dict(folds=folds, steps=steps, load=os.getloadavg(), **rows)))


if __name__ == "__main__":
    main()
