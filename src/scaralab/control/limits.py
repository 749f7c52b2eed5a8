"""How much of its drives' limits a simulated motion uses.

For each joint: peak and RMS motor torque (link side) as fractions of the motor's peak and rated torque
through the gear (N × datasheet value), peak motor speed as a fraction of the maximum speed, and the
peak torque through the reducer (the joint spring's torque) as a fraction of the reducer's peak
torque.  A fraction is ``None`` when the robot file gives no such limit.  The simulation itself
saturates the torque and limits the speed (:class:`scaralab.control.plant.ArmPlant`), so a motion that
asks for more is still simulated, saturated, and :attr:`LimitUsage.violations` says which limit bound.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.robot.drives import curve_torque
from scaralab.outputs.serialize import frozen_arrays

__all__ = ["LimitUsage", "limit_usage", "gear_torque", "SATURATION_FRACTION"]

#: a peak at or above this fraction of a limit counts as reaching it (the saturated simulation clips there)
SATURATION_FRACTION = 1.0 - 1e-6


def gear_torque(robot: Any, deflection: Any) -> np.ndarray:
    """Elastic torque through each joint's reducer at a torsion angle.

    Parameters
    ----------
    robot : Scara
        Its reducer curve (when given) or ``joints.stiffness``.
    deflection : array_like [rad], shape (..., 2)
        Motor angle (link side) minus link angle.

    Returns
    -------
    ndarray, shape (..., 2)
        [N m].
    """
    red = robot.drives.reducer
    if red is not None and red.has_curve:
        k, t = red.segments()
        return curve_torque(deflection, k, t)
    return np.asarray(robot.joints.stiffness, dtype=float) * np.asarray(deflection, dtype=float)


def _fraction(value: np.ndarray, limit: Any) -> np.ndarray | None:
    if limit is None:
        return None
    return value / np.asarray(limit, dtype=float)


@dataclass(frozen=True)
@frozen_arrays
class LimitUsage:
    """Limit usage of one motion, per joint (link side).

    Parameters
    ----------
    peak_torque_nm, rms_torque_nm : ndarray, shape (2,)
        Largest |motor torque| and its RMS over the motion [N m].
    peak_speed_rad_s : ndarray, shape (2,)
        Largest |motor speed| referred to the link side [rad/s].
    peak_gear_torque_nm : ndarray, shape (2,)
        Largest |torque through the reducer| [N m].
    peak_torque_fraction, rms_torque_fraction : ndarray, shape (2,), or None
        Of N × the motor's peak and rated torque.
    peak_speed_fraction : ndarray, shape (2,), or None
        Of the joint's maximum speed (motor maximum / N).
    gear_peak_fraction : ndarray, shape (2,), or None
        Of the reducer's peak torque.
    """

    peak_torque_nm: np.ndarray
    rms_torque_nm: np.ndarray
    peak_speed_rad_s: np.ndarray
    peak_gear_torque_nm: np.ndarray
    peak_torque_fraction: np.ndarray | None
    rms_torque_fraction: np.ndarray | None
    peak_speed_fraction: np.ndarray | None
    gear_peak_fraction: np.ndarray | None

    @property
    def known(self) -> bool:
        """True when the robot gives motor limits (otherwise nothing can bind)."""
        return self.peak_torque_fraction is not None

    def violations(self, rms: bool = True) -> list[str]:
        """Which limits the motion reached or exceeded, e.g. ``["joint 1 peak torque"]``.

        Parameters
        ----------
        rms : bool, optional
            Also hold the RMS torque to the rated torque (a duty the drives sustain); False: a burst,
            only the peak limits count.

        Returns
        -------
        list of str
        """
        out = []
        checks = (
            ("peak torque", self.peak_torque_fraction),
            ("speed", self.peak_speed_fraction),
            ("reducer peak torque", self.gear_peak_fraction),
            ("rated (RMS) torque", self.rms_torque_fraction if rms else None),
        )
        for name, frac in checks:
            if frac is None:
                continue
            for j in range(2):
                if frac[j] >= SATURATION_FRACTION:
                    out.append(f"joint {j + 1} {name}")
        return out

    @property
    def within_limits(self) -> bool:
        """No limit reached (peak and RMS torque, speed, reducer torque)."""
        return not self.violations()

    def binding(self, margin: float = 0.95) -> list[str]:
        """Limits used to at least ``margin`` of their value (what stops a faster motion).

        Parameters
        ----------
        margin : float, optional
            Fraction of a limit that counts as binding.

        Returns
        -------
        list of str
        """
        out = []
        for name, frac in (
            ("peak torque", self.peak_torque_fraction),
            ("speed", self.peak_speed_fraction),
            ("reducer peak torque", self.gear_peak_fraction),
            ("rated (RMS) torque", self.rms_torque_fraction),
        ):
            if frac is not None:
                out += [f"joint {j + 1} {name}" for j in range(2) if frac[j] >= margin]
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, unit-suffixed keys; fractions are null where the robot gives no limit."""

        def lst(v: Any) -> Any:
            return None if v is None else [float(x) for x in v]

        return {
            "peak_torque_nm": lst(self.peak_torque_nm),
            "rms_torque_nm": lst(self.rms_torque_nm),
            "peak_speed_rad_s": lst(self.peak_speed_rad_s),
            "peak_gear_torque_nm": lst(self.peak_gear_torque_nm),
            "peak_torque_fraction": lst(self.peak_torque_fraction),
            "rms_torque_fraction": lst(self.rms_torque_fraction),
            "peak_speed_fraction": lst(self.peak_speed_fraction),
            "gear_peak_fraction": lst(self.gear_peak_fraction),
            "limits_known": self.known,
            "violations": self.violations(),
        }


def limit_usage(robot: Any, t: Any, tau: Any, motor_speed: Any, deflection: Any) -> LimitUsage:
    """Limit usage of a sampled motion.

    Parameters
    ----------
    robot : Scara
        The simulated arm (its ``drives.motor`` and ``drives.reducer`` limits).
    t : array_like [s], shape (n,)
        Sample times (for the time-weighted RMS).
    tau : array_like [N m], shape (n, 2)
        Motor torques referred to the link side.
    motor_speed : array_like [rad/s], shape (n, 2)
        Motor speeds referred to the link side.
    deflection : array_like [rad], shape (n, 2)
        Joint torsion (motor angle minus link angle).

    Returns
    -------
    LimitUsage
    """
    t = np.asarray(t, dtype=float)
    tau = np.asarray(tau, dtype=float)
    span = float(t[-1] - t[0]) if t.size > 1 else 0.0
    # the RMS of tau / max|tau|, scaled back: the square of a finite torque cannot overflow (a diverging run's
    # record, reported unstable, may hold torques past 1e154 N m)
    scale = np.abs(tau).max(axis=0) if tau.size else np.ones(tau.shape[1:])
    scale = np.where(np.isfinite(scale) & (scale > 0), scale, 1.0)
    unit = tau / scale
    if span > 0.0:
        rms = scale * np.sqrt(np.trapezoid(unit**2, t, axis=0) / span)
    else:
        rms = scale * np.sqrt(np.mean(unit**2, axis=0))
    peak = np.abs(tau).max(axis=0)
    speed = np.abs(np.asarray(motor_speed, dtype=float)).max(axis=0)
    gear = np.abs(gear_torque(robot, deflection)).max(axis=0)
    d = robot.drives
    n = np.asarray(d.gear_ratio, dtype=float)
    rated = None if d.motor is None else n * np.asarray(d.motor.rated_torque)
    red_peak = None if d.reducer is None or d.reducer.peak_torque is None else d.reducer.peak_torque
    return LimitUsage(
        peak_torque_nm=peak,
        rms_torque_nm=rms,
        peak_speed_rad_s=speed,
        peak_gear_torque_nm=gear,
        peak_torque_fraction=_fraction(peak, d.peak_torque_link),
        rms_torque_fraction=_fraction(rms, rated),
        peak_speed_fraction=_fraction(speed, d.max_joint_speed),
        gear_peak_fraction=_fraction(gear, red_peak),
    )
