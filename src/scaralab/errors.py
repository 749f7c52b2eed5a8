"""User-facing errors of scaralab.

Every problem a user can cause (a bad configuration, an unreachable target, a
singular pose, an invalid linear system) raises a subclass of
:class:`ScaraError`.  The command-line interface turns it into one line on
stderr and exit status 2; programming errors are not caught.
"""

from __future__ import annotations
import signal

__all__ = [
    "ScaraError",
    "ConfigError",
    "UnreachableError",
    "JointLimitError",
    "SingularPoseError",
    "InvalidSystemError",
    "OutputError",
    "Interrupted",
    "MeasurementError",
]


class ScaraError(ValueError):
    """Base class of every error a user can cause."""


class ConfigError(ScaraError):
    """An invalid robot or analysis parameter (names the field and the constraint)."""


class UnreachableError(ScaraError):
    """A tool-point target outside the annulus ``|a - b| <= r <= a + b``."""


class JointLimitError(ScaraError):
    """A pose or inverse-kinematics solution outside the joint limits."""


class SingularPoseError(ScaraError):
    """A pose where the Jacobian is singular (arm stretched or folded)."""


class InvalidSystemError(ScaraError):
    """A linear vibration system that is not symmetric, definite or finite."""


class OutputError(ConfigError):
    """An output that cannot be written safely: an unwritable, full or foreign folder, a file scaralab did not write.

    Parameters
    ----------
    parameter : str
        The parameter (``out``, ``path``) or, from the command line, the flag (``--out``) that named the output.
    path : str or os.PathLike
        The folder or file concerned.
    reason : str
        What is wrong, and what the user can do.
    """

    def __init__(self, parameter: str, path: object, reason: str) -> None:
        self.parameter, self.path, self.reason = parameter, str(path), reason
        super().__init__(f"{parameter} {self.path}: {reason}")

    def with_parameter(self, parameter: str) -> "OutputError":
        """The same error naming another parameter.

        Parameters
        ----------
        parameter : str
            The name to show, e.g. the CLI's flag ``--out``.

        Returns
        -------
        OutputError
            A new error with the same path and reason.
        """
        return OutputError(parameter, self.path, self.reason)


class Interrupted(BaseException):
    """SIGTERM or SIGHUP arrived while outputs were being written (raised so that clean-up runs).

    Not a :class:`ScaraError`: like ``KeyboardInterrupt`` it passes through ``except Exception``.

    Attributes
    ----------
    signum : int
        The signal number; the command line exits with status ``128 + signum``.
    """

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(f"interrupted by {signal.Signals(signum).name}")


class MeasurementError(ConfigError):
    """Measured data that cannot be used: a missing or malformed file, an unknown direction code,
    an FRF that is not force-normalised, mismatched frequency axes, NaN, too few modes in band."""
