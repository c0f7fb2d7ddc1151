"""Speed of the arms' kinematics from Python, against Pinocchio (PyPI
`pin`) and ikpy, measured in one run on one core (not a test: the numbers
go to docs/RESULTS.md).

    taskset -c 1 python python/bench_arms.py [--urdf ../shared/urdf/panda.urdf --tip panda_link8]

- FK of 1,000 random configurations of a 7-DoF arm: `Arm.fk` batched
  against Pinocchio's Python API over the same configurations
  (`framesForwardKinematics` and the tip frame per configuration);
- IK along a 200-point smooth trajectory, warm-started from the previous
  solution: `Arm.ik` against ikpy's `inverse_kinematics_frame` (position
  and orientation) and a damped-least-squares loop on Pinocchio
  (`computeFrameJacobian`, the loop Pinocchio's documentation gives), each
  to 1e-9 m / rad or its iteration cap; reports how many points each
  solved to 1e-6 and the median of repeats;
- IK of 100 random poses, each from a seed 0.3 to 0.5 rad away per joint:
  `Arm.ik` against ikpy on the same poses and seeds (ikpy's chain spelled
  from base to tip by tests/ikpy_reference.py).

A UR arm (`--urdf ../shared/urdf/ur10.urdf --base base_link --tip tool0`)
runs the closed-form IK (`Arm.closed_form_ik`).
"""

import argparse
import pathlib
import sys
import statistics
import time

import numpy as np

import cnmp

ROOT = pathlib.Path(__file__).resolve().parents[1]


def median_time(f, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def pose_error(arm, q, target):
    got = arm.fk(q)
    dp = np.linalg.norm(got[:3] - target[:3])
    dot = abs(float(np.dot(got[3:], target[3:])))
    return dp, 2.0 * np.arccos(min(1.0, dot))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--urdf", default=str(ROOT.parent / "shared" / "urdf" / "panda.urdf"))
    ap.add_argument("--base", default=None)
    ap.add_argument("--tip", default="panda_link8")
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()

    import pinocchio as pin

    arm = cnmp.robots.Arm(a.urdf, base=a.base, tip=a.tip)
    print(f"arm: {arm!r}")
    rng = np.random.default_rng(0)
    lo = np.maximum(arm.limits["lower"], -np.pi)
    hi = np.minimum(arm.limits["upper"], np.pi)
    qs = rng.uniform(lo, hi, size=(1000, arm.dof))

    model = pin.buildModelFromUrdf(a.urdf)
    data = model.createData()
    fid = model.getFrameId(arm.tip, pin.FrameType.BODY)
    idx = [model.joints[model.getJointId(n)].idx_q for n in arm.joint_names]
    assert all(model.joints[model.getJointId(n)].nq == 1 for n in arm.joint_names)
    base_q = pin.neutral(model)

    def pin_fk():
        out = np.empty((len(qs), 7))
        for i, q in enumerate(qs):
            qp = base_q.copy()
            qp[idx] = q
            pin.framesForwardKinematics(model, data, qp)
            out[i] = pin.SE3ToXYZQUAT(data.oMf[fid])
        return out

    ours = arm.fk(qs)
    theirs = pin_fk()
    assert np.abs(ours[:, :3] - theirs[:, :3]).max() < 1e-9
    t_ours = median_time(lambda: arm.fk(qs), a.repeats)
    t_pin = median_time(pin_fk, a.repeats)
    print(f"fk 1000 x {arm.dof} joints: cnmp {t_ours * 1e3:.3f} ms, pinocchio {t_pin * 1e3:.3f} ms, ratio {t_pin / t_ours:.1f}x")

    # A 200-point smooth path and its poses.
    t = np.linspace(0, 10, 200)
    centre = np.clip(arm.home, lo + 0.5, hi - 0.5)
    path = centre + 0.3 * np.sin(0.6 * t[:, None] + np.arange(arm.dof)[None, :])
    path = np.clip(path, lo, hi)
    poses = arm.fk(path)
    seed = path[0]

    vidx = [model.joints[model.getJointId(n)].idx_v for n in arm.joint_names]

    def scatter(dq):
        v = np.zeros(model.nv)
        v[vidx] = dq
        return v

    def ours_ik():
        return arm.ik(poses, seed=seed)

    def pin_dls():
        q = base_q.copy()
        q[idx] = seed
        out = np.empty((len(poses), arm.dof))
        for k, p in enumerate(poses):
            target = pin.XYZQUATToSE3(p)
            for _ in range(200):
                pin.framesForwardKinematics(model, data, q)
                err = pin.log6(data.oMf[fid].actInv(target)).vector
                if np.linalg.norm(err[:3]) < 1e-9 and np.linalg.norm(err[3:]) < 1e-9:
                    break
                J = pin.computeFrameJacobian(model, data, q, fid)[:, vidx]
                dq = J.T @ np.linalg.solve(J @ J.T + 1e-10 * np.eye(6), err)
                q = pin.integrate(model, q, scatter(dq))
            out[k] = q[idx]
        return out

    solved = {}
    sol = ours_ik()
    solved["cnmp"] = sum(max(pose_error(arm, q, p)) < 1e-6 for q, p in zip(sol, poses))
    sol = pin_dls()
    solved["pinocchio DLS"] = sum(max(pose_error(arm, q, p)) < 1e-6 for q, p in zip(sol, poses))
    t_ik = median_time(ours_ik, a.repeats)
    t_dls = median_time(pin_dls, max(1, a.repeats // 2))
    print(f"ik 200-point path: cnmp {t_ik * 1e3:.2f} ms ({solved['cnmp']}/200 to 1e-6), "
          f"pinocchio DLS {t_dls * 1e3:.1f} ms ({solved['pinocchio DLS']}/200), ratio {t_dls / t_ik:.1f}x")

    try:
        import ikpy  # noqa: F401
    except ImportError:
        print("ik: ikpy is not installed, not compared")
        return
    sys.path.insert(0, str(ROOT / "python" / "tests"))
    import ikpy_reference

    chain, movable = ikpy_reference.chain(a.urdf, arm.base, arm.tip, arm.joint_names)

    def ikpy_path():
        q = seed
        out = np.empty((len(poses), arm.dof))
        for k, p in enumerate(poses):
            q = ikpy_reference.solve(chain, movable, p, q)
            out[k] = q
        return out

    def count(sol, targets, tol):
        return sum(max(pose_error(arm, q, p)) <= tol for q, p in zip(sol, targets))

    sol = ikpy_path()
    t_ikpy = median_time(ikpy_path, 1)
    print(f"ik 200-point path: ikpy {t_ikpy * 1e3:.1f} ms ({count(sol, poses, 1e-6)}/200 to 1e-6, "
          f"{count(sol, poses, 1e-3)}/200 to 1e-3), ratio {t_ikpy / t_ik:.1f}x")

    # Random poses, each from a seed 0.3 to 0.5 rad away per joint.
    n = 100
    targets = arm.fk(qs[:n])
    d = rng.uniform(0.3, 0.5, size=(n, arm.dof)) * rng.choice([-1.0, 1.0], size=(n, arm.dof))
    first = qs[:n] + d
    inside = (first >= arm.limits["lower"]) & (first <= arm.limits["upper"])
    seeds = np.clip(np.where(inside, first, qs[:n] - d), arm.limits["lower"], arm.limits["upper"])

    def ours_far():
        out = np.full((n, arm.dof), np.nan)
        for k in range(n):
            try:
                out[k] = arm.ik(targets[k], seed=seeds[k])
            except ValueError:
                pass
        return out

    def ikpy_far():
        return np.array([ikpy_reference.solve(chain, movable, p, s) for p, s in zip(targets, seeds)])

    ours = ours_far()
    theirs = ikpy_far()
    t_o = median_time(ours_far, a.repeats)
    t_i = median_time(ikpy_far, 1)
    ok_o = count(ours, targets, 1e-6)
    print(f"ik {n} random poses from seeds 0.3-0.5 rad away: cnmp {t_o * 1e3:.2f} ms ({ok_o}/{n} to 1e-6, "
          f"{'closed form' if arm.closed_form_ik else 'numerical'}), ikpy {t_i * 1e3:.1f} ms "
          f"({count(theirs, targets, 1e-6)}/{n} to 1e-6, {count(theirs, targets, 1e-3)}/{n} to 1e-3), "
          f"ratio {t_i / t_o:.1f}x")

if __name__ == "__main__":
    main()
