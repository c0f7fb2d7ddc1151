"""Shared fixtures: the `cnmp` binary of this checkout and small models."""

import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import cnmp

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cnmp_binary() -> pathlib.Path:
    """The `cnmp` command, built from this checkout when CNMP_BIN is unset."""
    env = os.environ.get("CNMP_BIN")
    if env:
        return pathlib.Path(env)
    subprocess.run(
        ["cargo", "build", "--quiet", "--release", "-p", "cnmp-cli"],
        cwd=ROOT,
        check=True,
    )
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "cnmp"


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    path = cnmp_binary()
    assert path.exists(), path
    return path


@pytest.fixture(scope="session")
def updown_model() -> cnmp.Model:
    """A small seeded model of the built-in updown set (a few seconds)."""
    ds = cnmp.Dataset.builtin("updown")
    return cnmp.train(ds, steps=1500, seed=3, width=32, validate_every=500, progress=False)


@pytest.fixture(scope="session")
def arms_model() -> cnmp.Model:
    # As the CLI test of the same plan: the defaults, 12,000 seeded steps.
    ds = cnmp.Dataset.builtin("two-arms")
    return cnmp.train(ds, steps=12000, progress=False)


def obs(*rows):
    return np.array(rows, dtype=np.float64)
