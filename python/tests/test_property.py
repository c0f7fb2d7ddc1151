"""Property tests over random shapes and values: the binding answers with
a result or a ValueError, never a crash, and agrees with itself."""

import numpy as np
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

import cnmp

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=300, deadline=None)
@given(
    shape=st.tuples(st.integers(0, 6), st.integers(0, 4)),
    data=st.data(),
    tp=st.one_of(st.none(), st.lists(floats, max_size=3), st.text(max_size=5)),
    phases=st.one_of(st.integers(-3, 40), st.lists(st.floats(-0.5, 1.5), max_size=5)),
)
def test_predict_never_crashes(updown_model, shape, data, tp, phases):
    obs = data.draw(hnp.arrays(np.float64, shape, elements=floats))
    try:
        mean, std = updown_model.predict(obs, tp=tp, phases=phases)
    except ValueError:
        return
    assert mean.shape == std.shape and mean.shape[1] == 1
    # Far outside the data (y = 293 for a model of values in [-0.3, 0.5])
    # the softplus of the std underflows to 0 with the default std floor
    # of 0: finite and never negative is what holds everywhere.
    assert np.all(np.isfinite(mean)) and np.all(np.isfinite(std)) and np.all(std >= 0)


@settings(max_examples=100, deadline=None)
@given(
    t=st.floats(0, 1),
    y=st.floats(-1, 1),
    dtype=st.sampled_from([np.float16, np.float32, np.float64, np.int32]),
)
def test_dtype_conversion_is_one_cast(updown_model, t, y, dtype):
    o = np.array([[t, y]]).astype(dtype)
    ref = updown_model.predict(o.astype(np.float64), tp=[1.0], phases=9)
    got = updown_model.predict(o, tp=[1.0], phases=9)
    np.testing.assert_array_equal(ref[0], got[0])


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 5),
    rows=st.integers(0, 5),
    cols=st.integers(0, 3),
    bad=st.booleans(),
)
def test_from_arrays_never_crashes(n, rows, cols, bad):
    demos = [np.random.default_rng(i).normal(size=(rows, cols)) for i in range(n)]
    if bad and rows and cols:
        demos[-1][0, 0] = np.nan
    try:
        ds = cnmp.Dataset.from_arrays(demos)
    except ValueError:
        return
    assert len(ds) == n and ds.d_y == cols
