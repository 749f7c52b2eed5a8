"""The measures of a simulated move (:class:`MoveResult`, :func:`measure_move`); their definitions are in
:mod:`scaralab.control.moves`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.control import settling as _settle
from scaralab.control.limits import LimitUsage
from scaralab.control.policy import DEFAULT_BAND_MM
from scaralab.control.shapers import Shaper
from scaralab.errors import ConfigError
from scaralab.outputs import frozen_arrays, html_table, human_header
from scaralab.outputs.plottable import Plottable

__all__ = ["MoveResult", "measure_move"]


@dataclass(frozen=True)
@frozen_arrays
class MoveResult(Plottable):
    """Measures and histories of one simulated move (see the module docstring for definitions).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time [s] (the whole record: the settle window, extended when settling had to be proved).
    x, y : ndarray, shape (n,)
        Simulated tool point [m].
    x_cmd, y_cmd : ndarray, shape (n,)
        Commanded (shaped) tool point [m].
    q, q_ref, tau : ndarray, shape (n, 2)
        Link angles [rad], joint reference [rad], joint torques [N m].
    deviation_mm : ndarray, shape (n,)
        |p − p_target| [mm].
    residual_amplitude_mm, max_tracking_error_mm : float
        [mm]; meaningful down to ``resolution_mm`` only.
    settling_time_s : float
        [s] after the reference ends; NaN when not proved settled within ``settling_checked_s``.
    resolution_mm : float
        Numerical resolution of the deviations [mm] (:mod:`scaralab.control.settling`).
    settling_checked_s : float
        Length of the record after the reference ends [s] (the N of "not settled within N s").
    settle_window_s : float
        The window of the residual amplitude [s].
    limits : LimitUsage or None
        Peak and RMS torque, speed and reducer torque as fractions of the drives' limits
        (:mod:`scaralab.control.limits`); None for a run without motor states.
    target : tuple of float
        Target tool point (x, y) [m].
    reference_end_s : float
        Time the (shaped) reference ends [s].
    cycle_time_s : float
        Reference end plus settling time [s]; NaN when not settled.
    peak_torque_nm : tuple of float
        Peak |τ| per joint [N m].
    band_mm : float
        Settling band half-width [mm].
    shaper : Shaper
        The shaper applied.
    label : str
        Name of the run (e.g. the shaper's).
    controller : str
        Description of the controller.
    model : str
        Description of the simulated model.
    motor_speed, deflection : ndarray, shape (n, 2), or None
        Motor speeds (link side) [rad/s] and joint torsion θm − q [rad].
    bending : BendingSplit or None
        A flexible-link plant's dynamic and quasi-static bending vectors
        (:func:`scaralab.control.plant.bending_split`); None for the flexible-joint model.
    stable : bool
        False when the run diverged: its closed loop at the target has a growing mode
        (:func:`scaralab.control.settling.has_growing_mode`) or its tool point left the target by more
        than :data:`~scaralab.control.policy.DIVERGED_MM`.  The record then stops at that sample (the
        histories stay finite), the residual amplitude is inf and nothing is settled.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    x_cmd: np.ndarray
    y_cmd: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    deviation_mm: np.ndarray
    target: tuple[float, float]
    reference_end_s: float
    residual_amplitude_mm: float
    settling_time_s: float
    cycle_time_s: float
    max_tracking_error_mm: float
    peak_torque_nm: tuple[float, float]
    band_mm: float
    shaper: Shaper
    label: str
    controller: str
    model: str
    resolution_mm: float = 0.0
    settling_checked_s: float = math.nan
    settle_window_s: float = math.nan
    limits: LimitUsage | None = None
    motor_speed: np.ndarray | None = None
    deflection: np.ndarray | None = None
    bending: Any = None
    stable: bool = True

    @property
    def settled(self) -> bool:
        """True when the settling time is proved (see the module docstring)."""
        return not math.isnan(self.settling_time_s)

    def settling_text(self) -> str:
        """The settling time for printing: '1.234' [s] or 'not settled within N s'."""
        if self.settled:
            return f"{self.settling_time_s:.3f}"
        if not self.stable:
            return "unstable (diverges)"
        return f"not settled within {self.settling_checked_s:g} s"

    def to_dict(self, histories: bool = True) -> dict:
        """JSON-ready measures with unit-suffixed keys (bounds below the resolution).

        Parameters
        ----------
        histories : bool
            Include the sampled histories (``t_s``, ``x_m``, ..., ``deviation_mm``).

        Returns
        -------
        dict
        """
        res = self.resolution_mm
        out = {
            "label": self.label,
            "controller": self.controller,
            "model": self.model,
            "stable": self.stable,
            **_settle.bounded_entries("residual_amplitude_mm", "residual", self.residual_amplitude_mm, res),
            "resolution_mm": res,
            "settling_time_s": None if math.isnan(self.settling_time_s) else self.settling_time_s,
            "settled": self.settled,
            "settling_checked_s": self.settling_checked_s,
            "settle_window_s": self.settle_window_s,
            "cycle_time_s": None if math.isnan(self.cycle_time_s) else self.cycle_time_s,
            "reference_duration_s": self.reference_end_s,
            "shaper_delay_s": self.shaper.duration,
            **_settle.bounded_entries("max_tracking_error_mm", "tracking_error", self.max_tracking_error_mm, res),
            "peak_torque_nm": list(self.peak_torque_nm),
            "band_mm": self.band_mm,
            "target_m": list(self.target),
            "shaper": self.shaper.to_dict(),
        }
        if self.bending is not None:
            out["bending"] = self.bending.to_dict()
        if self.limits is not None:
            lim = self.limits.to_dict()
            out["limits"] = lim
            out["peak_torque_fraction"] = lim["peak_torque_fraction"]
            out["rms_torque_fraction"] = lim["rms_torque_fraction"]
            out["peak_speed_fraction"] = lim["peak_speed_fraction"]
            out["limits_violated"] = lim["violations"]
        if histories:
            out.update(
                {
                    "t_s": self.t,
                    "x_m": self.x,
                    "y_m": self.y,
                    "x_cmd_m": self.x_cmd,
                    "y_cmd_m": self.y_cmd,
                    "q_rad": self.q,
                    "q_ref_rad": self.q_ref,
                    "tau_nm": self.tau,
                    "deviation_mm": self.deviation_mm,
                }
            )
        return out

    def _repr_html_(self) -> str:
        """Notebook view: the move's measures (residual, settling, cycle time, tracking, torque)."""
        d = self.to_dict(histories=False)
        keys = [
            k for k in ("residual_amplitude_mm", "settling_time_s", "cycle_time_s", "max_tracking_error_mm") if k in d
        ]
        rows = [[k, d[k]] for k in keys] + [["peak_torque_n_m", " / ".join(f"{v:.4g}" for v in d["peak_torque_nm"])]]
        return html_table(
            ["measure", "value"],
            [[human_header(k), v] for k, v in rows],
            f"Move: {self.label} ({self.controller}, {self.model})",
        )

    def to_csv(self) -> str:
        """Histories as CSV text (one row per sample)."""
        cols = [
            self.t,
            self.x,
            self.y,
            self.x_cmd,
            self.y_cmd,
            self.q[:, 0],
            self.q[:, 1],
            self.q_ref[:, 0],
            self.q_ref[:, 1],
            self.tau[:, 0],
            self.tau[:, 1],
            self.deviation_mm,
        ]
        head = "t_s,x_m,y_m,x_cmd_m,y_cmd_m,q1_rad,q2_rad,q1_ref_rad,q2_ref_rad,tau1_nm,tau2_nm,deviation_mm"
        rows = np.column_stack(cols)
        return head + "\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows) + "\n"


def measure_move(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    x_cmd: np.ndarray,
    y_cmd: np.ndarray,
    tau: np.ndarray,
    target: tuple[float, float],
    reference_end: float,
    band_mm: float = DEFAULT_BAND_MM,
    window: float | None = None,
    stays_in_band: bool = True,
) -> dict:
    """The measures of a move from sampled histories (see the module docstring).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time [s].
    x, y, x_cmd, y_cmd : ndarray, shape (n,)
        Tool point and command [m].
    tau : ndarray, shape (n, 2)
        Joint torques [N m].
    target : (float, float)
        Final tool point [m].
    reference_end : float
        Time the reference ends [s].
    band_mm : float
        Settling band half-width [mm].
    window : float, optional
        Residual window after the reference end [s] (default: the whole record).
    stays_in_band : bool
        Whether the response is known to stay in the band after the record (the
        modal-envelope proof of :func:`~scaralab.control.moves.run_moves`); False: not settled (NaN).

    Examples
    --------
    >>> t = np.linspace(0.0, 2.0, 2001)
    >>> x = 1e-4 * np.exp(-t) * (t > 1.0)
    >>> m = measure_move(t, x, 0 * t, 0 * t, 0 * t, np.zeros((t.size, 2)), (0.0, 0.0), 1.0)
    >>> round(m["residual_amplitude_mm"], 4), round(m["settling_time_s"], 2)
    (0.0368, 0.61)
    """
    if not (math.isfinite(band_mm) and band_mm > 0):
        raise ConfigError(f"band_mm: must be > 0 mm (got {band_mm!r})")
    dev = 1e3 * np.hypot(x - target[0], y - target[1])
    after = t >= reference_end - 1e-12
    in_window = after if window is None else after & (t <= reference_end + window + 1e-12)
    residual = float(dev[in_window].max()) if np.any(in_window) else float("nan")
    outside = np.flatnonzero(after & ~(dev <= band_mm))
    if not stays_in_band:
        settling = float("nan")
    elif outside.size == 0:
        settling = 0.0
    elif outside[-1] == t.size - 1:
        settling = float("nan")
    else:
        settling = float(t[outside[-1] + 1] - reference_end)
    during = t <= reference_end + 1e-12
    track = 1e3 * np.hypot(x - x_cmd, y - y_cmd)
    return {
        "deviation_mm": dev,
        "residual_amplitude_mm": residual,
        "settling_time_s": settling,
        "cycle_time_s": reference_end + settling,
        "max_tracking_error_mm": float(track[during].max()),
        "peak_torque_nm": tuple(float(v) for v in np.abs(tau).max(axis=0)),
    }
