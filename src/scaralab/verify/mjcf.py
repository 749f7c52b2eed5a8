"""MuJoCo (MJCF) models of the robot: the independent multibody engine of :mod:`scaralab.verify.suite`.

Four models, each the multibody counterpart of one of our equation sets:

=====================  ======================================================================
``rigid``              the horizontal arm of :mod:`scaralab.models.rigid_arm`: shoulder and elbow
                       hinges (z), the Z slide (quill) and the wrist hinge, the quill, tool and
                       payload as bodies, gravity along -z; no springs.
``flexible-joint``     the 2-DOF compliant-joint arm ("motors held"): shoulder and elbow hinges
                       with ``stiffness``, ``damping`` and ``springref`` = the pose; the Z and
                       wrist axes are braked, so the quill, tool and payload are welded to
                       link 2 (exactly the lumped tip of the linear model).
``flexible-joint-4dof`` the same with two-inertia drives: rotors N^2 J_m on their own hinges
                       under PD servo (hinge stiffness kp, damping kd), the gear springs as
                       fixed tendons link - motor.
``paper``              the physical system of eqs (13)-(16) of [1]: a double pendulum hanging
                       in the vertical x-z plane, gravity -z, point masses m1, m2 at mid-link
                       with rotary inertia m_i L_i^2 about their centres (see docs/models.md).
``pendulum``           the physically consistent double pendulum of Table 1: centre of mass at
                       ``com``, rotary inertia ``inertia_zz`` about it, the quill and tool at
                       the end of link 2 and the payload beyond it by its offset.
=====================  ======================================================================

MuJoCo refuses a moving body whose inertia has a zero principal moment
("inertia must have positive eigenvalues") and a moving body without mass.
Table 1's tensor ``[0.083 0 0; 0 0 0; 0 0 0.083]`` has a zero moment about the
link's long axis, and the default quill and tool are massless.  We represent them
with a *token* regularisation: a zero (or below :data:`_TOKEN_INERTIA` relative)
principal moment becomes the token max(``_TOKEN_INERTIA`` I_max, 1e-12 kg m^2),
along its own principal axis only; a massless quill or tool body that carries a joint gets
:data:`_TOKEN_MASS`.  For the horizontal arm neither changes anything we compare
beyond 1e-11 relative: rotations about z see only I_zz, which the long-axis
moment does not enter, and a token mass of 1e-12 kg at radius r <= a + b changes
M by at most 1e-12 (a + b)^2 kg m^2.  A tensor MuJoCo cannot take even so (the
triangle inequality I_a + I_b >= I_c, which MuJoCo enforces exactly, violated by
more than the token) is refused with a :class:`~scaralab.errors.ConfigError`
naming the field.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs (13)-(27), Table 1.
.. [2] MuJoCo XML reference, https://mujoco.readthedocs.io/en/stable/XMLreference.html
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.models.registry import ModelOptions
from scaralab.outputs import OutputDir

__all__ = [
    "robot_to_mjcf",
    "write_mjcf",
    "load_model",
    "layout",
]

_MJCF_MODELS = ("rigid", "flexible-joint", "flexible-joint-4dof", "paper", "pendulum")

_TOKEN_MASS = 1.0e-12  # [kg], a massless quill or tool body that carries a joint
_TOKEN_INERTIA = 1.0e-12  # relative to the largest principal moment
_ABS_INERTIA_FLOOR = 1.0e-12  # [kg m^2]; MuJoCo refuses principal moments below ~1e-14 as it computes them


@dataclass(frozen=True)
class _MjcfLayout:
    """How the MuJoCo coordinates of a model map to ours.

    Attributes
    ----------
    model : str
        One of :data:`_MJCF_MODELS`.
    joints : tuple of str
        MuJoCo joint names in qpos order.
    to_ours : ndarray, shape (nv, nv)
        T with ours = T @ mujoco: the identity for the horizontal arms (joint
        angles q1, q2, then the quill and wrist, or the motor angles), and
        ``[[1, 0], [1, 1]]`` for the pendulums, whose linear systems use absolute
        angles theta1, theta2 where MuJoCo's second hinge is relative.
    site : str
        Name of the site at the tool point (free end of link 2).
    """

    model: str
    joints: tuple[str, ...]
    to_ours: np.ndarray
    site: str = "tool"


def layout(model: str) -> _MjcfLayout:
    """The :class:`_MjcfLayout` of ``model``: its joint names and the map to our coordinates.

    Parameters
    ----------
    model : str
        One of :data:`_MJCF_MODELS`.

    Returns
    -------
    _MjcfLayout
        Joint names in qpos order, the map ``to_ours`` and the tool site.

    Raises
    ------
    ConfigError
        For an unknown model.

    Examples
    --------
    >>> layout("pendulum").to_ours.tolist()
    [[1.0, 0.0], [1.0, 1.0]]
    """
    _check_model(model)
    joints = {
        "rigid": ("shoulder", "elbow", "quill", "wrist"),
        "flexible-joint": ("shoulder", "elbow"),
        "flexible-joint-4dof": ("shoulder", "elbow", "motor1", "motor2"),
    }
    if model in joints:
        return _MjcfLayout(model, joints[model], np.eye(len(joints[model])))
    return _MjcfLayout(model, ("theta1", "phi2"), np.array([[1.0, 0.0], [1.0, 1.0]]))


def _check_model(model: str) -> None:
    if model in ("flexible-link", "flexible-link-4dof"):
        raise ConfigError(
            f"model: {model} is not exported to MuJoCo: MuJoCo represents bending links only "
            "approximately (composite/flexcomp), so no MJCF model matches ours; verify and export "
            "the flexible-joint models instead"
        )
    if model not in _MJCF_MODELS:
        raise ConfigError(f"model: MJCF export supports {', '.join(_MJCF_MODELS)} (got {model!r})")


def _f(x: float) -> str:
    """Shortest round-trip text of a float (so the XML carries every bit)."""
    x = float(x)
    return "0" if x == 0.0 else repr(x)


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


def _representable_inertia(name: str, tensor: Any) -> np.ndarray:
    """The inertia tensor [kg m^2] as MuJoCo can take it: token-regularised or refused.

    With the token t = max(``_TOKEN_INERTIA`` * I_max, 1e-12 kg m^2), principal
    moments below t are raised to t along their own principal axes (MuJoCo refuses
    moments below ~1e-14 kg m^2 as its eigen-solver computes them); a lamina
    (I_a + I_b = I_c) or a violation of the triangle inequality no larger than t
    gets a margin of t on its smallest moment, so that MuJoCo's rounding cannot
    turn it into a violation.  The tensor moves by at most 2 t.

    Parameters
    ----------
    name : str
        Field named in the error message, e.g. ``"link1.inertia"``.
    tensor : array_like [kg m^2], shape (3, 3)
        Inertia tensor about the centre of mass (symmetrised here).

    Returns
    -------
    ndarray [kg m^2], shape (3, 3)
        The tensor itself if MuJoCo can take it, otherwise the regularised one.

    Raises
    ------
    ConfigError
        If the triangle inequality is violated by more than the token (the robot
        accepts violations up to 1e-9 relative; MuJoCo accepts none).

    Examples
    --------
    >>> i = _representable_inertia("link1.inertia", [[0.083, 0, 0], [0, 0, 0], [0, 0, 0.083]])
    >>> float(i[2, 2]), bool(i[1, 1] > 0)
    (0.083, True)
    """
    arr = np.asarray(tensor, dtype=float)
    arr = 0.5 * (arr + arr.T)
    p, vecs = np.linalg.eigh(arr)
    token = max(_TOKEN_INERTIA * float(p.max()), _ABS_INERTIA_FLOOR)
    small = p < token
    p = np.where(small, token, p)
    order = np.argsort(p)
    deficit = p[order[2]] - p[order[0]] - p[order[1]]
    if deficit > token:
        raise ConfigError(
            f"{name}: MuJoCo requires the principal moments to satisfy I_a + I_b >= I_c exactly; "
            f"violated by {deficit:.3g} kg m^2 (more than the token {token:.3g})"
        )
    near_lamina = deficit > -token
    if near_lamina:
        # a lamina (I_a + I_b = I_c) or a violation within the token: keep a margin of one token
        # so that MuJoCo's own eigen-decomposition cannot round it into a violation
        p[order[0]] += deficit + token
    if not small.any() and not near_lamina:
        return arr
    out = (vecs * p) @ vecs.T
    return 0.5 * (out + out.T)


def _inertial(body: ET.Element, name: str, pos: tuple[float, float, float], mass: float, tensor: np.ndarray) -> None:
    t = _representable_inertia(name, tensor)
    ET.SubElement(
        body,
        "inertial",
        pos=_v(*pos),
        mass=_f(mass),
        fullinertia=_v(t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2]),
    )


def _disk(izz: float) -> np.ndarray:
    """A body known only by its moment about z: the thin disk (Izz/2, Izz/2, Izz)."""
    return np.diag([0.5 * izz, 0.5 * izz, izz])


def _header(
    robot: Any, model: str, timestep: float, integrator: str, gravity: tuple[float, float, float]
) -> ET.Element:
    root = ET.Element("mujoco", model=f"scaralab {model}: {robot.name}")
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ET.SubElement(root, "option", timestep=_f(timestep), integrator=integrator, gravity=_v(*gravity))
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", group="1", rgba="0.55 0.6 0.7 1")
    ET.SubElement(default, "site", size="0.01", rgba="0.9 0.2 0.2 1")
    return root


def _limit(joint: ET.Element, lo_hi: tuple[float, float], full: tuple[float, float]) -> None:
    if (lo_hi[0], lo_hi[1]) != (full[0], full[1]):
        joint.set("range", _v(*lo_hi))


def _horizontal(robot: Any, model: str, options: ModelOptions, timestep: float, integrator: str) -> ET.Element:
    root = _header(robot, model, timestep, integrator, (0.0, 0.0, -robot.gravity))
    world = ET.SubElement(root, "worldbody")
    l1, l2 = robot.link1, robot.link2
    a, b = l1.length, l2.length
    radius = 0.02 * max(a, b)
    ET.SubElement(
        world, "geom", name="base", type="cylinder", size=_v(2 * radius, 0.5 * radius), pos=_v(0, 0, -0.5 * radius)
    )
    flexible = model in ("flexible-joint", "flexible-joint-4dof")
    two_inertia = model == "flexible-joint-4dof"
    pose = (float(options.q1), float(options.q2))
    full = (-math.pi, math.pi)

    def arm_joint(body: ET.Element, name: str, i: int, limits: tuple[float, float]) -> None:
        j = ET.SubElement(body, "joint", name=name, type="hinge", axis="0 0 1")
        if two_inertia:
            return  # the gear spring is the tendon between link and motor
        if flexible:
            j.set("stiffness", _f(robot.joints.stiffness[i]))
            j.set("damping", _f(robot.joints.damping[i]))
            j.set("springref", _f(pose[i]))
        else:
            _limit(j, limits, full)

    link1 = ET.SubElement(world, "body", name="link1")
    arm_joint(link1, "shoulder", 0, robot.limits.q1)
    _inertial(link1, "link1.inertia", (l1.com, 0.0, 0.0), l1.mass, np.asarray(l1.inertia))
    ET.SubElement(link1, "geom", name="link1", type="capsule", fromto=_v(0, 0, 0, a, 0, 0), size=_f(radius))
    link2 = ET.SubElement(link1, "body", name="link2", pos=_v(a, 0, 0))
    arm_joint(link2, "elbow", 1, robot.limits.q2)
    _inertial(link2, "link2.inertia", (l2.com, 0.0, 0.0), l2.mass, np.asarray(l2.inertia))
    ET.SubElement(link2, "geom", name="link2", type="capsule", fromto=_v(0, 0, 0, b, 0, 0), size=_f(0.8 * radius))

    quill = ET.SubElement(link2, "body", name="quill", pos=_v(b, 0, 0))
    q, t, p = robot.quill, robot.tool, robot.payload
    if flexible:
        # Z and wrist braked: the tip bodies are welded to link 2, exactly the lumped tip.
        if q.mass > 0 or q.inertia_zz > 0:
            _inertial(quill, "quill", (0, 0, 0), q.mass, _disk(q.inertia_zz))
        tool = ET.SubElement(quill, "body", name="tool")
        if t.mass > 0 or t.inertia_zz > 0:
            _inertial(tool, "tool", (0, 0, 0), t.mass, _disk(t.inertia_zz))
    else:
        jz = ET.SubElement(quill, "joint", name="quill", type="slide", axis="0 0 1")
        if q.stroke > 0:
            jz.set("range", _v(-q.stroke, 0.0))
        _inertial(quill, "quill", (0, 0, 0), max(q.mass, _TOKEN_MASS), _disk(q.inertia_zz))
        tool = ET.SubElement(quill, "body", name="tool")
        jw = ET.SubElement(tool, "joint", name="wrist", type="hinge", axis="0 0 1")
        _limit(jw, robot.limits.yaw, full)
        _inertial(tool, "tool", (0, 0, 0), max(t.mass, _TOKEN_MASS), _disk(t.inertia_zz))
    ET.SubElement(
        quill, "geom", name="quill", type="cylinder", size=_v(0.5 * radius, 2 * radius), pos=_v(0, 0, -2 * radius)
    )
    ET.SubElement(tool, "site", name="tool")
    if p.mass > 0 or p.inertia_zz > 0:
        pay = ET.SubElement(tool, "body", name="payload", pos=_v(p.offset, 0, 0))
        _inertial(pay, "payload", (0, 0, 0), p.mass, _disk(p.inertia_zz))
        ET.SubElement(pay, "site", name="payload")
    if two_inertia:
        _motors(robot, world, root, pose, radius)
    if flexible:
        keyframe = ET.SubElement(root, "keyframe")
        ET.SubElement(keyframe, "key", name="pose", qpos=_v(*(pose + pose if two_inertia else pose)))
    return root


def _motors(robot: Any, world: ET.Element, root: ET.Element, pose: tuple[float, float], radius: float) -> None:
    """The two-inertia drives of ``flexible-joint-4dof``, referred to the link side.

    Each motor is a rotor of inertia N^2 J_m on its own hinge about z, drawn under the
    base: the linear model couples a rotor only to its own angle (the reduced
    two-inertia model; the rotor's carrier motion is neglected), so the rotor is not
    carried by the links.  Its centre of mass is on its axis and gravity along it, so
    its (nominal, 1 kg) mass enters nothing.  The PD servo is the hinge's
    ``stiffness`` kp and ``damping`` kd about ``springref`` = the pose; the gear is a
    fixed tendon link - motor with the joint ``stiffness`` and ``damping``.
    """
    d = robot.drives
    tendons = ET.Element("tendon")
    for i in range(2):
        body = ET.SubElement(world, "body", name=f"motor{i + 1}", pos=_v(0, 0, -(3 + 3 * i) * radius))
        ET.SubElement(
            body,
            "joint",
            name=f"motor{i + 1}",
            type="hinge",
            axis="0 0 1",
            stiffness=_f(d.kp[i]),
            damping=_f(d.kd[i]),
            springref=_f(pose[i]),
        )
        _inertial(body, f"drives.rotor_inertia[{i}]", (0, 0, 0), 1.0, _disk(d.reflected_inertia[i]))
        ET.SubElement(body, "geom", name=f"motor{i + 1}", type="cylinder", size=_v(1.5 * radius, radius))
        gear = ET.SubElement(
            tendons,
            "fixed",
            name=f"gear{i + 1}",
            stiffness=_f(robot.joints.stiffness[i]),
            damping=_f(robot.joints.damping[i]),
            springlength="0",
        )
        ET.SubElement(gear, "joint", joint=("shoulder", "elbow")[i], coef="1")
        ET.SubElement(gear, "joint", joint=f"motor{i + 1}", coef="-1")
    root.append(tendons)


def _pendulum_parameters(robot: Any, model: str) -> list[tuple[float, float, float, float]]:
    """(mass, length, centre-of-mass distance, rotary inertia about the centre of mass) per link."""
    out = []
    for lk in (robot.link1, robot.link2):
        if model == "paper":
            # eq (13): translational 1/2 m (L/2 theta')^2 plus rotational 1/2 m (L theta')^2
            out.append((lk.mass, lk.length, 0.5 * lk.length, lk.mass * lk.length**2))
        else:
            out.append((lk.mass, lk.length, lk.com, lk.inertia_zz))
    return out


def _vertical(robot: Any, model: str, timestep: float, integrator: str) -> ET.Element:
    root = _header(robot, model, timestep, integrator, (0.0, 0.0, -robot.gravity))
    world = ET.SubElement(root, "worldbody")
    (m1, l1, c1, i1), (m2, l2, c2, i2) = _pendulum_parameters(robot, model)
    radius = 0.02 * max(l1, l2)
    ET.SubElement(world, "geom", name="pivot", type="sphere", size=_f(1.5 * radius))
    # axis -y: a positive angle swings the link towards +x; theta measured from the downward vertical
    link1 = ET.SubElement(world, "body", name="link1")
    ET.SubElement(link1, "joint", name="theta1", type="hinge", axis="0 -1 0")
    # the link as a lamina in the x-z plane: moment i about y, i/2 about x and z (I_x + I_z = I_y)
    name = "paper: m1 L1^2" if model == "paper" else "link1.inertia_zz"
    _inertial(link1, name, (0, 0, -c1), m1, np.diag([0.5 * i1, i1, 0.5 * i1]))
    ET.SubElement(link1, "geom", name="link1", type="capsule", fromto=_v(0, 0, 0, 0, 0, -l1), size=_f(radius))
    link2 = ET.SubElement(link1, "body", name="link2", pos=_v(0, 0, -l1))
    ET.SubElement(link2, "joint", name="phi2", type="hinge", axis="0 -1 0")
    name = "paper: m2 L2^2" if model == "paper" else "link2.inertia_zz"
    _inertial(link2, name, (0, 0, -c2), m2, np.diag([0.5 * i2, i2, 0.5 * i2]))
    ET.SubElement(link2, "geom", name="link2", type="capsule", fromto=_v(0, 0, 0, 0, 0, -l2), size=_f(0.8 * radius))
    ET.SubElement(link2, "site", name="tool", pos=_v(0, 0, -l2))
    if model == "pendulum":
        # the quill, tool (at L2) and payload (at L2 + offset) hang on link 2, welded, as in
        # scaralab.models.paper.pendulum_system; each body's own moment about the swing axis is its inertia_zz
        q, t, p = robot.quill, robot.tool, robot.payload
        for name, mass, izz, dist in (
            ("quill", q.mass, q.inertia_zz, l2),
            ("tool", t.mass, t.inertia_zz, l2),
            ("payload", p.mass, p.inertia_zz, l2 + p.offset),
        ):
            if mass > 0 or izz > 0:
                body = ET.SubElement(link2, "body", name=name, pos=_v(0, 0, -dist))
                _inertial(body, name, (0, 0, 0), mass, np.diag([0.5 * izz, izz, 0.5 * izz]))
    return root


def robot_to_mjcf(
    robot: Any,
    model: str = "rigid",
    options: ModelOptions | None = None,
    *,
    timestep: float = 1.0e-3,
    integrator: str = "RK4",
) -> str:
    """The MJCF (MuJoCo XML) text of ``robot`` as ``model``.

    Parameters
    ----------
    robot : Scara
        The robot (SI units; the token regularisation of the module docstring applies).
    model : {"rigid", "flexible-joint", "flexible-joint-4dof", "paper", "pendulum"}
        See the module docstring; the mapping is documented in ``docs/models.md``.
    options : ModelOptions, optional
        ``q1, q2`` [rad]: the pose of the flexible-joint models (the springs'
        ``springref``, the servo set-points and the keyframe ``pose``).
    timestep : float
        Integrator time step [s] written to ``<option>``.
    integrator : str
        MuJoCo integrator name (``RK4``, ``implicit``, ``Euler``, ...).

    Returns
    -------
    str
        The XML text; it loads with ``mujoco.MjModel.from_xml_string``.

    Raises
    ------
    ConfigError
        For an unknown model, or a parameter MuJoCo cannot represent (naming the field).

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> xml = robot_to_mjcf(Scara.paper(), "flexible-joint")
    >>> 'stiffness="1000.0"' in xml and 'site name="tool"' in xml
    True
    """
    _check_model(model)
    if not (math.isfinite(timestep) and timestep > 0):
        raise ConfigError(f"timestep: must be > 0 s (got {timestep})")
    options = options or ModelOptions()
    if model == "paper" and options.printed:
        raise ConfigError(
            "paper_printed: eq (27) as printed (M22 = 5/4 m2 L1^2) is not the mechanical system of "
            "eqs (13)-(16); only the corrected paper model has an MJCF"
        )
    if model in ("rigid", "flexible-joint", "flexible-joint-4dof"):
        root = _horizontal(robot, model, options, timestep, integrator)
    else:
        root = _vertical(robot, model, timestep, integrator)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def load_model(robot: Any, model: str = "rigid", options: ModelOptions | None = None, **kwargs: Any) -> Any:
    """Compile the MJCF of ``robot`` into a ``mujoco.MjModel``.

    Parameters
    ----------
    robot : Scara
        The robot.
    model : {"rigid", "flexible-joint", "flexible-joint-4dof", "paper", "pendulum"}
        Which multibody model (module docstring).
    options : ModelOptions, optional
        ``q1, q2`` [rad]: the pose of the flexible-joint models.
    **kwargs
        ``timestep`` [s] and ``integrator`` of :func:`robot_to_mjcf`.

    Returns
    -------
    mujoco.MjModel
        Compiled from the text of :func:`robot_to_mjcf`.

    Raises
    ------
    ConfigError
        If MuJoCo refuses the model (the message names MuJoCo's complaint and element).
    """
    import mujoco  # local: heavy (mujoco)

    xml = robot_to_mjcf(robot, model, options, **kwargs)
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        raise ConfigError(
            f"model: MuJoCo cannot represent this robot as {model} ({' '.join(str(exc).split())})"
        ) from None


def write_mjcf(
    robot: Any,
    path: str | Path,
    model: str = "rigid",
    options: ModelOptions | None = None,
    *,
    make_folder: bool = False,
    **kwargs: Any,
) -> Path:
    """Write the MJCF of ``robot`` to ``path`` atomically (temporary file renamed into place).

    ``path`` is checked before the model is built: its folder must exist (or
    ``make_folder``) and be writable, and an existing ``path`` is replaced only if scaralab wrote
    it (listed unchanged in the folder's ``.scaralab-outputs.json``); a
    directory, a symbolic link, a device node, a FIFO or any other file is
    refused (:class:`~scaralab.errors.OutputError` naming ``path``).  The model
    is compiled by MuJoCo first, so a file that is written also loads.  The
    file gets the permissions the umask gives (0644 under umask 022).

    Parameters
    ----------
    robot : Scara
        The robot.
    path : str or Path
        The MJCF file to write (not a directory); replaced only if scaralab wrote it.
    model : {"rigid", "flexible-joint", "flexible-joint-4dof", "paper", "pendulum"}
        Which multibody model (module docstring).
    options : ModelOptions, optional
        ``q1, q2`` [rad]: the pose of the flexible-joint models; the paper's printed equations.
    make_folder : bool
        Create the folder of ``path`` (and its parents) if missing.
    **kwargs
        ``timestep`` [s] and ``integrator`` of :func:`robot_to_mjcf`.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    OutputError
        If the folder of ``path`` is missing (without ``make_folder``) or cannot
        be written, or ``path`` is a directory, a link, a special file or a file
        scaralab did not write (checked before the model is built).
    ConfigError
        For an unknown model or a robot MuJoCo cannot represent.
    """
    p = Path(path)
    target = OutputDir(p.parent, "path", create=make_folder, names=[p.name])  # before any work
    load_model(robot, model, options, **kwargs)
    target.write_text(p.name, robot_to_mjcf(robot, model, options, **kwargs))
    target.commit()
    return p
