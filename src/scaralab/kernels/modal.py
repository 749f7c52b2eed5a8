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
    """The two natural frequencies [Hz] of the 2-DOF flexible-joint arm, ascending, at cos q2 = ``c2``.

    M = [[m11_0 + 2 ac c2, j2 + ac c2], [j2 + ac c2, j2]] and K = [[k11, k12], [k12, k22]]: the closed-form
    Cholesky reduction of K phi = lambda M phi as :func:`scaralab.models.eigen.eig2` computes it, the larger
    eigenvalue p + sqrt(h^2 + a12^2) (p, h: half the sum and half the difference of the reduced diagonal), the
    smaller as det / larger, both clipped at 0, and f = sqrt(lambda) / (2 pi).

    Parameters
    ----------
    c2 : float
        cos q2 of the elbow angle [-].
    m11_0 : float
        J1 + J2 + m2 a^2 [kg m^2], M11 without its cos q2 term.
    j2 : float
        J2 [kg m^2] (M22, and M12 without its cos q2 term).
    ac : float
        a s2 [kg m^2], the coefficient of cos q2 in M12 (twice it in M11).
    k11, k12, k22 : float
        Joint stiffness entries [N m/rad].
    det_k : float
        k11 k22 - k12^2 [N^2 m^2/rad^2] (computed once per call by the loop).

    Returns
    -------
    f_low, f_high : float
        The natural frequencies [Hz], f_low <= f_high; NaN propagates from the inputs.
    """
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
    """The two natural frequencies [Hz] at each elbow angle: the loop of :func:`frequencies_2dof`.

    cos q2 of the kinematics kernels' trigonometry (:func:`scaralab.kernels.trig.sincos_reduced`, angles past
    ``REDUCTION_LIMIT`` recomputed by ``math.cos`` in a second pass), then :func:`freqs2`.

    Parameters
    ----------
    q2 : sequence of float, shape (n,)
        Elbow angles [rad] (a contiguous 1-D float64 array compiled, a list interpreted).
    m11_0, j2, ac : float
        J1 + J2 + m2 a^2, J2 and a s2 [kg m^2] (see :func:`freqs2`).
    k11, k12, k22 : float
        Joint stiffness entries [N m/rad].
    out : sequence of float, shape (2 n,)
        Output, written in place: the ascending frequencies [Hz] of pose i in ``out[2 i]``, ``out[2 i + 1]``.

    Returns
    -------
    int
        How many angles were past ``REDUCTION_LIMIT`` and recomputed by libm.
    """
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
