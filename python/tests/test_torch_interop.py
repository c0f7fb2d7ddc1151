"""Model files against the thesis's PyTorch reference (../shared/reference/
cnmp_torch.py): a model trained here loads into the reference's `CNMP`
module by `load_state_dict` (the same tensor names and shapes, strict), and
the reference's forward pass gives the package's predictions (mean and
softplus std, in data units through the file's normaliser).

The reference builds ReLU networks only; for the other activations the
test swaps the reference module's `nn.ReLU` layers for PyTorch's own
SiLU, tanh, softplus and tanh-approximated GELU, so every activation the
model file records is checked against PyTorch's definition of it.

Needs PyTorch (`pip install torch`) and ../shared; without either the
tests report themselves skipped, except under CNMP_REQUIRE_TORCH=1 (CI's
Python stage, `CNMP_TORCH=1 python/ci/test.sh`, installs PyTorch and sets
it), where their absence fails."""

import importlib.util
import json
import os
import struct
from pathlib import Path

import numpy as np
import pytest

import cnmp

if os.environ.get("CNMP_REQUIRE_TORCH") == "1":
    import torch  # CI installed it: its absence is a failure, not a skip
else:
    torch = pytest.importorskip("torch", reason="PyTorch is not installed: the reference interop is not checked")

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT.parent / "shared" / "reference" / "cnmp_torch.py"

# The model file's activation names and PyTorch's modules for them.
ACTIVATIONS = {
    "relu": lambda: torch.nn.ReLU(),
    "silu": lambda: torch.nn.SiLU(),
    "tanh": lambda: torch.nn.Tanh(),
    "softplus": lambda: torch.nn.Softplus(),
    "gelu-tanh": lambda: torch.nn.GELU(approximate="tanh"),
}


@pytest.fixture(scope="module")
def reference():
    if not REFERENCE.is_file() and os.environ.get("CNMP_REQUIRE_TORCH") != "1":
        pytest.skip(f"{REFERENCE} is absent: the PyTorch reference is not compared")
    spec = importlib.util.spec_from_file_location("cnmp_torch", REFERENCE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def tensors(path):
    """The file's tensors (float64, by name) and its metadata, read from
    the safetensors layout itself: an 8-byte little-endian header length,
    the JSON header, the data."""
    raw = Path(path).read_bytes()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8 : 8 + n])
    meta = header.pop("__metadata__", {})
    data = raw[8 + n :]
    out = {}
    for name, info in header.items():
        assert info["dtype"] == "F64", name
        lo, hi = info["data_offsets"]
        out[name] = torch.from_numpy(np.frombuffer(data[lo:hi], dtype="<f8").reshape(info["shape"]).copy())
    return out, meta


def reference_module(reference, activation, d_x, d_y, width):
    net = reference.CNMP(d_x, d_y, h=width).to(torch.float64)
    for seq in (net.encoder, net.decoder):
        for i, layer in enumerate(seq):
            if isinstance(layer, torch.nn.ReLU):
                seq[i] = ACTIVATIONS[activation]()
    return net


# The thesis's network (ReLU, no normalisation: the reference as it is)
# and a normalised network of every activation.
CASES = [("relu", True)] + [(a, False) for a in sorted(ACTIVATIONS)]


@pytest.mark.parametrize(
    ("activation", "thesis"), CASES, ids=[("thesis-" if t else "") + a for a, t in CASES]
)
def test_reference_module_loads_the_file_and_predicts_the_same(reference, tmp_path, activation, thesis):
    data = cnmp.Dataset.builtin("three-skills")
    kwargs = {"thesis": True} if thesis else {"activation": activation, "width": 32}
    model = cnmp.train(data, steps=300, seed=4, progress=False, **kwargs)
    path = tmp_path / "m.cnmp"
    model.save(path)
    weights, _ = tensors(path)
    shift = weights.pop("normaliser.shift")
    scale = weights.pop("normaliser.scale")
    if thesis:
        assert torch.equal(shift, torch.zeros_like(shift)) and torch.equal(scale, torch.ones_like(scale))

    d_x, d_y = 1 + model.d_tp, model.d_y
    width = weights["encoder.0.weight"].shape[0]
    net = reference_module(reference, activation, d_x, d_y, width)
    # Strict: every name and shape of the reference's state is in the file
    # and nothing else is.
    net.load_state_dict(weights, strict=True)

    rng = np.random.default_rng(0)
    phases = np.linspace(0.0, 1.0, 41)
    for skill, tp in model.skills.items():
        obs = np.column_stack([rng.uniform(0, 1, 3), rng.uniform(-0.5, 1.5, (3, d_y))])
        mean, std = model.predict(obs, tp=tp, phases=phases, pass_through="off")
        # The reference's inputs: x = [t, tp], the values normalised.
        tps = np.tile(tp, (len(obs), 1))
        y = (torch.from_numpy(obs[:, 1:]) - shift) / scale
        x_obs = torch.from_numpy(np.column_stack([obs[:, :1], tps]))
        target = torch.from_numpy(np.column_stack([phases, np.tile(tp, (len(phases), 1))]))
        with torch.no_grad():
            out = net(torch.cat([x_obs, y], 1), target)
        mu, sigma = out.chunk(2, -1)
        ref_mean = (mu * scale + shift).numpy()
        ref_std = (torch.nn.functional.softplus(sigma) * scale).numpy()
        np.testing.assert_allclose(mean, ref_mean, rtol=0, atol=1e-12 * max(1.0, np.abs(ref_mean).max()), err_msg=skill)
        np.testing.assert_allclose(std, ref_std, rtol=1e-10, atol=1e-300, err_msg=skill)
