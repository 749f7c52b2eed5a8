"""The catalogue of real drive components from public datasheets.

Modules: parts (servo motors, reducers and Z-axis ball-screw splines, read from the TOML files of this
package; every entry cites its document, edition and table).  ``scaralab catalogue`` prints it.

The public names below are importable from the wing itself (``from scaralab.catalogue import ...``); they are
resolved on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "MotorPart": "parts",
    "ReducerPart": "parts",
    "ScrewPart": "parts",
    "Catalogue": "parts",
    "load_catalogue": "parts",
    "find_motor": "parts",
    "find_reducer": "parts",
    "find_screw": "parts",
    "motor_pair": "parts",
    "reducer_pair": "parts",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
