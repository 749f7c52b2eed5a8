"""The SCARA robot model: parameters only, in SI units, validated on construction.

A :class:`Scara` is a frozen dataclass; variants are made with
:func:`dataclasses.replace` (or :meth:`Scara.replace_path` for nested
fields), which re-validates.  Angles are radians inside the package; the TOML
file names every non-SI quantity by its unit (``q1_deg``).

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", Table 1.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
import os
import stat
from importlib import resources

__all__ = [
    "Link",
    "Quill",
    "Tool",
    "Payload",
    "JointLimits",
    "Joints",
    "Drives",
    "Motor",
    "Reducer",
    "SERVO_KINDS",
    "curve_torque",
    "Scara",
    "load_robot",
    "save_robot",
    "robot_from_dict",
    "robot_to_dict",
    "read_text_file",
    "RANGES",
    "LIMIT_MAX_DEG",
    "PresetInfo",
    "preset_names",
    "preset_info",
    "load_preset",
    "DEFAULTED_FIELDS",
    "default_values",
    "describe_defaults",
    "check_numeric_path",
]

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
    "mass": "kg", "length": "m", "com": "m", "offset": "m", "stroke": "m", "inertia": "kg m^2",
    "inertia_zz": "kg m^2", "gravity": "m/s^2", "stiffness": "N m/rad", "damping": "N m s/rad",
    "rotor_inertia": "kg m^2", "gear_ratio": "1", "kp": "N m/rad", "kd": "N m s/rad",
    "velocity_integral_time": "s", "current_loop_bandwidth_hz": "Hz", "bending_stiffness": "N m^2",
}

#: Joint limits may span several turns (a wrist's [-360, 360] deg); every limit lies in
#: [-LIMIT_MAX_DEG, LIMIT_MAX_DEG] deg.
LIMIT_MAX_DEG = 720.0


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
    if not (isinstance(value, (list, tuple)) and len(value) == 3
            and all(isinstance(r, (list, tuple, np.ndarray)) and len(r) == 3 for r in value)):
        raise ConfigError(f"{name}: must be a 3x3 matrix of numbers [kg m^2] (got {_type_name(value)})")
    arr = np.array([[_finite(f"{name}[{i}][{j}]", x) for j, x in enumerate(r)] for i, r in enumerate(value)])
    lo, hi, unit = RANGES["inertia"]
    if np.abs(arr).max() > hi:
        raise ConfigError(f"{name}: every entry must lie in the physical range [-{hi:g}, {hi:g}] {unit} "
                          f"(got {np.abs(arr).max():g})")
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
            object.__setattr__(self, "bending_stiffness",
                               _positive(f"{n}.bending_stiffness", self.bending_stiffness, "N m^2"))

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
            object.__setattr__(self, "bending_stiffness",
                               _positive("quill.bending_stiffness", self.bending_stiffness, "N m^2"))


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
    ±``LIMIT_MAX_DEG`` = ±720 deg.  Angles are compared modulo a turn
    (:func:`scaralab.kinematics.within_limits`), so a range of a turn or more admits every angle.
    The TOML file gives them in degrees (``q1_deg``, ...).

    Parameters
    ----------
    q1, q2 : (float, float) [rad]
        Lower and upper limit of the shoulder and the elbow angle, lower < upper,
        each within ±``LIMIT_MAX_DEG``.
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
                raise ConfigError(f"limits.{nm}: lower limit must be < upper limit "
                                  f"(got [{math.degrees(lo):g}, {math.degrees(hi):g}] deg)")
            bound = math.radians(LIMIT_MAX_DEG) * (1.0 + 1e-12)
            if not (-bound <= lo and hi <= bound):
                raise ConfigError(f"limits.{nm}: every limit must lie within ±{LIMIT_MAX_DEG:g} deg "
                                  f"(got [{math.degrees(lo):g}, {math.degrees(hi):g}] deg)")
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


def _optional_pair(name: str, value: Any, unit: str, *, positive: bool = True) -> tuple[float, float] | None:
    if value is None:
        return None
    pair = _pair(name, value)
    check = _positive if positive else _nonnegative
    return (check(f"{name}[0]", pair[0], unit), check(f"{name}[1]", pair[1], unit))


@dataclass(frozen=True)
class Motor:
    """Servo motor of joints 1 and 2, as its datasheet gives it (values at the motor shaft).

    Parameters
    ----------
    rated_torque : (float, float)
        Continuous (S1) torque [N m], > 0.
    peak_torque : (float, float)
        Peak (pulse) torque [N m], >= ``rated_torque``: the servo saturates here.
    max_speed : (float, float)
        Largest speed [rad/s] at the motor shaft, > 0 (the robot file gives ``max_speed_rpm``).
    """

    rated_torque: tuple[float, float]
    peak_torque: tuple[float, float]
    max_speed: tuple[float, float]

    def __post_init__(self) -> None:
        rated = _optional_pair("drives.motor.rated_torque", self.rated_torque, "N m")
        peak = _optional_pair("drives.motor.peak_torque", self.peak_torque, "N m")
        speed = _optional_pair("drives.motor.max_speed", self.max_speed, "rad/s")
        for i in range(2):
            if peak[i] < rated[i]:
                raise ConfigError(f"drives.motor.peak_torque[{i}]: must be >= rated_torque = {rated[i]:g} N m "
                                  f"(got {peak[i]:g})")
        for nm, v in (("rated_torque", rated), ("peak_torque", peak), ("max_speed", speed)):
            object.__setattr__(self, nm, v)


@dataclass(frozen=True)
class Reducer:
    """Reducer (strain-wave or cycloidal gear, optionally with a belt stage) of joints 1 and 2.

    Torques are at the output (link side).  The torsional stiffness is either one value per joint
    (``stiffness``) or the catalogue's three-segment curve of strain-wave gears: stiffness ``k1``
    below the torque ``t1``, ``k2`` between ``t1`` and ``t2``, ``k3`` above ``t2``.  A belt stage
    (``belt_stiffness``, referred to the link side) acts in series.

    Parameters
    ----------
    rated_torque : (float, float), optional
        Rated output torque [N m], > 0.
    peak_torque : (float, float), optional
        Limit for repeated peak torque at the output [N m], >= ``rated_torque``.
    stiffness : (float, float), optional
        Torsional stiffness, one value per joint [N m/rad], > 0.
    k1, k2, k3 : (float, float), optional
        Segment stiffnesses of the catalogue curve [N m/rad], > 0 (all three, with ``t1`` and ``t2``).
    t1, t2 : (float, float), optional
        Breakpoint torques of the curve [N m], 0 < t1 < t2.
    belt_stiffness : (float, float), optional
        Stiffness of a belt stage in series, referred to the link side [N m/rad], > 0.
    """

    rated_torque: tuple[float, float] | None = None
    peak_torque: tuple[float, float] | None = None
    stiffness: tuple[float, float] | None = None
    k1: tuple[float, float] | None = None
    k2: tuple[float, float] | None = None
    k3: tuple[float, float] | None = None
    t1: tuple[float, float] | None = None
    t2: tuple[float, float] | None = None
    belt_stiffness: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        units = {"rated_torque": "N m", "peak_torque": "N m", "stiffness": "N m/rad", "k1": "N m/rad",
                 "k2": "N m/rad", "k3": "N m/rad", "t1": "N m", "t2": "N m", "belt_stiffness": "N m/rad"}
        for nm, unit in units.items():
            object.__setattr__(self, nm, _optional_pair(f"drives.reducer.{nm}", getattr(self, nm), unit))
        if (self.rated_torque is None) != (self.peak_torque is None):
            raise ConfigError("drives.reducer: give rated_torque and peak_torque together")
        if self.rated_torque is not None:
            for i in range(2):
                if self.peak_torque[i] < self.rated_torque[i]:
                    raise ConfigError(f"drives.reducer.peak_torque[{i}]: must be >= rated_torque = "
                                      f"{self.rated_torque[i]:g} N m (got {self.peak_torque[i]:g})")
        curve = [getattr(self, nm) is not None for nm in ("k1", "k2", "k3", "t1", "t2")]
        if any(curve) and not all(curve):
            raise ConfigError("drives.reducer: the stiffness curve needs all of k1, k2, k3, t1, t2")
        if all(curve) and self.stiffness is not None:
            raise ConfigError("drives.reducer: give either stiffness or the curve k1, k2, k3, t1, t2, not both")
        if all(curve):
            for i in range(2):
                if not self.t1[i] < self.t2[i]:
                    raise ConfigError(f"drives.reducer.t2[{i}]: must be > t1 = {self.t1[i]:g} N m (got {self.t2[i]:g})")

    @property
    def has_curve(self) -> bool:
        """True if the three-segment catalogue curve is given."""
        return self.k1 is not None

    @property
    def has_stiffness(self) -> bool:
        """True if the reducer defines the joint stiffness (one value or the curve)."""
        return self.has_curve or self.stiffness is not None

    def segments(self) -> tuple[np.ndarray, np.ndarray]:
        """Segment stiffnesses and breakpoints of the joint spring, belt in series.

        Returns
        -------
        stiffness : ndarray, shape (2, 3)
            Tangent stiffness of the three segments of each joint [N m/rad] (equal for a single value).
        breakpoints : ndarray, shape (2, 2)
            Torques t1, t2 where the segments meet [N m] (infinite for a single value).
        """
        if self.has_curve:
            k = np.array([self.k1, self.k2, self.k3], dtype=float).T
            t = np.array([self.t1, self.t2], dtype=float).T
        elif self.stiffness is not None:
            k = np.repeat(np.array(self.stiffness, dtype=float)[:, None], 3, axis=1)
            t = np.full((2, 2), np.inf)
        else:
            raise ConfigError("drives.reducer: no stiffness given")
        if self.belt_stiffness is not None:
            kb = np.array(self.belt_stiffness, dtype=float)[:, None]
            k = k * kb / (k + kb)
        return k, t

    def tangent_stiffness(self, torque: Any = 0.0) -> np.ndarray:
        """Tangent stiffness of each joint's spring at an operating torque (belt in series).

        Parameters
        ----------
        torque : float or array_like [N m], shape (...) or (..., 2)
            Output torque the joint carries; its magnitude selects the segment.

        Returns
        -------
        ndarray, shape (..., 2)
            [N m/rad].
        """
        k, t = self.segments()
        tau = np.asarray(torque, dtype=float)
        if tau.ndim == 0:
            tau = np.full(2, float(tau))
        if tau.shape[-1] != 2:
            raise ConfigError(f"torque: last axis must hold joints 1 and 2 (got shape {tau.shape})")
        tau = np.abs(tau)
        seg = (tau >= t[:, 0]).astype(int) + (tau >= t[:, 1]).astype(int)
        return np.take_along_axis(np.broadcast_to(k, tau.shape + (3,)), seg[..., None], axis=-1)[..., 0]

    def spring_torque(self, deflection: Any) -> np.ndarray:
        """Torque of each joint's spring at a torsion angle: the catalogue curve, odd in the angle.

        Parameters
        ----------
        deflection : array_like [rad], shape (..., 2)
            Torsion of joints 1 and 2 (motor angle referred to the link side minus link angle).

        Returns
        -------
        ndarray, shape (..., 2)
            [N m]; piecewise linear, continuous, with the segment stiffnesses of :meth:`segments`.
        """
        k, t = self.segments()
        return curve_torque(deflection, k, t)


def curve_torque(deflection: Any, stiffness: Any, breakpoints: Any) -> np.ndarray:
    """Torque of three-segment torsional springs (the strain-wave catalogue curve), odd in the angle.

    The one definition of the curve: :meth:`Reducer.spring_torque` and the simulation's joint springs
    (:class:`scaralab.control.plant.ArmPlant`) both call it.

    Parameters
    ----------
    deflection : array_like [rad], shape (..., 2)
        Torsion of each spring.
    stiffness : array_like [N m/rad], shape (..., 2, 3)
        Segment stiffnesses k1, k2, k3 (broadcast against ``deflection``).
    breakpoints : array_like [N m], shape (..., 2, 2)
        Torques t1 < t2 where the segments meet (``inf`` for a linear spring).

    Returns
    -------
    ndarray, shape (..., 2)
        [N m]: k1 φ up to t1, then slope k2 up to t2, then slope k3; continuous.
    """
    k = np.asarray(stiffness, dtype=float)
    t = np.asarray(breakpoints, dtype=float)
    phi = np.asarray(deflection, dtype=float)
    a = np.abs(phi)
    with np.errstate(invalid="ignore"):
        phi1 = t[..., 0] / k[..., 0]
        phi2 = phi1 + (t[..., 1] - t[..., 0]) / k[..., 1]
        out = np.where(a <= phi1, k[..., 0] * a,
                       np.where(a <= phi2, t[..., 0] + k[..., 1] * (a - phi1), t[..., 1] + k[..., 2] * (a - phi2)))
    return np.sign(phi) * out


SERVO_KINDS = ("pd", "cascade")


@dataclass(frozen=True)
class Drives:
    """Drive trains of joints 1 and 2: motor, reducer (as a spring) and the position servo.

    Parameters
    ----------
    rotor_inertia : (float, float)
        Motor rotor (plus gear input) inertia at the motor shaft [kg m^2], > 0.
    gear_ratio : (float, float)
        Reduction ratio N (motor turns per link turn), >= 1.
    kp : (float, float)
        Servo proportional gain on the motor angle referred to the link side
        [N m/rad], >= 0.  For a cascade servo: ``velocity_gain * position_gain``.
    kd : (float, float)
        Servo derivative gain referred to the link side [N m s/rad], >= 0.  For a cascade servo:
        ``velocity_gain``.
    servo : str
        ``"pd"`` (``kp``, ``kd`` as given) or ``"cascade"``: the industrial position-P / velocity-P
        cascade, ``tau = Kv_vel (Kp_pos (q_ref - theta) + q_ref' - theta')``, which is exactly a PD
        law with ``kp = Kv_vel Kp_pos`` and ``kd = Kv_vel``.
    position_gain : (float, float), optional
        Position-loop gain Kp_pos of a cascade servo [1/s].
    velocity_gain : (float, float), optional
        Velocity-loop gain Kv_vel of a cascade servo, referred to the link side [N m s/rad].
    motor : Motor, optional
        Torque and speed limits of the motors (None: no limit known).
    reducer : Reducer, optional
        Torque limits and stiffness of the reducers (None: no limit known; the joint stiffness is
        ``joints.stiffness``).
    velocity_integral_time : (float, float), optional
        Integral time Ti of a PI velocity loop [s], > 0: the velocity loop becomes
        ``tau = Kv (e_v + z / Ti)``, ``z' = e_v``, with the velocity error ``e_v = w_cmd - theta'`` and
        the velocity command ``w_cmd = q_ref' + (kp / kd)(q_ref - theta)`` (for a PD servo ``Kv = kd``:
        the PD law read as the cascade it is).  None: a P velocity loop (no integrator).
    current_loop_bandwidth : (float, float), optional
        Bandwidth w_c of the current (torque) loop [rad/s] (the robot file gives
        ``current_loop_bandwidth_hz``): the motor torque follows its command through the first-order
        lag ``tau' = w_c (tau_cmd - tau)``.  None: an ideal current loop (tau = tau_cmd).
    """

    rotor_inertia: tuple[float, float] = (1.0e-4, 5.0e-5)
    gear_ratio: tuple[float, float] = (50.0, 50.0)
    kp: tuple[float, float] = (4000.0, 2000.0)
    kd: tuple[float, float] = (80.0, 40.0)
    servo: str = "pd"
    position_gain: tuple[float, float] | None = None
    velocity_gain: tuple[float, float] | None = None
    motor: Motor | None = None
    reducer: Reducer | None = None
    velocity_integral_time: tuple[float, float] | None = None
    current_loop_bandwidth: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.velocity_integral_time is not None:
            pair = _pair("drives.velocity_integral_time", self.velocity_integral_time)
            object.__setattr__(self, "velocity_integral_time", tuple(
                _in_range(f"drives.velocity_integral_time[{i}]", pair[i], "drives.velocity_integral_time")
                for i in range(2)))
        if self.current_loop_bandwidth is not None:  # rad/s inside; the range is the robot file's, in Hz
            pair = _pair("drives.current_loop_bandwidth", self.current_loop_bandwidth)
            object.__setattr__(self, "current_loop_bandwidth", tuple(
                2.0 * math.pi * _in_range(f"drives.current_loop_bandwidth_hz[{i}]", pair[i] / (2.0 * math.pi),
                                          "drives.current_loop_bandwidth_hz") for i in range(2)))
        ri = _pair("drives.rotor_inertia", self.rotor_inertia)
        gr = _pair("drives.gear_ratio", self.gear_ratio)
        for i in range(2):
            _in_range(f"drives.rotor_inertia[{i}]", ri[i], "drives.rotor_inertia")
            if gr[i] < 1.0:
                raise ConfigError(f"drives.gear_ratio[{i}]: must be >= 1 (got {gr[i]:g})")
        if self.servo not in SERVO_KINDS:
            raise ConfigError(f"drives.servo: must be one of {', '.join(SERVO_KINDS)} (got {self.servo!r})")
        if self.servo == "cascade":
            if self.position_gain is None or self.velocity_gain is None:
                absent = [f"drives.{nm}" for nm in ("position_gain", "velocity_gain") if getattr(self, nm) is None]
                raise ConfigError(f"{', '.join(absent)}: missing; servo = \"cascade\" needs position_gain [1/s] and "
                                  "velocity_gain [N m s/rad]")
            pg = _optional_pair("drives.position_gain", self.position_gain, "1/s")
            vg = _optional_pair("drives.velocity_gain", self.velocity_gain, "N m s/rad")
            kp = (vg[0] * pg[0], vg[1] * pg[1])
            kd = vg
            object.__setattr__(self, "position_gain", pg)
            object.__setattr__(self, "velocity_gain", vg)
        else:
            if self.position_gain is not None or self.velocity_gain is not None:
                given = "position_gain" if self.position_gain is not None else "velocity_gain"
                raise ConfigError(f"drives.{given}: only for servo = \"cascade\" (a PD servo takes kp, kd)")
            kp = _pair("drives.kp", self.kp)
            kd = _pair("drives.kd", self.kd)
        for i in range(2):
            _in_range(f"drives.gear_ratio[{i}]", gr[i], "drives.gear_ratio")
            _in_range(f"drives.kp[{i}]", kp[i], "drives.kp")
            _in_range(f"drives.kd[{i}]", kd[i], "drives.kd")
        for nm, typ in (("motor", Motor), ("reducer", Reducer)):
            v = getattr(self, nm)
            if isinstance(v, dict):
                v = _table_to(typ, f"drives.{nm}", v)
            if v is not None and not isinstance(v, typ):
                raise ConfigError(f"drives.{nm}: must be a table")
            object.__setattr__(self, nm, v)
        for nm, v in (("rotor_inertia", ri), ("gear_ratio", gr), ("kp", kp), ("kd", kd)):
            object.__setattr__(self, nm, v)

    @property
    def velocity_integral_gain(self) -> tuple[float, float]:
        """Integral gain of the velocity loop, Kv / Ti, link side [N m/rad] (zero without an integrator)."""
        if self.velocity_integral_time is None:
            return (0.0, 0.0)
        return tuple(kd / ti for kd, ti in zip(self.kd, self.velocity_integral_time))  # type: ignore[return-value]

    @property
    def position_loop_gain(self) -> tuple[float, float]:
        """Position-loop gain of the cascade, kp / kd [1/s] (zero where kd = 0)."""
        return tuple(kp / kd if kd > 0 else 0.0 for kp, kd in zip(self.kp, self.kd))  # type: ignore[return-value]

    @property
    def reflected_inertia(self) -> tuple[float, float]:
        """Rotor inertia referred to the link side, N^2 J_m [kg m^2]."""
        return tuple(n * n * j for n, j in zip(self.gear_ratio, self.rotor_inertia))  # type: ignore[return-value]

    @property
    def peak_torque_link(self) -> tuple[float, float] | None:
        """Saturation torque of each drive at the link side, N × motor peak torque [N m] (None: unknown)."""
        if self.motor is None:
            return None
        return tuple(n * t for n, t in zip(self.gear_ratio, self.motor.peak_torque))  # type: ignore[return-value]

    @property
    def max_joint_speed(self) -> tuple[float, float] | None:
        """Largest joint speed, motor maximum speed / N [rad/s] (None: unknown)."""
        if self.motor is None:
            return None
        return tuple(w / n for n, w in zip(self.gear_ratio, self.motor.max_speed))  # type: ignore[return-value]


_MOTOR_KEYS = {"rated_torque", "peak_torque", "max_speed_rpm"}
_REDUCER_KEYS = {"rated_torque", "peak_torque", "stiffness", "k1", "k2", "k3", "t1", "t2", "belt_stiffness"}


def _table_to(cls: type, name: str, data: dict[str, Any]) -> Any:
    """A Motor or Reducer from its robot-file table (``max_speed_rpm`` converted to rad/s)."""
    allowed = _MOTOR_KEYS if cls is Motor else _REDUCER_KEYS
    _check_keys(name, data, allowed)
    kwargs = dict(data)
    if cls is Motor:
        missing = sorted(_MOTOR_KEYS - set(data))
        if missing:
            raise ConfigError(f"{name}: missing {', '.join(missing)} (a motor needs rated and peak torque and max speed)")
        rpm = _pair(f"{name}.max_speed_rpm", kwargs.pop("max_speed_rpm"))
        kwargs["max_speed"] = tuple(v * 2.0 * math.pi / 60.0 for v in rpm)
    return cls(**kwargs)


TABLE1_INERTIA: Inertia = ((0.083, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.083))


@dataclass(frozen=True)
class Scara:
    """A SCARA arm: two horizontal links, the Z quill, the wrist/tool and a payload.

    All quantities are SI. The default instance is :meth:`Scara.paper`.

    Parameters
    ----------
    link1, link2 : Link
        Shoulder link (length ``a`` of [1]) and elbow link (length ``b``); default
        Table 1: 1 kg, 1 m, centre of mass at mid-link, I_zz = 0.083 kg m^2.
    quill : Quill
        The Z axis (stroke [m], moving mass [kg], inertia [kg m^2]).
    tool : Tool
        Wrist and end effector (mass [kg], inertia [kg m^2]).
    payload : Payload
        Carried part (mass [kg], inertia [kg m^2], offset [m] <= link2.length).
    limits : JointLimits
        Joint ranges [rad].
    joints : Joints
        Joint stiffness [N m/rad] and damping [N m s/rad] (flexible-joint models).
    drives : Drives
        Rotor inertias [kg m^2], gear ratios, servo gains (4-DOF model).
    gravity : float [m/s^2]
        Gravitational acceleration, >= 0 (stiffens only the vertical models, paper and pendulum).
    name : str
        Human-readable robot name.
    defaults_used : tuple of str
        The fields of :data:`DEFAULTED_FIELDS` that a robot file left out, so
        that the Table 1 defaults stood in for the user's data
        (``("joints.stiffness", "drives.kp", ...)``); empty for presets built in
        code, which count as "all given".  It is bookkeeping: it does not take
        part in comparisons; :func:`dataclasses.replace` keeps it and
        :meth:`replace_path` keeps it less the field it sets.

    Raises
    ------
    ConfigError
        If a part is of the wrong type, gravity is negative or not finite, or the
        payload offset exceeds link 2 (the message names the field).

    Examples
    --------
    >>> robot = Scara.paper()
    >>> robot.link1.mass, robot.link2.length, robot.link1.inertia_zz
    (1.0, 1.0, 0.083)
    >>> import dataclasses
    >>> heavier = dataclasses.replace(robot, payload=Payload(mass=0.5))
    >>> heavier.payload.mass
    0.5
    """

    link1: Link = field(default_factory=lambda: Link(1.0, 1.0, 0.5, TABLE1_INERTIA, "link1"))
    link2: Link = field(default_factory=lambda: Link(1.0, 1.0, 0.5, TABLE1_INERTIA, "link2"))
    quill: Quill = field(default_factory=Quill)
    tool: Tool = field(default_factory=Tool)
    payload: Payload = field(default_factory=Payload)
    limits: JointLimits = field(default_factory=JointLimits)
    joints: Joints = field(default_factory=Joints)
    drives: Drives = field(default_factory=Drives)
    gravity: float = 9.81
    name: str = "Table 1 of the paper"
    defaults_used: tuple[str, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "defaults_used", tuple(str(f) for f in self.defaults_used))
        for nm, typ in (("link1", Link), ("link2", Link), ("quill", Quill), ("tool", Tool),
                        ("payload", Payload), ("limits", JointLimits), ("joints", Joints), ("drives", Drives)):
            if not isinstance(getattr(self, nm), typ):
                raise ConfigError(f"{nm}: must be a {typ.__name__}")
        object.__setattr__(self, "gravity", _in_range("gravity", self.gravity, "gravity"))
        if not isinstance(self.name, str):
            raise ConfigError(f"name: must be a string (got {_type_name(self.name)})")
        red = self.drives.reducer
        if red is not None and red.has_stiffness:
            k0 = tuple(float(v) for v in red.tangent_stiffness(0.0))
            if any(not math.isclose(a, b, rel_tol=1e-12) for a, b in zip(k0, self.joints.stiffness)):
                raise ConfigError(
                    f"joints.stiffness: the reducer defines it ({k0[0]:g}, {k0[1]:g} N m/rad at zero torque); "
                    f"give the joint stiffness in one place, [joints] or [drives.reducer] (got "
                    f"{self.joints.stiffness[0]:g}, {self.joints.stiffness[1]:g})")
        if self.payload.offset > self.link2.length:
            raise ConfigError(
                f"payload.offset: must be <= link2.length = {self.link2.length:g} m (got {self.payload.offset:g})"
            )

    @classmethod
    def preset(cls, name: str) -> "Scara":
        """A robot shipped with scaralab, by name: :func:`load_preset`.

        Parameters
        ----------
        name : str
            One of :func:`preset_names` (``scara-400``, ``scara-600``, ``scara-800``).

        Returns
        -------
        Scara
            The preset, its rated payload as ``payload``.
        """
        return load_preset(name)

    @classmethod
    def paper(cls) -> "Scara":
        """Table 1 of [1]: m1 = m2 = 1 kg, L1 = L2 = 1 m, centres of mass at mid-link,
        inertia tensors ``[0.083 0 0; 0 0 0; 0 0 0.083]`` kg m^2 (a thin 1 kg, 1 m rod has
        m L^2 / 12 = 0.0833 kg m^2).  Quill, tool and payload are massless (the paper has
        none); joint stiffness 1000 N m/rad (see ``docs/models.md`` for the reasoning)."""
        return cls()

    # -- derived quantities (no algorithms beyond bookkeeping) -------------------
    @property
    def a(self) -> float:
        """Length of link 1, ``a`` in [1] [m]."""
        return self.link1.length

    @property
    def b(self) -> float:
        """Length of link 2, ``b`` in [1] [m]."""
        return self.link2.length

    @property
    def reach(self) -> float:
        """Outer workspace radius a + b [m]."""
        return self.a + self.b

    @property
    def inner_radius(self) -> float:
        """Inner workspace radius |a - b| [m]."""
        return abs(self.a - self.b)

    @property
    def tip_mass(self) -> float:
        """Mass lumped at the end of link 2: quill + tool + payload [kg]."""
        return self.quill.mass + self.tool.mass + self.payload.mass

    def replace_path(self, path: str, value: Any) -> "Scara":
        """A copy with one (possibly nested) field replaced, re-validated.

        One element of a per-joint pair is set by its index:
        ``robot.replace_path("joints.stiffness[0]", 2e4)``.

        Parameters
        ----------
        path : str
            Dotted field path, e.g. ``"link1.mass"`` or ``"joints.stiffness"``,
            optionally ending in ``[i]`` for one joint's element;
            ``"<link>.inertia_zz"`` sets a Table 1-form tensor diag(I, 0, I) [kg m^2].
        value : Any
            New value, in SI units (radians for limits).

        Returns
        -------
        Scara
            A new, validated robot; ``self`` is unchanged.

        Raises
        ------
        ConfigError
            For an unknown field or an invalid value.

        Examples
        --------
        >>> Scara.paper().replace_path("link1.mass", 2.0).link1.mass
        2.0
        """
        parts = path.split(".")
        if parts[0] == "drives" and len(parts) > 1:
            # a new reducer stiffness carries the joint stiffness with it (one concept, one place)
            drives = _replace_nested(self.drives, parts[1:], value, path)
            red = drives.reducer
            joints = self.joints
            if red is not None and red.has_stiffness:
                joints = Joints(stiffness=tuple(float(v) for v in red.tangent_stiffness(0.0)), damping=joints.damping)
            out = dataclasses.replace(self, drives=drives, joints=joints)
        else:
            out = _replace_nested(self, parts, value, path)
        given = tuple(f for f in out.defaults_used if not (f == path or f.startswith(path + ".")
                                                           or path.startswith(f + ".")))
        return dataclasses.replace(out, defaults_used=given) if given != out.defaults_used else out


#: the fields of each part of a :class:`Scara` that hold a number [SI] (``Link``: ``inertia_zz`` sets the Table 1
#: tensor) or, in the per-joint parts, a pair of numbers (one element by ``[i]``); the tables by part
def _numeric_fields() -> dict[type, tuple[set[str], bool]]:
    return {
        Scara: ({"gravity"}, False), Link: ({"mass", "length", "com", "inertia_zz", "bending_stiffness"}, False),
        Quill: ({"stroke", "mass", "inertia_zz", "bending_stiffness"}, False), Tool: ({"mass", "inertia_zz"}, False),
        Payload: ({"mass", "inertia_zz", "offset"}, False), Joints: ({"stiffness", "damping"}, True),
        Drives: ({"rotor_inertia", "gear_ratio", "kp", "kd", "position_gain", "velocity_gain", "velocity_integral_time",
                  "current_loop_bandwidth"}, True),
        Motor: ({"rated_torque", "peak_torque", "max_speed"}, True),
        Reducer: ({f.name for f in dataclasses.fields(Reducer)}, True),
    }


_PARTS: dict[str, type] = {"link1": Link, "link2": Link, "quill": Quill, "tool": Tool, "payload": Payload,
                           "joints": Joints, "drives": Drives, "motor": Motor, "reducer": Reducer}


def check_numeric_path(path: str) -> str:
    """Refuse a field path that does not name a number of a :class:`Scara` (what a parameter study varies).

    A name, the bookkeeping ``defaults_used``, a joint range (``limits.q1``: a lower and an upper limit), a
    full inertia tensor or the servo kind are not a physical number to set to each of a list of values.

    Parameters
    ----------
    path : str
        Dotted field path of :meth:`Scara.replace_path` (``"link1.mass"``, ``"joints.stiffness[0]"``).

    Returns
    -------
    str
        ``path``, unchanged.

    Raises
    ------
    ConfigError
        Naming the path, what it is, and the numeric fields of its part.

    Examples
    --------
    >>> check_numeric_path("drives.kp[1]")
    'drives.kp[1]'
    """
    tables = _numeric_fields()
    cls: type = Scara
    parts = str(path).split(".")
    for depth, part in enumerate(parts):
        m = re.fullmatch(r"(\w+)(\[(\d+)\])?", part)
        name = m.group(1) if m else part
        numeric, pairs = tables[cls]
        nested = {f.name for f in dataclasses.fields(cls)} & set(_PARTS)
        where = ".".join(parts[:depth]) or "the robot"
        fields = {f.name for f in dataclasses.fields(cls)}
        known = f"numbers of {where}: {', '.join(sorted(numeric))}" + (
            f"; parts with numbers: {', '.join(sorted(nested))}" if nested else "")
        if depth < len(parts) - 1:
            if m is None or m.group(2) or name not in nested:
                what = "holds no number a study varies" if name in fields else "is not a part of " + where
                raise ConfigError(f"{path}: {name!r} {what} ({known})")
            cls = _PARTS[name]
            continue
        if m is None or name not in numeric:
            what = "a part, not a number" if name in nested else ("not a number" if name in fields else "unknown field")
            raise ConfigError(f"{path}: {what}; a parameter study varies a number ({known})")
        if m.group(2) and (not pairs or int(m.group(3)) > 1):
            raise ConfigError(f"{path}: {name!r} has no element [{m.group(3)}]"
                              + (" (one value, not one per joint)" if not pairs else " (joints 0 and 1)"))
    return path


def _replace_nested(obj: Any, parts: list[str], value: Any, path: str) -> Any:
    head = parts[0]
    names = {f.name for f in dataclasses.fields(obj)}
    indexed = re.fullmatch(r"(\w+)\[(\d+)\]", head)
    if indexed and len(parts) == 1 and indexed.group(1) in names:
        # one element of a per-joint pair: ``joints.stiffness[0]``
        name, i = indexed.group(1), int(indexed.group(2))
        current = getattr(obj, name)
        if not isinstance(current, tuple) or i >= len(current):
            raise ConfigError(f"{path}: {name!r} has no element [{i}]")
        return dataclasses.replace(obj, **{name: current[:i] + (value,) + current[i + 1:]})
    if head == "inertia_zz" and isinstance(obj, Link):
        # as ``inertia_zz`` in the TOML file: a slender link along its y axis, Table 1's form
        izz = _in_range(path, value, "inertia")
        return dataclasses.replace(obj, inertia=((izz, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, izz)))
    if head not in names:
        raise ConfigError(f"{path}: unknown field {head!r} (known: {', '.join(sorted(names))})")
    if len(parts) == 1:
        return dataclasses.replace(obj, **{head: value})
    child = getattr(obj, head)
    if child is None and head in _PARTS:
        raise ConfigError(f"{path}: the robot has no {head} (its table is not in the robot file)")
    if not dataclasses.is_dataclass(child):
        raise ConfigError(f"{path}: {head!r} has no fields (it is a value: stop the path at {head!r})")
    return dataclasses.replace(obj, **{head: _replace_nested(child, parts[1:], value, path)})


# -- TOML ---------------------------------------------------------------------------

_LINK_KEYS = {"mass", "length", "com", "inertia_zz", "inertia", "bending_stiffness"}
_TABLES: dict[str, set[str]] = {
    "link1": _LINK_KEYS,
    "link2": _LINK_KEYS,
    "quill": {"stroke", "mass", "inertia_zz", "bending_stiffness"},
    "tool": {"mass", "inertia_zz"},
    "payload": {"mass", "inertia_zz", "offset"},
    "limits": {"q1_deg", "q2_deg", "yaw_deg"},
    "joints": {"stiffness", "damping"},
    "drives": {"rotor_inertia", "gear_ratio", "kp", "kd", "servo", "position_gain", "velocity_gain", "motor",
               "reducer", "velocity_integral_time", "current_loop_bandwidth_hz"},
}
_TOP_KEYS = {"name", "gravity"}

#: Physical fields whose absence from a robot file is announced: the Table 1 default stands in for
#: data only the user has.  (Quill, tool and payload default to nothing, the limits to a full turn;
#: those defaults describe an absence and are not announced.)
DEFAULTED_FIELDS: tuple[str, ...] = (
    "link1.mass", "link1.length", "link1.com", "link1.inertia",
    "link2.mass", "link2.length", "link2.com", "link2.inertia",
    "joints.stiffness", "joints.damping",
    "drives.rotor_inertia", "drives.gear_ratio", "drives.kp", "drives.kd", "drives.motor", "drives.reducer",
    "drives.velocity_integral_time",
)


def _missing_fields(data: dict[str, Any]) -> tuple[str, ...]:
    """The :data:`DEFAULTED_FIELDS` a robot file's mapping does not give."""
    out = []
    drives = data.get("drives", {})
    drives = drives if isinstance(drives, dict) else {}
    missing_drives = set(_missing_drive_fields(drives))
    reducer = drives.get("reducer", {})
    reducer_stiffness = isinstance(reducer, dict) and ("stiffness" in reducer or "k1" in reducer)
    for path in DEFAULTED_FIELDS:
        table, key = path.split(".")
        given = data.get(table, {})
        if not isinstance(given, dict):
            given = {}
        if table == "drives":  # the sizing rule's gaps (models.drive_sizing)
            if key in ("kp", "kd"):
                present = "servo gains" not in missing_drives or key in drives
            elif key == "velocity_integral_time":  # the rule's integrator comes with the rule's gains only
                present = not ("servo gains" in missing_drives and "kp" not in drives and "kd" not in drives)
            else:
                present = key not in missing_drives
        elif path == "joints.stiffness" and reducer_stiffness:
            present = True
        elif key == "inertia":
            present = "inertia" in given or "inertia_zz" in given
        elif key == "com":
            present = "com" in given or "length" in given  # com follows a given length (mid-link)
        else:
            present = key in given
        if not present:
            out.append(path)
    return tuple(out)


def _reducer_joint_stiffness(red: Reducer) -> tuple[float, float]:
    """The joint stiffness a reducer gives (tangent at zero torque, belt in series), checked against the
    ``joints.stiffness`` range in the names of the reducer fields it comes from (the user never wrote it)."""
    k0 = tuple(float(v) for v in red.tangent_stiffness(0.0))
    lo, hi, unit = RANGES["joints.stiffness"]
    source = "k1" if red.has_curve else "stiffness"
    for i, k in enumerate(k0):
        if not lo <= k <= hi:
            fields = f"drives.reducer.{source}[{i}]" + (f" with belt_stiffness[{i}] in series"
                                                        if red.belt_stiffness is not None else "")
            raise ConfigError(f"{fields}: the joint stiffness it gives (joints.stiffness[{i}], at zero torque) must "
                              f"lie in the physical range [{lo:g}, {hi:g}] {unit} (got {k:g})")
    return k0  # type: ignore[return-value]


def _check_keys(table: str, data: dict[str, Any], allowed: set[str]) -> None:
    for key in data:
        if key not in allowed:
            where = f"{table}.{key}" if table else key
            raise ConfigError(f"{where}: unknown field (allowed: {', '.join(sorted(allowed))})")


def _link_from(name: str, data: dict[str, Any], default: Link) -> Link:
    if not isinstance(data, dict):
        raise ConfigError(f"{name}: must be a table")
    _check_keys(name, data, _LINK_KEYS)
    if "inertia" in data and "inertia_zz" in data:
        raise ConfigError(f"{name}: give either inertia_zz or a full 3x3 inertia, not both")
    length = data.get("length", default.length)
    if "inertia" in data:
        inertia = data["inertia"]
    elif "inertia_zz" in data:
        izz = _in_range(f"{name}.inertia_zz", data["inertia_zz"], "inertia")
        inertia = ((izz, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, izz))
    else:
        inertia = default.inertia
    com = data.get("com", default.com if "length" not in data else 0.5 * _finite(f"{name}.length", length))
    return Link(mass=data.get("mass", default.mass), length=length, com=com, inertia=inertia, name=name,
                bending_stiffness=data.get("bending_stiffness", default.bending_stiffness))


def robot_from_dict(data: dict[str, Any]) -> Scara:
    """Build a :class:`Scara` from the nested mapping of a robot TOML file.

    Missing fields take the Table 1 defaults; unknown fields are refused.
    The robot's ``defaults_used`` lists the missing fields of :data:`DEFAULTED_FIELDS`.

    Parameters
    ----------
    data : dict
        Tables ``link1``, ``link2``, ``quill``, ``tool``, ``payload``, ``limits``
        (``q1_deg``, ``q2_deg``, ``yaw_deg`` [deg]), ``joints``, ``drives`` and the
        keys ``name``, ``gravity``; every other quantity in SI units.  A link
        given a ``length`` but no ``com`` gets its centre of mass at mid-link.

    Returns
    -------
    Scara
        The validated robot.

    Raises
    ------
    ConfigError
        Naming the field and the constraint.
    """
    _check_keys("", data, set(_TABLES) | _TOP_KEYS)
    base = Scara.paper()
    kwargs: dict[str, Any] = {}
    for nm in ("link1", "link2"):
        if nm in data:
            kwargs[nm] = _link_from(nm, data[nm], getattr(base, nm))
    defaults = _missing_fields(data)  # before the placeholders below fill the drives table
    drives_table = data.get("drives", {})
    if not isinstance(drives_table, dict):
        raise ConfigError("drives: must be a table")
    missing_drives = _missing_drive_fields(drives_table)
    if missing_drives:  # parse what is given (placeholders for the rest); the sizing rule fills the gaps below
        data = {**data, "drives": {**_toy_drive_fields(drives_table), **drives_table}}
    for nm, cls in (("quill", Quill), ("tool", Tool), ("payload", Payload), ("drives", Drives), ("joints", Joints)):
        if nm in data:
            if not isinstance(data[nm], dict):
                raise ConfigError(f"{nm}: must be a table")
            _check_keys(nm, data[nm], _TABLES[nm])
            table = dict(data[nm])
            red = kwargs["drives"].reducer if "drives" in kwargs else None
            if nm == "joints" and red is not None and red.has_stiffness:
                if "stiffness" in table:
                    source = ("drives.reducer.k1, k2, k3, t1, t2 (the catalogue curve)" if red.has_curve
                              else "drives.reducer.stiffness")
                    raise ConfigError(f"joints.stiffness, {source}: both give the joint stiffness; give it in one "
                                      "place")
                table["stiffness"] = _reducer_joint_stiffness(red)
            if nm == "drives" and "current_loop_bandwidth_hz" in table:
                hz = _pair("drives.current_loop_bandwidth_hz", table.pop("current_loop_bandwidth_hz"))
                table["current_loop_bandwidth"] = tuple(
                    2.0 * math.pi * _in_range(f"drives.current_loop_bandwidth_hz[{i}]", hz[i],
                                              "drives.current_loop_bandwidth_hz") for i in range(2))
            kwargs[nm] = cls(**table)
    red = kwargs["drives"].reducer if "drives" in kwargs else None
    if "joints" not in kwargs and red is not None and red.has_stiffness:
        # linear analyses use the tangent stiffness at zero torque (an arm at rest carries none)
        kwargs["joints"] = Joints(stiffness=_reducer_joint_stiffness(red))
    if "limits" in data:
        lim = data["limits"]
        if not isinstance(lim, dict):
            raise ConfigError("limits: must be a table")
        _check_keys("limits", lim, _TABLES["limits"])
        kwargs["limits"] = JointLimits(**{
            k[:-4]: tuple(math.radians(x) for x in _pair(f"limits.{k}", v)) for k, v in lim.items()
        })
    if "gravity" in data:
        kwargs["gravity"] = data["gravity"]
    if missing_drives:
        kwargs["drives"] = _sized_drives(kwargs, drives_table, missing_drives)
    if "name" in data:
        if not isinstance(data["name"], str):
            raise ConfigError("name: must be a string")
        kwargs["name"] = data["name"]
    return Scara(**kwargs, defaults_used=defaults)


#: SI unit of each of :data:`DEFAULTED_FIELDS`, for messages.
DEFAULTED_UNITS: dict[str, str] = {k: ("" if v == "1" else v) for k, v in FIELD_UNITS.items()}


def describe_defaults(robot: "Scara") -> str:
    """One line naming the defaults that stood in for a robot file's missing fields ('' if none).

    Parameters
    ----------
    robot : Scara
        Its ``defaults_used`` (set by :func:`robot_from_dict`).

    Returns
    -------
    str
        ``"Table 1 defaults stand in for ...: field = value unit; ..."``, or ``""``.

    Examples
    --------
    >>> describe_defaults(robot_from_dict({"name": "x", "link1": {"mass": 2.0, "length": 1.0, "inertia_zz": 0.1},
    ...     "link2": {"mass": 1.0, "length": 1.0, "inertia_zz": 0.1}, "joints": {"stiffness": [1e3, 1e3]},
    ...     "drives": {"rotor_inertia": [1e-4, 1e-4], "gear_ratio": [50, 50], "kp": [1e3, 1e3], "kd": [1.0, 1.0]}}))
    'Table 1 defaults stand in for fields the robot file does not give: joints.damping = [0.0, 0.0] N m s/rad'
    """
    if not robot.defaults_used:
        return ""
    table1 = [f for f in robot.defaults_used if not f.startswith("drives.")]
    sized = [f for f in robot.defaults_used if f.startswith("drives.")]
    used = robot_to_dict(robot)
    parts = []
    if table1:
        vals = default_values(table1)
        items = [f"{f} = {v}{' ' + DEFAULTED_UNITS.get(f.split('.')[1], '') if DEFAULTED_UNITS.get(f.split('.')[1]) else ''}"
                 for f, v in vals.items()]
        parts.append("Table 1 defaults stand in for fields the robot file does not give: " + "; ".join(items))
    if sized:
        items = []
        for f in sized:
            key = f.split(".")[1]
            v = used["drives"].get(key)
            if isinstance(v, dict):  # motor, reducer: name the limits
                v = ", ".join(f"{k} {_fmt(x)}" for k, x in v.items())
            else:
                v = _fmt(v)
            unit = DEFAULTED_UNITS.get(key, "")
            items.append(f"{f} = {v}{' ' + unit if unit else ''}")
        parts.append("drives sized from the arm (rule: scaralab.models.drive_sizing) for fields the robot file does "
                     "not give: " + "; ".join(items))
    return "; ".join(parts)


def _fmt(v: Any) -> str:
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(f"{float(x):.4g}" for x in v) + "]"
    return f"{float(v):.4g}" if isinstance(v, (int, float)) else str(v)


def default_values(fields: tuple[str, ...] | list[str]) -> dict[str, Any]:
    """The Table 1 default of each named field, SI units.

    Parameters
    ----------
    fields : sequence of str
        Dotted names from :data:`DEFAULTED_FIELDS`, e.g. ``"joints.stiffness"``.

    Returns
    -------
    dict
        Field -> value as in :func:`robot_to_dict` (``"joints.stiffness"`` -> ``[1000.0, 1000.0]`` [N m/rad]).
    """
    base = robot_to_dict(Scara.paper())
    return {f: base[f.split(".")[0]][f.split(".")[1]] for f in fields}


#: the pieces of a drive train a robot file may leave out; the sizing rule of
#: :mod:`scaralab.models.drive_sizing` stands in for each missing one (announced as a default).  Motor
#: and reducer limits are sized only when the file has no ``[drives]`` at all: inside a given table
#: their absence means "no limit known".
DRIVE_PIECES = ("rotor_inertia", "gear_ratio", "servo gains", "motor", "reducer")


def _missing_drive_fields(table: dict[str, Any]) -> tuple[str, ...]:
    missing = [k for k in ("rotor_inertia", "gear_ratio") if k not in table]
    if table.get("servo", "pd") == "pd" and not ("kp" in table and "kd" in table):
        missing.append("servo gains")
    if not table:  # no [drives] at all: motors and reducers are sized too; a given table without them means "unknown"
        missing += ["motor", "reducer"]
    return tuple(missing)


def _toy_drive_fields(table: dict[str, Any]) -> dict[str, Any]:
    """Placeholders so that a partial [drives] table parses; the sized values replace them."""
    toy = Drives()
    out: dict[str, Any] = {"rotor_inertia": toy.rotor_inertia, "gear_ratio": toy.gear_ratio}
    if table.get("servo", "pd") == "pd":
        out.update(kp=toy.kp, kd=toy.kd)
    return out


def _sized_drives(kwargs: dict[str, Any], table: dict[str, Any], missing: tuple[str, ...]) -> Drives:
    # local import: the sizing rule uses the rigid-arm dynamics of the models wing, which imports this module
    from scaralab.models.drive_sizing import size_drives  # local: cycle with scaralab.models.drive_sizing

    given = kwargs["drives"]
    probe = Scara(**kwargs)
    try:
        sized = size_drives(probe, gear_ratio=None if "gear_ratio" in missing else given.gear_ratio,
                            rotor_inertia=None if "rotor_inertia" in missing else given.rotor_inertia)
    except ConfigError as exc:  # a sized value out of its range: the user never wrote it; say where it came from
        field_name, _, constraint = str(exc).partition(": ")
        k = ", ".join(f"{v:g}" for v in probe.joints.stiffness)
        raise ConfigError(
            f"{field_name}: not in the robot file but sized from the arm (rule: scaralab.models.drive_sizing, from "
            f"the joint stiffness [{k}] N m/rad and the links' inertia), and the sized value {constraint}; give "
            f"[drives] {', '.join(m for m in missing if m not in ('motor', 'reducer')).replace('servo gains', 'kp, kd')}"
            " in the robot file") from None
    ti = given.velocity_integral_time
    if given.servo == "cascade" or "servo gains" not in missing:
        kp, kd = given.kp, given.kd
    else:  # a PD servo with one gain or none given: the rule's for the missing ones (and its integrator)
        kp = given.kp if "kp" in table else sized.kp
        kd = given.kd if "kd" in table else sized.kd
        if "velocity_integral_time" not in table and "kp" not in table and "kd" not in table:
            ti = sized.velocity_integral_time
    return dataclasses.replace(
        given,
        rotor_inertia=sized.rotor_inertia if "rotor_inertia" in missing else given.rotor_inertia,
        gear_ratio=sized.gear_ratio if "gear_ratio" in missing else given.gear_ratio,
        kp=kp,
        kd=kd,
        velocity_integral_time=ti,
        motor=sized.motor if "motor" in missing else given.motor,
        reducer=sized.reducer if "reducer" in missing else given.reducer,
    )


def robot_to_dict(robot: Scara) -> dict[str, Any]:
    """The nested mapping written by :func:`save_robot` (round-trips through :func:`robot_from_dict`).

    Parameters
    ----------
    robot : Scara
        The robot.

    Returns
    -------
    dict
        TOML-ready tables, SI units except the limits (``q1_deg``, ... [deg]);
        link inertias as full 3x3 lists [kg m^2].
    """

    def link(lk: Link) -> dict[str, Any]:
        out = {"mass": lk.mass, "length": lk.length, "com": lk.com, "inertia": [list(r) for r in lk.inertia]}
        if lk.bending_stiffness is not None:  # absent = rigid (TOML has no null)
            out["bending_stiffness"] = lk.bending_stiffness
        return out

    def without_none(d: dict[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in d.items() if v is not None}

    return {
        "name": robot.name,
        "gravity": robot.gravity,
        "link1": link(robot.link1),
        "link2": link(robot.link2),
        "quill": without_none(dataclasses.asdict(robot.quill)),
        "tool": dataclasses.asdict(robot.tool),
        "payload": dataclasses.asdict(robot.payload),
        "limits": {f"{nm}_deg": [math.degrees(x) for x in getattr(robot.limits, nm)] for nm in ("q1", "q2", "yaw")},
        "joints": ({"damping": list(robot.joints.damping)}
                   if robot.drives.reducer is not None and robot.drives.reducer.has_stiffness
                   else {"stiffness": list(robot.joints.stiffness), "damping": list(robot.joints.damping)}),
        "drives": _drives_to_dict(robot.drives),
    }


def _drives_to_dict(d: Drives) -> dict[str, Any]:
    out: dict[str, Any] = {"rotor_inertia": list(d.rotor_inertia), "gear_ratio": list(d.gear_ratio), "servo": d.servo}
    if d.servo == "cascade":
        out["position_gain"] = list(d.position_gain)
        out["velocity_gain"] = list(d.velocity_gain)
    else:
        out["kp"] = list(d.kp)
        out["kd"] = list(d.kd)
    if d.velocity_integral_time is not None:
        out["velocity_integral_time"] = list(d.velocity_integral_time)
    if d.current_loop_bandwidth is not None:
        out["current_loop_bandwidth_hz"] = [w / (2.0 * math.pi) for w in d.current_loop_bandwidth]
    if d.motor is not None:
        out["motor"] = {"rated_torque": list(d.motor.rated_torque), "peak_torque": list(d.motor.peak_torque),
                        "max_speed_rpm": [w * 60.0 / (2.0 * math.pi) for w in d.motor.max_speed]}
    if d.reducer is not None:
        out["reducer"] = {f.name: list(getattr(d.reducer, f.name)) for f in dataclasses.fields(d.reducer)
                          if getattr(d.reducer, f.name) is not None}
    return out


#: Largest robot file read [bytes]; a robot file is a few hundred bytes.
MAX_FILE_BYTES = 1 << 20


def load_robot(path: str | Path | None = None) -> Scara:
    """Read a robot TOML file; ``None`` gives the embedded default, :meth:`Scara.paper`.

    Only a regular, non-empty UTF-8 file of at most ``MAX_FILE_BYTES`` is read (a
    directory, a FIFO or a device is refused before it is opened, so nothing blocks).

    Parameters
    ----------
    path : str or Path or None
        The robot file (TOML, SI units; every field in docs/robot-file.md).

    Returns
    -------
    Scara
        The validated robot.

    Raises
    ------
    ConfigError
        If the file is missing, not a regular file, empty, not UTF-8, not valid TOML
        (or nested too deeply), or holds an invalid field.
    """
    if path is None:
        return Scara.paper()
    p = Path(path)
    text = read_text_file(p, "--config", MAX_FILE_BYTES)
    if not text.strip():
        raise ConfigError(f"--config {p}: the file is empty (leave out --config for the Table 1 robot)")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"--config {p}: malformed TOML ({' '.join(str(exc).split())})") from None
    except RecursionError:
        raise ConfigError(f"--config {p}: malformed TOML (nested too deeply)") from None
    return robot_from_dict(data)


def read_text_file(path: Path, option: str, max_bytes: int) -> str:
    """The UTF-8 text of a regular file, refusing anything else before opening it.

    Parameters
    ----------
    path : Path
        The file.
    option : str
        Name of the input in messages (``--config``, ``--history``), or ``""`` to name it by its path
        alone (a positional argument).
    max_bytes : int
        Largest size accepted [bytes].

    Returns
    -------
    str

    Raises
    ------
    ConfigError
        Missing, not a regular file (directory, FIFO, device), too large, unreadable or
        not UTF-8.
    """
    where = f"{option} {path}" if option else str(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise ConfigError(f"{where}: cannot read file ({exc.strerror})") from None
    except ValueError as exc:  # an embedded NUL byte in the name
        raise ConfigError(f"{option + ' ' if option else ''}{path!r}: invalid file name ({exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise ConfigError(f"{where}: is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise ConfigError(f"{where}: not a regular file (a FIFO, socket or device is not read)")
    if st.st_size > max_bytes:
        raise ConfigError(f"{where}: too large ({st.st_size} bytes > {max_bytes})")
    try:
        with open(path, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise ConfigError(f"{where}: cannot read file ({exc.strerror})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{where}: not UTF-8 text (byte {exc.start} is invalid)") from None


def save_robot(robot: Scara, path: str | Path) -> None:
    """Write ``robot`` as TOML (atomically: a temporary file renamed into place).

    Parameters
    ----------
    robot : Scara
        The robot (written as :func:`robot_to_dict`).
    path : str or Path
        Destination file; ``<path>.tmp`` is written first and renamed over it.
    """
    import tomli_w  # local: heavy (tomli_w)

    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(tomli_w.dumps(robot_to_dict(robot)), encoding="utf-8")
    tmp.replace(p)


# -- presets: realistic robots shipped with the package ---------------------------------

@dataclass(frozen=True)
class PresetInfo:
    """What the preset index says about a shipped robot (the robot file cannot hold it).

    Parameters
    ----------
    name : str
        The preset's name (``--robot NAME``).
    file : str
        Its robot TOML file inside the package folder ``scaralab/presets``.
    max_payload_kg : float
        The vendor class's maximum payload [kg]; the file's ``payload.mass`` is the rated payload.
    description : str
        One line: the industrial class it stands for.
    source_doc : str
        Where each of its numbers is sourced or estimated (``docs/robots.md#NAME``).
    """

    name: str
    file: str
    max_payload_kg: float
    description: str
    source_doc: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (``max_payload_kg``, ...)."""
        return dataclasses.asdict(self)


def _preset_index() -> dict[str, PresetInfo]:
    text = resources.files("scaralab").joinpath("presets", "index.toml").read_text(encoding="utf-8")
    return {name: PresetInfo(name=name, **entry) for name, entry in tomllib.loads(text).items()}


def preset_names() -> tuple[str, ...]:
    """Names of the robots shipped with scaralab, sorted.

    Returns
    -------
    tuple of str
        The names ``--robot`` and :func:`load_preset` accept.

    Examples
    --------
    >>> preset_names()
    ('scara-400', 'scara-600', 'scara-800')
    """
    return tuple(sorted(_preset_index()))


def preset_info(name: str) -> PresetInfo:
    """The index entry of a shipped robot.

    Parameters
    ----------
    name : str
        One of :func:`preset_names`.

    Returns
    -------
    PresetInfo
        Its file, maximum payload [kg], description and documentation anchor.

    Raises
    ------
    ConfigError
        For an unknown name, naming ``robot`` and listing the known names.
    """
    index = _preset_index()
    if name not in index:
        raise ConfigError(f"robot: unknown robot {name!r} (known: {', '.join(sorted(index))})")
    return index[name]


def load_preset(name: str) -> Scara:
    """A robot shipped with scaralab, read from its TOML file inside the package.

    Parameters
    ----------
    name : str
        One of :func:`preset_names`.

    Returns
    -------
    Scara
        With the rated payload as ``payload``; sources and estimate rules of every value in
        ``docs/robots.md``.

    Raises
    ------
    ConfigError
        For an unknown name, naming ``robot`` and listing the known names.

    Examples
    --------
    >>> r = load_preset("scara-600")
    >>> round(r.reach, 3), r.payload.mass
    (0.6, 3.0)
    """
    info = preset_info(name)
    text = resources.files("scaralab").joinpath("presets", info.file).read_text(encoding="utf-8")
    return robot_from_dict(tomllib.loads(text))
