"""Type stubs of the cnmp package (the compiled module cnmp._cnmp)."""

from collections.abc import Callable, Mapping, Sequence
from os import PathLike
from typing import Any, Optional, Union, final

import numpy as np
import numpy.typing as npt

from . import robots as robots

__version__: str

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

_ArrayLike = npt.ArrayLike
_F64Array = npt.NDArray[np.float64]
_TaskParameters = Union[None, str, float, Sequence[float], npt.ArrayLike]
_Phases = Union[int, npt.ArrayLike]

class ModelError(ValueError):
    """A model file (or model bytes) that is not a valid CNMP model."""

class UnsafeTrajectory(ValueError):
    """A joint trajectory the safety check refuses."""

    point: int
    joint: Optional[str]

class TrainingError(RuntimeError):
    """Training failed while running (the loss diverged)."""

class ExecutionFault(RuntimeError):
    """A fault that stopped a closed-loop run."""

    tick: int
    time: float
    joint: Optional[str]

@final
class Dataset:
    """Demonstrations sharing their dimensions and names."""

    @staticmethod
    def builtin(name: str) -> Dataset:
        """A built-in dataset: "updown", "three-skills", "two-arms" or "reach"."""
    @staticmethod
    def from_dir(path: Union[str, PathLike[str]], manifest: Optional[Union[str, PathLike[str]]] = None) -> Dataset:
        """A folder of CSV demos, with DIR/dataset.toml or `manifest`."""
    @staticmethod
    def from_arrays(
        demos: Sequence[_ArrayLike],
        times: Optional[Sequence[_ArrayLike]] = None,
        task_parameters: Optional[Sequence[Sequence[float]]] = None,
        skills: Optional[Sequence[Optional[str]]] = None,
        validation: Optional[Sequence[bool]] = None,
        names: Optional[Sequence[str]] = None,
        task_parameter_names: Optional[Sequence[str]] = None,
        orientations: Optional[Sequence[Sequence[str]]] = None,
    ) -> Dataset:
        """Demonstrations from (T_i, d_y) arrays in data units; `orientations`
        names groups of four value columns [x, y, z, w] that form unit quaternions."""
    def __len__(self) -> int: ...
    @property
    def orientations(self) -> list[list[str]]:
        """The orientation groups, each the value names [x, y, z, w]."""
    @property
    def flipped(self) -> int:
        """Rows whose quaternions loading negated."""
    @property
    def d_y(self) -> int:
        """Number of value dimensions."""
    @property
    def d_tp(self) -> int:
        """Number of task parameters."""
    @property
    def names(self) -> list[str]:
        """Names of the value dimensions."""
    @property
    def task_parameter_names(self) -> list[str]:
        """Names of the task parameters."""
    @property
    def skills(self) -> dict[str, list[float]]:
        """The skills the data names: name -> task parameters."""
    def demo(self, i: int) -> dict[str, Any]:
        """Demo i: "name", "phase", "values", "tp", "skill", "validation"."""
    def demos(self) -> list[dict[str, Any]]:
        """Every demo, as `demo` gives them."""
    def to_bytes(self) -> bytes:
        """The dataset as bytes (what pickling sends to another process)."""
    @staticmethod
    def from_bytes(data: bytes) -> Dataset:
        """A dataset from `to_bytes`, checked as any loaded one."""

@final
class Model:
    """A trained CNMP."""

    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> Model:
        """Loads a model file written by `cnmp train` or `Model.save`."""
    @staticmethod
    def from_bytes(data: bytes) -> Model:
        """A model from the bytes of a model file."""
    def save(self, path: Union[str, PathLike[str]]) -> None:
        """Saves the model atomically, in the CLI's format."""
    def to_bytes(self) -> bytes:
        """The bytes of the model file."""
    def predict(
        self,
        obs: _ArrayLike,
        tp: _TaskParameters = None,
        phases: Optional[_Phases] = None,  # None: 200
        pass_through: Union[float, str, None] = None,
        precision: str = ...,  # "f64"
    ) -> tuple[_F64Array, _F64Array]:
        """(mean, std), each (P, d_y), from (n, 1 + d_y) observations.

        The mean passes through the observations by default: None or
        "auto" bends it with a Gaussian kernel of the length training chose
        from the demos (`Model.pass_through`), a number uses that length,
        "off" or 0 gives the model as it is."""
    def predict_many(
        self,
        obs_sets: Sequence[_ArrayLike],
        tps: Optional[Sequence[_TaskParameters]] = None,
        phases: Optional[_Phases] = None,  # None: 200
        pass_through: Union[float, str, None] = None,
        precision: str = ...,  # "f64"
    ) -> tuple[_F64Array, _F64Array]:
        """(means, stds), each (B, P, d_y), in one batched call;
        `pass_through` as for `predict`."""
    def evaluate(self, dataset: Dataset) -> dict[str, dict[str, dict[str, Any]]]:
        """The thesis table, shaped as `cnmp eval --json`: per kind and task
        parameter "mse", "mae", "rmse" and "smoothness" ({"velocity_jump_ratio",
        "jerk_ratio"} of the roughest prediction against its demo, or None)."""
    @property
    def variant(self) -> str: ...
    @property
    def d_y(self) -> int: ...
    @property
    def d_tp(self) -> int: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def orientations(self) -> list[list[str]]:
        """The orientation groups, each the value names [x, y, z, w]."""
    @property
    def pose_weight(self) -> float:
        """The pose distance weight rho (value units per radian)."""
    @property
    def task_parameter_names(self) -> list[str]: ...
    @property
    def skills(self) -> dict[str, list[float]]: ...
    @property
    def n_params(self) -> int: ...
    @property
    def pass_through(self) -> float:
        """The kernel length `pass_through="auto"` uses: chosen from the
        training demos, or 0.1 for a model file that records none."""
    @property
    def obs_noise(self) -> Optional[float]:
        """The observation noise the model was trained with (a fraction of
        each dimension's std); None for a model file that records none."""
    @property
    def start_obs(self) -> Optional[float]:
        """The probability with which a training task observed its start
        first; None for a model file that records none."""

def train(
    dataset: Dataset,
    variant: Optional[str] = None,
    steps: Optional[int] = None,
    time_budget: Optional[float] = None,
    seed: int = 0,
    progress: bool = True,
    callback: Optional[Callable[[int, float, float], object]] = None,
    *,
    batch: Optional[int] = None,
    targets: Optional[int] = None,
    obs_max: Optional[int] = None,
    lr: Optional[float] = None,
    schedule: Optional[str] = None,
    normalise: Optional[bool] = None,
    augment: Optional[str] = None,
    obs_noise: Union[float, str, None] = None,
    start_obs: Optional[float] = None,
    width: Optional[int] = None,
    validate_every: Optional[int] = None,
    patience: Optional[int] = None,
    thesis: bool = False,
    precision: Optional[str] = None,
    activation: Optional[str] = None,
    phase_scale: Optional[Union[float, str]] = None,
    checkpoint: Optional[Union[str, PathLike[str]]] = None,
    checkpoint_every: Optional[float] = None,
    resume: Optional[Union[str, PathLike[str]]] = None,
) -> Model:
    """Trains a CNMP; the GIL is released and Ctrl-C raises KeyboardInterrupt."""

def blend(
    model: Model,
    conditions: Sequence[Mapping[str, Any]],
    schedule: str = ...,  # "linear"
    steps: int = 200,
    search: str = ...,  # "all-pairs"
    window: str = ...,  # "span"
    path: str = ...,  # "follow"
    pass_through: float = ...,  # 0.1
    weights: Optional[Sequence[float]] = None,
) -> dict[str, Any]:
    """A trajectory through conditions dict(t=, tp=, y=) of several skills."""

def plan(
    model: Model,
    start: _ArrayLike,
    goal: Optional[_ArrayLike] = None,
    goal_dims: Optional[Union[str, Mapping[str, float]]] = None,
    tol: float = 0.05,
    depth: int = 4,
    strategy: Optional[str] = None,
    prune: Optional[Sequence[str]] = None,
    constraints: Optional[Sequence[str]] = None,
    levels: Optional[Mapping[str, Sequence[float]]] = None,
    world_jump: Optional[float] = None,
    skills: Optional[Mapping[str, Sequence[float]]] = None,
    precision: str = ...,  # "f32"
    max_nodes: int = 10_000_000,
    steps: int = 200,
    junctions: Union[float, str] = ...,  # "auto"
) -> dict[str, Any]:
    """Chains the model's skills from `start` with a search tree."""

@final
class Executor:
    """A skill run tick by tick on an arm the caller reads and commands,
    re-conditioned on the measured joint state at every tick."""

    def __new__(
        cls,
        model: Model,
        robot: Union[str, PathLike[str], robots.Arm],
        duration: float,
        rate: Optional[float] = None,
        tp: _TaskParameters = None,
        goal: Optional[_ArrayLike] = None,
        via: Optional[_ArrayLike] = None,
        speed: float = 1.0,
        phase_stop: bool = True,
        closed_loop: bool = True,
        pass_through: Optional[float] = None,
    ) -> Executor: ...
    def start(self, measured: _ArrayLike, t: float = 0.0) -> _F64Array:
        """Starts at the arm's joints; returns the first setpoint."""
    def step(self, t: float, measured: Optional[_ArrayLike]) -> _F64Array:
        """One tick at time t (s) with the measured joints (None: none arrived); returns the next setpoint."""
    @property
    def speed(self) -> float:
        """The speed factor (settable at any tick, 0 to 10)."""
    @speed.setter
    def speed(self, value: float) -> None: ...
    @property
    def phase(self) -> float:
        """The phase now, in [0, 1]."""
    @property
    def done(self) -> bool:
        """Whether the run has ended."""
    @property
    def behind(self) -> bool:
        """Whether the arm fell behind at the last tick."""
    @property
    def velocity(self) -> _F64Array:
        """The last setpoint's velocity feed-forward (rad/s)."""
    @property
    def joint_names(self) -> list[str]:
        """The joint names, in the order of every array."""
    def plan(self, phases: _ArrayLike) -> _F64Array:
        """The open-loop plan at phases, (P, joints)."""
    def log(self) -> dict[str, Any]:
        """time, phase, command, measured, tracking_error, behind, joint_names."""
