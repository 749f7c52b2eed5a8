"""The catalogue of real drive components: servo motors, reducers and Z-axis ball-screw splines.

The data are TOML files shipped in this package (``motors.toml``, ``reducers.toml``, ``screws.toml``), one
table per part keyed by its catalogue name.  Every number is copied from the public document named in the
part's ``source`` (document, edition, table); a value a document does not publish is absent from its table
and ``None`` here, never filled in.  Inside the library every quantity is SI (speeds rad/s, angles rad,
lengths m); the files keep a catalogue's own unit where it is not SI and say so in the key
(``max_speed_rpm``, ``backlash_max_arcmin``, ``torsional_rigidity_nm_per_arcmin``).

A part converts into the robot file's drive data: :func:`motor_pair` gives a
:class:`scaralab.robot.Motor`, :func:`reducer_pair` a :class:`scaralab.robot.Reducer` (joints 1 and 2).
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from scaralab.errors import ConfigError

__all__ = [
    "RPM",
    "ARCMIN",
    "MotorPart",
    "ReducerPart",
    "ScrewPart",
    "Catalogue",
    "load_catalogue",
    "find_motor",
    "find_reducer",
    "find_screw",
    "motor_pair",
    "reducer_pair",
]

#: the folder of the shipped catalogue files
_CATALOGUE_DIR = Path(__file__).resolve().parent
#: section of the catalogue -> its file
_CATALOGUE_FILES = {"motors": "motors.toml", "reducers": "reducers.toml", "screws": "screws.toml"}
#: 1 r/min in rad/s
RPM = 2.0 * math.pi / 60.0
#: 1 arcmin in rad
ARCMIN = math.pi / (180.0 * 60.0)
#: how many close names an unknown part's error offers
CLOSEST_NAMES = 3


@dataclass(frozen=True)
class _Field:
    """One field of a part: its attribute, file key, factor to SI, JSON key, unit, whether required."""

    attr: str
    key: str
    factor: float
    json: str
    unit: str
    required: bool = True


def _num(attr: str, unit: str, json: str, key: str | None = None, factor: float = 1.0, required: bool = True) -> _Field:
    return _Field(attr, key or attr, factor, json, unit, required)


_TEXT = ("vendor", "family", "source")


def _positive(where: str, name: str, value: float | None, unit: str) -> None:
    if value is not None and not value > 0.0:
        raise ConfigError(f"{where}.{name}: must be > 0 {unit} (got {value:g})")


def _at_least(where: str, name: str, value: float | None, other: str, bound: float | None, unit: str) -> None:
    if value is not None and bound is not None and value < bound:
        raise ConfigError(f"{where}.{name}: must be >= {other} = {bound:g} {unit} (got {value:g})")


def _at_most(where: str, name: str, value: float | None, other: str, bound: float | None, unit: str) -> None:
    if value is not None and bound is not None and value > bound:
        raise ConfigError(f"{where}.{name}: must be <= {other} = {bound:g} {unit} (got {value:g})")


def _check_text(where: str, part: Any) -> None:
    for name in _TEXT:
        value = getattr(part, name)
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(f"{where}.{name}: must be a non-empty text (got {value!r})")


def _check_positive(where: str, part: Any) -> None:
    for f in part._FIELDS:
        _positive(where, f.key, _shown(part, f), _file_unit(f))


def _shown(part: Any, f: _Field) -> float | None:
    """The value as the file writes it (the catalogue's unit), for error messages."""
    value = getattr(part, f.attr)
    return None if value is None else value / f.factor


def _file_unit(f: _Field) -> str:
    return {RPM: "r/min", ARCMIN: "arcmin"}.get(f.factor, f.unit)


def _as_dict(part: Any) -> dict[str, Any]:
    out: dict[str, Any] = {"name": part.name}
    out.update({name: getattr(part, name) for name in ("vendor", "family")})
    for extra in getattr(part, "_PLAIN", ()):
        out[extra] = getattr(part, extra)
    for f in part._FIELDS:
        out[f.json] = getattr(part, f.attr)
    out["source"] = part.source
    return out


@dataclass(frozen=True)
class MotorPart:
    """A servo motor as its datasheet gives it (values at the motor shaft).

    Attributes
    ----------
    name : str
        Catalogue name (the vendor's model, e.g. ``"SGM7J-04A"``).
    vendor, family : str
        Maker and motor series.
    rated_power : float
        Rated output [W], > 0.
    rated_torque : float
        Rated (continuous, S1) torque [N m], > 0.
    peak_torque : float
        Peak (instantaneous maximum) torque [N m], >= ``rated_torque``.
    rotor_inertia : float
        Rotor moment of inertia without brake [kg m^2], > 0.
    rated_speed, max_speed : float
        Rated and maximum speed [rad/s], ``max_speed >= rated_speed > 0`` (the files give r/min).
    source : str
        The document, edition and table every number is copied from.
    thermal_time_constant : float or None
        Thermal time constant of the winding [s], > 0; None where the document publishes none.
    """

    name: str
    vendor: str
    family: str
    rated_power: float
    rated_torque: float
    peak_torque: float
    rotor_inertia: float
    rated_speed: float
    max_speed: float
    source: str
    thermal_time_constant: float | None = None

    _FIELDS = (
        _num("rated_power", "W", "rated_power_w"),
        _num("rated_torque", "N m", "rated_torque_nm"),
        _num("peak_torque", "N m", "peak_torque_nm"),
        _num("rotor_inertia", "kg m^2", "rotor_inertia_kg_m2"),
        _num("rated_speed", "rad/s", "rated_speed_rad_s", key="rated_speed_rpm", factor=RPM),
        _num("max_speed", "rad/s", "max_speed_rad_s", key="max_speed_rpm", factor=RPM),
        _num("thermal_time_constant", "s", "thermal_time_constant_s", required=False),
    )

    def __post_init__(self) -> None:
        where = f"[{self.name}]"
        _check_text(where, self)
        _check_positive(where, self)
        _at_least(where, "peak_torque", self.peak_torque, "rated_torque", self.rated_torque, "N m")
        _at_least(where, "max_speed_rpm", self.max_speed / RPM, "rated_speed_rpm", self.rated_speed / RPM, "r/min")

    def to_dict(self) -> dict[str, Any]:
        """The part as JSON-ready data: unit-suffixed keys, SI values, ``None`` where unpublished.

        Returns
        -------
        dict
            ``name``, ``vendor``, ``family``, the numbers (``rated_torque_nm``, ``max_speed_rad_s``, ...) and
            ``source``.
        """
        return _as_dict(self)


@dataclass(frozen=True)
class ReducerPart:
    """A reducer (strain-wave, planetary, ...) as its catalogue gives it; torques and stiffness at the output.

    Attributes
    ----------
    name : str
        Catalogue name (e.g. ``"CHA-25A-100"``).
    vendor, family : str
        Maker and series.
    kind : str
        ``"strain-wave"``, ``"planetary"`` or ``"cycloidal"``.
    size : int
        The catalogue's size code, > 0.
    ratio : float
        Reduction ratio, > 1.
    source : str
        The document, edition and table every number is copied from.
    rated_torque : float or None
        Rated output torque [N m], > 0 (at ``rated_input_speed`` where the catalogue names one).
    rated_input_speed : float or None
        Input speed at which ``rated_torque`` holds [rad/s], > 0 (the files give r/min).
    peak_torque : float or None
        Limit for repeated peak (start/stop, acceleration) torque at the output [N m], >= ``rated_torque``.
    average_torque : float or None
        Limit for the average (cube-mean over the cycle) output torque [N m], > 0 and <= ``peak_torque``.
    momentary_torque : float or None
        Limit for momentary (emergency stop, collision) torque [N m], >= ``peak_torque``.
    k1, k2, k3 : float or None
        Segment stiffnesses of the catalogue curve [N m/rad], ``0 < k1 <= k2 <= k3`` (all with ``t1``, ``t2``).
    t1, t2 : float or None
        Limit torques where the segments meet [N m], ``0 < t1 < t2``.
    stiffness : float or None
        One torsional stiffness [N m/rad] where the catalogue gives no curve (the files give N m/arcmin).
    input_inertia : float or None
        Moment of inertia at the input [kg m^2], > 0.
    max_input_speed : float or None
        Maximum input speed [rad/s], > 0 (the files give r/min).
    average_input_speed : float or None
        Limit for the average input speed over the cycle [rad/s], > 0 and <= ``max_input_speed``.
    hysteresis_loss_max, lost_motion_max, backlash_max : float or None
        Catalogue upper bounds [rad], > 0 (the files give arcmin).
    hysteresis_loss_typical : float or None
        Typical hysteresis loss [rad], > 0, where the catalogue gives a typical value, not a bound (files: arcmin).
    """

    name: str
    vendor: str
    family: str
    kind: str
    size: int
    ratio: float
    source: str
    rated_torque: float | None = None
    rated_input_speed: float | None = None
    peak_torque: float | None = None
    average_torque: float | None = None
    momentary_torque: float | None = None
    k1: float | None = None
    k2: float | None = None
    k3: float | None = None
    t1: float | None = None
    t2: float | None = None
    stiffness: float | None = None
    input_inertia: float | None = None
    max_input_speed: float | None = None
    average_input_speed: float | None = None
    hysteresis_loss_max: float | None = None
    lost_motion_max: float | None = None
    backlash_max: float | None = None
    hysteresis_loss_typical: float | None = None

    KINDS = ("strain-wave", "planetary", "cycloidal")
    _PLAIN = ("kind", "size", "ratio")
    _FIELDS = (
        _num("rated_torque", "N m", "rated_torque_nm", required=False),
        _num(
            "rated_input_speed",
            "rad/s",
            "rated_input_speed_rad_s",
            key="rated_input_speed_rpm",
            factor=RPM,
            required=False,
        ),
        _num("peak_torque", "N m", "peak_torque_nm", required=False),
        _num("average_torque", "N m", "average_torque_nm", required=False),
        _num("momentary_torque", "N m", "momentary_torque_nm", required=False),
        _num("k1", "N m/rad", "k1_nm_per_rad", required=False),
        _num("k2", "N m/rad", "k2_nm_per_rad", required=False),
        _num("k3", "N m/rad", "k3_nm_per_rad", required=False),
        _num("t1", "N m", "t1_nm", required=False),
        _num("t2", "N m", "t2_nm", required=False),
        _num(
            "stiffness",
            "N m/rad",
            "stiffness_nm_per_rad",
            key="torsional_rigidity_nm_per_arcmin",
            factor=1.0 / ARCMIN,
            required=False,
        ),
        _num("input_inertia", "kg m^2", "input_inertia_kg_m2", required=False),
        _num(
            "max_input_speed", "rad/s", "max_input_speed_rad_s", key="max_input_speed_rpm", factor=RPM, required=False
        ),
        _num(
            "average_input_speed",
            "rad/s",
            "average_input_speed_rad_s",
            key="average_input_speed_rpm",
            factor=RPM,
            required=False,
        ),
        _num(
            "hysteresis_loss_max",
            "rad",
            "hysteresis_loss_max_rad",
            key="hysteresis_loss_max_arcmin",
            factor=ARCMIN,
            required=False,
        ),
        _num(
            "lost_motion_max", "rad", "lost_motion_max_rad", key="lost_motion_max_arcmin", factor=ARCMIN, required=False
        ),
        _num("backlash_max", "rad", "backlash_max_rad", key="backlash_max_arcmin", factor=ARCMIN, required=False),
        _num(
            "hysteresis_loss_typical",
            "rad",
            "hysteresis_loss_typical_rad",
            key="hysteresis_loss_typical_arcmin",
            factor=ARCMIN,
            required=False,
        ),
    )

    def __post_init__(self) -> None:
        where = f"[{self.name}]"
        _check_text(where, self)
        if self.kind not in self.KINDS:
            raise ConfigError(f"{where}.kind: must be one of {', '.join(self.KINDS)} (got {self.kind!r})")
        if isinstance(self.size, bool) or not isinstance(self.size, int) or self.size <= 0:
            raise ConfigError(f"{where}.size: must be a whole number > 0 (got {self.size!r})")
        if not self.ratio > 1.0:
            raise ConfigError(f"{where}.ratio: must be > 1 (got {self.ratio:g})")
        _check_positive(where, self)
        _at_least(where, "peak_torque", self.peak_torque, "rated_torque", self.rated_torque, "N m")
        _at_least(where, "momentary_torque", self.momentary_torque, "peak_torque", self.peak_torque, "N m")
        _at_most(where, "average_torque", self.average_torque, "peak_torque", self.peak_torque, "N m")
        if self.average_input_speed is not None and self.max_input_speed is not None:
            _at_most(
                where,
                "average_input_speed_rpm",
                self.average_input_speed / RPM,
                "max_input_speed_rpm",
                self.max_input_speed / RPM,
                "r/min",
            )
        curve = [getattr(self, n) is not None for n in ("k1", "k2", "k3", "t1", "t2")]
        if any(curve) and not all(curve):
            missing = [n for n, given in zip(("k1", "k2", "k3", "t1", "t2"), curve) if not given]
            raise ConfigError(f"{where}.{missing[0]}: the stiffness curve needs all of k1, k2, k3, t1, t2")
        if all(curve):
            if self.stiffness is not None:
                raise ConfigError(
                    f"{where}.torsional_rigidity_nm_per_arcmin: give either the curve k1, k2, k3, "
                    "t1, t2 or one torsional rigidity, not both"
                )
            _at_least(where, "k2", self.k2, "k1", self.k1, "N m/rad")
            _at_least(where, "k3", self.k3, "k2", self.k2, "N m/rad")
            if not self.t1 < self.t2:
                raise ConfigError(f"{where}.t2: must be > t1 = {self.t1:g} N m (got {self.t2:g})")

    @property
    def has_curve(self) -> bool:
        """True if the catalogue gives the three-segment stiffness curve (k1, k2, k3, t1, t2)."""
        return self.k1 is not None

    @property
    def rest_stiffness(self) -> float | None:
        """Stiffness at zero torque [N m/rad]: ``k1`` of the curve, else the single value (None if neither)."""
        return self.k1 if self.has_curve else self.stiffness

    def to_dict(self) -> dict[str, Any]:
        """The part as JSON-ready data: unit-suffixed keys, SI values, ``None`` where unpublished.

        Returns
        -------
        dict
            ``name``, ``vendor``, ``family``, ``kind``, ``size``, ``ratio``, the numbers (``k1_nm_per_rad``, ...)
            and ``source``.
        """
        return _as_dict(self)


@dataclass(frozen=True)
class ScrewPart:
    """A Z-axis ball-screw spline (ball screw and ball spline on one shaft) as its catalogue gives it.

    Attributes
    ----------
    name : str
        Catalogue name (e.g. ``"PBSA 20-20"``).
    vendor, family : str
        Maker and series.
    shaft_diameter : float
        Outer diameter of the shaft [m], > 0.
    lead : float
        Screw lead [m] per turn, > 0.
    source : str
        The document, edition and table every number is copied from.
    inner_diameter : float or None
        Bore of the hollow shaft [m], ``0 < inner_diameter < shaft_diameter``.
    axial_stiffness : float or None
        Axial stiffness of the screw nut [N/m], > 0.
    screw_dynamic_load, screw_static_load : float or None
        Basic dynamic and static load ratings of the ball screw [N], > 0.
    screw_nut_mass : float or None
        Mass of the ball-screw nut [kg], > 0.
    spline_dynamic_load, spline_static_load : float or None
        Basic dynamic and static load ratings of the ball spline [N], > 0.
    spline_dynamic_torque, spline_static_torque : float or None
        Basic dynamic and static torque ratings of the ball spline [N m], > 0.
    spline_nut_mass : float or None
        Mass of the spline nut [kg], > 0.
    shaft_mass_per_length : float or None
        Mass of the shaft per metre [kg/m], > 0.
    """

    name: str
    vendor: str
    family: str
    shaft_diameter: float
    lead: float
    source: str
    inner_diameter: float | None = None
    axial_stiffness: float | None = None
    screw_dynamic_load: float | None = None
    screw_static_load: float | None = None
    screw_nut_mass: float | None = None
    spline_dynamic_load: float | None = None
    spline_static_load: float | None = None
    spline_dynamic_torque: float | None = None
    spline_static_torque: float | None = None
    spline_nut_mass: float | None = None
    shaft_mass_per_length: float | None = None

    _FIELDS = (
        _num("shaft_diameter", "m", "shaft_diameter_m"),
        _num("lead", "m", "lead_m"),
        _num("inner_diameter", "m", "inner_diameter_m", required=False),
        _num("axial_stiffness", "N/m", "axial_stiffness_n_per_m", required=False),
        _num("screw_dynamic_load", "N", "screw_dynamic_load_n", required=False),
        _num("screw_static_load", "N", "screw_static_load_n", required=False),
        _num("screw_nut_mass", "kg", "screw_nut_mass_kg", required=False),
        _num("spline_dynamic_load", "N", "spline_dynamic_load_n", required=False),
        _num("spline_static_load", "N", "spline_static_load_n", required=False),
        _num("spline_dynamic_torque", "N m", "spline_dynamic_torque_nm", required=False),
        _num("spline_static_torque", "N m", "spline_static_torque_nm", required=False),
        _num("spline_nut_mass", "kg", "spline_nut_mass_kg", required=False),
        _num("shaft_mass_per_length", "kg/m", "shaft_mass_per_length_kg_per_m", required=False),
    )

    def __post_init__(self) -> None:
        where = f"[{self.name}]"
        _check_text(where, self)
        _check_positive(where, self)
        if self.inner_diameter is not None and not self.inner_diameter < self.shaft_diameter:
            raise ConfigError(
                f"{where}.inner_diameter: must be < shaft_diameter = {self.shaft_diameter:g} m "
                f"(got {self.inner_diameter:g})"
            )

    @property
    def lead_per_radian(self) -> float:
        """Travel of the nut per radian of screw rotation [m/rad]: ``lead / (2 pi)``."""
        return self.lead / (2.0 * math.pi)

    def to_dict(self) -> dict[str, Any]:
        """The part as JSON-ready data: unit-suffixed keys, SI values, ``None`` where unpublished.

        Returns
        -------
        dict
            ``name``, ``vendor``, ``family``, the numbers (``lead_m``, ...) and ``source``.
        """
        return _as_dict(self)


_SECTIONS: dict[str, type] = {"motors": MotorPart, "reducers": ReducerPart, "screws": ScrewPart}


@dataclass(frozen=True)
class Catalogue:
    """The whole catalogue, parts in file order.

    Attributes
    ----------
    motors : tuple of MotorPart
    reducers : tuple of ReducerPart
    screws : tuple of ScrewPart
    """

    motors: tuple[MotorPart, ...] = field(default=())
    reducers: tuple[ReducerPart, ...] = field(default=())
    screws: tuple[ScrewPart, ...] = field(default=())

    def to_dict(self) -> dict[str, list[dict[str, Any]]]:
        """``{"motors": [...], "reducers": [...], "screws": [...]}``, each part as :meth:`MotorPart.to_dict`.

        Returns
        -------
        dict
            One list per section, a dict per part (unit-suffixed keys, ``source`` on every entry).
        """
        return {name: [p.to_dict() for p in getattr(self, name)] for name in _SECTIONS}


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: catalogue file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None


def _number(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}.{key}: must be a number (got {type(value).__name__} {value!r})")
    if not math.isfinite(value):
        raise ConfigError(f"{where}.{key}: must be finite (got {value!r})")
    return float(value)


def _part(cls: type, path: Path, name: str, table: Any) -> Any:
    where = f"{path.name}: [{name}]"
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: must be a table of fields (got {type(table).__name__})")
    by_key = {f.key: f for f in cls._FIELDS}
    plain = ("vendor", "family", "source", *getattr(cls, "_PLAIN", ()))
    unknown = sorted(set(table) - set(by_key) - set(plain))
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}: unknown field (known: {', '.join([*plain, *by_key])})")
    kwargs: dict[str, Any] = {"name": name}
    for key in plain:
        if key not in table:
            raise ConfigError(
                f"{where}.{key}: missing (every part names its vendor, family and source)"
                if key in _TEXT
                else f"{where}.{key}: missing"
            )
        value = table[key]
        kwargs[key] = _number(where, key, value) if key == "ratio" else value
    for f in cls._FIELDS:
        if f.key in table:
            kwargs[f.attr] = _number(where, f.key, table[f.key]) * f.factor
        elif f.required:
            raise ConfigError(f"{where}.{f.key}: missing")
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        raise ConfigError(f"{path.name}: {exc}") from None


@lru_cache(maxsize=8)
def _load(directory: str) -> Catalogue:
    base = Path(directory)
    sections: dict[str, tuple[Any, ...]] = {}
    for section, cls in _SECTIONS.items():
        path = base / _CATALOGUE_FILES[section]
        data = _read_toml(path)
        sections[section] = tuple(_part(cls, path, name, table) for name, table in data.items())
    names: dict[str, str] = {}
    for section, parts in sections.items():
        for p in parts:
            if p.name in names:
                raise ConfigError(
                    f"{_CATALOGUE_FILES[section]}: [{p.name}]: the name is already a part in "
                    f"{_CATALOGUE_FILES[names[p.name]]} (catalogue names are unique)"
                )
            names[p.name] = section
    return Catalogue(**sections)


def load_catalogue(directory: str | Path | None = None) -> Catalogue:
    """The catalogue, read and validated once per folder (cached).

    Parameters
    ----------
    directory : str or Path, optional
        Folder holding ``motors.toml``, ``reducers.toml`` and ``screws.toml``; default: the shipped catalogue
        (:data:`_CATALOGUE_DIR`).

    Returns
    -------
    Catalogue

    Raises
    ------
    ConfigError
        A file is missing or not TOML, or a part breaks a constraint: the message names the file, the part and
        the field.

    Examples
    --------
    >>> cat = load_catalogue()
    >>> all(p.source for p in (*cat.motors, *cat.reducers, *cat.screws))
    True
    """
    return _load(str(Path(_CATALOGUE_DIR if directory is None else directory).resolve()))


def _find(section: str, label: str, name: str, catalogue: Catalogue | None) -> Any:
    parts = getattr(load_catalogue() if catalogue is None else catalogue, section)
    if not isinstance(name, str):
        raise ConfigError(f"{label}: a catalogue part name must be a text (got {type(name).__name__} {name!r})")
    by_name = {p.name: p for p in parts}
    if name in by_name:
        return by_name[name]
    folded = {p.name.casefold(): p for p in parts}
    if name.strip().casefold() in folded:
        return folded[name.strip().casefold()]
    close = difflib.get_close_matches(name, list(by_name), n=CLOSEST_NAMES, cutoff=0.0)
    hint = f"closest: {', '.join(close)}; " if close else ""
    raise ConfigError(f"{label}: unknown catalogue part {name!r} ({hint}all: scaralab catalogue)")


def find_motor(name: str, catalogue: Catalogue | None = None) -> MotorPart:
    """The catalogue motor called ``name`` (exact, else ignoring case).

    Parameters
    ----------
    name : str
        Catalogue name, e.g. ``"SGM7J-04A"`` (``scaralab catalogue`` lists them).
    catalogue : Catalogue, optional
        Where to look; default: the shipped catalogue.

    Returns
    -------
    MotorPart

    Raises
    ------
    ConfigError
        No such part: the message names it and the closest names.

    Examples
    --------
    >>> m = find_motor("SGM7J-04A")
    >>> m.rated_torque, m.peak_torque                  # N m
    (1.27, 4.46)
    >>> round(m.max_speed, 1)                          # rad/s (6000 r/min)
    628.3
    >>> find_motor("SGM7J-4A")
    Traceback (most recent call last):
    ...
    scaralab.errors.ConfigError: motor: unknown catalogue part 'SGM7J-4A' (closest: SGM7J-04A, SGM7J-C2A, SGM7J-08A; all: scaralab catalogue)
    """
    return _find("motors", "motor", name, catalogue)


def find_reducer(name: str, catalogue: Catalogue | None = None) -> ReducerPart:
    """The catalogue reducer called ``name`` (exact, else ignoring case).

    Parameters
    ----------
    name : str
        Catalogue name, e.g. ``"CHA-32A-100"`` (``scaralab catalogue`` lists them).
    catalogue : Catalogue, optional
        Where to look; default: the shipped catalogue.

    Returns
    -------
    ReducerPart

    Raises
    ------
    ConfigError
        No such part: the message names it and the closest names.

    Examples
    --------
    >>> r = find_reducer("CHA-32A-100")
    >>> r.t1, r.t2, r.k1, r.k2, r.k3                   # N m, N m/rad
    (29.0, 108.0, 67000.0, 110000.0, 120000.0)
    """
    return _find("reducers", "reducer", name, catalogue)


def find_screw(name: str, catalogue: Catalogue | None = None) -> ScrewPart:
    """The catalogue ball-screw spline called ``name`` (exact, else ignoring case).

    Parameters
    ----------
    name : str
        Catalogue name, e.g. ``"PBSA 20-20"`` (``scaralab catalogue`` lists them).
    catalogue : Catalogue, optional
        Where to look; default: the shipped catalogue.

    Returns
    -------
    ScrewPart

    Raises
    ------
    ConfigError
        No such part: the message names it and the closest names.

    Examples
    --------
    >>> s = find_screw("PBSA 20-20")
    >>> s.lead, round(s.lead_per_radian * 1e3, 4)      # m per turn, mm per rad
    (0.02, 3.1831)
    """
    return _find("screws", "screw", name, catalogue)


def motor_pair(joint1: MotorPart, joint2: MotorPart) -> Any:
    """The robot file's motor data of joints 1 and 2 from two catalogue motors.

    Parameters
    ----------
    joint1, joint2 : MotorPart
        The motors of joints 1 and 2.

    Returns
    -------
    scaralab.robot.Motor
        Rated and peak torque [N m] and maximum speed [rad/s] per joint (the rotor inertias go to
        ``Drives.rotor_inertia``: ``(joint1.rotor_inertia, joint2.rotor_inertia)``).

    Examples
    --------
    >>> motor_pair(find_motor("HG-KN43"), find_motor("HG-KN13")).peak_torque
    (3.8, 0.95)
    """
    from scaralab.robot import Motor  # local: cycle with scaralab.robot (a robot file may name catalogue parts)

    return Motor(
        rated_torque=(joint1.rated_torque, joint2.rated_torque),
        peak_torque=(joint1.peak_torque, joint2.peak_torque),
        max_speed=(joint1.max_speed, joint2.max_speed),
        thermal_time_constant=(
            (joint1.thermal_time_constant, joint2.thermal_time_constant)
            if joint1.thermal_time_constant is not None and joint2.thermal_time_constant is not None
            else None
        ),
    )


def reducer_pair(joint1: ReducerPart, joint2: ReducerPart) -> Any:
    """The robot file's reducer data of joints 1 and 2 from two catalogue reducers.

    Both parts must describe their stiffness the same way (both the curve, or both one value); the torque
    ratings are carried over when both parts publish rated and peak torque, else left out.

    Parameters
    ----------
    joint1, joint2 : ReducerPart
        The reducers of joints 1 and 2.

    Returns
    -------
    scaralab.robot.Reducer

    Raises
    ------
    ConfigError
        The two parts give their stiffness differently, or one gives none.

    Examples
    --------
    >>> red = reducer_pair(find_reducer("CHA-32A-100"), find_reducer("CHA-25A-100"))
    >>> red.k1, red.t2
    ((67000.0, 31000.0), (108.0, 48.0))
    """
    from scaralab.robot import Reducer  # local: cycle with scaralab.robot (a robot file may name catalogue parts)

    for i, part in enumerate((joint1, joint2), start=1):
        if part.rest_stiffness is None:
            raise ConfigError(f"reducer of joint {i}: catalogue part '{part.name}' publishes no torsional stiffness")
    if joint1.has_curve != joint2.has_curve:
        raise ConfigError(
            f"reducer: '{joint1.name}' and '{joint2.name}' give their stiffness differently "
            "(one the k1, k2, k3, t1, t2 curve, one a single value): give both joints the same kind"
        )
    kwargs: dict[str, Any] = {}
    if all(p.rated_torque is not None and p.peak_torque is not None for p in (joint1, joint2)):
        kwargs.update(
            rated_torque=(joint1.rated_torque, joint2.rated_torque),
            peak_torque=(joint1.peak_torque, joint2.peak_torque),
        )
    names = ("k1", "k2", "k3", "t1", "t2") if joint1.has_curve else ("stiffness",)
    for n in names:
        kwargs[n] = (getattr(joint1, n), getattr(joint2, n))
    if joint1.max_input_speed is not None and joint2.max_input_speed is not None:
        kwargs["max_input_speed"] = (joint1.max_input_speed, joint2.max_input_speed)
    return Reducer(**kwargs)
