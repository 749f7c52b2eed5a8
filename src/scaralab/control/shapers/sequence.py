"""The input shaper itself: an impulse sequence, its convolution with others and with a sampled signal.

An input shaper is a sequence of impulses A_i δ(t − t_i) with Σ A_i = 1 (:class:`Shaper`).  A reference
convolved with it (:func:`shape_signal`) reaches the same end later by the shaper's duration t_n; multi-mode
shapers are the convolution of single-mode ones (:func:`convolve`: times add, amplitudes multiply).  The
designs are in :mod:`~scaralab.control.shapers.design` and :mod:`~scaralab.control.shapers.robust`, what a
shaper leaves of a mode in :mod:`~scaralab.control.shapers.measures`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.outputs import frozen_arrays

__all__ = [
    "Shaper",
    "convolve",
    "shape_signal",
]


@dataclass(frozen=True)
@frozen_arrays
class Shaper:
    """An impulse sequence: amplitudes (sum 1) at times [s] (first at 0, ascending).

    Attributes
    ----------
    amplitudes : ndarray, shape (n,)
        Impulse amplitudes [-], summing to 1 (sorted with the times; read-only).
    times : ndarray, shape (n,)
        Impulse times [s], >= 0, ascending (read-only).
    name : str
        Shaper type or the names of the convolved shapers ("zv+zvd").
    design_omega : tuple of float
        Design frequencies [rad/s], one per shaped mode.
    design_zeta : tuple of float
        Design damping ratios [-], one per shaped mode.

    Raises
    ------
    ConfigError
        Amplitudes and times not finite 1-D arrays of equal length, a negative
        time, or amplitudes not summing to 1.
    """

    amplitudes: np.ndarray
    times: np.ndarray
    name: str = "shaper"
    design_omega: tuple[float, ...] = ()
    design_zeta: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        a = np.atleast_1d(np.asarray(self.amplitudes, dtype=float))
        t = np.atleast_1d(np.asarray(self.times, dtype=float))
        if a.shape != t.shape or a.ndim != 1 or not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
            raise ConfigError("shaper: amplitudes and times must be finite 1-D arrays of equal length")
        order = np.argsort(t, kind="stable")
        a, t = a[order], t[order]
        if t[0] < 0.0:
            raise ConfigError(f"shaper: impulse times must be >= 0 s (got {t[0]:g})")
        if abs(a.sum() - 1.0) > 1e-9:
            raise ConfigError(f"shaper: amplitudes must sum to 1 (got {a.sum():.12g})")
        a.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "amplitudes", a)
        object.__setattr__(self, "times", t)

    @property
    def duration(self) -> float:
        """Time of the last impulse: the delay the shaper adds to a move [s]."""
        return float(self.times[-1])

    @classmethod
    def identity(cls) -> "Shaper":
        """The unshaped command (one unit impulse at 0)."""
        return cls(np.array([1.0]), np.array([0.0]), "none")

    def to_csv(self, cycle: float) -> str:
        """The impulses as CSV text, with each time rounded to a controller cycle.

        Parameters
        ----------
        cycle : float
            Controller cycle [s] (> 0).

        Returns
        -------
        str
            ``impulse, time_s, amplitude, time_quantised_s, controller_cycles``, one line per impulse.
        """
        rows = ["impulse,time_s,amplitude,time_quantised_s,controller_cycles"]
        for i, (t, a) in enumerate(zip(self.times, self.amplitudes)):
            tick = int(round(t / cycle))
            rows.append(f"{i},{t:.9g},{a:.12g},{tick * cycle:.9g},{tick}")
        return "\n".join(rows) + "\n"

    def to_dict(self) -> dict:
        """JSON-ready impulse sequence: amplitudes, ``times_s`` [s], ``duration_s`` [s], design modes [Hz]."""
        return {
            "name": self.name,
            "amplitudes": self.amplitudes,
            "times_s": self.times,
            "duration_s": self.duration,
            "design_freq_hz": [w / (2.0 * math.pi) for w in self.design_omega],
            "design_damping_ratio": list(self.design_zeta),
        }


def convolve(*shapers: Shaper) -> Shaper:
    """Multi-mode shaper: the convolution of impulse sequences (times add, amplitudes multiply).

    Parameters
    ----------
    *shapers : Shaper
        The shapers convolved (none: the identity).

    Returns
    -------
    Shaper
        Coincident impulses merged; duration the sum of the durations [s]; the
        design frequencies and damping ratios of all of them.

    Examples
    --------
    >>> from scaralab.control.shapers import zv
    >>> s = convolve(zv(2 * np.pi), zv(4 * np.pi))
    >>> s.times.tolist(), s.amplitudes.tolist()
    ([0.0, 0.25, 0.5, 0.75], [0.25, 0.25, 0.25, 0.25])
    """
    if not shapers:
        return Shaper.identity()
    a, t = np.array([1.0]), np.array([0.0])
    for s in shapers:
        a = (a[:, None] * s.amplitudes[None, :]).ravel()
        t = (t[:, None] + s.times[None, :]).ravel()
    # merge coincident impulses
    tr = np.round(t, 12)
    uniq, inv = np.unique(tr, return_inverse=True)
    amp = np.zeros(uniq.size)
    np.add.at(amp, inv, a)
    name = "+".join(s.name for s in shapers)
    return Shaper(
        amp / amp.sum(),
        uniq,
        name,
        sum((s.design_omega for s in shapers), ()),
        sum((s.design_zeta for s in shapers), ()),
    )


def shape_signal(t: Any, values: Any, shaper: Shaper, extend: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Convolve sampled signals with the shaper: Σ A_i f(t − t_i).

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniform sample times [s]; the signals are held at their first value before
        t[0] and their last value after t[-1] (a move between rests).
    values : array_like, shape (n, ...)
        Signals sampled on ``t`` (positions, rates, accelerations alike: the
        convolution commutes with differentiation).
    shaper : Shaper
        The impulse sequence.
    extend : bool
        Extend the grid by the shaper duration so the shaped signal reaches its end.

    Returns
    -------
    t_out, shaped : ndarray
        The (extended) grid and the shaped signals, shape (m, ...).
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    dt = float(t[1] - t[0])
    n_ext = int(math.ceil(shaper.duration / dt - 1e-9)) if extend else 0
    t_out = t[0] + dt * np.arange(t.size + n_ext)
    flat = v.reshape(v.shape[0], -1)
    out = np.zeros((t_out.size, flat.shape[1]))
    for a, ti in zip(shaper.amplitudes, shaper.times):
        tt = t_out - ti
        for j in range(flat.shape[1]):
            out[:, j] += a * np.interp(tt, t, flat[:, j])
    return t_out, out.reshape((t_out.size,) + v.shape[1:])
