"""The bending links' accelerations of one arm, the reduced flexible-link model: plain Python, compiled or interpreted.

:func:`bending_accel` is the link side of :class:`scaralab.control.plant.arm.ArmPlant` with dynamic bending
vectors (``flexible-link`` with every vector dynamic, ``flexible-link-full``) for one arm at one state:
M(q2) x'' = B_j f − K_b x − q2' M'(q2) x' + ½ e_q2 x'ᵀ M'(q2) x' − C_b η', x = (q, η), solved by Gaussian
elimination with partial pivoting.  The servo law's closed loop (:mod:`scaralab.kernels.servo`) calls it in
place of the rigid links' forward dynamics.  Its constants are flat sequences (numpy arrays compiled, Python
lists interpreted: :mod:`scaralab.kernels.engine`); it agrees with the plant's array expressions (numpy's
LAPACK solve) to rounding.  Importing this module does not import numba.
"""

from __future__ import annotations

import math

__all__ = ["HELPERS", "scratch_size", "weighted_pair", "bending_accel"]

#: the scalar helpers (inlined into the compiled loops)
HELPERS = ("weighted_pair", "bending_accel")


def scratch_size(nf):  # noqa: ANN001, ANN201
    """Length of the scratch sequence :func:`bending_accel` needs for ``nf`` dynamic bending vectors.

    Parameters
    ----------
    nf : int
        Dynamic bending vectors.

    Returns
    -------
    int
        (2 + nf)² + (2 + nf): the mass matrix and the right-hand side.

    Examples
    --------
    >>> scratch_size(4)
    42
    """
    return (2 + nf) * (2 + nf) + 2 + nf


def weighted_pair(parts, p, step, w0, w1, w2, w3, w4, w5, v0, v1, v2, v3, v4, v5):  # noqa: ANN001, ANN201
    """One entry of a mass matrix M(q2) = sum_k w_k parts_k and of its q2-derivative, from its six parts.

    Parameters
    ----------
    parts : sequence of float
        The parts, flat: the entry's k-th part at ``p + k * step``.
    p, step : int
        Where the entry's first part is, and the stride between parts.
    w0, w1, w2, w3, w4, w5 : float
        The weights (1, cos, sin, cos², sin², sin cos) of q2.
    v0, v1, v2, v3, v4, v5 : float
        Their q2-derivatives.

    Returns
    -------
    m, dm : float
        The entry and its q2-derivative, summed in the order of the parts.
    """
    m = w0 * parts[p]
    d = v0 * parts[p]
    m += w1 * parts[p + step]
    d += v1 * parts[p + step]
    m += w2 * parts[p + 2 * step]
    d += v2 * parts[p + 2 * step]
    m += w3 * parts[p + 3 * step]
    d += v3 * parts[p + 3 * step]
    m += w4 * parts[p + 4 * step]
    d += v4 * parts[p + 4 * step]
    m += w5 * parts[p + 5 * step]
    d += v5 * parts[p + 5 * step]
    return m, d


def bending_accel(y, o, b, nf, f1, f2, mparts, kbend, cbend, sc, out):  # noqa: ANN001, ANN201
    """The accelerations (q'', η'') of arm ``b`` on bending links under the joint torques ``f1, f2``, into ``out``.

    Parameters
    ----------
    y : sequence of float
        States, arm after arm: (q, θm, q', θm') [rad, rad/s], then η (``nf``) and η' (``nf``); the arm's at ``o``.
    o, b : int
        Where the arm's state starts; the arm (into the constants).
    nf : int
        Dynamic bending vectors.
    f1, f2 : float
        Joint spring and damper torques on the links [N m].
    mparts : sequence of float, shape (B * 6 * nx * nx,)
        The mass matrix M(q2) as coefficients of the weights (1, cos, sin, cos², sin², sin cos) of q2, nx = 2 + nf,
        index ((b * 6 + k) * nx + i) * nx + j.
    kbend : sequence of float, shape (B * nx * nx,)
        The bending stiffness K_b on x.
    cbend : sequence of float, shape (B * nf * nf,)
        The bending damping C_b on η'.
    sc : sequence of float, shape (scratch_size(nf),)
        Scratch, overwritten.
    out : sequence of float
        The accelerations written at ``out[o + 4]``, ``out[o + 5]`` (q'') and ``out[o + 8 + nf:]`` (η'').
    """
    nx = 2 + nf
    ir = nx * nx
    c = math.cos(y[o + 1])
    s = math.sin(y[o + 1])
    sc2 = s * c
    w0, w1, w2, w3, w4, w5 = 1.0, c, s, c * c, s * s, sc2
    v0, v1, v2, v3, v4, v5 = 0.0, -s, c, -2.0 * sc2, 2.0 * sc2, c * c - s * s
    base = b * 6 * nx * nx
    step = nx * nx
    dq2 = y[o + 5]
    vdmv = 0.0
    for i in range(nx):
        dmv = 0.0
        kx = 0.0
        for j in range(nx):
            m, d = weighted_pair(mparts, base + i * nx + j, step, w0, w1, w2, w3, w4, w5, v0, v1, v2, v3, v4, v5)
            sc[i * nx + j] = m
            vj = y[o + 4 + j] if j < 2 else y[o + 6 + nf + j]
            xj = y[o + j] if j < 2 else y[o + 6 + j]
            dmv += d * vj
            kx += kbend[(b * nx + i) * nx + j] * xj
        r = -kx - dq2 * dmv
        if i >= 2:
            cv = 0.0
            for j in range(nf):
                cv += cbend[(b * nf + i - 2) * nf + j] * y[o + 8 + nf + j]
            r -= cv
        vi = y[o + 4 + i] if i < 2 else y[o + 6 + nf + i]
        vdmv += vi * dmv
        sc[ir + i] = r
    sc[ir + 1] += 0.5 * vdmv
    sc[ir] += f1
    sc[ir + 1] += f2
    for k in range(nx):  # Gaussian elimination with partial pivoting (M is symmetric positive definite)
        piv = k
        big = abs(sc[k * nx + k])
        for i in range(k + 1, nx):
            a = abs(sc[i * nx + k])
            if a > big:
                big = a
                piv = i
        if piv != k:
            for j in range(nx):
                t = sc[k * nx + j]
                sc[k * nx + j] = sc[piv * nx + j]
                sc[piv * nx + j] = t
            t = sc[ir + k]
            sc[ir + k] = sc[ir + piv]
            sc[ir + piv] = t
        for i in range(k + 1, nx):
            f = sc[i * nx + k] / sc[k * nx + k]
            for j in range(k + 1, nx):
                sc[i * nx + j] -= f * sc[k * nx + j]
            sc[ir + i] -= f * sc[ir + k]
    for i in range(nx - 1, -1, -1):
        acc = sc[ir + i]
        for j in range(i + 1, nx):
            acc -= sc[i * nx + j] * sc[ir + j]
        sc[ir + i] = acc / sc[i * nx + i]
    out[o + 4] = sc[ir]
    out[o + 5] = sc[ir + 1]
    for j in range(nf):
        out[o + 8 + nf + j] = sc[ir + 2 + j]
