"""Per-fold RMSEs of the ProMP baseline of ../shared/reference/lasa_promp.py.

The reference prints means only; this runs the same fit and conditioning
fold by fold, with the reference's own `load`, `PROTOCOLS` and `STEPS`, and
prints one JSON object shaped as `cargo run -p cnmp-bench --example
lasa_promp` prints it: {"start": mean, ..., "folds": [{"shape", "held_out",
"start", "start_mid", "three"}, ...]}. It checks that its means equal the
reference's `run`.

Usage: python lasa_promp_folds.py REFERENCE_PY DATA_DIR [--weights 20] [--ycov 1.0]
Needs numpy and movement_primitives (0.9.1 was checked).
"""
import argparse
import importlib.util
import json
import os

import numpy as np
from movement_primitives.promp import ProMP


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("reference", help="path of lasa_promp.py")
    ap.add_argument("data_dir")
    ap.add_argument("--weights", type=int, default=20)
    ap.add_argument("--ycov", type=float, default=1.0)
    a = ap.parse_args()
    spec = importlib.util.spec_from_file_location("lasa_promp", a.reference)
    ref = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ref)

    folds = []
    shapes = sorted(
        d for d in os.listdir(a.data_dir) if os.path.isdir(os.path.join(a.data_dir, d))
    )
    for shape in shapes:
        T, Y = ref.load(os.path.join(a.data_dir, shape))
        for h in range(len(Y)):
            train = np.delete(Y, h, 0)
            promp = ProMP(n_dims=Y.shape[2], n_weights_per_dim=a.weights)
            promp.imitate(np.tile(T, (len(train), 1)), train)
            fold = {"shape": shape, "held_out": h}
            for name, phases in ref.PROTOCOLS.items():
                q = promp
                for p in phases:
                    i = int(round(p * (ref.STEPS - 1)))
                    q = q.condition_position(
                        Y[h, i], y_cov=a.ycov * np.eye(Y.shape[2]), t=T[i], t_max=1.0
                    )
                pred = q.mean_trajectory(T)
                fold[name] = float(np.sqrt(np.mean(np.sum((pred - Y[h]) ** 2, 1))))
            folds.append(fold)
    means = {k: float(np.mean([f[k] for f in folds])) for k in ref.PROTOCOLS}
    theirs, _ = ref.run(a.data_dir, a.weights, a.ycov, None)
    for k in ref.PROTOCOLS:
        assert abs(theirs[k] - means[k]) < 1e-12, (k, theirs[k], means[k])
    print(json.dumps({**means, "folds": folds}))


if __name__ == "__main__":
    main()
