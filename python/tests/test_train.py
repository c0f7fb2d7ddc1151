"""Datasets from arrays and folders, training with the CLI's settings,
seeds, the GIL, Ctrl-C and the callback."""

import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import cnmp

ROOT = pathlib.Path(__file__).resolve().parents[2]
LEAF = ROOT / "data" / "lasa" / "Leaf_1"


def line_demos():
    t = np.linspace(0, 1, 40)
    return [np.stack([a * t, a * t**2], axis=1) for a in (0.5, 1.0, 1.5)]


def test_builtin_sets():
    for name, d_y, d_tp in [("updown", 1, 1), ("three-skills", 1, 3), ("two-arms", 3, 8)]:
        ds = cnmp.Dataset.builtin(name)
        assert (ds.d_y, ds.d_tp) == (d_y, d_tp)
        assert len(ds) > 0 and len(ds.names) == d_y
    with pytest.raises(ValueError, match="unknown built-in dataset"):
        cnmp.Dataset.builtin("sideways")


def test_from_dir_reads_the_shipped_lasa_shape():
    ds = cnmp.Dataset.from_dir(str(LEAF))
    assert len(ds) == 7 and ds.names == ["x", "y"] and ds.d_tp == 0
    d = ds.demo(0)
    assert d["values"].shape == (d["phase"].shape[0], 2)
    assert d["phase"][0] == 0.0 and d["phase"][-1] == 1.0
    with pytest.raises(FileNotFoundError):
        cnmp.Dataset.from_dir(str(LEAF / "missing"))


def test_from_arrays_defaults_and_names():
    demos = line_demos()
    ds = cnmp.Dataset.from_arrays(
        demos,
        task_parameters=[[0.5], [1.0], [1.5]],
        skills=["slow", None, "fast"],
        validation=[False, True, False],
        names=["x", "y"],
        task_parameter_names=["speed"],
    )
    assert (len(ds), ds.d_y, ds.d_tp) == (3, 2, 1)
    assert ds.names == ["x", "y"] and ds.task_parameter_names == ["speed"]
    assert ds.skills == {"slow": [0.5], "fast": [1.5]}
    assert ds.demo(1)["validation"] and not ds.demo(-1)["validation"]
    np.testing.assert_array_equal(ds.demo(2)["values"], demos[2])
    plain = cnmp.Dataset.from_arrays(demos)
    assert plain.names == ["y0", "y1"] and plain.d_tp == 0
    np.testing.assert_allclose(plain.demo(0)["phase"], np.linspace(0, 1, 40))
    timed = cnmp.Dataset.from_arrays(demos, times=[np.linspace(2, 6, 40)] * 3)
    np.testing.assert_allclose(timed.demo(0)["phase"], np.linspace(0, 1, 40))


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(demos=[]), "at least one demo"),
        (dict(demos=[np.zeros(5)]), "demos[0]: expected a 2-D array"),
        (dict(demos=[np.zeros((1, 2))]), "demos[0]: 1 rows"),
        (dict(demos=[np.zeros((4, 2)), np.zeros((4, 3))]), "demos[1]: 3 value columns"),
        (dict(demos=[np.full((4, 1), np.inf)]), "demos[0]: non-finite value at row 0"),
        (dict(demos=[np.zeros((4, 1))], times=[np.arange(3.0)]), "times[0]"),
        (dict(demos=[np.zeros((4, 1))], times=[np.array([0, 2, 1, 3.0])]), "times[0]: time does not increase"),
        (dict(demos=[np.zeros((4, 1))], times=[np.array([0, 1, 1, 3.0])]), "times[0]: time does not increase (or is not a number) at entry 2"),
        (dict(demos=[np.zeros((4, 2))], names=["x", "x"]), "the name `x` is given to two dimensions"),
        (dict(demos=[np.zeros((4, 1))], task_parameters=[[1.0]], names=["a"], task_parameter_names=["a"]),
         "value 0 and task parameter 0"),
        (dict(demos=[np.zeros((4, 1))], task_parameters=[[1.0], [2.0]]), "task_parameters: 2 entries"),
        (dict(demos=[np.zeros((4, 1))] * 2, task_parameters=[[1.0], [1.0, 2.0]]), "task_parameters[1]"),
        (dict(demos=[np.zeros((4, 1))], names=["a", "b"]), "names: 2 names"),
        (dict(demos=[np.zeros((4, 1))], validation=[True]), "no training demo"),
    ],
)
def test_from_arrays_refuses_bad_input(kwargs, words):
    with pytest.raises(ValueError) as e:
        cnmp.Dataset.from_arrays(**kwargs)
    assert words in str(e.value)


def test_same_seed_same_model_and_options_apply():
    ds = cnmp.Dataset.from_arrays(line_demos(), task_parameters=[[0.5], [1.0], [1.5]])
    a = cnmp.train(ds, steps=300, seed=7, width=16, validate_every=100, progress=False)
    b = cnmp.train(ds, steps=300, seed=7, width=16, validate_every=100, progress=False)
    assert a.to_bytes() == b.to_bytes()
    c = cnmp.train(ds, steps=300, seed=8, width=16, validate_every=100, progress=False)
    assert a.to_bytes() != c.to_bytes()
    small = cnmp.train(ds, steps=10, width=8, batch=2, targets=3, lr=1e-2, schedule="constant",
                       augment="convex:0.5", normalise=False, variant="query-only", progress=False)
    assert small.variant == "query-only" and small.n_params < a.n_params
    # updown's demos are determined by their start: `auto` (the default)
    # adds no noise, so it trains exactly as an explicit 0 does; noise
    # given by hand changes the model (after enough steps that training
    # improves on the initial weights, which validation keeps otherwise).
    up = cnmp.Dataset.builtin("updown")
    auto = cnmp.train(up, steps=200, width=8, obs_noise="auto", progress=False)
    none = cnmp.train(up, steps=200, width=8, obs_noise=0.0, progress=False)
    noisy = cnmp.train(up, steps=200, width=8, obs_noise=0.3, progress=False)
    assert auto.evaluate(up) == none.evaluate(up) != noisy.evaluate(up)


@pytest.mark.parametrize(
    "kwargs, exc, words",
    [
        (dict(variant="sideways"), ValueError, "unknown variant"),
        (dict(batch=0), ValueError, "batch"),
        (dict(batch="four"), ValueError, "batch: `four` is not a whole number"),
        (dict(schedule="linear"), ValueError, "schedule: `linear`"),
        (dict(augment="mirror"), ValueError, "augment"),
        (dict(obs_noise="loud"), ValueError, "obs_noise: `loud` is not `auto` or a number"),
        (dict(obs_noise=-0.5), ValueError, "obs_noise"),
        (dict(start_obs=1.5), ValueError, "start_obs: `1.5` is not a probability in [0, 1]"),
        (dict(start_obs="often"), ValueError, "start_obs: `often` is not a number in [0, 1]"),
        (dict(precision="f16"), ValueError, "precision: "),
        (dict(width=0), ValueError, "width"),
        (dict(bogus=1), TypeError, "unexpected keyword argument 'bogus'"),
        (dict(resume="/nonexistent/ckpt"), FileNotFoundError, "/nonexistent/ckpt"),
    ],
)
def test_bad_settings(kwargs, exc, words):
    ds = cnmp.Dataset.builtin("updown")
    with pytest.raises(exc) as e:
        cnmp.train(ds, steps=5, progress=False, **kwargs)
    assert words in str(e.value)


def test_resume_adopts_the_checkpoints_network(tmp_path):
    # A checkpoint of a non-default network (width 16, query-only) resumes
    # without repeating either; naming another width is refused.
    ds = cnmp.Dataset.builtin("updown")
    ckpt = tmp_path / "run.ckpt"
    first = cnmp.train(ds, steps=20, width=16, variant="query-only", checkpoint=str(ckpt),
                       checkpoint_every=0, progress=False)
    resumed = cnmp.train(ds, steps=40, resume=str(ckpt), progress=False)
    assert resumed.variant == "query-only" and resumed.n_params == first.n_params
    with pytest.raises(ValueError):
        cnmp.train(ds, steps=40, width=32, resume=str(ckpt), progress=False)


def test_stub_lists_every_training_option():
    # The stub's keyword-only parameters of train() are the library's
    # training settings (the binding takes them by name from the library's
    # one list), so the stub cannot fall behind.
    import ast

    stub = ast.parse((ROOT / "python" / "py_src" / "cnmp" / "__init__.pyi").read_text())
    train = next(f for f in stub.body if isinstance(f, ast.FunctionDef) and f.name == "train")
    assert sorted(a.arg for a in train.args.kwonlyargs) == sorted(cnmp._cnmp.train_options())


def test_callback_sees_every_validation_and_can_stop_training():
    ds = cnmp.Dataset.builtin("updown")
    seen = []
    cnmp.train(ds, steps=300, width=16, validate_every=100, progress=False,
               callback=lambda step, loss, valid: seen.append((step, valid)))
    assert [s for s, _ in seen] == [0, 100, 200, 300]
    assert all(v >= 0 for _, v in seen)

    def boom(step, loss, valid):
        if step >= 100:
            raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        cnmp.train(ds, steps=100000, width=16, validate_every=100, progress=False, callback=boom)


def test_training_releases_the_gil():
    ds = cnmp.Dataset.builtin("updown")
    count = [0]
    done = threading.Event()

    def counter():
        while not done.is_set():
            count[0] += 1
            time.sleep(0.001)

    t = threading.Thread(target=counter)
    t.start()
    start = time.perf_counter()
    cnmp.train(ds, time_budget=1.0, width=32, progress=False)
    elapsed = time.perf_counter() - start
    done.set()
    t.join()
    # With the GIL held the counter could not run at all while training.
    assert elapsed >= 0.9
    assert count[0] > 100, count[0]


CTRL_C = """
import sys, cnmp
ds = cnmp.Dataset.builtin("updown")
print("ready", flush=True)
try:
    cnmp.train(ds, time_budget=60, progress=False, checkpoint=sys.argv[1])
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(7)
"""


def test_ctrl_c_raises_keyboard_interrupt_within_a_second(tmp_path):
    ckpt = tmp_path / "run.ckpt"
    p = subprocess.Popen([sys.executable, "-c", CTRL_C, str(ckpt)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.5)  # well inside training
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=10)
    took = time.perf_counter() - sent
    assert p.returncode == 7, out
    assert "interrupted" in out
    assert took < 1.0, took
    # The checkpoint holds the state at the interrupt and resumes.
    assert ckpt.exists()
    ds = cnmp.Dataset.builtin("updown")
    m = cnmp.train(ds, steps=10, progress=False, resume=str(ckpt))
    assert m.d_y == 1
