"""Blends, plans and the robots' kinematics and safety check from Python."""

import numpy as np
import pytest

import cnmp


def test_blend_meets_its_conditions(updown_model):
    conds = [dict(t=0.0, tp=[1.0], y=[-0.05]), dict(t=1.0, tp="down", y=[0.05])]
    for schedule in ["linear", "sigmoid:10", "step:0.5", "log", "minjerk"]:
        r = cnmp.blend(updown_model, conds, schedule=schedule, steps=101)
        assert r["t"].shape == (101,)
        assert r["mean"].shape == r["std"].shape == (101, 1)
        assert r["tp"].shape == (101, 1) and r["path"].shape == (101, 3)
        assert max(r["condition_errors"]) < 1e-6
        assert r["tp"][0, 0] == 1.0 and r["tp"][-1, 0] == 2.0
    thesis = cnmp.blend(updown_model, conds, path="thesis", pass_through=0.0)
    assert len(thesis["baseline_condition_errors"]) == 2


@pytest.mark.parametrize(
    "conds, kwargs, words",
    [
        ([dict(t=0.0, tp=[1.0], y=[0.0])], {}, "two or more"),
        ([dict(t=0.0, tp=[1.0], y=[0.0]), dict(t=2.0, tp=[2.0], y=[0.0])], {}, "conditions[1]: phase"),
        ([dict(t=0.0, tp=[1.0], y=[0.0]), dict(t=1.0, y=[0.0])], {}, "`tp` is missing"),
        ([dict(t=0.0, tp=[1.0], y=[0.0, 1.0]), dict(t=1.0, tp=[2.0], y=[0.0])], {}, "2 values given"),
        ([dict(t=0.0, tp=[1.0], y=[0.0]), dict(t=1.0, tp=[2.0], z=[0.0])], {}, "unknown key `z`"),
        ([dict(t=0.0, tp=[1.0], y=[0.0]), dict(t=1.0, tp=[2.0], y=[0.0])], dict(schedule="cubic"), "unknown schedule"),
        ([dict(t=0.0, tp=[1.0], y=[0.0]), dict(t=1.0, tp=[2.0], y=[0.0])], dict(search="some"), "unknown search"),
        ([dict(t=0.0, tp=[1.0], y=[0.0]), dict(t=1.0, tp=[2.0], y=[0.0])], dict(window="closest:3"), "window"),
        ([dict(t=0.0, tp=[1.0], y=[0.0]), dict(t=1.0, tp=[2.0], y=[0.0])], dict(steps=1), "steps"),
        ([dict(t=0.0, tp=[1.0], y=[0.0]), dict(t=1.0, tp=[2.0], y=[0.0])], dict(steps=10**12), "steps"),
        ([dict(t=0.0, tp=[1.0], y=[0.0]), dict(t=1.0, tp=[2.0], y=[0.0])], dict(weights=[1, 2]), "weights"),
    ],
)
def test_blend_refuses_bad_input(updown_model, conds, kwargs, words):
    with pytest.raises(ValueError) as e:
        cnmp.blend(updown_model, conds, **kwargs)
    assert words in str(e.value)


def test_plan_of_updown(updown_model):
    p = cnmp.plan(updown_model, start=[0.0], depth=3, prune=["junction:0.1"])
    assert p["found"] and len(p["plan"]) == 3
    assert p["trajectory"].shape == (600, 1) and p["t"].shape == (600,)
    assert p["skill"][0] == p["plan"][0] and p["skill"][-1] == p["plan"][-1]
    assert p["pruned"] == p["prune_counts"].get("junction", 0)
    exhaustive = cnmp.plan(updown_model, start=[0.0], depth=2, precision="f64")
    assert exhaustive["leaves"] == 4
    # skills and levels as the docstring gives them: dicts NAME -> numbers
    # (a sequence of pairs works too).
    only = cnmp.plan(updown_model, start=[0.0], depth=2, precision="f64", skills={"a": [1.0]})
    assert only["leaves"] == 1 and set(only["plan"]) == {"a"}
    pairs = cnmp.plan(updown_model, start=[0.0], depth=2, precision="f64", skills=[("a", [1.0])])
    assert pairs["plan"] == only["plan"]
    leveled = cnmp.plan(updown_model, start=[0.0], depth=2, precision="f64",
                        levels={updown_model.names[0]: [0.0, 1.0]})
    assert leveled["leaves"] >= 1
    with pytest.raises(TypeError, match="skills: expected a dict"):
        cnmp.plan(updown_model, start=[0.0], depth=2, skills=3)
    with pytest.raises(ValueError, match="start: 2 values"):
        cnmp.plan(updown_model, start=[0.0, 1.0], depth=2)
    with pytest.raises(ValueError, match="prune"):
        cnmp.plan(updown_model, start=[0.0], depth=2, prune=["sideways:1"])
    with pytest.raises(ValueError, match="precision"):
        cnmp.plan(updown_model, start=[0.0], depth=2, precision="f16")
    for kwargs, words in [
        (dict(depth=1025), "1..=1024"),
        (dict(depth=2, steps=10**9), "2..=100000"),
        (dict(depth=40, prune=["none"], max_nodes=2**64 - 1), "MB of memory available"),
    ]:
        with pytest.raises(ValueError, match=words.replace(".", r"\.")):
            cnmp.plan(updown_model, start=[0.0], **kwargs)


def test_two_arm_plan_never_puts_both_arms_in_the_centre(arms_model):
    p = cnmp.plan(arms_model, start=[0.0, 0.0, 2.0], goal_dims={"object": 2}, tol=0.1, depth=6,
                  constraints=["left_arm=1 & right_arm=1"], prune=["junction:0.2"], world_jump=0.2)
    assert p["found"]
    assert p["plan"] == [
        "left-pick-place-to-centre",
        "left-move-to-side",
        "right-move-to-centre",
        "right-pick-place-to-side",
    ]
    names = p["names"]
    tr = p["trajectory"]
    left, obj, right = (tr[:, names.index(n)] for n in ["left_arm", "object", "right_arm"])
    assert abs(obj[-1] - 2.0) <= 0.1 + 1e-6
    assert not np.any((np.abs(left - 1) < 0.2) & (np.abs(right - 1) < 0.2))
    same = cnmp.plan(arms_model, start=[0.0, 0.0, 2.0], goal_dims="object=2", tol=0.1, depth=6,
                     constraints=["left_arm=1 & right_arm=1"], prune=["junction:0.2"], world_jump=0.2)
    assert same["plan"] == p["plan"]


def test_robot_kinematics_round_trip():
    q = np.array([[0.1, -1.2, 1.0, -0.5, 0.3, 0.2], [0.12, -1.18, 0.98, -0.52, 0.31, 0.21]])
    poses = cnmp.robots.fk("ur10", q)
    assert poses.shape == (2, 7)
    np.testing.assert_allclose(np.linalg.norm(poses[:, 3:], axis=1), 1.0, atol=1e-12)
    back = cnmp.robots.ik("ur10", poses, seed=q[0])
    np.testing.assert_allclose(cnmp.robots.fk("ur10", back), poses, atol=1e-4)
    assert len(cnmp.robots.joint_names("baxter-left")) == 7
    with pytest.raises(ValueError, match="joints: 5 columns"):
        cnmp.robots.fk("ur10", np.zeros((1, 5)))
    with pytest.raises(ValueError, match="unknown robot"):
        cnmp.robots.fk("kuka", np.zeros((1, 6)))


def test_safety_check_names_point_and_joint():
    t = np.linspace(0, 2, 50)
    q = np.zeros((50, 6))
    q[:, 1] = -1.0 + 0.2 * np.sin(t)
    cnmp.robots.check("ur10", q, t)  # safe: returns None
    q[30, 2] += 1.0
    with pytest.raises(cnmp.UnsafeTrajectory) as e:
        cnmp.robots.check("ur10", q, t)
    assert e.value.point in (30, 31)
    assert e.value.joint == cnmp.robots.joint_names("ur10")[2]
    assert isinstance(e.value, ValueError)
    with pytest.raises(cnmp.UnsafeTrajectory):
        cnmp.robots.check("ur10", np.zeros((50, 6)), t, current=np.full(6, 0.5))
    with pytest.raises(ValueError, match="times: 3 entries"):
        cnmp.robots.check("ur10", q, t[:3])



@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_safety_check_refuses_a_non_finite_current_state(bad):
    t = np.linspace(0, 2, 50)
    q = np.zeros((50, 6))
    q[:, 1] = -1.0
    now = q[0].copy()
    cnmp.robots.check("ur10", q, t, current=now)
    now[3] = bad
    with pytest.raises(cnmp.UnsafeTrajectory, match="current joint state is") as e:
        cnmp.robots.check("ur10", q, t, current=now)
    assert e.value.point == 0
    assert e.value.joint == cnmp.robots.joint_names("ur10")[3]
    with pytest.raises(cnmp.UnsafeTrajectory, match="current joint state is NaN"):
        cnmp.robots.check("ur10", q, t, current=[float("nan")] * 6)

def test_plan_prunes_junction_jumps_by_default(arms_model):
    p = cnmp.plan(arms_model, start=[0.0, 0.0, 2.0], goal_dims={"object": 2}, tol=0.1, depth=6)
    assert p["junction"]["source"] == "default" and p["junction"]["fraction"] == 0.1
    assert len(p["junction"]["tolerance"]) == 3
    # Every skill's start region is checked too.
    assert p["junction"]["start_regions"] == len(arms_model.skills) == 8
    assert p["plan"] == [
        "left-pick-place-to-centre",
        "left-move-to-side",
        "right-move-to-centre",
        "right-pick-place-to-side",
    ]
    off = cnmp.plan(arms_model, start=[0.0, 0.0, 2.0], goal_dims={"object": 2}, tol=0.1, depth=6,
                    prune=["none"])
    assert off["junction"]["source"] == "none" and off["pruned"] == 0
    with pytest.raises(ValueError, match="give it alone"):
        cnmp.plan(arms_model, start=[0.0, 0.0, 2.0], depth=2, prune=["none", "std:1"])


def test_plan_trajectory_closes_its_junctions(arms_model):
    kw = dict(start=[0.0, 0.0, 2.0], goal_dims={"object": 2}, tol=0.1, depth=6)
    closed = cnmp.plan(arms_model, **kw)
    open_ = cnmp.plan(arms_model, junctions="off", **kw)
    assert closed["plan"] == open_["plan"] and len(closed["plan"]) == 4

    def jumps(p):
        t, y = p["t"], p["trajectory"]
        return [float(np.abs(y[i] - y[i - 1]).max()) for i in range(1, len(t)) if t[i] == t[i - 1]]

    assert len(jumps(closed)) == 3 and max(jumps(closed)) < 1e-6
    assert max(jumps(open_)) > 1e-3  # the searched predictions' junctions jump
    np.testing.assert_allclose(closed["trajectory"][0], kw["start"], atol=1e-6)
    assert closed["trajectory_reaches_goal"] in (True, False)
    assert cnmp.plan(arms_model, start=[0.0, 0.0, 2.0], depth=1)["trajectory_reaches_goal"] is None
    for bad in (-1.0, "sometimes"):
        with pytest.raises(ValueError, match="junctions"):
            cnmp.plan(arms_model, junctions=bad, **kw)
