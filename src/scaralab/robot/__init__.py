"""The SCARA robot: its parameters (frozen, SI, validated) and the robot file that gives them.

Modules: parts (links, quill, tool, payload, joint limits and compliance; the physical ranges of
every field), drives (motors, reducers and the position servo of joints 1 and 2), scara (the
:class:`Scara` of its parts, :meth:`Scara.replace_path`), files (the TOML reader and writer, the
defaults of missing fields: drives sized by :mod:`scaralab.models.drive_sizing`), presets (the
robots shipped with scaralab), published (the cited specifications of real robots that validation
compares against) and build (robot files from published figures by one stated rule set).  parts, drives
and scara hold parameters only and import no model; files, presets and build sit above the models, whose
sizing rules fill the drives a file leaves out and choose a built robot's parts.

The public names below are importable from the package itself (``from scaralab.robot import ...``);
they are resolved on first use, so the models can import the dataclasses without the reader.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "Link": "parts",
    "Quill": "parts",
    "Tool": "parts",
    "Payload": "parts",
    "JointLimits": "parts",
    "Joints": "parts",
    "Drives": "drives",
    "Motor": "drives",
    "Reducer": "drives",
    "AxisDrive": "drives",
    "Scara": "scara",
    "load_robot": "files",
    "save_robot": "files",
    "robot_to_toml": "files",
    "robot_from_dict": "files",
    "robot_to_dict": "files",
    "describe_defaults": "files",
    "PresetInfo": "presets",
    "preset_names": "presets",
    "preset_info": "presets",
    "load_preset": "presets",
    "PublishedRobot": "published",
    "published_robots": "published",
    "published_robot": "published",
    "build_robot_table": "build",
}

#: names the package resolves beside its public ones (module constants that other wings and the tests read)
_ALSO = {
    "Inertia": "parts",
    "FIELD_UNITS": "parts",
    "TABLE1_INERTIA": "scara",
    "DEFAULTED_UNITS": "files",
    "DRIVE_PIECES": "files",
    "MAX_FILE_BYTES": "files",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    where = _EXPORTS.get(name) or _ALSO.get(name)
    if where is not None:
        return getattr(importlib.import_module(f"{__name__}.{where}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS) | set(_ALSO))
