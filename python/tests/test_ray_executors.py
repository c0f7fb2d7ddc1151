"""`cnmp.bench` without Ray: this process's threads and concurrent.futures
executors give, fold by fold, the numbers of `cnmp bench ... --json` bit for
bit at a fixed step count; the data and the datasets pickle; bad settings
are refused before any fold runs; `executor="ray"` without Ray is one line
saying what to install. (The Ray cluster's tests: test_ray_cluster.py.)"""

import concurrent.futures
import json
import pickle
import subprocess
import sys

import pytest

import cnmp
import cnmp.bench
from conftest import ROOT

LASA = ROOT / "data" / "lasa"
STEPS = 300


def timeless(v):
    """`v` without the seconds trained (the one field that is the clock's)."""
    if isinstance(v, dict):
        return {k: timeless(x) for k, x in v.items() if k not in ("seconds", "seconds_per_fold")}
    if isinstance(v, list):
        return [timeless(x) for x in v]
    return v


def cli_json(cli, *args):
    out = subprocess.run(
        [str(cli), "bench", *args, "--json"], capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def lasa_cli(cli):
    return cli_json(cli, "lasa", "--data", str(LASA), "--steps", str(STEPS))


@pytest.fixture(scope="module")
def lasa_data():
    return cnmp.bench.load_lasa(LASA)


def test_lasa_on_threads_is_the_cli_fold_by_fold(lasa_cli, lasa_data, capfd):
    out = cnmp.bench.lasa(lasa_data, steps=STEPS, jobs=2)
    assert timeless(out) == timeless(lasa_cli)
    assert [f["held_out"] for f in out["per_fold"]] == list(range(7))
    assert out["folds"] == 7 and out["steps_per_fold"] == STEPS
    err = capfd.readouterr().err
    # The progress line of the CLI, one per fold.
    assert "[7/7] Leaf_1 demo " in err, err
    assert err.count("/7] Leaf_1 demo ") == 7


def test_a_path_and_a_thread_pool_give_the_same_numbers(lasa_cli):
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        out = cnmp.bench.lasa(LASA, folds=[1, 4], steps=STEPS, executor=pool, progress=False)
    want = [f for f in lasa_cli["per_fold"] if f["held_out"] in (1, 4)]
    assert timeless(out["per_fold"]) == timeless(want)


def test_a_process_pool_gets_the_data_pickled_and_the_same_numbers(lasa_cli, lasa_data):
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        out = cnmp.bench.lasa(lasa_data, folds="0,6", steps=STEPS, executor=pool, progress=False)
    want = [f for f in lasa_cli["per_fold"] if f["held_out"] in (0, 6)]
    assert timeless(out["per_fold"]) == timeless(want)


def test_few_demos_is_the_cli(cli):
    want = cli_json(cli, "few-demos", "--data", str(LASA), "--steps", "200", "--folds", "0,2")
    got = cnmp.bench.few_demos(LASA, folds=[0, 2], steps=200, progress=False)
    assert timeless(got) == timeless(want)
    assert got["folds"] == 4 and len(got["per_set"]) == 2


def test_the_data_pickles_whole(lasa_data):
    back = pickle.loads(pickle.dumps(lasa_data))
    assert back.set_names == ["Leaf_1"] and len(back) == 1 and back.kind == "lasa"
    assert back.to_bytes() == lasa_data.to_bytes()
    ds = cnmp.Dataset.builtin("three-skills")
    again = pickle.loads(pickle.dumps(ds))
    assert repr(again) == repr(ds)
    assert again.to_bytes() == ds.to_bytes()
    with pytest.raises(ValueError, match="not a dataset"):
        cnmp.Dataset.from_bytes(b"{}")
    with pytest.raises(ValueError, match="not benchmark data"):
        cnmp.bench.BenchData.from_bytes(b"[1]")


def test_settings_are_refused_before_any_fold(lasa_data, capfd):
    cases = [
        (dict(folds=[9]), ValueError, "folds: shape `Leaf_1` has 7 demos, there is no demo 9"),
        (dict(lr=-1.0), ValueError, "lr"),
        (dict(jobs=0), ValueError, "jobs"),
        (dict(time_budget_per_fold=-2.0), ValueError, "time_budget_per_fold"),
        (dict(pass_through="sometimes"), ValueError, "pass_through"),
        (dict(margin=0.1), TypeError, "margin"),
        (dict(bogus=1), TypeError, "bogus"),
        (dict(executor="dask"), ValueError, "executor"),
        (dict(executor=3), TypeError, "executor"),
    ]
    for kwargs, kind, words in cases:
        with pytest.raises(kind, match=words):
            cnmp.bench.lasa(lasa_data, steps=10, **kwargs)
    with pytest.raises(ValueError, match="few_demos"):
        cnmp.bench.few_demos(lasa_data, steps=10)
    with pytest.raises(ValueError, match="nothing left to run"):
        cnmp.bench.few_demos(None, synthetic=False)
    with pytest.raises(FileNotFoundError):
        cnmp.bench.lasa(ROOT / "no-such-folder")
    assert "Leaf_1 demo" not in capfd.readouterr().err


def test_ray_missing_is_one_line_saying_what_to_install(lasa_data):
    code = (
        "import sys; sys.modules['ray'] = None\n"
        "import cnmp.bench\n"
        f"cnmp.bench.lasa({str(LASA)!r}, folds=[0], steps=5, executor='ray')\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode != 0
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("ImportError: ") and "pip install" in last and "[ray]" in last, last
    # Nothing ran before the refusal, and executor=None still works.
    assert "Leaf_1 demo" not in r.stderr
    code = "import sys; sys.modules['ray'] = None\nimport cnmp.tune\n"
    code += "cnmp.tune.search(cnmp.Dataset.builtin('updown'), {}, steps=5)\n"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert "pip install" in r.stderr.strip().splitlines()[-1], r.stderr
