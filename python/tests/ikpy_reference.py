"""ikpy (PyPI `ikpy`) as a reference inverse-kinematics solver for an arm
of a URDF file: its chain from the arm's base link to its tip link, and a
solve of one pose. Shared by tests/test_urdf_arms.py and bench_arms.py.

ikpy follows a URDF's first child joint unless the path is spelled out
(`base_elements`): on the Panda that is the self-collision twin
`panda_link0_sc_joint`, on Baxter the head. `chain` spells the whole
path, link, joint, link, ..., tip, read from the file's <joint>s.
"""

import warnings
import xml.etree.ElementTree as ET

import numpy as np


def element_path(urdf, base, tip):
    """[base, joint, link, ..., tip]: the URDF's path from `base` to `tip`."""
    parent_of = {}
    for j in ET.parse(str(urdf)).getroot().iter("joint"):
        parent = j.find("parent")
        child = j.find("child")
        if parent is not None and child is not None:
            parent_of[child.attrib["link"]] = (j.attrib["name"], parent.attrib["link"])
    path = [tip]
    while path[-1] != base:
        if path[-1] not in parent_of:
            raise ValueError(f"{urdf}: `{tip}` is not below `{base}`")
        joint, parent = parent_of[path[-1]]
        path += [joint, parent]
    return path[::-1]


def chain(urdf, base, tip, joint_names):
    """ikpy's chain from `base` to `tip`, and the indices of its links that
    are the arm's joints `joint_names` (in that order)."""
    import ikpy.chain

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c = ikpy.chain.Chain.from_urdf_file(
            str(urdf), base_elements=element_path(urdf, base, tip), last_link_vector=None
        )
        mask = [link.joint_type != "fixed" and link.name in joint_names for link in c.links]
        c = ikpy.chain.Chain(c.links, active_links_mask=mask)
    movable = [i for i, link in enumerate(c.links) if link.name in joint_names]
    names = [c.links[i].name for i in movable]
    if names != list(joint_names):
        raise ValueError(f"ikpy's chain has joints {names}, the arm {list(joint_names)}")
    return c, movable


def frame(pose):
    """The 4x4 matrix of a pose (x, y, z, qx, qy, qz, qw)."""
    x, y, z, w = pose[3:]
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = pose[:3]
    return m


def solve(c, movable, pose, seed):
    """ikpy's joints for `pose` (position and full orientation) from `seed`."""
    q = np.zeros(len(c.links))
    q[movable] = seed
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = c.inverse_kinematics_frame(frame(pose), initial_position=q, orientation_mode="all")
    return np.asarray(out)[movable]
