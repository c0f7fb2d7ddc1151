"""Arms of URDF files from Python: cnmp.robots.Arm, its kinematics, limits
and safety check, and (when PyPI's `pin` and ../shared/urdf are there)
forward kinematics of the nine shared arms against Pinocchio."""

import pathlib
import warnings

import numpy as np
import pytest

import cnmp

ROOT = pathlib.Path(__file__).resolve().parents[2]
UR10 = ROOT / "robots" / "urdf" / "ur10.urdf"
SHARED = ROOT.parent / "shared" / "urdf"

# (file, base, tip) of each shared chain, as ../shared/urdf/README.md names them.
CHAINS = [
    ("ur10.urdf", "base_link", "tool0"),
    ("ur5e.urdf", "base_link", "tool0"),
    ("panda.urdf", "panda_link0", "panda_link8"),
    ("lbr_iiwa_14_r820.urdf", "base_link", "tool0"),
    ("kinova_gen3.urdf", "base_link", "EndEffector_Link"),
    ("baxter.urdf", "base", "left_gripper"),
    ("baxter.urdf", "base", "right_gripper"),
    ("sawyer.urdf", "base", "right_hand"),
    ("abb_irb120_3_58.urdf", "base_link", "tool0"),
    ("fanuc_lrmate200ic.urdf", "base_link", "tool0"),
]

SMALL = """<robot name="small">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tool"/>
  <joint name="pan" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" velocity="1.5"/></joint>
  <joint name="lift" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="10000"/></joint>
  <joint name="roll" type="continuous"><parent link="l2"/><child link="tool"/>
    <origin xyz="0.4 0 0"/><axis xyz="1 0 0"/><limit velocity="2"/></joint>
</robot>
"""


def random_q(arm, rng, n):
    lo = np.maximum(arm.limits["lower"], -np.pi)
    hi = np.minimum(arm.limits["upper"], np.pi)
    return rng.uniform(lo, hi, size=(n, arm.dof))


def test_an_arm_of_a_urdf_file(tmp_path):
    path = tmp_path / "small.urdf"
    path.write_text(SMALL)
    with pytest.warns(UserWarning, match="joint `lift` has velocity limit 10000"):
        arm = cnmp.robots.Arm(path, acceleration=3.0)
    assert arm.joint_names == ["pan", "lift", "roll"]
    assert (arm.base, arm.tip, arm.dof) == ("base", "tool", 3)
    assert arm.limits["upper"][2] == np.inf
    np.testing.assert_allclose(arm.limits["velocity"], [1.5, 1.5, 2.0])
    np.testing.assert_allclose(arm.limits["acceleration"], 3.0)
    assert len(arm.limit_notes) == 1
    assert repr(arm).startswith("Arm('") and "joints=[pan, lift, roll]" in repr(arm)
    # At zero the tool sits 0.4 m along x, 0.5 m up.
    np.testing.assert_allclose(arm.fk(np.zeros(3))[:3], [0.4, 0.0, 0.5], atol=1e-15)
    # Position and orientation round trip, as a batch and through the
    # module functions, which take an Arm or a path.
    rng = np.random.default_rng(1)
    q = random_q(arm, rng, 20)
    poses = arm.fk(q)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        np.testing.assert_allclose(cnmp.robots.fk(str(path), q), poses)
    back = arm.ik(poses[:1], seed=q[0] + 0.2)
    np.testing.assert_allclose(arm.fk(back), poses[:1], atol=1e-8)
    np.testing.assert_allclose(cnmp.robots.fk(arm, q), poses)
    assert cnmp.robots.joint_names(arm) == arm.joint_names
    # Three joints: not a UR geometry, IK by damped least squares; the
    # built-in UR10 (and its file) in closed form.
    assert not arm.closed_form_ik
    assert cnmp.robots.Arm("ur10").closed_form_ik
    assert cnmp.robots.Arm(UR10, tip="tool0").closed_form_ik


def test_the_safety_check_names_urdf_joints():
    arm = cnmp.robots.Arm(UR10, tip="tool0")
    t = np.linspace(0, 2, 50)
    q = np.tile(cnmp.robots.Arm("ur10").home, (50, 1))
    arm.check(q, t)
    q[25:, 2] = np.linspace(0, 7.0, 25)  # the elbow past +2 pi
    with pytest.raises(cnmp.UnsafeTrajectory) as e:
        cnmp.robots.check(arm, q, t, max_step=10.0)
    assert e.value.joint == "elbow_joint"


def test_bad_urdfs_are_one_line_errors(tmp_path):
    cases = {
        "zero.urdf": (SMALL.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'), r"zero.urdf:5: joint `lift`: <axis xyz=\"0 0 0\"> has zero length"),
        "nan.urdf": (SMALL.replace('upper="2"', 'upper="nan"'), r"nan.urdf:3: joint `pan`: <limit upper> is NaN"),
        "missing.urdf": (SMALL.replace('<child link="tool"/>', '<child link="hand"/>'), r"missing.urdf:7: joint `roll`: child link `hand` is not defined"),
        "bomb.urdf": ('<!DOCTYPE r [<!ENTITY a "aaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>' + SMALL, r"bomb.urdf:1: <!DOCTYPE>: document type declarations are refused"),
    }
    for name, (text, message) in cases.items():
        (tmp_path / name).write_text(text)
        with pytest.raises(ValueError, match=message) as e:
            cnmp.robots.Arm(tmp_path / name)
        assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="tie at"):
        cnmp.robots.Arm(SHARED / "ur10.urdf" if SHARED.exists() else _tie(tmp_path))
    with pytest.raises(ValueError, match="no such link"):
        cnmp.robots.Arm(UR10, tip="hand")
    with pytest.raises(ValueError, match="unknown robot `kuka`"):
        cnmp.robots.Arm("kuka")


def _tie(tmp_path):
    """SMALL with a second leaf x behind a continuous joint beside roll."""
    p = tmp_path / "tie.urdf"
    extra = '<link name="x"/><joint name="f" type="continuous"><parent link="l2"/><child link="x"/></joint>'
    p.write_text(SMALL.replace("</robot>", extra + "</robot>"))
    return p


def _pinocchio():
    try:
        import pinocchio  # noqa: F401
    except ImportError:
        pytest.skip("PyPI's `pin` (Pinocchio) is not installed: FK is not checked against it")
    if not SHARED.exists():
        pytest.skip(f"{SHARED} is absent: the shared arms are not checked against Pinocchio")
    import pinocchio

    return pinocchio


@pytest.mark.parametrize("file,base,tip", CHAINS)
def test_shared_fk_agrees_with_pinocchio(file, base, tip):
    pin = _pinocchio()
    arm = cnmp.robots.Arm(SHARED / file, base=base, tip=tip)
    model = pin.buildModelFromUrdf(str(SHARED / file))
    data = model.createData()
    base_id = model.getFrameId(base, pin.FrameType.BODY)
    tip_id = model.getFrameId(tip, pin.FrameType.BODY)
    assert base_id < model.nframes and tip_id < model.nframes
    rng = np.random.default_rng(24)
    qs = random_q(arm, rng, 1000)
    ours = arm.fk(qs)
    worst_p = worst_r = 0.0
    for q, pose in zip(qs, ours):
        qp = pin.neutral(model)
        for name, v in zip(arm.joint_names, q):
            j = model.joints[model.getJointId(name)]
            if j.nq == 2:  # continuous: cos, sin
                qp[j.idx_q], qp[j.idx_q + 1] = np.cos(v), np.sin(v)
            else:
                qp[j.idx_q] = v
        pin.framesForwardKinematics(model, data, qp)
        t = data.oMf[base_id].inverse() * data.oMf[tip_id]
        worst_p = max(worst_p, np.linalg.norm(t.translation - pose[:3]))
        x, y, z, w = pose[3:]
        r = pin.Quaternion(w, x, y, z).toRotationMatrix()
        worst_r = max(worst_r, np.linalg.norm(pin.log3(r.T @ t.rotation)))
    print(f"{file} {base} -> {tip}: 1000 configurations, worst {worst_p:.2e} m, {worst_r:.2e} rad")
    assert worst_p < 1e-9 and worst_r < 1e-9


def _ikpy():
    try:
        import ikpy.chain  # noqa: F401
    except ImportError:
        pytest.skip("PyPI's `ikpy` is not installed: IK is not compared with it")
    if not SHARED.exists():
        pytest.skip(f"{SHARED} is absent: IK is not compared with ikpy on the shared arms")
    import ikpy_reference

    return ikpy_reference


def far_seeds(arm, qs, rng):
    """Per configuration a seed 0.3 to 0.5 rad away in every joint, within limits."""
    lo, hi = arm.limits["lower"], arm.limits["upper"]
    d = rng.uniform(0.3, 0.5, size=qs.shape) * rng.choice([-1.0, 1.0], size=qs.shape)
    first, other = qs + d, qs - d
    inside = (first >= lo) & (first <= hi)
    return np.clip(np.where(inside, first, other), lo, hi)


def pose_errors(arm, q, target):
    got = arm.fk(q)
    dot = min(1.0, abs(float(np.dot(got[3:], target[3:]))))
    return float(np.linalg.norm(got[:3] - target[:3])), 2.0 * float(np.arccos(dot))


# What counts as solved for ikpy (scipy's least squares on position and
# rotation-matrix residuals): looser than the 1e-6 the toolkit must reach,
# so that every pose ikpy nearly solves is among those compared.
IKPY_SOLVED = (1e-4, 1e-3)


@pytest.mark.parametrize("file,base,tip", CHAINS)
def test_shared_ik_solves_the_poses_ikpy_solves(file, base, tip):
    import time

    ref = _ikpy()
    arm = cnmp.robots.Arm(SHARED / file, base=base, tip=tip)
    assert arm.closed_form_ik == file.startswith("ur"), file
    chain, movable = ref.chain(SHARED / file, base, tip, arm.joint_names)
    rng = np.random.default_rng(24)
    qs = random_q(arm, rng, 40)
    seeds = far_seeds(arm, qs, rng)
    poses = arm.fk(qs)
    # ikpy's FK of the same configurations agrees with the toolkit's.
    for q, p in zip(qs[:5], poses[:5]):
        full = np.zeros(len(chain.links))
        full[movable] = q
        np.testing.assert_allclose(chain.forward_kinematics(full), ref.frame(p), atol=1e-9)
    ikpy_ok, ikpy_tight, ours_ok, t_ikpy, t_ours = [], 0, [], 0.0, 0.0
    for p, s in zip(poses, seeds):
        t0 = time.perf_counter()
        q = ref.solve(chain, movable, p, s)
        t_ikpy += time.perf_counter() - t0
        pe, re = pose_errors(arm, q, p)
        ikpy_ok.append(pe <= IKPY_SOLVED[0] and re <= IKPY_SOLVED[1])
        ikpy_tight += pe <= 1e-6 and re <= 1e-6
        t0 = time.perf_counter()
        try:
            q = arm.ik(p, seed=s)
        except ValueError:
            ours_ok.append(False)
            t_ours += time.perf_counter() - t0
            continue
        t_ours += time.perf_counter() - t0
        assert np.all((q >= arm.limits["lower"]) & (q <= arm.limits["upper"]))
        pe, re = pose_errors(arm, q, p)
        ours_ok.append(pe <= 1e-6 and re <= 1e-6)
    n = len(poses)
    print(
        f"{file} {base} -> {tip}: ikpy solved {sum(ikpy_ok)}/{n} to {IKPY_SOLVED[0]:g} m and "
        f"{IKPY_SOLVED[1]:g} rad, {ikpy_tight}/{n} to 1e-6 ({t_ikpy / n * 1e3:.2f} ms a pose), cnmp {sum(ours_ok)}/{n} to 1e-6 "
        f"({t_ours / n * 1e3:.3f} ms a pose, {'closed form' if arm.closed_form_ik else 'numerical'})"
    )
    missed = [i for i, (a, b) in enumerate(zip(ikpy_ok, ours_ok)) if a and not b]
    assert not missed, f"poses ikpy solves and cnmp does not: {missed}"
