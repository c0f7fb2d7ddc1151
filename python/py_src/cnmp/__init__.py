"""Conditional Neural Movement Primitives: learn robot skills from a few
demonstrations in one network, then blend and chain them.

NumPy in, NumPy out; the work runs in the toolkit's Rust library (the same
code and model files as the ``cnmp`` command).

>>> import numpy as np, cnmp
>>> ds = cnmp.Dataset.builtin("updown")
>>> model = cnmp.train(ds, steps=2000, progress=False)
>>> mean, std = model.predict(np.array([[0.0, 0.0]]), tp=[1.0], phases=50)
>>> mean.shape, std.shape
((50, 1), (50, 1))
"""

from ._cnmp import (
    Dataset,
    ExecutionFault,
    Executor,
    Model,
    ModelError,
    TrainingError,
    UnsafeTrajectory,
    __version__,
    blend,
    plan,
    train,
)
from . import robots

__all__ = [
    "Dataset",
    "ExecutionFault",
    "Executor",
    "Model",
    "ModelError",
    "TrainingError",
    "UnsafeTrajectory",
    "blend",
    "plan",
    "robots",
    "train",
    "__version__",
]
