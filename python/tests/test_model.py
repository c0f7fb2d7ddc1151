"""Model files, predictions, shapes and dtypes, and the CLI agreeing with
the package bit for bit."""

import csv
import pickle
import subprocess

import numpy as np
import pytest

import cnmp
from conftest import obs


def read_predict_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array(rows[1:], dtype=np.float64)
    return header, body


def test_properties(updown_model):
    m = updown_model
    assert (m.variant, m.d_y, m.d_tp) == ("both", 1, 1)
    assert m.names == ["y"]
    assert m.skills == {"up": [1.0], "down": [2.0]}
    assert "Model(" in repr(m) and "up" in repr(m)


def test_predict_shapes_and_owned_outputs(updown_model):
    mean, std = updown_model.predict(obs([0.0, 0.0]), tp=[1.0], phases=7)
    assert mean.shape == std.shape == (7, 1)
    assert mean.dtype == std.dtype == np.float64
    assert mean.flags.writeable and mean.flags.owndata is not None
    assert np.all(std > 0)
    mean[:] = 5.0  # the caller owns it
    again, _ = updown_model.predict(obs([0.0, 0.0]), tp=[1.0], phases=7)
    assert not np.allclose(again, 5.0)


def test_phases_as_array_and_skill_names(updown_model):
    ts = np.array([0.0, 0.25, 1.0])
    a, _ = updown_model.predict(obs([0.0, 0.0]), tp="up", phases=ts)
    b, _ = updown_model.predict(obs([0.0, 0.0]), tp=[1.0], phases=ts)
    np.testing.assert_array_equal(a, b)
    full, _ = updown_model.predict(obs([0.0, 0.0]), tp=[1.0], phases=5)
    np.testing.assert_array_equal(a[[0, 2]], full[[0, 4]])


def test_float32_and_strided_inputs_match(updown_model):
    base = np.array([[0.0, 0.0], [0.5, 0.3]])
    ref = updown_model.predict(base, tp=[1.0])
    f32 = updown_model.predict(base.astype(np.float32), tp=np.array([1.0], dtype=np.float32))
    wide = np.zeros((2, 4))
    wide[:, ::2] = base  # a non-contiguous view
    strided = updown_model.predict(wide[:, ::2], tp=[1.0])
    fortran = updown_model.predict(np.asfortranarray(base), tp=[1.0])
    listed = updown_model.predict(base.tolist(), tp=1.0)
    for other in (strided, fortran, listed):
        np.testing.assert_array_equal(ref[0], other[0])
        np.testing.assert_array_equal(ref[1], other[1])
    # float32 inputs are converted once: the values differ only where
    # float32 cannot hold them (0.3).
    np.testing.assert_allclose(ref[0], f32[0], rtol=1e-5, atol=1e-6)


def test_predict_many_matches_single_calls(updown_model):
    sets = [obs([0.0, 0.0]), obs([0.0, 0.1], [1.0, 0.4]), obs([0.5, 0.2])]
    tps = [[1.0], "down", [1.5]]
    means, stds = updown_model.predict_many(sets, tps=tps, phases=50)
    assert means.shape == stds.shape == (3, 50, 1)
    for i, (s, tp) in enumerate(zip(sets, tps)):
        m, sd = updown_model.predict(s, tp=tp, phases=50)
        np.testing.assert_allclose(means[i], m, rtol=0, atol=1e-12)
        np.testing.assert_allclose(stds[i], sd, rtol=0, atol=1e-12)


def test_pass_through_meets_observations(updown_model):
    o = obs([0.0, 0.02], [0.5, 0.3])
    mean, _ = updown_model.predict(o, tp=[1.0], phases=np.array([0.0, 0.5]), pass_through=0.1)
    np.testing.assert_allclose(mean[:, 0], [0.02, 0.3], atol=1e-9)


def test_predictions_pass_through_by_default_with_the_models_length(updown_model):
    m = updown_model
    # updown's demos of a skill differ by a constant offset: training
    # records the longest candidate length.
    assert m.pass_through == 2.0
    assert "pass_through=2" in repr(m)
    o = obs([0.0, 0.02], [0.5, 0.3])
    ts = np.array([0.0, 0.5, 1.0])
    mean, std = m.predict(o, tp=[1.0], phases=ts)
    np.testing.assert_allclose(mean[:2, 0], [0.02, 0.3], atol=1e-9)
    for same in ("auto", None, m.pass_through):
        np.testing.assert_array_equal(m.predict(o, tp=[1.0], phases=ts, pass_through=same)[0], mean)
    off, off_std = m.predict(o, tp=[1.0], phases=ts, pass_through="off")
    np.testing.assert_array_equal(m.predict(o, tp=[1.0], phases=ts, pass_through=0)[0], off)
    assert not np.allclose(off, mean, rtol=0, atol=1e-9)
    # The pass-through moves the means only.
    np.testing.assert_allclose(std, off_std, rtol=1e-12)
    # predict_many takes the same words.
    means, _ = m.predict_many([o, o], tps=[[1.0], [1.0]], phases=ts)
    np.testing.assert_allclose(means[0], mean, rtol=0, atol=1e-12)
    offs, _ = m.predict_many([o], tps=[[1.0]], phases=ts, pass_through="off")
    np.testing.assert_allclose(offs[0], off, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "call, exc, words",
    [
        (lambda m: m.predict(obs([0.0])), ValueError, "obs: 1 columns"),
        (lambda m: m.predict(np.zeros(2), tp=[1.0]), ValueError, "obs: expected a 2-D array"),
        (lambda m: m.predict(np.zeros((0, 2)), tp=[1.0]), ValueError, "obs: at least one"),
        (lambda m: m.predict(obs([0.0, np.nan]), tp=[1.0]), ValueError, "not finite"),
        (lambda m: m.predict(obs([1.5, 0.0]), tp=[1.0]), ValueError, "outside [0, 1]"),
        (lambda m: m.predict(obs([0.0, 0.0]), tp=[1.0, 2.0]), ValueError, "tp: 2 task parameters"),
        (lambda m: m.predict(obs([0.0, 0.0])), ValueError, "tp: 0 task parameters"),
        (lambda m: m.predict(obs([0.0, 0.0]), tp="sideways"), ValueError, "unknown skill"),
        (lambda m: m.predict(obs([0.0, 0.0]), tp=[1.0], phases=1), ValueError, "phases"),
        (lambda m: m.predict(obs([0.0, 0.0]), tp=[1.0], phases=10**12), ValueError, "phases is outside 2..=1000000"),
        (lambda m: m.predict(obs([0.0, 0.0]), tp=[1.0], phases=2**62), ValueError, "phases is outside 2..=1000000"),
        (lambda m: m.predict(obs([0.0, 0.0]), tp=[1.0], phases=[0.0, 2.0]), ValueError, "phases: entry 1"),
        (lambda m: m.predict(obs([0.0, 0.0]), tp=[1.0], pass_through=-1.0), ValueError, "pass_through"),
        (lambda m: m.predict(obs([0.0, 0.0]), tp=[1.0], pass_through="sideways"), ValueError, "pass_through: `sideways`"),
        (lambda m: m.predict(obs([0.0, 0.0]), tp=[1.0], pass_through=True), ValueError, "pass_through"),
        (lambda m: m.predict(obs([0.0, 0.0]), tp=[1.0], pass_through=[0.1]), ValueError, "pass_through"),
        (lambda m: m.predict_many([obs([0.0, 0.0])], tps=[[1.0]], pass_through=float("nan")), ValueError, "pass_through"),
        (lambda m: m.predict(obs([0.0, 1e200]), tp=[1.0]), ValueError, "beyond"),
        (lambda m: m.predict("0,0", tp=[1.0]), ValueError, "obs: expected an array of numbers"),
        (lambda m: m.predict(np.array([[0j, 0j]]), tp=[1.0]), ValueError, "dtype"),
        (lambda m: m.predict_many([obs([0.0, 0.0])], tps=[[1.0], [2.0]]), ValueError, "tps: 2 entries"),
        (lambda m: m.predict_many([obs([0.0, 0.0]), obs([0.0])], tps=[[1.0], [1.0]]), ValueError, "obs_sets[1]"),
    ],
)
def test_bad_inputs_raise_named_errors(updown_model, call, exc, words):
    with pytest.raises(exc) as e:
        call(updown_model)
    assert words in str(e.value)


def test_files_and_pickling(updown_model, tmp_path):
    path = tmp_path / "m.cnmp"
    updown_model.save(str(path))
    loaded = cnmp.Model.load(path)
    o = obs([0.0, 0.0])
    np.testing.assert_array_equal(updown_model.predict(o, tp=[1.0])[0], loaded.predict(o, tp=[1.0])[0])
    assert path.read_bytes() == updown_model.to_bytes()
    back = pickle.loads(pickle.dumps(updown_model))
    np.testing.assert_array_equal(updown_model.predict(o, tp=[2.0])[0], back.predict(o, tp=[2.0])[0])
    with pytest.raises(FileNotFoundError):
        cnmp.Model.load(tmp_path / "missing.cnmp")
    bad = tmp_path / "bad.cnmp"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    bad.write_bytes(bytes(data))
    with pytest.raises(cnmp.ModelError):
        cnmp.Model.load(bad)
    with pytest.raises(cnmp.ModelError):
        cnmp.Model.from_bytes(b"not a model at all")
    assert issubclass(cnmp.ModelError, ValueError)


def test_cli_model_predicts_the_same_in_python(cli, tmp_path):
    model = tmp_path / "cli.cnmp"
    subprocess.run(
        [str(cli), "train", "--dataset", "updown", "--steps", "600", "--width", "16",
         "--validate-every", "300", "--seed", "5", "--out", str(model), "--quiet"],
        check=True, capture_output=True,
    )
    out = tmp_path / "p.csv"
    m = cnmp.Model.load(model)
    # The default (the model's own pass-through), off, and a length given.
    for flag, kwarg in [([], None), (["--pass-through", "off"], "off"), (["--pass-through", "0.3"], 0.3)]:
        subprocess.run(
            [str(cli), "predict", "--model", str(model), "--obs", "0,0.01;0.6,0.3", "--tp", "1",
             "--steps", "33", "--out", str(out)] + flag,
            check=True, capture_output=True,
        )
        header, body = read_predict_csv(out)
        assert header == ["t", "y_mean", "y_std"]
        mean, std = m.predict(obs([0.0, 0.01], [0.6, 0.3]), tp=[1.0], phases=33, pass_through=kwarg)
        np.testing.assert_array_equal(body[:, 0], np.linspace(0, 1, 33))
        np.testing.assert_array_equal(body[:, 1], mean[:, 0])  # bit for bit
        np.testing.assert_array_equal(body[:, 2], std[:, 0])


def test_python_model_predicts_the_same_in_the_cli(cli, updown_model, tmp_path):
    model = tmp_path / "py.cnmp"
    updown_model.save(model)
    out = tmp_path / "p.csv"
    subprocess.run(
        [str(cli), "predict", "--model", str(model), "--obs", "0,0", "--tp", "2",
         "--steps", "20", "--out", str(out)],
        check=True, capture_output=True,
    )
    _, body = read_predict_csv(out)
    mean, std = updown_model.predict(obs([0.0, 0.0]), tp=[2.0], phases=20)
    np.testing.assert_array_equal(body[:, 1], mean[:, 0])
    np.testing.assert_array_equal(body[:, 2], std[:, 0])
    ev = subprocess.run(
        [str(cli), "eval", "--model", str(model), "--dataset", "updown", "--json"],
        check=True, capture_output=True, text=True,
    )
    import json

    assert json.loads(ev.stdout.strip().splitlines()[-1]) == updown_model.evaluate(
        cnmp.Dataset.builtin("updown")
    )


def test_single_precision_is_close(updown_model):
    o = obs([0.0, 0.1], [0.5, 0.3])
    m64, s64 = updown_model.predict(o, tp=[1.0])
    m32, s32 = updown_model.predict(o, tp=[1.0], precision="f32")
    assert m32.dtype == np.float64
    np.testing.assert_allclose(m32, m64, atol=1e-5)
    np.testing.assert_allclose(s32, s64, atol=1e-5)
    many, _ = updown_model.predict_many([o, o], tps=[[1.0], [1.0]], precision="f32")
    np.testing.assert_array_equal(many[0], m32)
    with pytest.raises(ValueError, match="precision"):
        updown_model.predict(o, tp=[1.0], precision="f16")


def test_predict_releases_the_gil(updown_model):
    import threading
    import time

    count = [0]
    running = threading.Event()
    done = threading.Event()

    def counter():
        running.set()
        while not done.is_set():
            count[0] += 1
            time.sleep(0.001)

    t = threading.Thread(target=counter)
    t.start()
    running.wait()
    before = count[0]
    start = time.perf_counter()
    # A long query grid, so that the call takes a while.
    updown_model.predict(obs([0.0, 0.5]), tp=[1.0], phases=500_000)
    elapsed = time.perf_counter() - start
    during = count[0] - before
    done.set()
    t.join()
    # With the GIL held the counter could not run while predicting.
    assert elapsed >= 0.05, elapsed
    assert during > 10, (during, elapsed)
