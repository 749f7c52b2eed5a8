"""The compiled loop of the series springs of a quasi-static flexible-link plant (numba, loaded on first use).

:func:`series_loop` is the joint law of :class:`scaralab.control.plant.arm.ArmPlant` for quasi-static bending
vectors without dynamic ones (its ``_series_spring``), one loop over the rows, operation for operation (tested
against the array version).  Importing this module does not import numba.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

__all__ = ["series_loop", "series_compiled"]

#: the compiled :func:`series_loop` (numba, loaded on the first quasi-static plant without dynamic vectors)
_SERIES_COMPILED: list[Callable[..., Any]] = []


def series_loop(q2, dq1, dq2, e1, e2, de1, de2, ib, parts, kinv, k, c, curved, seg, steps, out):  # noqa: ANN001
    """The series springs' joint torques [N m] without dynamic vectors, one loop over the rows (numba-compiled).

    The same operations (tested against the array version): ``parts`` (B, 6, 2, 2 + nq) the (M_qq, M_qs)
    parts, ``kinv`` (B, nq, nq), ``k``, ``c`` (B, 2), ``seg`` (B, 2, 7) = (p1, p2, b2, b3, k1, k2, k3) of
    the curve's segments, row i of the states taking those of arm ``ib[i]``; ``out`` (n, 2) the joint torques.
    """
    nb = out.shape[0]
    nq = kinv.shape[1]
    nc = 2 + nq
    m = np.empty((2, nc))
    dm = np.empty((2, nc))
    a = np.empty((2, nq))
    w = np.empty(6)
    dw = np.empty(6)
    rhs = np.empty(nq)
    eta = np.empty(nq)
    e = np.empty(2)
    kt = np.empty(2)
    bt = np.empty(2)
    phi = np.empty(2)
    for i in range(nb):
        b = ib[i]
        cs = math.cos(q2[i])
        sn = math.sin(q2[i])
        sc = sn * cs
        w[0], w[1], w[2], w[3], w[4], w[5] = 1.0, cs, sn, cs * cs, sn * sn, sc
        dw[0], dw[1], dw[2], dw[3], dw[4], dw[5] = 0.0, -sn, cs, -2.0 * sc, 2.0 * sc, cs * cs - sn * sn
        for r in range(2):
            for j in range(nc):
                x = 0.0
                y = 0.0
                for kk in range(6):
                    x += w[kk] * parts[b, kk, r, j]
                    y += dw[kk] * parts[b, kk, r, j]
                m[r, j] = x
                dm[r, j] = y
        det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
        for j in range(nq):  # A = M_qq^-1 M_qs
            a[0, j] = (m[1, 1] * m[0, 2 + j] - m[0, 1] * m[1, 2 + j]) / det
            a[1, j] = (m[0, 0] * m[1, 2 + j] - m[1, 0] * m[0, 2 + j]) / det
        g00 = 0.0
        g01 = 0.0
        g11 = 0.0
        for j in range(nq):  # G = A K_ss^-1 A^T
            for kk in range(nq):
                g00 += a[0, j] * kinv[b, j, kk] * a[0, kk]
                g01 += a[0, j] * kinv[b, j, kk] * a[1, kk]
                g11 += a[1, j] * kinv[b, j, kk] * a[1, kk]
        v1 = dq1[i]
        v2 = dq2[i]
        d0 = dm[0, 0] * v1 + dm[1, 0] * v2  # dM_qq v (symmetric)
        d1 = dm[0, 1] * v1 + dm[1, 1] * v2
        rx0 = -v2 * d0
        rx1 = -v2 * d1 + 0.5 * (v1 * d0 + v2 * d1)
        for j in range(nq):  # r_s - A^T r_x, r_s = -q2' dM_sq v
            rhs[j] = -v2 * (dm[0, 2 + j] * v1 + dm[1, 2 + j] * v2) - (a[0, j] * rx0 + a[1, j] * rx1)
        for j in range(nq):
            x = 0.0
            for kk in range(nq):
                x += kinv[b, j, kk] * rhs[kk]
            eta[j] = x
        e[0] = e1[i]
        e[1] = e2[i]
        for r in range(2):
            x = 0.0
            for j in range(nq):
                x += a[r, j] * eta[j]
            e[r] += x
        kt[0] = k[b, 0]
        kt[1] = k[b, 1]
        bt[0] = 0.0
        bt[1] = 0.0
        phi[0] = e[0]
        phi[1] = e[1]
        fa = 0.0
        fb = 0.0
        for it in range(steps + 1):
            if curved:  # the segment of each torsion: slope kt and offset bt
                same = it > 0
                for r in range(2):
                    x = abs(phi[r])
                    if x <= seg[b, r, 0]:
                        ks, off = seg[b, r, 4], 0.0
                    elif x <= seg[b, r, 1]:
                        ks, off = seg[b, r, 5], seg[b, r, 2]
                    else:
                        ks, off = seg[b, r, 6], seg[b, r, 3]
                    off = off if phi[r] > 0 else (-off if phi[r] < 0 else 0.0)
                    if ks != kt[r] or off != bt[r]:
                        same = False
                    kt[r] = ks
                    bt[r] = off
                if same or it == steps:
                    break
            # damper: c (I + G K_t)^-1 de
            m00 = 1.0 + g00 * kt[0]
            m01 = g01 * kt[1]
            m10 = g01 * kt[0]
            m11 = 1.0 + g11 * kt[1]
            dt = m00 * m11 - m01 * m10
            da = c[b, 0] * ((m11 * de1[i] - m01 * de2[i]) / dt)
            db = c[b, 1] * ((m00 * de2[i] - m10 * de1[i]) / dt)
            # (I + K_t G) f = K_t e + b + damp
            m00 = 1.0 + kt[0] * g00
            m01 = kt[0] * g01
            m10 = kt[1] * g01
            m11 = 1.0 + kt[1] * g11
            dt = m00 * m11 - m01 * m10
            ra = kt[0] * e[0] + bt[0] + da
            rb = kt[1] * e[1] + bt[1] + db
            fa = (m11 * ra - m01 * rb) / dt
            fb = (m00 * rb - m10 * ra) / dt
            if not curved:
                break
            phi[0] = e[0] - (g00 * fa + g01 * fb)
            phi[1] = e[1] - (g01 * fa + g11 * fb)
        out[i, 0] = fa
        out[i, 1] = fb


def series_compiled() -> Callable[..., Any]:
    """:func:`series_loop` compiled by numba (imported, and the loop compiled or loaded from cache, on first call).

    Returns
    -------
    callable
        The numba dispatcher.
    """
    if not _SERIES_COMPILED:
        import numba  # local: heavy (numba), loaded for a quasi-static plant's first evaluation

        _SERIES_COMPILED.append(numba.njit(cache=True, nogil=True, error_model="numpy")(series_loop))
    return _SERIES_COMPILED[0]
