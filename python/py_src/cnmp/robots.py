"""Arms and their kinematics and safety check, on NumPy arrays: the
built-in "ur10", "baxter-left" and "baxter-right", or any serial chain of a
URDF file (``Arm("panda.urdf", tip="panda_link8")``). Every function takes
an ``Arm``, a built-in name or a URDF path."""

from ._cnmp import robots as _robots

Arm = _robots.Arm
fk = _robots.fk
ik = _robots.ik
check = _robots.check
joint_names = _robots.joint_names

__all__ = ["Arm", "fk", "ik", "check", "joint_names"]
