"""The small-motion range of the linear(ised) vibration models, and the flag of a result that leaves it.

Every vibration model is linearised about an equilibrium: the paper's model
and the pendulum replace sin θ by θ and cos θ by 1 (eqs. (19), (22) of [1]);
the flexible-joint models freeze the configuration-dependent mass matrix
M(q2) at the pose.  The bound on an angular coordinate is the angle where
the linearisation errs by 1 %: sin x = 0.99 x, x = :data:`SMALL_ANGLE_BOUND_RAD`
≈ 0.2453 rad (14.1°).  There, cos x is 3 % below 1, and M(q2) of the
flexible-joint arm (a function of cos q2) changes by at most a few per cent.
A response whose largest angle exceeds it is still computed, but flagged: it is
the linear model's answer, not the robot's (docs/models.md, "Validity of
the linear models").

For random responses the largest angle is taken as :data:`RMS_PEAK_FACTOR` (3)
times the RMS value: a Gaussian response stays below 3σ 99.7 % of the time.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs. (19), (22).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scaralab.outputs.serialize import frozen_arrays

__all__ = [
    "SMALL_ANGLE_BOUND_RAD",
    "SMALL_ANGLE_ERROR",
    "RMS_PEAK_FACTOR",
    "LinearValidity",
    "linear_validity",
    "VALIDITY_CRITERION",
]

#: Relative error of the linearisation sin x ≈ x that defines the bound.
SMALL_ANGLE_ERROR = 0.01


def _bound(err: float) -> float:
    """The x > 0 with sin x = (1 - err) x (Newton from the series x ≈ sqrt(6 err))."""
    x = np.sqrt(6.0 * err)
    for _ in range(30):
        f = np.sin(x) - (1.0 - err) * x
        x -= f / (np.cos(x) - (1.0 - err))
    return float(x)


#: Largest angular motion [rad] for which the linear models are trusted: sin x = 0.99 x at x ≈ 0.2453 rad.
SMALL_ANGLE_BOUND_RAD = _bound(SMALL_ANGLE_ERROR)

#: Peak-to-RMS factor used for the validity of random responses (3σ).
RMS_PEAK_FACTOR = 3.0

VALIDITY_CRITERION = (
    f"largest angular coordinate <= {SMALL_ANGLE_BOUND_RAD:.4f} rad, where sin x deviates from x "
    f"by {100 * SMALL_ANGLE_ERROR:g} % (random responses: {RMS_PEAK_FACTOR:g} x RMS)"
)


@dataclass(frozen=True, kw_only=True)
@frozen_arrays
class LinearValidity:
    """Whether a linear response stays in the small-motion range.

    Attributes
    ----------
    ok : bool
        ``max_angle_rad <= bound_rad`` (True when the system has no angular coordinate).
    max_angle_rad : float
        The largest |angle| of the response [rad] (3 × RMS for random responses).
    bound_rad : float
        :data:`SMALL_ANGLE_BOUND_RAD`.
    coordinate : str or None
        The coordinate reaching ``max_angle_rad``.
    measure : str
        What ``max_angle_rad`` is, e.g. ``"max |q(t)|"``.
    """

    ok: bool
    max_angle_rad: float
    bound_rad: float
    coordinate: str | None
    measure: str

    def describe(self) -> str:
        """One line: the verdict with the numbers.

        Returns
        -------
        str
            Within or OUTSIDE the linear range, with the measure and the bound [rad].
        """
        if self.ok:
            return f"within the linear range: {self.measure} = {self.max_angle_rad:.3g} rad <= {self.bound_rad:.3g} rad"
        return (
            f"OUTSIDE the linear range: {self.measure} = {self.max_angle_rad:.3g} rad ({self.coordinate}) "
            f"> {self.bound_rad:.3g} rad, where sin x deviates from x by {100 * SMALL_ANGLE_ERROR:g} %; "
            "these are the linearised model's numbers, not the robot's"
        )

    def to_dict(self) -> dict:
        """JSON-ready flag: ``ok``, ``max_angle_rad``, ``bound_rad``, ``coordinate``, ``measure``, ``criterion``.

        Returns
        -------
        dict
            The keys above, angles in [rad].
        """
        return {
            "ok": self.ok,
            "max_angle_rad": self.max_angle_rad,
            "bound_rad": self.bound_rad,
            "coordinate": self.coordinate,
            "measure": self.measure,
            "criterion": VALIDITY_CRITERION,
        }


def linear_validity(system, max_abs, measure: str = "max |q|") -> LinearValidity:
    """Flag a response whose angular coordinates leave the small-motion range.

    Parameters
    ----------
    system : LinearSystem
        Its ``dof_units`` say which coordinates are angles (``"rad"``).
    max_abs : array_like, shape (n,)
        Largest |value| of each coordinate [rad] (NaN/inf count as out of range).
    measure : str
        What ``max_abs`` is, for the message.

    Returns
    -------
    LinearValidity
        The largest amplitude [rad], the bound [rad] and whether it holds.

    Examples
    --------
    >>> from scaralab.models.linear_system import LinearSystem
    >>> s = LinearSystem([[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]])
    >>> linear_validity(s, [0.1, 1.26]).ok, linear_validity(s, [0.1, 0.2]).ok
    (False, True)
    """
    amp = np.abs(np.asarray(max_abs, dtype=float)).reshape(-1)
    ang = np.array([u == "rad" for u in system.dof_units])
    if not ang.any():
        return LinearValidity(
            ok=True, max_angle_rad=0.0, bound_rad=SMALL_ANGLE_BOUND_RAD, coordinate=None, measure=measure
        )
    vals = np.where(np.isfinite(amp), amp, np.inf)[ang]
    names = [nm for nm, a in zip(system.dof_names, ang) if a]
    j = int(np.argmax(vals))
    top = float(vals[j])
    return LinearValidity(
        ok=bool(top <= SMALL_ANGLE_BOUND_RAD),
        max_angle_rad=top,
        bound_rad=SMALL_ANGLE_BOUND_RAD,
        coordinate=names[j],
        measure=measure,
    )
