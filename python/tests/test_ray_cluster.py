"""`cnmp.bench` and `cnmp.tune` on a real Ray cluster of two nodes on this
machine (`ray start --head --num-cpus 1` and a second `ray start --address
... --num-cpus 1`, both on 127.0.0.1, stopped at the end, also on failure):
the LASA benchmark's folds, bit for bit, as `cnmp bench lasa --steps N
--json` and as `executor=None`, with tasks on both nodes; a worker killed
during a fold, retried, the same result; an 8-trial settings search whose
best trial reproduces its validation error.

Without Ray installed these tests skip, unless CNMP_REQUIRE_RAY is set
(python/ci/ray-test.sh sets it), where they fail."""

import json
import os
import pathlib
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

import pytest

# Ray 2.60's `ray start` asks for an authentication token, and every client
# of the cluster (the second node, this driver) for the token mode, which
# Ray reads when it is imported.
os.environ["RAY_AUTH_MODE"] = "token"

if os.environ.get("CNMP_REQUIRE_RAY"):
    import ray
else:
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install './python[ray]')")

import cnmp
import cnmp.bench
import cnmp.tune
from conftest import ROOT
from test_ray_executors import LASA, cli_json, timeless

STEPS = 300
# Long enough folds that a worker is killed while one runs.
KILL_STEPS = 3000


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ray_cli() -> str:
    exe = pathlib.Path(sys.executable).with_name("ray")
    return str(exe) if exe.exists() else "ray"


def _run(*args, timeout=180):
    r = subprocess.run([_ray_cli(), *args], capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0:
        raise RuntimeError(f"ray {' '.join(args)} failed ({r.returncode}): {r.stderr[-2000:]}")
    return r.stdout


@pytest.fixture(scope="module")
def cluster():
    """A head node and a worker node, one CPU each, on 127.0.0.1; the
    driver connected to it. Both stopped at the end, also on failure."""
    # A short root: Ray's socket paths must fit the 107 bytes of AF_UNIX.
    temp = tempfile.mkdtemp(prefix="cnmpray", dir="/tmp")
    port = _free_port()
    address = f"127.0.0.1:{port}"
    env_before = os.environ.get("RAY_ADDRESS")
    try:
        _run("get-auth-token", "--generate")
        _run(
            "start", "--head", "--num-cpus", "1", "--node-ip-address", "127.0.0.1",
            "--port", str(port), "--temp-dir", temp, "--dashboard-host", "127.0.0.1",
            "--dashboard-port", str(_free_port()), "--disable-usage-stats",
            "--object-store-memory", str(200 * 2**20),
        )
        _run(
            "start", "--address", address, "--num-cpus", "1",
            "--node-ip-address", "127.0.0.1", "--disable-usage-stats",
            "--object-store-memory", str(200 * 2**20),
        )
        os.environ["RAY_ADDRESS"] = address
        ray.init(address=address, log_to_driver=False)
        deadline = time.time() + 60
        while len([n for n in ray.nodes() if n["Alive"]]) < 2:
            assert time.time() < deadline, f"the second node did not join: {ray.nodes()}"
            time.sleep(0.5)
        yield address
    finally:
        try:
            ray.shutdown()
        finally:
            subprocess.run([_ray_cli(), "stop", "--force"], capture_output=True, timeout=120)
            if env_before is None:
                os.environ.pop("RAY_ADDRESS", None)
            else:
                os.environ["RAY_ADDRESS"] = env_before
            shutil.rmtree(temp, ignore_errors=True)


@pytest.fixture(scope="module")
def lasa_cli(cli):
    return cli_json(cli, "lasa", "--data", str(LASA), "--steps", str(STEPS))


def _fold_tasks():
    from ray.util.state import list_tasks

    return [t for t in list_tasks(limit=10000, detail=True) if t.name.startswith("cnmp-fold ")]


def test_lasa_on_two_nodes_is_the_cli_and_the_threads_bit_for_bit(cluster, lasa_cli, capfd):
    before = {t.task_id for t in _fold_tasks()}
    got = cnmp.bench.lasa(LASA, steps=STEPS, executor="ray")
    local = cnmp.bench.lasa(LASA, steps=STEPS, progress=False)
    assert timeless(got) == timeless(lasa_cli)
    assert timeless(got) == timeless(local)
    assert [f["held_out"] for f in got["per_fold"]] == list(range(7))
    err = capfd.readouterr().err
    assert err.count("/7] Leaf_1 demo ") == 7 and "[7/7] " in err, err
    # Tasks ran on both nodes, one fold per task.
    ours = []
    deadline = time.time() + 30
    while time.time() < deadline:
        ours = [t for t in _fold_tasks() if t.task_id not in before and t.state == "FINISHED"]
        if len(ours) >= 7:
            break
        time.sleep(0.5)
    assert len(ours) == 7, [(t.name, t.state) for t in ours]
    nodes = {t.node_id for t in ours}
    assert len(nodes) == 2, nodes
    assert {n["NodeID"] for n in ray.nodes() if n["Alive"]} == nodes


def _fold_workers():
    """The pids of the worker processes running a fold now (Ray titles a
    worker `ray::<task name>` while it runs one)."""
    out = subprocess.run(["ps", "-eo", "pid=,args="], capture_output=True, text=True).stdout
    return [int(line.split(None, 1)[0]) for line in out.splitlines() if "ray::cnmp-fold" in line]


def test_a_worker_killed_during_a_fold_is_retried_and_the_result_is_identical(cluster):
    want = cnmp.bench.lasa(LASA, folds=[0, 1, 2, 3], steps=KILL_STEPS, progress=False)
    result = {}

    def drive():
        try:
            result["out"] = cnmp.bench.lasa(
                LASA, folds=[0, 1, 2, 3], steps=KILL_STEPS, executor="ray", progress=False
            )
        except BaseException as e:  # handed to the test's thread
            result["error"] = e

    driver = threading.Thread(target=drive)
    driver.start()
    killed = None
    deadline = time.time() + 120
    while killed is None and time.time() < deadline and driver.is_alive():
        pids = _fold_workers()
        if pids:
            time.sleep(0.5)  # well inside the fold
            os.kill(pids[0], signal.SIGKILL)
            killed = pids[0]
        else:
            time.sleep(0.05)
    driver.join(timeout=600)
    assert killed is not None, "no fold's worker was seen running"
    assert not driver.is_alive()
    assert "error" not in result, result.get("error")
    assert timeless(result["out"]) == timeless(want)
    # The killed fold ran again: one task had a second attempt.
    retried = [t for t in _fold_tasks() if t.attempt_number > 0]
    assert retried, "no fold was retried"


def test_tune_search_of_8_trials_and_its_best_trial_reproduces(cluster, tmp_path):
    from ray import tune

    ds = cnmp.Dataset.builtin("updown")
    space = {"lr": tune.loguniform(3e-4, 3e-3), "width": tune.choice([16, 32]), "batch": tune.choice([2, 4])}
    result = cnmp.tune.search(
        ds, space, num_samples=8, steps=400, seed=5, validate_every=50,
        storage_path=tmp_path / "tune", name="updown",
    )
    assert len(result.trials) == 8
    assert all(t["error"] is None for t in result.trials), result.trials
    done = [t for t in result.trials if t["completed"]]
    assert done and all(t["step"] == 400 for t in done)
    # ASHA stopped some trials before their end.
    stopped = [t for t in result.trials if not t["completed"]]
    assert all(t["step"] < 400 for t in stopped)
    assert result.best_valid_mse == min(t["valid_mse"] for t in done)
    assert set(result.best_config) >= {"lr", "width", "batch", "steps", "seed", "validate_every"}
    assert list(result.table.columns)[:3] == ["lr", "width", "batch"]

    # The best trial's settings, trained again with the same seed here,
    # give its validation error exactly.
    seen = []
    again = cnmp.train(ds, progress=False, callback=lambda s, l, v: seen.append(v), **result.best_config)
    assert min(seen) == result.best_valid_mse
    # Its model was saved as a model file, loaded like any other: the same
    # network as the one trained here.
    model = result.model()
    assert model.to_bytes() == again.to_bytes()
    phases = 20
    import numpy as np

    obs = np.array([[0.0, 0.0]])
    m1, _ = model.predict(obs, tp=[1.0], phases=phases)
    m2, _ = again.predict(obs, tp=[1.0], phases=phases)
    np.testing.assert_array_equal(m1, m2)
