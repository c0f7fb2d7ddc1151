"""Closed-loop execution from Python: cnmp.Executor in the caller's own
control loop, on an arm simulated here (ideal: it is at each setpoint on
time; a pushed joint yields to the push)."""

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

import cnmp

GOAL = np.array([0.5, -1.2, 0.9, -1.8, 0.3, 0.9])
PERIOD = 1.0 / 125.0


@pytest.fixture(scope="session")
def reach_model() -> cnmp.Model:
    """The built-in reach demos (a UR10 reaching one goal from different
    starts), 3000 seeded steps."""
    ds = cnmp.Dataset.builtin("reach")
    return cnmp.train(ds, steps=3000, seed=1, validate_every=3000, progress=False)


def start_state():
    ds = cnmp.Dataset.builtin("reach")
    return ds.demo(0)["values"][0] + 0.05


def min_jerk(x):
    x = min(max(x, 0.0), 1.0)
    return x**3 * (10 - 15 * x + 6 * x * x)


def drive(ex, q, push=None, speed_at=None, measured=None):
    """Runs `ex` on an ideal arm from `q`; `push` = (t0, joint, delta, secs)
    moves that joint along a minimum-jerk profile whatever it is sent.
    Returns the setpoints sent and the states read, per tick."""
    sent, read = [], []
    cmd = ex.start(q)
    t = 0.0
    pushed_from = None
    while not ex.done:
        sent.append(cmd.copy())
        t += PERIOD
        q = cmd.copy()
        if push is not None:
            t0, j, delta, secs = push
            if t0 <= t <= t0 + secs:
                if pushed_from is None:
                    pushed_from = read[-1][j]
                q[j] = pushed_from + delta * min_jerk((t - t0) / secs)
        if measured is not None:
            q = measured(t, q)
        read.append(None if q is None else q.copy())
        if speed_at is not None and speed_at[0] <= t < speed_at[0] + PERIOD:
            ex.speed = speed_at[1]
        cmd = ex.step(t, q)
    return np.array(sent), np.array(read)


def test_a_push_is_absorbed_and_the_run_ends_at_the_goal(reach_model):
    ex = cnmp.Executor(reach_model, "ur10", duration=4.0, goal=GOAL)
    assert "Executor(joints=[shoulder_pan_joint" in repr(ex)
    sent, read = drive(ex, start_state(), push=(2.0, 2, 0.2, 0.54))
    assert np.abs(read[-1] - GOAL).max() < 0.02
    log = ex.log()
    n = len(log["time"])
    assert log["command"].shape == log["measured"].shape == (n, 6)
    assert log["phase"][-1] == 1.0 and np.all(np.diff(log["phase"]) >= 0)
    assert log["joint_names"][2] == "elbow_joint"
    assert log["behind"].count(True) > 0
    # After the push every setpoint is within one tick at the velocity
    # limit of the state it was computed from.
    limits = np.array([2.0944, 2.0944, 3.1416, 3.1416, 3.1416, 3.1416]) * PERIOD
    after = [i for i in range(1, n - 1) if log["time"][i] > 2.6]
    steps = np.abs(log["command"][[i + 1 for i in after]] - log["measured"][after])
    assert (steps <= limits).all()
    assert log["tracking_error"][after].max() < 0.01
    assert ex.velocity.shape == (6,)


def test_the_plan_and_open_loop_match(reach_model):
    closed = cnmp.Executor(reach_model, "ur10", duration=4.0, goal=GOAL)
    open_ = cnmp.Executor(reach_model, "ur10", duration=4.0, goal=GOAL, closed_loop=False)
    s1, _ = drive(closed, start_state())
    s2, _ = drive(open_, start_state())
    plan = closed.plan(np.linspace(0, 1, 11))
    assert plan.shape == (11, 6)
    assert np.abs(plan[-1] - GOAL).max() < 1e-6
    # On an ideal arm re-conditioning follows the plan (no drift).
    span = np.ptp(s2, axis=0)
    assert (np.abs(s1[: len(s2)] - s2[: len(s1)]).max(axis=0) < 0.01 * span).all()


def test_speed_can_change_at_any_tick(reach_model):
    ex = cnmp.Executor(reach_model, "ur10", duration=4.0, goal=GOAL)
    sent, read = drive(ex, start_state(), speed_at=(1.0, 2.0))
    assert ex.speed == 2.0
    assert len(sent) * PERIOD < 3.0
    assert np.abs(read[-1] - GOAL).max() < 0.02
    with pytest.raises(ValueError, match="speed"):
        ex.speed = -1.0


@pytest.mark.parametrize(
    "bad, words",
    [
        (lambda t, q: np.where(np.arange(6) == 3, np.nan, q) if t > 1 else q, "joint `wrist_1_joint`: measured position is NaN"),
        (lambda t, q: None if t > 1 else q, "no joint state for 3 ticks"),
        (lambda t, q: q + np.where(np.arange(6) == 2, 0.1, 0.0) if t > 1 else q, "joint `elbow_joint`: measured state jumped"),
    ],
)
def test_faults_raise_execution_fault_naming_tick_and_joint(reach_model, bad, words):
    ex = cnmp.Executor(reach_model, "ur10", duration=4.0, goal=GOAL)
    with pytest.raises(cnmp.ExecutionFault, match=words) as e:
        drive(ex, start_state(), measured=bad)
    assert e.value.tick >= 125 and e.value.time >= 1.0
    assert str(e.value).startswith(f"tick {e.value.tick} (t=")
    assert len(ex.log()["time"]) == e.value.tick
    assert not ex.done
    with pytest.raises(ValueError, match="stopped by a fault"):
        ex.step(10.0, start_state())


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(robot="ur11"), "unknown robot `ur11`"),
        (dict(goal=[0.0, 1.0]), "goal"),
        (dict(goal=[9.0, 0, 0, 0, 0, 0]), "goal"),
        (dict(via=[[0.5, 0.0]]), "via: 2 columns, expected 7"),
        (dict(duration=-1.0), "duration"),
        (dict(rate=0.0), "rate"),
        (dict(speed=50.0), "speed"),
        (dict(tp=[1.0]), "tp"),
        (dict(pass_through=0.0), "pass_through"),
    ],
)
def test_bad_settings_are_refused_naming_the_keyword(reach_model, kwargs, words):
    args = dict(robot="ur10", duration=4.0, goal=GOAL)
    args.update(kwargs)
    with pytest.raises(ValueError, match=words):
        cnmp.Executor(reach_model, **args)


def test_a_model_of_other_values_is_refused(updown_model):
    with pytest.raises(ValueError, match="not the joints of ur10"):
        cnmp.Executor(updown_model, "ur10", duration=1.0)


@settings(max_examples=10, deadline=None)
@given(st.lists(st.one_of(st.just(0.0), st.floats(0.25, 3.0)), min_size=1, max_size=4))
def test_the_phase_never_decreases_whatever_the_speed(reach_model, speeds):
    assume(any(s > 0 for s in speeds))
    ex = cnmp.Executor(reach_model, "ur10", duration=2.0, goal=GOAL)
    cmd = ex.start(start_state())
    t, phases = 0.0, []
    # At least a quarter of the speed on average: 32 s at most.
    for k in range(5000):
        if k % 50 == 0:
            ex.speed = speeds[(k // 50) % len(speeds)]
        t += PERIOD
        cmd = ex.step(t, cmd)
        phases.append(ex.phase)
        if ex.done:
            break
    assert ex.done and phases[-1] == 1.0
    assert all(b >= a for a, b in zip(phases, phases[1:]))
