"""Type stubs of cnmp.robots."""

import os
from typing import Optional, Union, final

import numpy as np
import numpy.typing as npt

__all__ = ["Arm", "fk", "ik", "check", "joint_names"]

@final
class Arm:
    """A serial chain of a URDF file from ``base`` to ``tip`` (defaults: the
    root, and the one leaf reached through the most movable joints), or a
    built-in arm by name. ``acceleration`` (rad/s^2) sets every joint's
    acceleration limit. Untrusted URDF velocity limits are warned about."""

    def __new__(
        cls,
        robot: Union[str, os.PathLike[str]],
        base: Optional[str] = None,
        tip: Optional[str] = None,
        acceleration: Optional[float] = None,
    ) -> Arm: ...
    def fk(self, joints: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Joints (P, dof) or (dof,) in rad -> poses (P, 7) or (7,): x, y, z, qx, qy, qz, qw."""
    def ik(self, poses: npt.ArrayLike, seed: Optional[npt.ArrayLike] = None) -> npt.NDArray[np.float64]:
        """Poses (P, 7) or (7,) -> joints (P, dof) or (dof,), each solved from the previous one."""
    def check(
        self,
        joints: npt.ArrayLike,
        times: npt.ArrayLike,
        current: Optional[npt.ArrayLike] = None,
        max_step: float = ...,
    ) -> None:
        """Raises cnmp.UnsafeTrajectory naming the point and the URDF joint."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def limits(self) -> dict[str, npt.NDArray[np.float64]]:
        """lower, upper (inf for continuous joints), velocity, acceleration."""
    @property
    def limit_notes(self) -> list[str]: ...
    @property
    def home(self) -> npt.NDArray[np.float64]: ...
    @property
    def dof(self) -> int: ...
    @property
    def base(self) -> str: ...
    @property
    def tip(self) -> str: ...
    @property
    def closed_form_ik(self) -> bool:
        """Whether `ik` is in closed form (a UR geometry); else damped least squares."""
    @property
    def name(self) -> str: ...

_Robot = Union[Arm, str, os.PathLike[str]]

def fk(robot: _Robot, joints: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Joints (P, dof) in rad -> poses (P, 7): x, y, z, qx, qy, qz, qw."""

def ik(robot: _Robot, poses: npt.ArrayLike, seed: Optional[npt.ArrayLike] = None) -> npt.NDArray[np.float64]:
    """Poses (P, 7) -> joints (P, dof), each solved from the previous one."""

def check(
    robot: _Robot,
    joints: npt.ArrayLike,
    times: npt.ArrayLike,
    current: Optional[npt.ArrayLike] = None,
    max_step: float = ...,
) -> None:
    """Raises cnmp.UnsafeTrajectory naming the point and joint."""

def joint_names(robot: _Robot) -> list[str]:
    """Joint names of the robot."""
