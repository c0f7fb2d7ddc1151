"""Type stubs of cnmp.robots."""

from typing import Optional

import numpy as np
import numpy.typing as npt

def fk(robot: str, joints: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Joints (P, dof) in rad -> poses (P, 7): x, y, z, qx, qy, qz, qw."""

def ik(robot: str, poses: npt.ArrayLike, seed: Optional[npt.ArrayLike] = None) -> npt.NDArray[np.float64]:
    """Poses (P, 7) -> joints (P, dof), each solved from the previous one."""

def check(
    robot: str,
    joints: npt.ArrayLike,
    times: npt.ArrayLike,
    current: Optional[npt.ArrayLike] = None,
    max_step: float = 0.15,
) -> None:
    """Raises cnmp.UnsafeTrajectory naming the point and joint."""

def joint_names(robot: str) -> list[str]:
    """Joint names of the robot."""
