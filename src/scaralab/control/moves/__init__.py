"""Pick-and-place moves of the servo-driven flexible SCARA and their vibration measures."""

from scaralab.control.moves.run import *  # noqa: F401,F403
from scaralab.control.moves.run import __all__  # noqa: F401
