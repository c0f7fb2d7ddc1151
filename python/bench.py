"""Speed of the Python package against the Rust library and the PyTorch
reference, measured in one run on one core (not a test: the numbers go to
docs/RESULTS.md).

    taskset -c 1 python python/bench.py [--torch-python PY] [--no-rust]

- `model.predict` of 200 phases from one observation (the default
  network, as the Rust bench `predict/trajectory_200`; the model alone,
  `pass_through="off"`, as that bench), median of repeats;
- the Rust criterion bench `predict/trajectory_200`, run here by cargo;
- `model.predict_many` of 1,000 sets of one observation and 200 phases;
- the PyTorch reference's `predict_200_us`
  (`../shared/reference/cnmp_torch.py bench --threads 1`) when a Python
  with torch is given (`--torch-python`, or `TORCH_PYTHON`).
"""

import argparse
import os
import pathlib
import re
import statistics
import subprocess
import sys
import time

import numpy as np

import cnmp

ROOT = pathlib.Path(__file__).resolve().parents[1]
REFERENCE = ROOT.parent / "shared" / "reference" / "cnmp_torch.py"


def median_us(fn, inner, repeats=15):
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t0) / inner * 1e6)
    return statistics.median(times)


def rust_bench():
    out = subprocess.run(
        ["cargo", "bench", "-p", "cnmp-benches", "--bench", "core", "--", "predict/trajectory_200$"],
        cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout
    m = re.search(r"predict/trajectory_200\s+time:\s+\[\S+ \S+ (\S+) (\S+)", out)
    if not m:
        raise SystemExit(f"could not read the criterion output:\n{out}")
    value, unit = float(m.group(1)), m.group(2)
    return value * {"ns": 1e-3, "µs": 1.0, "us": 1.0, "ms": 1e3}[unit]


def torch_bench(python):
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    out = subprocess.run([python, str(REFERENCE), "bench", "--threads", "1"], capture_output=True,
                         text=True, check=True, env=env).stdout
    f64 = [line for line in out.splitlines() if "dtype=float64" in line][0]
    return float(re.search(r"predict_200_us=([\d.]+)", f64).group(1))


TORCH_FEW = """
import sys, time, numpy as np, torch
sys.path.insert(0, sys.argv[1])
import cnmp_torch as R
torch.set_num_threads(1)
train, _ = R.updown()
model = R.CNMP(2, 1).to(torch.float64)
X, Y = train[0]
obs = R.to_t(np.concatenate([X[:1], Y[:1]], 1)).to(torch.float64)
for q_rows in (200, 2):
    q = R.to_t(X[:q_rows]).to(torch.float64)
    with torch.no_grad():
        for _ in range(50): model(obs, q)
        m = 2000; t0 = time.perf_counter()
        for _ in range(m): model(obs, q)
    print(q_rows, (time.perf_counter() - t0) / m * 1e6)
"""


def torch_calls(python):
    """The reference network's forward time per single call (f64, one
    thread) with 200 and with 2 queries."""
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    out = subprocess.run([python, "-c", TORCH_FEW, str(REFERENCE.parent)], capture_output=True,
                         text=True, check=True, env=env).stdout
    return {int(a): float(b) for a, b in (line.split() for line in out.splitlines())}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--torch-python", default=os.environ.get("TORCH_PYTHON"))
    p.add_argument("--no-rust", action="store_true")
    a = p.parse_args()

    ds = cnmp.Dataset.builtin("updown")
    model = cnmp.train(ds, steps=200, progress=False)  # the default network; speed does not depend on training
    demo = ds.demo(0)
    obs = np.array([[demo["phase"][0], demo["values"][0, 0]]])
    phases = demo["phase"]
    assert len(phases) == 200
    single = median_us(lambda: model.predict(obs, tp=[1.0], phases=phases, pass_through="off"), inner=200)
    single32 = median_us(lambda: model.predict(obs, tp=[1.0], phases=phases, precision="f32", pass_through="off"), inner=200)
    sets = [obs] * 1000
    tps = [[1.0]] * 1000
    many = {}
    for prec in ("f64", "f32"):
        for q in (200, 2):
            ts = phases[:q] if q == 2 else phases
            many[prec, q] = median_us(
                lambda: model.predict_many(sets, tps=tps, phases=ts, precision=prec, pass_through="off"),
                inner=1,
                repeats=7,
            )
    print(f"python predict (200 phases, 1 observation): f64 {single:.1f} us, f32 {single32:.1f} us")
    for (prec, q), us in many.items():
        print(f"python predict_many (1000 sets x {q} phases, {prec}): {us:.0f} us ({us / 1000:.2f} us per set)")
    # The decoder per query: (t, tp) into the first layer (the set's
    # representation is projected once per set), 128 x 128, 128 x 2.
    flop = 2 * 200 * (2 * 128 + 128 * 128 + 128 * 2)
    print(f"  decoder arithmetic of 200 queries: {flop / 1e6:.2f} MFLOP -> {flop / single / 1e3:.1f} GFLOP/s in f64")
    if not a.no_rust:
        rust = rust_bench()
        print(f"rust criterion predict/trajectory_200: {rust:.1f} us; python / rust = {single / rust:.2f}x")
    if a.torch_python:
        ref = torch_bench(a.torch_python)
        print(f"pytorch reference predict_200_us (f64): {ref:.1f} us; speed-up {ref / single:.2f}x")
        calls = torch_calls(a.torch_python)
        for q in (200, 2):
            for prec in ("f64", "f32"):
                print(f"1000 single pytorch calls of {q} queries: {1000 * calls[q]:.0f} us; "
                      f"predict_many {prec} speed-up {1000 * calls[q] / many[prec, q]:.1f}x")
    else:
        print("pytorch reference: not run (give --torch-python PY with torch installed)")


if __name__ == "__main__":
    sys.exit(main())
