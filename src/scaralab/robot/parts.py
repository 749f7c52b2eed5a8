"""The parts of a SCARA arm: links, quill, tool, payload, joint limits and joint compliance.

Frozen dataclasses, SI units, validated on construction; each error names the field
(``link2.mass``) and the constraint.  The physical ranges of the robot file (:data:`RANGES`) and the
unit of each field (:data:`FIELD_UNITS`) are defined here, with the checks every part of the robot
(:mod:`scaralab.robot.drives`, :mod:`scaralab.robot.scara`, the reader :mod:`scaralab.robot.files`)
validates its numbers by.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", Table 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError

__all__ = ["Link", "Quill", "Tool", "Payload", "JointLimits", "Joints", "RANGES"]

Inertia = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]


#: Documented physical ranges of the robot file (SI).  Values outside are refused by name:
#: they are not SCARA arms, and beyond them the numerics (eigenvalues, time steps) lose meaning
#: or the work of an analysis grows without bound.  (lo, hi) inclusive; lo = 0 means ">= 0".
RANGES: dict[str, tuple[float, float, str]] = {
    "link.mass": (1e-9, 1e6, "kg"),
    "link.length": (1e-3, 10.0, "m"),
    "inertia": (0.0, 1e6, "kg m^2"),
    "lumped.mass": (0.0, 1e6, "kg"),
    "quill.stroke": (0.0, 10.0, "m"),
    "gravity": (0.0, 100.0, "m/s^2"),
    "joints.stiffness": (1e-6, 1e10, "N m/rad"),
    "joints.damping": (0.0, 1e6, "N m s/rad"),
    "drives.rotor_inertia": (1e-20, 1e3, "kg m^2"),
    "drives.gear_ratio": (1.0, 1e4, ""),
    "drives.kp": (0.0, 1e12, "N m/rad"),
    "drives.kd": (0.0, 1e9, "N m s/rad"),
    "drives.velocity_integral_time": (1e-12, 1e3, "s"),
    "drives.current_loop_bandwidth_hz": (1e-2, 1e5, "Hz"),
}

#: The SI unit of each robot-file field, by the last part of its path (``link2.mass`` -> ``"kg"``; ``"1"``:
#: dimensionless).  The one table: the defaults' announcement, the studies' variables and the figures' labels
#: read it (the figures print ``^2`` as a superscript).
FIELD_UNITS: dict[str, str] = {
    "mass": "kg",
    "length": "m",
    "com": "m",
    "offset": "m",
    "stroke": "m",
    "inertia": "kg m^2",
    "inertia_zz": "kg m^2",
    "gravity": "m/s^2",
    "stiffness": "N m/rad",
    "damping": "N m s/rad",
    "rotor_inertia": "kg m^2",
    "gear_ratio": "1",
    "kp": "N m/rad",
    "kd": "N m s/rad",
    "velocity_integral_time": "s",
    "current_loop_bandwidth_hz": "Hz",
    "bending_stiffness": "N m^2",
}

#: Joint limits may span several turns (a wrist's [-360, 360] deg); every limit lies in
#: [-_LIMIT_MAX_DEG, _LIMIT_MAX_DEG] deg.
_LIMIT_MAX_DEG = 720.0


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, str):
        return f"a string ({value!r})"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, (list, tuple)):
        return f"a list ({len(value)} items)"
    return f"{type(value).__name__} ({value!r})"


def _finite(name: str, value: Any) -> float:
    """A finite real number: int, float or numpy number (a bool or a string is refused)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
            value = value.item()
        else:
            raise ConfigError(f"{name}: must be a number (got {_type_name(value)})")
    try:
        v = float(value)
    except OverflowError:  # an integer beyond float range
        raise ConfigError(f"{name}: must be finite (got {value!r})") from None
    if not math.isfinite(v):
        raise ConfigError(f"{name}: must be finite (got {value!r})")
    return v


def _positive(name: str, value: Any, unit: str) -> float:
    v = _finite(name, value)
    if v <= 0.0:
        raise ConfigError(f"{name}: must be > 0 {unit} (got {v:g})")
    return v


def _nonnegative(name: str, value: Any, unit: str) -> float:
    v = _finite(name, value)
    if v < 0.0:
        raise ConfigError(f"{name}: must be >= 0 {unit} (got {v:g})")
    return v


def _in_range(name: str, value: Any, kind: str) -> float:
    """A finite number within ``RANGES[kind]`` (the physical range documented in docs/robot-file.md)."""
    lo, hi, unit = RANGES[kind]
    v = _finite(name, value)
    u = f" {unit}" if unit else ""
    if lo == 0.0 and v < 0.0:
        raise ConfigError(f"{name}: must be >= 0{u} (got {v:g})")
    if lo > 0.0 and v <= 0.0:
        raise ConfigError(f"{name}: must be > 0{u} (got {v:g})")
    if not lo <= v <= hi:
        raise ConfigError(f"{name}: must lie in the physical range [{lo:g}, {hi:g}]{u} (got {v:g})")
    return v


def _pair(name: str, value: Any) -> tuple[float, float]:
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_)):
        value = (value, value)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        raise ConfigError(f"{name}: must be a list of 2 numbers, one per joint (got {_type_name(value)})")
    items = list(value)
    if len(items) != 2:
        raise ConfigError(f"{name}: must be a list of 2 numbers, one per joint (got {len(items)})")
    return (_finite(f"{name}[0]", items[0]), _finite(f"{name}[1]", items[1]))


def _inertia(name: str, value: Any) -> Inertia:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not (
        isinstance(value, (list, tuple))
        and len(value) == 3
        and all(isinstance(r, (list, tuple, np.ndarray)) and len(r) == 3 for r in value)
    ):
        raise ConfigError(f"{name}: must be a 3x3 matrix of numbers [kg m^2] (got {_type_name(value)})")
    arr = np.array([[_finite(f"{name}[{i}][{j}]", x) for j, x in enumerate(r)] for i, r in enumerate(value)])
    lo, hi, unit = RANGES["inertia"]
    if np.abs(arr).max() > hi:
        raise ConfigError(
            f"{name}: every entry must lie in the physical range [-{hi:g}, {hi:g}] {unit} (got {np.abs(arr).max():g})"
        )
    if not np.allclose(arr, arr.T, rtol=0.0, atol=1e-12 * max(1.0, np.abs(arr).max())):
        raise ConfigError(f"{name}: must be symmetric")
    principal = np.linalg.eigvalsh(arr)
    scale = max(1e-300, principal.max())
    if principal.min() < -1e-12 * scale:
        raise ConfigError(f"{name}: must be positive semi-definite (principal moments {principal})")
    a, b, c = np.sort(principal)
    if a + b < c - 1e-9 * scale:
        raise ConfigError(
            f"{name}: principal moments must satisfy the triangle inequality "
            f"(I_a + I_b >= I_c; got {a:g} + {b:g} < {c:g})"
        )
    return tuple(tuple(float(x) for x in row) for row in arr)  # type: ignore[return-value]


def _check_keys(table: str, data: dict[str, Any], allowed: set[str]) -> None:
    for key in data:
        if key not in allowed:
            where = f"{table}.{key}" if table else key
            raise ConfigError(f"{where}: unknown field (allowed: {', '.join(sorted(allowed))})")


def _optional_pair(name: str, value: Any, unit: str, *, positive: bool = True) -> tuple[float, float] | None:
    if value is None:
        return None
    pair = _pair(name, value)
    check = _positive if positive else _nonnegative
    return (check(f"{name}[0]", pair[0], unit), check(f"{name}[1]", pair[1], unit))


@dataclass(frozen=True)
class Link:
    """A rigid link rotating about a vertical joint axis.

    Parameters
    ----------
    mass : float
        Link mass [kg], > 0.
    length : float
        Joint-to-joint length [m] (``a`` for link 1, ``b`` for link 2 in [1]), > 0.
    com : float
        Distance of the centre of mass from the link's joint along the link [m],
        0 <= com <= length.
    inertia : 3x3 tuple
        Inertia tensor about the centre of mass [kg m^2], in the link frame
        (x along the link, z along the joint axis). Table 1 of [1] gives
        ``[0.083 0 0; 0 0 0; 0 0 0.083]``.  Symmetric, positive semi-definite,
        principal moments satisfying the triangle inequality.
    name : str
        Field path used in error messages (``"link1"``, ``"link2"``).
    bending_stiffness : float or None
        Flexural rigidity EI for bending in the horizontal plane [N m^2], > 0;
        ``None`` (absent in the robot file): the link is rigid.  Used by the
        ``flexible-link`` models (:mod:`scaralab.models.flexible_link`).

    Raises
    ------
    ConfigError
        Naming ``<name>.<field>`` and the constraint violated.
    """

    mass: float
    length: float
    com: float
    inertia: Inertia
    name: str = "link"
    bending_stiffness: float | None = None

    def __post_init__(self) -> None:
        n = self.name
        object.__setattr__(self, "mass", _in_range(f"{n}.mass", self.mass, "link.mass"))
        object.__setattr__(self, "length", _in_range(f"{n}.length", self.length, "link.length"))
        com = _finite(f"{n}.com", self.com)
        if not 0.0 <= com <= self.length:
            raise ConfigError(f"{n}.com: must lie on the link, 0 <= com <= length = {self.length:g} m (got {com:g})")
        object.__setattr__(self, "com", com)
        object.__setattr__(self, "inertia", _inertia(f"{n}.inertia", self.inertia))
        if self.bending_stiffness is not None:
            object.__setattr__(
                self, "bending_stiffness", _positive(f"{n}.bending_stiffness", self.bending_stiffness, "N m^2")
            )

    @property
    def inertia_zz(self) -> float:
        """Moment of inertia about the centre of mass, about the joint axis z [kg m^2]."""
        return self.inertia[2][2]

    @property
    def inertia_about_joint(self) -> float:
        """Moment of inertia about the link's own joint axis [kg m^2] (parallel axis)."""
        return self.inertia_zz + self.mass * self.com**2


@dataclass(frozen=True)
class Quill:
    """The Z (quill) axis: a prismatic joint carried at the end of link 2.

    Parameters
    ----------
    stroke : float
        Travel of the quill [m], >= 0; z runs from 0 (top) to -stroke (down).
    mass : float
        Moving mass of the quill (ball-screw spline shaft) [kg], >= 0, lumped at
        the end of link 2.
    inertia_zz : float
        Its moment of inertia about its own axis [kg m^2], >= 0.
    bending_stiffness : float or None
        Flexural rigidity EI of the shaft [N m^2], > 0, the same in both horizontal
        directions; ``None`` (absent): a rigid quill.  Used by the ``flexible-link``
        models, where the quill hangs below link 2 as a cantilever of free length -z.
    """

    stroke: float = 0.2
    mass: float = 0.0
    inertia_zz: float = 0.0
    bending_stiffness: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "stroke", _in_range("quill.stroke", self.stroke, "quill.stroke"))
        object.__setattr__(self, "mass", _in_range("quill.mass", self.mass, "lumped.mass"))
        object.__setattr__(self, "inertia_zz", _in_range("quill.inertia_zz", self.inertia_zz, "inertia"))
        if self.bending_stiffness is not None:
            object.__setattr__(
                self, "bending_stiffness", _positive("quill.bending_stiffness", self.bending_stiffness, "N m^2")
            )


@dataclass(frozen=True)
class Tool:
    """Wrist rotation axis and end effector, lumped at the end of link 2.

    Parameters
    ----------
    mass : float
        Tool (gripper) mass [kg], >= 0.
    inertia_zz : float
        Moment of inertia about the wrist axis [kg m^2], >= 0.
    """

    mass: float = 0.0
    inertia_zz: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _in_range("tool.mass", self.mass, "lumped.mass"))
        object.__setattr__(self, "inertia_zz", _in_range("tool.inertia_zz", self.inertia_zz, "inertia"))


@dataclass(frozen=True)
class Payload:
    """The carried part.

    Parameters
    ----------
    mass : float
        Payload mass [kg], >= 0 (0: no payload).
    inertia_zz : float
        Moment of inertia about its own centre of mass, about z [kg m^2], >= 0.
    offset : float
        Radial offset of its centre of mass from the wrist axis [m], >= 0 and at
        most the length of link 2 (a part held further out is not a payload but
        a third link).  In the planar models it is taken along link 2.
    """

    mass: float = 0.0
    inertia_zz: float = 0.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _in_range("payload.mass", self.mass, "lumped.mass"))
        object.__setattr__(self, "inertia_zz", _in_range("payload.inertia_zz", self.inertia_zz, "inertia"))
        object.__setattr__(self, "offset", _nonnegative("payload.offset", self.offset, "m"))


@dataclass(frozen=True)
class JointLimits:
    """Joint ranges for q1, q2 (q2 relative) and the wrist yaw; z from the quill stroke.

    The defaults are unlimited (±π on the revolute joints, a full turn).  A range may
    span several turns (a wrist's datasheet range [-360, 360] deg): every limit lies within
    ±``_LIMIT_MAX_DEG`` = ±720 deg.  Angles are compared modulo a turn
    (:func:`scaralab.kinematics.within_limits`), so a range of a turn or more admits every angle.
    The TOML file gives them in degrees (``q1_deg``, ...).

    Parameters
    ----------
    q1, q2 : (float, float) [rad]
        Lower and upper limit of the shoulder and the elbow angle, lower < upper,
        each within ±``_LIMIT_MAX_DEG``.
    yaw : (float, float) [rad]
        Lower and upper limit of the wrist angle, same constraints.

    Raises
    ------
    ConfigError
        Naming ``limits.<joint>`` and the constraint violated.
    """

    q1: tuple[float, float] = (-math.pi, math.pi)
    q2: tuple[float, float] = (-math.pi, math.pi)
    yaw: tuple[float, float] = (-math.pi, math.pi)

    def __post_init__(self) -> None:
        for nm in ("q1", "q2", "yaw"):
            lo, hi = _pair(f"limits.{nm}", getattr(self, nm))
            if not lo < hi:
                raise ConfigError(
                    f"limits.{nm}: lower limit must be < upper limit "
                    f"(got [{math.degrees(lo):g}, {math.degrees(hi):g}] deg)"
                )
            bound = math.radians(_LIMIT_MAX_DEG) * (1.0 + 1e-12)
            if not (-bound <= lo and hi <= bound):
                raise ConfigError(
                    f"limits.{nm}: every limit must lie within ±{_LIMIT_MAX_DEG:g} deg "
                    f"(got [{math.degrees(lo):g}, {math.degrees(hi):g}] deg)"
                )
            object.__setattr__(self, nm, (lo, hi))


@dataclass(frozen=True)
class Joints:
    """Joint compliance used by the vibration models (the gear/belt as a torsional spring).

    Parameters
    ----------
    stiffness : (float, float)
        Torsional stiffness of joints 1 and 2 [N m/rad], > 0.
    damping : (float, float)
        Viscous damping of joints 1 and 2 [N m s/rad], >= 0.
    """

    stiffness: tuple[float, float] = (1000.0, 1000.0)
    damping: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        k = _pair("joints.stiffness", self.stiffness)
        c = _pair("joints.damping", self.damping)
        for i in range(2):
            _in_range(f"joints.stiffness[{i}]", k[i], "joints.stiffness")
            _in_range(f"joints.damping[{i}]", c[i], "joints.damping")
        object.__setattr__(self, "stiffness", k)
        object.__setattr__(self, "damping", c)
