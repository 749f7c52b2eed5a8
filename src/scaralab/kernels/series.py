"""The series springs of a quasi-static flexible-link plant, one joint pair per call: plain Python, compiled or interpreted.

:func:`series_row` is the joint law of :class:`scaralab.control.plant.arm.ArmPlant` for quasi-static bending
vectors without dynamic ones: the joint springs in series with the links' quasi-static compliance, for one arm
at one state.  :func:`series_rows` runs it on rows of states (the plant's ``spring``), and the closed loop of
:mod:`scaralab.kernels.servo` calls it in place of the bare springs (the whole right-hand side of such a plant
in one loop).  The constants are flat sequences (numpy arrays compiled, Python lists interpreted:
:mod:`scaralab.kernels.engine`), tested against the plant's array expressions.  Importing this module does not
import numba.
"""

from __future__ import annotations

import math

from scaralab.kernels.bending import weighted_pair

__all__ = ["HELPERS", "LOOPS", "STEPS", "SEGMENT", "scratch_size", "curve_segment", "series_row", "series_rows"]

#: the scalar helper (inlined into the compiled loops) and the row loop of this module
HELPERS = ("weighted_pair", "curve_segment", "series_row")
#: compiled as a function of its own and called (the servo law's loops reuse it: :mod:`scaralab.kernels.servo`)
CALLED = ("series_row",)
LOOPS = ("series_rows",)

#: at most this many segment solves of the series spring relation with a catalogue-curve reducer (piecewise
#: linear: exact once on the right segment; the series compliance is a few per cent of the spring's, so the
#: first solve's segment almost always is, the second then is)
STEPS = 4

#: values per arm and joint of the curve table ``seg``: the torsions where the first two segments end [rad],
#: the torque offsets of segments 2 and 3 [N m], the three slopes [N m/rad]
SEGMENT = 7


def scratch_size(nq):  # noqa: ANN001, ANN201
    """Length of the scratch sequence :func:`series_row` needs for ``nq`` quasi-static vectors.

    Parameters
    ----------
    nq : int
        Quasi-static bending vectors.

    Returns
    -------
    int
        4 (2 + nq) + 4 nq: the mass rows and their q2-derivatives, A, and two vectors of nq.

    Examples
    --------
    >>> scratch_size(4)
    40
    """
    return 4 * (2 + nq) + 4 * nq


def series_row(q2, dq1, dq2, e1, e2, de1, de2, b, nq, parts, kinv, k1, k2, c1, c2, curved, seg, sc):  # noqa: ANN001, ANN201, E501
    """The joint torques (f1, f2) [N m] of arm ``b``'s springs in series with its quasi-static bending.

    The mass rows M(q2) = sum_k w_k(q2) parts_k with w = (1, cos, sin, cos^2, sin^2, sin cos) and their
    q2-derivatives, A = M_qq^-1 M_qs, the series compliance G = A K_ss^-1 A^T, the torsion e corrected by the
    velocity-product bending, and f = (I + K_t G)^-1 (K_t e + b + D (I + G K_t)^-1 e') on the spring's segment
    (linear springs: once; the catalogue curve: solved again on the segment the torsion lands on until it
    stays, at most :data:`STEPS` times).

    Parameters
    ----------
    q2 : float
        Elbow link angle y2 [rad].
    dq1, dq2 : float
        Link rates y1', y2' [rad/s].
    e1, e2 : float
        Joint torsions theta_m - y [rad], before the quasi-static bending's correction.
    de1, de2 : float
        Their rates theta_m' - y' [rad/s].
    b : int
        The arm (into the constants' leading axis).
    nq : int
        Quasi-static bending vectors.
    parts : sequence of float, shape (B * 6 * 2 * (2 + nq),)
        The link rows (M_qq, M_qs) of the mass matrix as coefficients of the six weights w_k [kg m^2 for M_qq,
        kg m for M_qs], index ((b * 6 + k) * 2 + r) * (2 + nq) + j.
    kinv : sequence of float, shape (B * nq * nq,)
        K_ss^-1, the inverse bending stiffness of the quasi-static vectors [m/N].
    k1, k2 : float
        Joint stiffnesses [N m/rad] of linear springs (unused when ``curved``: the slopes come from ``seg``).
    c1, c2 : float
        Joint damping [N m s/rad].
    curved : bool
        The springs follow the reducers' piecewise-linear catalogue curves (``seg``).
    seg : sequence of float, shape (B * 2 * SEGMENT,)
        Per arm and joint the curve's :data:`SEGMENT` values (read only when ``curved``).
    sc : sequence of float, shape (scratch_size(nq),)
        Scratch, overwritten.

    Returns
    -------
    f1, f2 : float
        The joint torques [N m].
    """
    nc = 2 + nq
    im, idm, ia, ir, ie = 0, 2 * nc, 4 * nc, 4 * nc + 2 * nq, 4 * nc + 3 * nq  # m, dm (2 x nc), a (2 x nq)
    cs = math.cos(q2)
    sn = math.sin(q2)
    sca = sn * cs
    w0, w1, w2, w3, w4, w5 = 1.0, cs, sn, cs * cs, sn * sn, sca
    v0, v1, v2, v3, v4, v5 = 0.0, -sn, cs, -2.0 * sca, 2.0 * sca, cs * cs - sn * sn
    base = b * 12 * nc
    for r in range(2):
        for j in range(nc):
            x, y = weighted_pair(
                parts, base + r * nc + j, 2 * nc, w0, w1, w2, w3, w4, w5, v0, v1, v2, v3, v4, v5
            )  # parts[b, k, r, j]: the stride of k is 2 nc
            sc[im + r * nc + j] = x
            sc[idm + r * nc + j] = y
    m00, m01, m10, m11 = sc[im], sc[im + 1], sc[im + nc], sc[im + nc + 1]
    det = m00 * m11 - m01 * m10
    for j in range(nq):  # A = M_qq^-1 M_qs
        sc[ia + j] = (m11 * sc[im + 2 + j] - m01 * sc[im + nc + 2 + j]) / det
        sc[ia + nq + j] = (m00 * sc[im + nc + 2 + j] - m10 * sc[im + 2 + j]) / det
    g00 = 0.0
    g01 = 0.0
    g11 = 0.0
    kb = b * nq * nq
    for j in range(nq):  # G = A K_ss^-1 A^T
        a0j = sc[ia + j]
        a1j = sc[ia + nq + j]
        for kk in range(nq):
            kv = kinv[kb + j * nq + kk]
            g00 += a0j * kv * sc[ia + kk]
            g01 += a0j * kv * sc[ia + nq + kk]
            g11 += a1j * kv * sc[ia + nq + kk]
    d0 = sc[idm] * dq1 + sc[idm + nc] * dq2  # dM_qq v (symmetric)
    d1 = sc[idm + 1] * dq1 + sc[idm + nc + 1] * dq2
    rx0 = -dq2 * d0
    rx1 = -dq2 * d1 + 0.5 * (dq1 * d0 + dq2 * d1)
    for j in range(nq):  # r_s - A^T r_x, r_s = -q2' dM_sq v
        sc[ir + j] = -dq2 * (sc[idm + 2 + j] * dq1 + sc[idm + nc + 2 + j] * dq2) - (
            sc[ia + j] * rx0 + sc[ia + nq + j] * rx1
        )
    for j in range(nq):  # eta_v = K_ss^-1 (r_s - A^T r_x)
        x = 0.0
        for kk in range(nq):
            x += kinv[kb + j * nq + kk] * sc[ir + kk]
        sc[ie + j] = x
    x0 = 0.0
    x1 = 0.0
    for j in range(nq):
        x0 += sc[ia + j] * sc[ie + j]
        x1 += sc[ia + nq + j] * sc[ie + j]
    ea = e1 + x0
    eb = e2 + x1
    kt0, kt1 = k1, k2
    bt0, bt1 = 0.0, 0.0
    phi0, phi1 = ea, eb
    fa = 0.0
    fb = 0.0
    s0 = b * 2 * SEGMENT
    s1 = s0 + SEGMENT
    for it in range(STEPS + 1):
        if curved:  # the segment of each torsion: slope kt and offset bt
            ks0, off0 = curve_segment(phi0, seg, s0)
            ks1, off1 = curve_segment(phi1, seg, s1)
            same = it > 0 and ks0 == kt0 and off0 == bt0 and ks1 == kt1 and off1 == bt1
            kt0, bt0, kt1, bt1 = ks0, off0, ks1, off1
            if same or it == STEPS:
                break
        # damper: c (I + G K_t)^-1 de
        n00 = 1.0 + g00 * kt0
        n01 = g01 * kt1
        n10 = g01 * kt0
        n11 = 1.0 + g11 * kt1
        dt = n00 * n11 - n01 * n10
        da = c1 * ((n11 * de1 - n01 * de2) / dt)
        db = c2 * ((n00 * de2 - n10 * de1) / dt)
        # (I + K_t G) f = K_t e + b + damp
        n00 = 1.0 + kt0 * g00
        n01 = kt0 * g01
        n10 = kt1 * g01
        n11 = 1.0 + kt1 * g11
        dt = n00 * n11 - n01 * n10
        ra = kt0 * ea + bt0 + da
        rb = kt1 * eb + bt1 + db
        fa = (n11 * ra - n01 * rb) / dt
        fb = (n00 * rb - n10 * ra) / dt
        if not curved:
            break
        phi0 = ea - (g00 * fa + g01 * fb)
        phi1 = eb - (g01 * fa + g11 * fb)
    return fa, fb


def curve_segment(phi, seg, s):  # noqa: ANN001, ANN201
    """Slope [N m/rad] and signed offset [N m] of the catalogue curve's segment that torsion ``phi`` lies on.

    Parameters
    ----------
    phi : float
        Torsion [rad].
    seg : sequence of float
        Curve tables (:data:`SEGMENT` values per arm and joint).
    s : int
        Where this joint's table starts in ``seg``.

    Returns
    -------
    slope : float
        [N m/rad].
    offset : float
        [N m], with the sign of ``phi`` (0 at 0): the curve is slope * phi + offset on the segment.
    """
    x = abs(phi)
    if x <= seg[s]:
        ks, off = seg[s + 4], 0.0
    elif x <= seg[s + 1]:
        ks, off = seg[s + 5], seg[s + 2]
    else:
        ks, off = seg[s + 6], seg[s + 3]
    return ks, (off if phi > 0 else (-off if phi < 0 else 0.0))


def series_rows(q2, dq1, dq2, e1, e2, de1, de2, ib, nq, parts, kinv, par_k, par_c, curved, seg, sc, out):  # noqa: ANN001, ANN201, E501
    """:func:`series_row` on n rows of states (row i: the constants of arm ``ib[i]``).

    Parameters
    ----------
    q2, dq1, dq2, e1, e2, de1, de2 : sequence of float, shape (n,)
        Per row as :func:`series_row`.
    ib : sequence of int, shape (n,)
        The arm of each row.
    nq : int
        Quasi-static bending vectors.
    parts, kinv : sequence of float
        As :func:`series_row`.
    par_k, par_c : sequence of float, shape (B * 2,)
        Joint stiffnesses [N m/rad] and damping [N m s/rad], arm after arm.
    curved : bool
        Catalogue curves.
    seg : sequence of float, shape (B * 2 * SEGMENT,)
        The curve table.
    sc : sequence of float, shape (scratch_size(nq),)
        Scratch.
    out : sequence of float, shape (2 n,)
        The joint torques (f1, f2) of each row, written in place.
    """
    for i in range(len(q2)):
        b = ib[i]
        out[2 * i], out[2 * i + 1] = series_row(
            q2[i], dq1[i], dq2[i], e1[i], e2[i], de1[i], de2[i], b, nq, parts, kinv, par_k[2 * b],
            par_k[2 * b + 1], par_c[2 * b], par_c[2 * b + 1], curved, seg, sc,
        )  # fmt: skip
