"""Human labels with units for internal keys: robot-file paths and unit-suffixed result keys.

One mapping for tables and figures alike (``link2.mass`` → "link 2 mass [kg]", ``f1_hz`` → "f1 [Hz]").
"""

from __future__ import annotations

import re

from scaralab.robot import FIELD_UNITS as _ROBOT_UNITS

__all__ = ["human_label", "FIELD_UNITS", "SUFFIX_UNITS"]

#: unit of each robot-file field (the last part of a path such as ``link2.mass``): the robot's one table
#: (:data:`scaralab.robot.FIELD_UNITS`) as printed in figures (superscripts; "-" for dimensionless)
FIELD_UNITS = {k: ("-" if v == "1" else v.replace("^2", "²")) for k, v in _ROBOT_UNITS.items()}

#: unit of each key suffix of the results' ``to_dict()`` (longest first when matching)
SUFFIX_UNITS = {
    "hz": "Hz",
    "mm": "mm",
    "m": "m",
    "s": "s",
    "kg": "kg",
    "deg": "deg",
    "rad": "rad",
    "rad_s": "rad/s",
    "rad_s2": "rad/s²",
    "m2": "m²",
    "m_s": "m/s",
    "m_s2": "m/s²",
    "nm": "N m",
    "n": "N",
    "m_n": "m/N",
    "mm_n": "mm/N",
    "pct": "%",
}

_PARTS = {
    "link1": "link 1",
    "link2": "link 2",
    "quill": "quill",
    "tool": "tool",
    "payload": "payload",
    "joints": "joint",
    "drives": "drive",
    "limits": "limit",
}
_FIELDS = {
    "com": "centre of mass",
    "inertia_zz": "inertia about z",
    "kp": "servo kp",
    "kd": "servo kd",
    "rotor_inertia": "rotor inertia",
    "gear_ratio": "gear ratio",
    "bending_stiffness": "bending stiffness EI",
}
_GREEK = {"theta": "θ", "omega": "ω", "alpha": "α", "zeta": "ζ"}


def _words(text: str) -> str:
    for k, v in _GREEK.items():
        text = re.sub(rf"\b{k}(\d*)\b", lambda m, v=v: v + m.group(1), text)
    return text.replace("_", " ")


def human_label(key: str) -> str:
    """A reader's label with its unit for an internal key.

    Parameters
    ----------
    key : str
        A robot-file path (``"link2.mass"``), a unit-suffixed result key (``"f1_hz"``,
        ``"residual_amplitude_mm"``) or a mode-shape column (``"mode1_theta2"``).

    Returns
    -------
    str
        The label; a key it does not know is returned with underscores as spaces.

    Examples
    --------
    >>> human_label("link2.mass")
    'link 2 mass [kg]'
    >>> human_label("f1_hz")
    'f1 [Hz]'
    >>> human_label("residual_amplitude_mm")
    'residual amplitude [mm]'
    >>> human_label("mode2_theta2")
    'mode 2 shape, θ2 [-]'
    """
    if "." in key:
        part, _, fld = key.partition(".")
        unit = FIELD_UNITS.get(fld)
        text = f"{_PARTS.get(part, part)} {_FIELDS.get(fld, fld.replace('_', ' '))}"
        return f"{text} [{unit}]" if unit else text
    m = re.fullmatch(r"mode(\d+)_(\w+)", key)
    if m:
        return f"mode {m.group(1)} shape, {_words(m.group(2))} [-]"
    for suffix in sorted(SUFFIX_UNITS, key=len, reverse=True):
        if key.endswith("_" + suffix) and len(key) > len(suffix) + 1:
            return f"{_words(key[: -len(suffix) - 1])} [{SUFFIX_UNITS[suffix]}]"
    return _words(key)
