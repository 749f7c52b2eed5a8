"""URDF export of the robot, beside the MJCF export of :mod:`scaralab.verify.mjcf`.

The horizontal SCARA as the MJCF ``rigid`` model writes it, in the Unified Robot
Description Format that ROS, Pinocchio, yourdfpy, Drake and most robotics tools read:

==============  ===============================================================================
link            inertial
==============  ===============================================================================
``base_link``   none (fixed to the world)
``link1``       ``link1.mass`` at ``(link1.com, 0, 0)``, the full ``link1.inertia`` tensor
``link2``       the same for link 2, its frame at the end of link 1
``quill``       ``quill.mass``, the thin disk (I_zz/2, I_zz/2, I_zz) of ``quill.inertia_zz``
``tool``        ``tool.mass``, the disk of ``tool.inertia_zz``
``payload``     ``payload.mass`` at ``payload.offset`` along the tool's x, the disk of ``payload.inertia_zz``
==============  ===============================================================================

Joints: ``shoulder`` (revolute about z, at the base), ``elbow`` (revolute, at
``(link1.length, 0, 0)``), ``quill`` (prismatic along z at ``(link2.length, 0, 0)``,
``-quill.stroke`` to 0), ``wrist`` (revolute, ``limits.yaw``) and the fixed
``payload`` joint.  Revolute limits are ``limits.q1``/``limits.q2``/``limits.yaw``
[rad]; ``effort`` is the link-side peak torque (motor peak torque x gear ratio) and
``velocity`` the largest joint speed (motor speed / gear ratio) when the robot file
gives ``[drives.motor]``, else 0 with a comment (unknown).  Masses and
inertias are written exactly (URDF, unlike MuJoCo, takes a zero mass or a zero
principal moment, so no token regularisation), every float with all its digits.
The joint springs and servo of the flexible-joint models have no URDF element;
they are in the MJCF export.

References
----------
.. [1] URDF XML specification, http://wiki.ros.org/urdf/XML
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
from scaralab.outputs import OutputDir

__all__ = ["URDF_JOINTS", "robot_to_urdf", "write_urdf"]

#: The movable URDF joints in order: the coordinates q1, q2, z, yaw.
URDF_JOINTS = ("shoulder", "elbow", "quill", "wrist")


def _f(x: float) -> str:
    """Shortest round-trip text of a float (the file carries every bit)."""
    x = float(x)
    return "0" if x == 0.0 else repr(x)


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


def _disk(izz: float) -> np.ndarray:
    """A body known only by its moment about z: the thin disk (Izz/2, Izz/2, Izz), as in the MJCF."""
    return np.diag([0.5 * izz, 0.5 * izz, izz])


def _link(
    root: ET.Element,
    name: str,
    mass: float | None = None,
    com: tuple[float, float, float] = (0, 0, 0),
    tensor: Any = None,
) -> ET.Element:
    link = ET.SubElement(root, "link", name=name)
    if mass is not None:
        t = 0.5 * (np.asarray(tensor, dtype=float) + np.asarray(tensor, dtype=float).T)
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=_v(*com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=_f(mass))
        ET.SubElement(
            inertial,
            "inertia",
            ixx=_f(t[0, 0]),
            ixy=_f(t[0, 1]),
            ixz=_f(t[0, 2]),
            iyy=_f(t[1, 1]),
            iyz=_f(t[1, 2]),
            izz=_f(t[2, 2]),
        )
    return link


def _joint(
    root: ET.Element,
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz: tuple[float, float, float],
    limits: tuple[float, float] | None = None,
    effort: float | None = None,
    velocity: float | None = None,
) -> None:
    j = ET.SubElement(root, "joint", name=name, type=kind)
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link=child)
    ET.SubElement(j, "origin", xyz=_v(*xyz), rpy="0 0 0")
    if kind == "fixed":
        return
    ET.SubElement(j, "axis", xyz="0 0 1")
    if effort is None or velocity is None:
        j.append(ET.Comment(" effort and velocity unknown (no [drives.motor] in the robot file): written as 0 "))
    ET.SubElement(
        j, "limit", lower=_f(limits[0]), upper=_f(limits[1]), effort=_f(effort or 0.0), velocity=_f(velocity or 0.0)
    )


def robot_to_urdf(robot: Any) -> str:
    """The URDF text of ``robot``: the horizontal arm with its inertias, joint axes and limits.

    Parameters
    ----------
    robot : Scara
        The robot (SI): links, quill, tool, payload, limits and (optionally) motor data.

    Returns
    -------
    str
        The XML text (module docstring for its links and joints).

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> text = robot_to_urdf(Scara.paper())
    >>> '<joint name="elbow" type="revolute">' in text and '<mass value="1.0" />' in text
    True
    """
    root = ET.Element("robot", name=robot.name or "scara")
    root.append(ET.Comment(f" written by scaralab from the robot {robot.name!r}: SI units, angles in rad "))
    l1, l2, q, t, p = robot.link1, robot.link2, robot.quill, robot.tool, robot.payload
    effort = robot.drives.peak_torque_link
    speed = robot.drives.max_joint_speed
    _link(root, "base_link")
    _link(root, "link1", l1.mass, (l1.com, 0.0, 0.0), l1.inertia)
    _link(root, "link2", l2.mass, (l2.com, 0.0, 0.0), l2.inertia)
    _link(root, "quill", q.mass, (0.0, 0.0, 0.0), _disk(q.inertia_zz))
    _link(root, "tool", t.mass, (0.0, 0.0, 0.0), _disk(t.inertia_zz))
    _link(root, "payload", p.mass, (0.0, 0.0, 0.0), _disk(p.inertia_zz))
    _joint(
        root,
        "shoulder",
        "revolute",
        "base_link",
        "link1",
        (0.0, 0.0, 0.0),
        robot.limits.q1,
        None if effort is None else effort[0],
        None if speed is None else speed[0],
    )
    _joint(
        root,
        "elbow",
        "revolute",
        "link1",
        "link2",
        (l1.length, 0.0, 0.0),
        robot.limits.q2,
        None if effort is None else effort[1],
        None if speed is None else speed[1],
    )
    _joint(root, "quill", "prismatic", "link2", "quill", (l2.length, 0.0, 0.0), (-q.stroke, 0.0))
    _joint(root, "wrist", "revolute", "quill", "tool", (0.0, 0.0, 0.0), robot.limits.yaw)
    _joint(root, "payload", "fixed", "tool", "payload", (p.offset, 0.0, 0.0))
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_urdf(robot: Any, path: str | Path, *, make_folder: bool = False) -> Path:
    """Write the URDF of ``robot`` to ``path`` atomically; an existing file only if scaralab wrote it.

    ``path`` is checked before the text is built, as :func:`scaralab.verify.mjcf.write_mjcf` does.

    Parameters
    ----------
    robot : Scara
        The robot.
    path : str or Path
        The URDF file (not a directory).
    make_folder : bool
        Create the folder of ``path`` (and its parents) if missing.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    OutputError
        If the folder is missing (without ``make_folder``) or cannot be written, or ``path``
        is a directory, a link, a special file or a file scaralab did not write.
    """
    p = Path(path)
    target = OutputDir(p.parent, "path", create=make_folder, names=[p.name])  # before any work
    target.write_text(p.name, robot_to_urdf(robot))
    target.commit()
    return p
