"""Orientation groups through arrays: loading normalises and aligns signs,
predictions are unit quaternions, the metrics give angles, and the CLI and
the package give the same pose predictions bit for bit."""

import csv
import json
import subprocess

import numpy as np
import pytest

import cnmp

NAMES = ["x", "qx", "qy", "qz", "qw"]


def quat_z(angle):
    """Rotations about z (with a small tilt about x), scalar last."""
    half = 0.5 * angle
    q = np.stack([0.05 * np.ones_like(angle), np.zeros_like(angle), np.sin(half), np.cos(half)], axis=-1)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def pose_demos(flip=False, n=40):
    demos = []
    for k in range(3):
        s = np.linspace(0.0, 1.0, n)
        q = quat_z(0.3 + 1.2 * s + 0.1 * k)
        if flip:
            q[10 + 5 * k : 25 + 3 * k] *= -1.0
        demos.append(np.column_stack([s * (1.0 + 0.1 * k), q]))
    return demos


def test_from_arrays_aligns_signs_and_counts_flips():
    clean = cnmp.Dataset.from_arrays(pose_demos(), names=NAMES, orientations=[["qx", "qy", "qz", "qw"]])
    flipped = cnmp.Dataset.from_arrays(pose_demos(True), names=NAMES, orientations=[["qx", "qy", "qz", "qw"]])
    assert clean.orientations == [["qx", "qy", "qz", "qw"]]
    assert clean.flipped == 0
    assert flipped.flipped == 15 + 13 + 11
    for i in range(3):
        np.testing.assert_allclose(flipped.demo(i)["values"], clean.demo(i)["values"], rtol=0, atol=1e-15)
    bad = pose_demos()
    bad[1][4, 1:] *= 0.3
    with pytest.raises(ValueError, match=r"demo `demo_1`, row 5, column `qx`.*norm"):
        cnmp.Dataset.from_arrays(bad, names=NAMES, orientations=[["qx", "qy", "qz", "qw"]])
    with pytest.raises(ValueError, match="orientation `qv` is not a value column"):
        cnmp.Dataset.from_arrays(pose_demos(), names=NAMES, orientations=[["qx", "qy", "qz", "qv"]])


@pytest.fixture(scope="module")
def pose_model():
    ds = cnmp.Dataset.from_arrays(pose_demos(True), names=NAMES, orientations=[["qx", "qy", "qz", "qw"]])
    return cnmp.train(ds, steps=400, seed=2, width=16, validate_every=200, progress=False)


def test_predictions_are_unit_quaternions_through_the_observation(pose_model):
    assert pose_model.orientations == [["qx", "qy", "qz", "qw"]]
    assert pose_model.d_y == 5
    assert pose_model.pose_weight > 0
    q0 = quat_z(np.array(0.9))
    # The observation given with the other sign: the same rotation.
    mean, std = pose_model.predict(np.array([[0.0, 0.2, *(-q0)]]), phases=25)
    norms = np.linalg.norm(mean[:, 1:], axis=1)
    np.testing.assert_allclose(norms, 1.0, rtol=0, atol=1e-12)
    # Met at the start (the geodesic angle from the dot product, which
    # loses digits near 0: the Rust tests check 1e-9 rad exactly).
    dot = abs(float(mean[0, 1:] @ q0))
    assert 2 * np.arccos(min(1.0, dot)) < 1e-6
    # One angle (radians) in the group's four columns.
    assert np.all(std[:, 1:] == std[:, 1:2])
    report = pose_model.evaluate(
        cnmp.Dataset.from_arrays(pose_demos(), names=NAMES, orientations=[["qx", "qy", "qz", "qw"]])
    )
    group = report["demonstrated"]["-"]["orientation"]["qx"]
    assert 0 <= group["mean"] <= group["rms"] < 0.5


def test_a_pose_plan_reports_its_pose_junction(pose_model):
    """The default junction of a pose model is a pose distance, reported
    as such (not as an unknown source), with the skills whose start region
    it checks."""
    demo = pose_demos()[1]
    skills = {"move": []}
    p = cnmp.plan(pose_model, demo[0], goal=demo[-1], tol=0.3, depth=1, skills=skills)
    j = p["junction"]
    assert j["source"] == "default" and j["fraction"] == 0.1, j
    assert 0 < j["pose_distance"] < 0.2, j
    assert j["start_regions"] == len(pose_model.skills), j
    off = cnmp.plan(pose_model, demo[0], goal=demo[-1], tol=0.3, depth=1, skills=skills, prune=["none"])
    assert off["junction"] == {"source": "none"}, off["junction"]


def write_folder(folder, demos):
    folder.mkdir()
    for i, d in enumerate(demos):
        with open(folder / f"d{i}.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["t"] + NAMES)
            for j, row in enumerate(d):
                w.writerow([j] + [repr(float(v)) for v in row])
    (folder / "dataset.toml").write_text(
        'orientation = [["qx", "qy", "qz", "qw"]]\n'
        + "".join(f'[[demo]]\nfile = "d{i}.csv"\n' for i in range(len(demos)))
    )


def test_cli_and_python_give_the_same_pose_predictions(cli, tmp_path):
    data = tmp_path / "poses"
    write_folder(data, pose_demos(True))
    model = tmp_path / "pose.cnmp"
    out = subprocess.run(
        [str(cli), "train", "--data", str(data), "--steps", "300", "--width", "16",
         "--validate-every", "150", "--seed", "4", "--out", str(model), "--quiet", "--json"],
        check=True, capture_output=True, text=True,
    )
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    assert summary["flipped"] == 15 + 13 + 11
    assert summary["orientations"] == [["qx", "qy", "qz", "qw"]]
    m = cnmp.Model.load(model)
    q0 = quat_z(np.array(0.5))
    pred = tmp_path / "p.csv"
    obs_text = "0," + ",".join(repr(float(v)) for v in [0.1, *q0])
    for flag, kwarg in [([], None), (["--pass-through", "off"], "off")]:
        subprocess.run(
            [str(cli), "predict", "--model", str(model), "--obs", obs_text, "--steps", "17", "--out", str(pred)]
            + flag,
            check=True, capture_output=True,
        )
        with open(pred, newline="") as f:
            rows = list(csv.reader(f))
        body = np.array(rows[1:], dtype=np.float64)
        mean, std = m.predict(np.array([[0.0, 0.1, *q0]]), phases=17, pass_through=kwarg)
        np.testing.assert_array_equal(body[:, 1::2], mean)  # bit for bit
        np.testing.assert_array_equal(body[:, 2::2], std)
        np.testing.assert_allclose(np.linalg.norm(mean[:, 1:], axis=1), 1.0, rtol=0, atol=1e-12)
    ev = subprocess.run(
        [str(cli), "eval", "--model", str(model), "--data", str(data), "--json"],
        check=True, capture_output=True, text=True,
    )
    assert json.loads(ev.stdout.strip().splitlines()[-1]) == m.evaluate(cnmp.Dataset.from_dir(data))
