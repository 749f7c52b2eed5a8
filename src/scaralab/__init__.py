"""scaralab: kinematic and vibration analysis of SCARA robots.

The package implements, checks and corrects the paper "Vibration and kinematic
analysis of SCARA robot structure" [1], and adds the horizontal flexible-joint
model that real SCARA designers need.  Import the modules you need::

    from scaralab.robot import Scara
    from scaralab import kinematics

Nothing heavy is imported by ``import scaralab`` itself (the names below are
resolved on first use), so ``scaralab --help`` stays fast.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure".
"""

from __future__ import annotations

from typing import Any
import importlib

__all__ = ["Scara", "ScaraError", "load_robot", "__version__"]
__version__ = "0.1.0"

_LAZY = {"Scara": "scaralab.robot", "load_robot": "scaralab.robot", "ScaraError": "scaralab.errors"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'scaralab' has no attribute {name!r}")
