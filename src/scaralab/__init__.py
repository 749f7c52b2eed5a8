"""scaralab: kinematic and vibration analysis of SCARA robots.

The package implements, checks and corrects the paper "Vibration and kinematic
analysis of SCARA robot structure" [1], and adds the horizontal flexible-joint
model that real SCARA designers need.  Import the modules you need::

    from scaralab.robot import Scara
    from scaralab import kinematics

Heavy dependencies (scipy, sympy, matplotlib, mujoco) are imported only by the
modules that use them, so ``import scaralab`` and ``scaralab --help`` stay fast.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure".
"""

from .errors import ScaraError
from .robot import Scara, load_robot

__all__ = ["Scara", "ScaraError", "load_robot", "__version__"]
__version__ = "0.1.0"
