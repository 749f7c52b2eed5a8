"""Shapers designed from the modes of the servo-driven arm at a pose.

The modes to shape come from the complex eigenvalues of the linearised
servo-driven flexible-joint model at the end pose
(:func:`scaralab.control.plant.linearised_servo_system`; servo damping makes it
non-proportionally damped, so the state-space eigenvalues λ = −ζω ± jω_d are
used rather than the undamped ``eigh(K, M)`` modes, :func:`closed_loop_modes`).  :func:`design_shaper`
shapes the modes with the largest tool-point participation, one shaper per mode convolved into a
multi-mode shaper (:func:`~scaralab.control.shapers.sequence.convolve`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.control.plant import linearised_servo_system, reference_input
from scaralab.control.shapers.design import design_damping, make_shaper
from scaralab.control.shapers.sequence import Shaper, convolve

__all__ = [
    "Mode",
    "closed_loop_modes",
    "design_shaper",
]


@dataclass(frozen=True)
class Mode:
    """A mode of the (non-proportionally damped) closed loop: ω [rad/s], ζ, tip participation [m per rad of reference].

    Attributes
    ----------
    omega : float
        Undamped natural frequency |λ| [rad/s].
    zeta : float
        Damping ratio −Re λ / |λ| [-].
    participation : float
        Tool-point participation [m per rad of reference] (:func:`closed_loop_modes`).
    """

    omega: float
    zeta: float
    participation: float

    @property
    def freq_hz(self) -> float:
        return self.omega / (2.0 * math.pi)


def closed_loop_modes(system: Any, input_matrix: Any = None) -> list[Mode]:
    """Underdamped modes of a LinearSystem from its state-space eigenvalues, ascending in ω
    (rigid-body modes, |λ| <= 1e-6 max |λ|, are left out).

    ``participation`` is the magnitude of the mode's residue from the
    generalized-force input ``input_matrix`` (n, m) to the tool-point deflection
    (``system.tip_matrix``), divided by |λ| (the modal contribution to a step
    response); it ranks which modes a move excites at the tool point.

    Parameters
    ----------
    system : LinearSystem
        M, C, K (n, n) and ``tip_matrix`` (2, n) [m per coordinate unit]; without
        a tip matrix the coordinates themselves are the output.
    input_matrix : array_like, shape (n, m) or (2n + r, m), optional
        Maps the inputs to generalized forces (default: the generalized forces
        themselves, m = n); a matrix with as many rows as the state space is the state input
        itself (:func:`scaralab.control.plant.reference_input`: a servo with integrator or current-loop
        states).

    Returns
    -------
    list of Mode
        Underdamped elastic modes, ascending in ω.
    """
    a, b = system.state_space()
    n = system.n
    lam, vr = np.linalg.eig(a)
    vl = np.linalg.inv(vr)
    inp = None if input_matrix is None else np.asarray(input_matrix, dtype=float)
    bin_ = b if inp is None else (inp if inp.shape[0] == a.shape[0] and inp.shape[0] != n else b @ inp)
    tip = system.tip_matrix if system.tip_matrix is not None else np.eye(n)
    c = np.hstack([tip, np.zeros((tip.shape[0], a.shape[0] - n))])
    modes = []
    # rigid-body modes (a free motor, kp = 0: a double eigenvalue 0 that eig may split into a tiny
    # complex pair) are not vibration modes: a shaper "designed" on them would last for years
    elastic = np.abs(lam) > 1e-6 * np.abs(lam).max()
    for i in np.flatnonzero((lam.imag > 1e-9) & elastic):
        w = abs(lam[i])
        res = (c @ vr[:, i : i + 1]) @ (vl[i : i + 1, :] @ bin_)
        zeta = float(-lam[i].real / w)
        if -1e-7 < zeta < 0.0:  # an undamped mode: eig's round-off may put it a hair right of the axis
            zeta = 0.0
        modes.append(Mode(float(w), zeta, float(2.0 * np.abs(res).max() / w)))
    return sorted(modes, key=lambda m: m.omega)


def design_shaper(
    robot: Any,
    q1: float,
    q2: float,
    kind: str = "zvd",
    n_modes: int = 1,
    frequency_scale: float = 1.0,
    model: str = "flexible-joint",
    z: float = 0.0,
) -> Shaper:
    """Shaper of type ``kind`` for the dominant mode(s) of the servo-driven arm at pose (q1, q2).

    The modes are those of :func:`closed_loop_modes` on
    :func:`scaralab.control.plant.linearised_servo_system`; the ``n_modes`` with the
    largest tool-point participation are shaped (their shapers convolved).
    ``frequency_scale`` multiplies the design frequencies (to study a
    frequency error: a plant frequency 20 % above the design is
    ``frequency_scale = 1/1.2``).

    Parameters
    ----------
    robot : Scara
        The robot (with its servo gains).
    q1, q2 : float
        Joint angles of the pose [rad] (the move's end pose).
    kind : str
        Shaper type (one of :data:`SHAPERS`; "none": the identity).
    n_modes : int
        Number of modes shaped, >= 1.
    frequency_scale : float
        Factor on the design frequencies [-].
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model the modes come from (:data:`scaralab.control.plant.PLANT_MODELS`).
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    Shaper
        The shaper, or the convolution of one per mode.

    Raises
    ------
    ConfigError
        ``n_modes`` < 1, an unknown ``kind``, or no underdamped mode at the pose.
    """
    if kind == "none":
        return Shaper.identity()
    if n_modes < 1:
        raise ConfigError(f"n_modes: must be >= 1 (got {n_modes})")
    system = linearised_servo_system(robot, q1, q2, model=model, z=z)
    inp = reference_input(robot, system)
    modes = sorted(closed_loop_modes(system, inp), key=lambda m: -m.participation)[:n_modes]
    if not modes:
        raise ConfigError("shaper: the servo-driven arm has no underdamped mode at this pose (nothing to shape)")
    parts = [
        make_shaper(kind, m.omega * frequency_scale, design_damping(kind, m.zeta))
        for m in sorted(modes, key=lambda m: m.omega)
    ]
    shaper = convolve(*parts) if len(parts) > 1 else parts[0]
    return shaper
