"""Compares two per-fold ProMP score files (the Python reference's and the
Rust example's, see promp-vs-python.sh): prints the largest difference per
protocol and over all, and exits 1 if any fold differs by more than the
tolerance (default 1e-3, data units: mm on LASA).

Usage: python compare_promp.py PYTHON_JSON RUST_JSON [--tol 1e-3]
"""
import argparse
import json
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("python_json")
    ap.add_argument("rust_json")
    ap.add_argument("--tol", type=float, default=1e-3)
    a = ap.parse_args()
    py = json.load(open(a.python_json))
    rs = json.load(open(a.rust_json))
    protocols = ["start", "start_mid", "three"]
    key = lambda f: (f["shape"], f["held_out"])
    py_folds = {key(f): f for f in py["folds"]}
    rs_folds = {key(f): f for f in rs["folds"]}
    if set(py_folds) != set(rs_folds):
        sys.exit(f"the fold sets differ: {sorted(set(py_folds) ^ set(rs_folds))}")
    worst = (0.0, None, None)
    for p in protocols:
        d, at = max((abs(py_folds[k][p] - rs_folds[k][p]), k) for k in py_folds)
        print(f"{p:<10} python mean {py[p]:.6f}  rust mean {rs[p]:.6f}  "
              f"largest per-fold difference {d:.3e} ({at[0]} demo {at[1]})")
        if d > worst[0]:
            worst = (d, p, at)
    print(f"{len(py_folds)} folds, largest difference {worst[0]:.3e}"
          + (f" ({worst[1]}, {worst[2][0]} demo {worst[2][1]})" if worst[1] else ""))
    if worst[0] > a.tol:
        sys.exit(f"a fold differs by more than {a.tol}")


if __name__ == "__main__":
    main()
