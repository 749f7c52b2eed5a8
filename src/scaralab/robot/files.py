"""The robot file: the TOML reader and writer, and the defaults that stand in for missing fields.

:func:`load_robot` reads a robot TOML file (a regular UTF-8 file of at most :data:`MAX_FILE_BYTES`,
refused before it is opened otherwise: a FIFO never blocks), :func:`robot_from_dict` builds the
:class:`~scaralab.robot.Scara` from its tables, and :func:`save_robot` writes one atomically.  Fields a
file leaves out take the Table 1 defaults, except the drive trains: those are sized from the arm by
the rule of :mod:`scaralab.models.drive_sizing`, which this module calls.  That makes the reader a layer
above the models (which use the dataclasses of :mod:`scaralab.robot.parts`, :mod:`~scaralab.robot.drives`
and :mod:`~scaralab.robot.scara` only); every default used is announced (:func:`describe_defaults`).
"""

from __future__ import annotations

import dataclasses
import math
import os
import stat
import tomllib
from pathlib import Path
from typing import Any

from scaralab.errors import ConfigError
from scaralab.models.drive_sizing import size_drives
from scaralab.robot.drives import Drives, Reducer
from scaralab.robot.parts import (
    FIELD_UNITS,
    RANGES,
    JointLimits,
    Joints,
    Link,
    Payload,
    Quill,
    Tool,
    _check_keys,
    _finite,
    _in_range,
    _pair,
)
from scaralab.robot.scara import Scara

__all__ = [
    "load_robot",
    "save_robot",
    "robot_to_toml",
    "robot_from_dict",
    "robot_to_dict",
    "read_text_file",
    "read_toml_file",
    "DEFAULTED_FIELDS",
    "describe_defaults",
]

_LINK_KEYS = {"mass", "length", "com", "inertia_zz", "inertia", "bending_stiffness"}
_TABLES: dict[str, set[str]] = {
    "link1": _LINK_KEYS,
    "link2": _LINK_KEYS,
    "quill": {"stroke", "mass", "inertia_zz", "bending_stiffness"},
    "tool": {"mass", "inertia_zz"},
    "payload": {"mass", "inertia_zz", "offset"},
    "limits": {"q1_deg", "q2_deg", "yaw_deg"},
    "joints": {"stiffness", "damping"},
    "drives": {
        "rotor_inertia",
        "gear_ratio",
        "kp",
        "kd",
        "servo",
        "position_gain",
        "velocity_gain",
        "motor",
        "reducer",
        "velocity_integral_time",
        "current_loop_bandwidth_hz",
        "z",
        "yaw",
    },
}
_TOP_KEYS = {"name", "gravity"}

#: Physical fields whose absence from a robot file is announced: the Table 1 default stands in for
#: data only the user has.  (Quill, tool and payload default to nothing, the limits to a full turn;
#: those defaults describe an absence and are not announced.)
DEFAULTED_FIELDS: tuple[str, ...] = (
    "link1.mass",
    "link1.length",
    "link1.com",
    "link1.inertia",
    "link2.mass",
    "link2.length",
    "link2.com",
    "link2.inertia",
    "joints.stiffness",
    "joints.damping",
    "drives.rotor_inertia",
    "drives.gear_ratio",
    "drives.kp",
    "drives.kd",
    "drives.motor",
    "drives.reducer",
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
            fields = f"drives.reducer.{source}[{i}]" + (
                f" with belt_stiffness[{i}] in series" if red.belt_stiffness is not None else ""
            )
            raise ConfigError(
                f"{fields}: the joint stiffness it gives (joints.stiffness[{i}], at zero torque) must "
                f"lie in the physical range [{lo:g}, {hi:g}] {unit} (got {k:g})"
            )
    return k0  # type: ignore[return-value]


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
    return Link(
        mass=data.get("mass", default.mass),
        length=length,
        com=com,
        inertia=inertia,
        name=name,
        bending_stiffness=data.get("bending_stiffness", default.bending_stiffness),
    )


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
    if isinstance(data.get("drives"), dict) and data["drives"]:
        # catalogue parts by name: their data, as if typed (typed fields override)
        data = {**data, "drives": _named_parts(data["drives"])}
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
                    source = (
                        "drives.reducer.k1, k2, k3, t1, t2 (the catalogue curve)"
                        if red.has_curve
                        else "drives.reducer.stiffness"
                    )
                    raise ConfigError(
                        f"joints.stiffness, {source}: both give the joint stiffness; give it in one place"
                    )
                table["stiffness"] = _reducer_joint_stiffness(red)
            if nm == "drives" and "current_loop_bandwidth_hz" in table:
                hz = _pair("drives.current_loop_bandwidth_hz", table.pop("current_loop_bandwidth_hz"))
                table["current_loop_bandwidth"] = tuple(
                    2.0
                    * math.pi
                    * _in_range(f"drives.current_loop_bandwidth_hz[{i}]", hz[i], "drives.current_loop_bandwidth_hz")
                    for i in range(2)
                )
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
        kwargs["limits"] = JointLimits(
            **{k[:-4]: tuple(math.radians(x) for x in _pair(f"limits.{k}", v)) for k, v in lim.items()}
        )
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
        vals = _default_values(table1)
        items = [
            f"{f} = {v}{' ' + DEFAULTED_UNITS.get(f.split('.')[1], '') if DEFAULTED_UNITS.get(f.split('.')[1]) else ''}"
            for f, v in vals.items()
        ]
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
        parts.append(
            "drives sized from the arm (rule: scaralab.models.drive_sizing) for fields the robot file does "
            "not give: " + "; ".join(items)
        )
    return "; ".join(parts)


def _fmt(v: Any) -> str:
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(f"{float(x):.4g}" for x in v) + "]"
    return f"{float(v):.4g}" if isinstance(v, (int, float)) else str(v)


def _default_values(fields: tuple[str, ...] | list[str]) -> dict[str, Any]:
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
    given = kwargs["drives"]
    probe = Scara(**kwargs)
    try:
        sized = size_drives(
            probe,
            gear_ratio=None if "gear_ratio" in missing else given.gear_ratio,
            rotor_inertia=None if "rotor_inertia" in missing else given.rotor_inertia,
        )
    except ConfigError as exc:  # a sized value out of its range: the user never wrote it; say where it came from
        field_name, _, constraint = str(exc).partition(": ")
        k = ", ".join(f"{v:g}" for v in probe.joints.stiffness)
        raise ConfigError(
            f"{field_name}: not in the robot file but sized from the arm (rule: scaralab.models.drive_sizing, from "
            f"the joint stiffness [{k}] N m/rad and the links' inertia), and the sized value {constraint}; give "
            f"[drives] {', '.join(m for m in missing if m not in ('motor', 'reducer')).replace('servo gains', 'kp, kd')}"
            " in the robot file"
        ) from None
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
        "joints": (
            {"damping": list(robot.joints.damping)}
            if robot.drives.reducer is not None and robot.drives.reducer.has_stiffness
            else {"stiffness": list(robot.joints.stiffness), "damping": list(robot.joints.damping)}
        ),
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
        out["motor"] = _motor_table(d.motor)
    if d.reducer is not None:
        out["reducer"] = _reducer_table(d.reducer)
    for nm in ("z", "yaw"):
        if getattr(d, nm) is not None:
            out[nm] = _axis_table(getattr(d, nm))
    return out


def _motor_table(motor: Any) -> dict[str, Any]:
    """The ``[drives.motor]`` table of a :class:`Motor` (speeds in rpm, as the file writes them)."""
    out = {
        "rated_torque": list(motor.rated_torque),
        "peak_torque": list(motor.peak_torque),
        "max_speed_rpm": [w * 60.0 / (2.0 * math.pi) for w in motor.max_speed],
    }
    if motor.thermal_time_constant is not None:
        out["thermal_time_constant"] = list(motor.thermal_time_constant)
    return out


def _axis_table(axis: Any) -> dict[str, Any]:
    """The ``[drives.z]`` / ``[drives.yaw]`` table of an :class:`~scaralab.robot.AxisDrive` (speed in rpm)."""
    out = {f.name: getattr(axis, f.name) for f in dataclasses.fields(axis) if getattr(axis, f.name) is not None}
    out["max_speed_rpm"] = out.pop("max_speed") * 60.0 / (2.0 * math.pi)
    if axis.lead is None:  # the efficiency is the screw's: the wrist has none
        out.pop("efficiency")
    return out


def _named_axis_parts(name: str, table: Any) -> Any:
    """A ``[drives.z]`` / ``[drives.yaw]`` table with its ``motor = NAME`` and ``screw = NAME`` replaced by the
    catalogue's data (typed fields override): the motor gives its torques, speed, rotor inertia (and thermal
    time constant), the screw its lead (and axial stiffness where published)."""
    if not isinstance(table, dict):
        return table
    from scaralab.catalogue import find_motor, find_screw  # local: heavy (reads the catalogue files)

    out = {k: v for k, v in table.items() if k not in ("motor", "screw")}
    for key, find in (("motor", find_motor), ("screw", find_screw)):
        if key not in table:
            continue
        if key == "screw" and name == "drives.yaw":
            raise ConfigError("drives.yaw.screw: the ball-screw spline's lead belongs to [drives.z]")
        value = table[key]
        if not isinstance(value, str):
            raise ConfigError(f"{name}.{key}: a catalogue part name (got {value!r})")
        try:
            part = find(value)
        except ConfigError as exc:
            raise ConfigError(f"{name}.{key}: {str(exc).removeprefix(f'{key}: ')}") from None
        if key == "motor":
            data = {
                "rated_torque": part.rated_torque,
                "peak_torque": part.peak_torque,
                "max_speed_rpm": part.max_speed * 60.0 / (2.0 * math.pi),
                "rotor_inertia": part.rotor_inertia,
                "thermal_time_constant": part.thermal_time_constant,
            }
        else:
            data = {"lead": part.lead, "axial_stiffness": part.axial_stiffness}
        out = {**{k: v for k, v in data.items() if v is not None}, **out}
    return out


def _reducer_table(reducer: Reducer) -> dict[str, Any]:
    """The ``[drives.reducer]`` table of a :class:`Reducer` (the fields it gives; speeds in rpm, as the file
    writes them)."""
    out = {
        f.name: list(getattr(reducer, f.name))
        for f in dataclasses.fields(reducer)
        if getattr(reducer, f.name) is not None
    }
    if "max_input_speed" in out:
        out["max_input_speed_rpm"] = [w * 60.0 / (2.0 * math.pi) for w in out.pop("max_input_speed")]
    return out


def _named_parts(drives: dict[str, Any]) -> dict[str, Any]:
    """``drives`` with the catalogue parts it names replaced by their data (:mod:`scaralab.catalogue`).

    ``motor`` or ``reducer`` may be a part name (both joints), a list of two names (joints 1 and 2), or a
    table with ``part`` (a name or two) beside typed fields, which override the catalogue's.  A named motor
    also gives ``rotor_inertia`` and a named reducer ``gear_ratio`` where the file does not type them.
    """
    from scaralab.catalogue import (
        find_motor,
        find_reducer,
        motor_pair,
        reducer_pair,
    )  # local: heavy (reads the catalogue files)

    out = dict(drives)
    for nm in ("z", "yaw"):
        if nm in out:
            out[nm] = _named_axis_parts(f"drives.{nm}", out[nm])
    for key, find, pair, to_table in (
        ("motor", find_motor, motor_pair, _motor_table),
        ("reducer", find_reducer, reducer_pair, _reducer_table),
    ):
        value = out.get(key)
        if isinstance(value, dict) and "part" in value:
            names, typed = value["part"], {k: v for k, v in value.items() if k != "part"}
        elif isinstance(value, (str, list)):
            names, typed = value, {}
        else:
            continue
        where = f"drives.{key}" + (".part" if typed or isinstance(value, dict) else "")
        names = [names, names] if isinstance(names, str) else names
        if not (isinstance(names, list) and len(names) == 2 and all(isinstance(n, str) for n in names)):
            raise ConfigError(f"{where}: a catalogue part name, or a list of two (joints 1 and 2) (got {names!r})")
        try:
            parts = [find(n) for n in names]
            out[key] = {**to_table(pair(*parts)), **typed}
        except ConfigError as exc:
            message = str(exc).removeprefix(f"{key}: ")  # the catalogue names the kind; the field says it here
            raise ConfigError(f"{where}: {message}") from None
        if key == "motor" and "rotor_inertia" not in out:
            out["rotor_inertia"] = [p.rotor_inertia for p in parts]
        if key == "reducer" and "gear_ratio" not in out:
            out["gear_ratio"] = [p.ratio for p in parts]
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
    return robot_from_dict(parse_toml(text, f"--config {p}"))


def parse_toml(text: str, where: str) -> dict:
    """The table of a TOML text; a malformed one refused in one line naming ``where``.

    Parameters
    ----------
    text : str
    where : str
        What the text is, in messages (``--config robot.toml``, a path).

    Returns
    -------
    dict

    Raises
    ------
    ConfigError
        Malformed TOML, or nested too deeply for the parser.
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: malformed TOML ({' '.join(str(exc).split())})") from None
    except RecursionError:
        raise ConfigError(f"{where}: malformed TOML (nested too deeply)") from None


def read_toml_file(path: Path, option: str, max_bytes: int) -> dict:
    """The table of a TOML file (:func:`read_text_file`'s checks, then :func:`parse_toml`).

    Parameters
    ----------
    path : Path
    option : str
        As for :func:`read_text_file`.
    max_bytes : int
        Largest size accepted [bytes].

    Returns
    -------
    dict

    Raises
    ------
    ConfigError
        As :func:`read_text_file` and :func:`parse_toml`.
    """
    text = read_text_file(path, option, max_bytes)
    return parse_toml(text, f"{option} {path}" if option else str(path))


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


def robot_to_toml(robot: Scara, comment: str = "") -> str:
    """The robot file's text: :func:`robot_to_dict` as TOML, after ``comment`` as comment lines (if any).

    Parameters
    ----------
    robot : Scara
    comment : str
        Text for the file's head, each of its lines written after a ``#`` (empty: no head).

    Returns
    -------
    str
        TOML that :func:`load_robot` reads back to an equal robot.

    Examples
    --------
    >>> text = robot_to_toml(Scara.paper(), "Table 1")
    >>> text.splitlines()[0], robot_from_dict(tomllib.loads(text)) == Scara.paper()
    ('# Table 1', True)
    """
    import tomli_w  # local: heavy (tomli_w)

    head = "".join(f"# {line}".rstrip() + "\n" for line in comment.splitlines())
    return head + tomli_w.dumps(robot_to_dict(robot))


def save_robot(robot: Scara, path: str | Path) -> None:
    """Write ``robot`` as TOML (atomically: a temporary file renamed into place).

    Parameters
    ----------
    robot : Scara
        The robot (written as :func:`robot_to_dict`).
    path : str or Path
        Destination file; ``<path>.tmp`` is written first and renamed over it.
    """
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(robot_to_toml(robot), encoding="utf-8")
    tmp.replace(p)
