"""The robots shipped with scaralab: the preset index and the preset robot files.

Each preset is a robot TOML file in the package folder ``scaralab/presets``, read by the robot file's
reader (:func:`scaralab.robot.files.robot_from_dict`); the index (``presets/index.toml``) holds what a
robot file cannot: the maximum payload, a description and where every number is sourced
(``docs/robots.md``).
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any

from scaralab.errors import ConfigError
from scaralab.robot.files import robot_from_dict
from scaralab.robot.scara import Scara

__all__ = ["PresetInfo", "preset_names", "preset_info", "load_preset"]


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
