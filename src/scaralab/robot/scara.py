"""The SCARA robot model: parameters only, in SI units, validated on construction.

A :class:`Scara` is a frozen dataclass of its parts (:mod:`scaralab.robot.parts`,
:mod:`scaralab.robot.drives`); variants are made with :func:`dataclasses.replace` (or
:meth:`Scara.replace_path` for nested fields), which re-validates.  Angles are radians inside the
package; the TOML file (:mod:`scaralab.robot.files`) names every non-SI quantity by its unit
(``q1_deg``).

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", Table 1.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Any

from scaralab.errors import ConfigError
from scaralab.robot.drives import Drives, Motor, Reducer
from scaralab.robot.parts import Inertia, JointLimits, Joints, Link, Payload, Quill, Tool, _in_range, _type_name

__all__ = ["Scara", "check_numeric_path"]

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
        for nm, typ in (
            ("link1", Link),
            ("link2", Link),
            ("quill", Quill),
            ("tool", Tool),
            ("payload", Payload),
            ("limits", JointLimits),
            ("joints", Joints),
            ("drives", Drives),
        ):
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
                    f"{self.joints.stiffness[0]:g}, {self.joints.stiffness[1]:g})"
                )
        if self.payload.offset > self.link2.length:
            raise ConfigError(
                f"payload.offset: must be <= link2.length = {self.link2.length:g} m (got {self.payload.offset:g})"
            )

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
        given = tuple(
            f for f in out.defaults_used if not (f == path or f.startswith(path + ".") or path.startswith(f + "."))
        )
        return dataclasses.replace(out, defaults_used=given) if given != out.defaults_used else out


#: the fields of each part of a :class:`Scara` that hold a number [SI] (``Link``: ``inertia_zz`` sets the Table 1
#: tensor) or, in the per-joint parts, a pair of numbers (one element by ``[i]``); the tables by part
def _numeric_fields() -> dict[type, tuple[set[str], bool]]:
    return {
        Scara: ({"gravity"}, False),
        Link: ({"mass", "length", "com", "inertia_zz", "bending_stiffness"}, False),
        Quill: ({"stroke", "mass", "inertia_zz", "bending_stiffness"}, False),
        Tool: ({"mass", "inertia_zz"}, False),
        Payload: ({"mass", "inertia_zz", "offset"}, False),
        Joints: ({"stiffness", "damping"}, True),
        Drives: (
            {
                "rotor_inertia",
                "gear_ratio",
                "kp",
                "kd",
                "position_gain",
                "velocity_gain",
                "velocity_integral_time",
                "current_loop_bandwidth",
            },
            True,
        ),
        Motor: ({"rated_torque", "peak_torque", "max_speed"}, True),
        Reducer: ({f.name for f in dataclasses.fields(Reducer)}, True),
    }


_PARTS: dict[str, type] = {
    "link1": Link,
    "link2": Link,
    "quill": Quill,
    "tool": Tool,
    "payload": Payload,
    "joints": Joints,
    "drives": Drives,
    "motor": Motor,
    "reducer": Reducer,
}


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
            f"; parts with numbers: {', '.join(sorted(nested))}" if nested else ""
        )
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
            raise ConfigError(
                f"{path}: {name!r} has no element [{m.group(3)}]"
                + (" (one value, not one per joint)" if not pairs else " (joints 0 and 1)")
            )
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
        return dataclasses.replace(obj, **{name: current[:i] + (value,) + current[i + 1 :]})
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
