"""The loop of the 2-DOF modal map, in plain Python: compiled by numba or interpreted (see
:mod:`scaralab.kernels.engine`, which runs it); :func:`frequencies_2dof` is its array entry point.

``modal2_loop`` reads each elbow angle once and writes its two natural frequencies once: M(q2) of the rigid
arm (:func:`scaralab.models.rigid_arm.mass_matrix`), the closed-form Cholesky reduction of K phi = lambda M phi
and its two eigenvalues, as :func:`scaralab.models.eigen.eig2` computes them (the same operations, in the
same order; ``hypot`` as sqrt(x^2 + y^2), which cannot overflow for physical inertias and stiffnesses), and
f = sqrt(max(lambda, 0)) / (2 pi) (times 1/(2 pi)).  cos q2 is the kinematics kernels' (within an ulp for every
finite angle: angles past their reduction are recomputed by libm in a second pass).  No branches on the data,
no fast-math.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from scaralab.kernels.engine import flat, run
from scaralab.kernels.trig import needs_libm, sincos_reduced

__all__ = ["HELPERS", "LOOPS", "freqs2", "modal2_loop", "frequencies_2dof"]

#: the helper and the loop of this module (the trigonometric helpers come with every module: the engine)
HELPERS = ("freqs2",)
LOOPS = ("modal2_loop",)

_INV_TWO_PI = 1.0 / (2.0 * math.pi)  # a multiplication, not two divisions per pose (within 1.5 ulp)


def freqs2(c2, m11_0, j2, ac, k11, k12, k22, det_k):
    """The two natural frequencies [Hz], ascending, at cos q2 = ``c2``."""
    c = ac * c2
    m11 = m11_0 + 2.0 * c
    m12 = j2 + c
    m22 = j2
    l11 = math.sqrt(m11)
    det_m = m11 * m22 - m12 * m12
    l22 = math.sqrt(det_m / m11)
    u, v = 1.0 / l11, 1.0 / l22
    w = -m12 / (m11 * l22)
    a11 = u * u * k11
    a12 = u * (w * k11 + v * k12)
    a22 = w * w * k11 + 2.0 * w * v * k12 + v * v * k22
    p = 0.5 * (a11 + a22)
    h = 0.5 * (a11 - a22)
    hi = p + math.sqrt(h * h + a12 * a12)
    det_a = det_k / det_m
    lo = (det_a / hi) if hi > 0.0 else 0.0
    lo = lo if lo <= hi else hi  # NaN propagates from hi
    lo = 0.0 if lo < 0.0 else lo
    hi = 0.0 if hi < 0.0 else hi
    return math.sqrt(lo) * _INV_TWO_PI, math.sqrt(hi) * _INV_TWO_PI


def modal2_loop(q2, m11_0, j2, ac, k11, k12, k22, out):
    """``out[2 i], out[2 i + 1]`` = the two frequencies [Hz] at elbow angle ``q2[i]`` [rad]; returns the libm count."""
    det_k = k11 * k22 - k12 * k12
    nbig = 0
    for i in range(len(q2)):
        c2 = sincos_reduced(q2[i])[1]
        out[2 * i], out[2 * i + 1] = freqs2(c2, m11_0, j2, ac, k11, k12, k22, det_k)
        nbig += 1 if needs_libm(q2[i]) else 0
    if nbig:
        for i in range(len(q2)):
            if needs_libm(q2[i]):
                out[2 * i], out[2 * i + 1] = freqs2(math.cos(q2[i]), m11_0, j2, ac, k11, k12, k22, det_k)
    return nbig


def frequencies_2dof(q2: np.ndarray, scalars: tuple[float, float, float, float, float, float]) -> np.ndarray:
    """The two natural frequencies [Hz] of the 2-DOF flexible-joint arm at each elbow angle, by :func:`modal2_loop`.

    Parameters
    ----------
    q2 : ndarray [rad]
        Elbow angles, any shape.
    scalars : tuple of float
        ``(J1 + J2 + m2 a^2, J2, a s2)`` [kg m^2, kg m^2, kg m^2] (the constants of
        :func:`scaralab.models.rigid_arm.mass_matrix`, in its order of operations) and the joint stiffness
        entries ``(k11, k12, k22)`` [N m/rad].

    Returns
    -------
    ndarray [Hz], shape ``q2.shape + (2,)``
        Ascending per pose.
    """
    out = np.empty(q2.shape + (2,))
    run("modal2_loop", q2.size, (flat(q2),), scalars, (out.reshape(-1),), module=sys.modules[__name__])
    return out
