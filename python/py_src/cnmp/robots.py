"""Kinematics and the safety check of the UR10 and the Baxter's arms
("ur10", "baxter-left", "baxter-right"), on NumPy arrays."""

from ._cnmp import robots as _robots

fk = _robots.fk
ik = _robots.ik
check = _robots.check
joint_names = _robots.joint_names

__all__ = ["fk", "ik", "check", "joint_names"]
