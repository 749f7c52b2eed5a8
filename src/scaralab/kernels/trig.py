"""The trigonometry of the compiled kernels and the kinematics loops on it, in plain Python.

Compiled by numba or interpreted by :mod:`scaralab.kernels.engine`; the array entry points of the loops
are :mod:`scaralab.kernels.kinematics`, and the modal map's loop (:mod:`scaralab.kernels.modal`) shares
the helpers.

Each ``*_loop`` reads its input sequences once and writes its outputs once; every helper is a few IEEE
operations in a fixed order with selects, no branches on the data (so LLVM vectorises the compiled loops)
and no fast-math.  The same code therefore gives the same bits compiled or interpreted; the engine
interprets it for a few poses in a process that has not loaded numba yet, and compiles it otherwise.

sin/cos: Cody--Waite reduction by pi/2 with a three-part pi/2 (31, 31 and 27 significant bits: their
products with the quadrant number k are exact for |k| < 2**22) and a 53-bit tail, summed into a
double-double ``hi + lo`` by error-free TwoSums [3]; then fdlibm's ``__kernel_sin``/``__kernel_cos``
minimax polynomials on [-pi/4, pi/4], which use ``lo`` [2].  The reduction holds for
|x| <= ``REDUCTION_LIMIT`` = 2**20 pi/2 (about 5.2e5 pi); the loops count larger finite angles and
recompute them by libm's ``sin``/``cos`` (``math.sin``) afterwards, so every finite angle is within
about 1 ulp; NaN and +-inf give NaN, as ``np.sin``.

atan2 (IK): t = min(|x|, |y|) / max(|x|, |y|) in [0, 1], reduced to [-tan(pi/8), tan(pi/8)] by
(t - 1)/(t + 1) around atan(1) (one division: (min - max)/(min + max)), fdlibm's ``atan`` polynomial, and
the octant (pi/2 -+ a, pi - a) by selects with pi/2 and pi in two parts (within 2 ulp); 0/0 gives NaN (the
IK blanks those targets anyway).

References
----------
.. [1] W. J. Cody, W. Waite, *Software Manual for the Elementary Functions*, Prentice-Hall 1980.
.. [2] fdlibm / musl libc: ``__rem_pio2.c``, ``__sin.c``, ``__cos.c``, ``s_atan.c``, ``e_atan2.c``.
.. [3] D. E. Knuth, *The Art of Computer Programming* vol. 2, §4.2.2 (TwoSum).
"""

from __future__ import annotations

import math

__all__ = [
    "REDUCTION_LIMIT",
    "LIMIT_PENDING",
    "HELPERS",
    "LOOPS",
    "two_sum",
    "sincos_reduced",
    "needs_libm",
    "atan2_poly",
    "sincos_loop",
    "atan2_loop",
    "fk_loop",
    "jacobian_loop",
    "ik_loop",
]

#: the scalar helpers every compiled loop may call (inlined), and the loops of this module

HELPERS = ("two_sum", "sincos_reduced", "needs_libm", "atan2_poly")
LOOPS = ("sincos_loop", "atan2_loop", "fk_loop", "jacobian_loop", "ik_loop")

_h = float.fromhex
# pi/2 reduction (musl __rem_pio2.c): 2/pi, three pieces of pi/2 with trailing zeros, and the tail
_INVPIO2 = _h("0x1.45f306dc9c883p-1")
_PIO2_1 = _h("0x1.921fb54400000p+0")
_PIO2_2 = _h("0x1.0b4611a600000p-34")
_PIO2_3 = _h("0x1.3198a2e000000p-69")
_PIO2_3T = _h("0x1.b839a252049c1p-104")
_SHIFTER = 1.5 * 2.0**52  # (v + shifter) - shifter rounds v to the nearest integer for |v| < 2**51
REDUCTION_LIMIT = 2.0**20 * _PIO2_1  # |k| < 2**20 + 1: the piece products are exact
_INF = math.inf
# __kernel_sin / __kernel_cos (musl __sin.c, __cos.c)
_S1, _S2, _S3 = _h("-0x1.5555555555549p-3"), _h("0x1.111111110f8a6p-7"), _h("-0x1.a01a019c161d5p-13")
_S4, _S5, _S6 = _h("0x1.71de357b1fe7dp-19"), _h("-0x1.ae5e68a2b9cebp-26"), _h("0x1.5d93a5acfd57cp-33")
_C1, _C2, _C3 = _h("0x1.555555555554cp-5"), _h("-0x1.6c16c16c15177p-10"), _h("0x1.a01a019cb1590p-16")
_C4, _C5, _C6 = _h("-0x1.27e4f809c52adp-22"), _h("0x1.1ee9ebdb4b1c4p-29"), _h("-0x1.8fae9be8838d4p-37")
# atan (fdlibm s_atan.c): polynomial for |u| < 7/16, atan(1) in two parts; pi/2 and pi in two parts
_AT = [
    _h(v)
    for v in (
        "0x1.555555555550dp-2",
        "-0x1.999999998ebc4p-3",
        "0x1.24924920083ffp-3",
        "-0x1.c71c6fe231671p-4",
        "0x1.745cdc54c206ep-4",
        "-0x1.3b0f2af749a6dp-4",
        "0x1.10d66a0d03d51p-4",
        "-0x1.dde2d52defd9ap-5",
        "0x1.97b4b24760debp-5",
        "-0x1.2b4442c6a6c2fp-5",
        "0x1.0ad3ae322da11p-6",
    )
]
_AT0, _AT1, _AT2, _AT3, _AT4, _AT5, _AT6, _AT7, _AT8, _AT9, _AT10 = _AT
_ATAN1_HI, _ATAN1_LO = _h("0x1.921fb54442d18p-1"), _h("0x1.1a62633145c07p-55")
_PIO2_HI, _PIO2_LO = _h("0x1.921fb54442d18p+0"), _h("0x1.1a62633145c07p-54")
_PI_HI, _PI_LO = _h("0x1.921fb54442d18p+1"), _h("0x1.1a62633145c07p-53")
_TAN_PI_8 = 0.41421356237309503
_TWO_PI = 2.0 * math.pi

# IK status codes (IKStatus in closed_form) and the offset of "valid, but check the joint limits"
_OK, _BOUNDARY, _UNREACHABLE, _ORIGIN, _NOT_FINITE = 0, 1, 2, 3, 5
LIMIT_PENDING = 8


def two_sum(a, b):
    """The rounded sum and its rounding error: ``(s, e)`` with s = fl(a + b) and a + b = s + e exactly.

    Knuth's TwoSum [3]: six IEEE operations, no branch, exact for any finite ``a, b`` whose sum does not
    overflow (no ordering of ``|a|``, ``|b|`` needed).  The sin/cos reduction sums its parts with it.

    Parameters
    ----------
    a, b : float
        The addends (any unit, the same for both).

    Returns
    -------
    s : float
        fl(a + b), the sum rounded to nearest.
    e : float
        The rounding error a + b - s, exactly.

    Examples
    --------
    >>> two_sum(1.0, 1e-16)
    (1.0, 1e-16)
    >>> s, e = two_sum(0.1, 0.2)
    >>> s, e
    (0.30000000000000004, -2.7755575615628914e-17)
    """
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def sincos_reduced(x):
    """sin x and cos x by the polynomial path: Cody--Waite reduction by pi/2, fdlibm's kernels [1], [2].

    Valid (within about 1 ulp) for ``|x| <= REDUCTION_LIMIT``; past it the result is inaccurate and the loops
    recompute those angles by libm (:func:`needs_libm`).  NaN and +-inf give NaN for both; -0.0 gives
    ``(-0.0, 1.0)``.  No branch on the data (selects only), so that compiled loops vectorise.

    Parameters
    ----------
    x : float
        Angle [rad].

    Returns
    -------
    sin, cos : float
        sin x and cos x [-].

    Examples
    --------
    >>> s, c = sincos_reduced(0.5)
    >>> abs(s - math.sin(0.5)) <= math.ulp(s), abs(c - math.cos(0.5)) <= math.ulp(c)
    (True, True)
    """
    k = (x * _INVPIO2 + _SHIFTER) - _SHIFTER
    r0 = x - k * _PIO2_1  # exact: k * _PIO2_1 is exact and within a factor 2 of x
    s, e1 = two_sum(r0, -(k * _PIO2_2))
    hi, e2 = two_sum(s, -(k * _PIO2_3))
    hi, lo = two_sum(hi, (e1 + e2) - k * _PIO2_3T)
    hi = x if k == 0.0 else hi  # the same value, but keeps the sign of -0.0
    z = hi * hi
    w = z * z
    # __kernel_sin(hi, lo)
    rs = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    v = z * hi
    sn = hi - ((z * (0.5 * lo - v * rs) - lo) - v * _S1)
    # __kernel_cos(hi, lo)
    rc = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w1 = 1.0 - hz
    cs = w1 + (((1.0 - w1) - hz) + (z * rc - hi * lo))
    # quadrant n = k mod 4 in {-2, -1, 0, 1, 2}; ±1 swap sin and cos, ±2 flip both signs
    n = k - 4.0 * ((k * 0.25 + _SHIFTER) - _SHIFTER)
    flip = 1.0 - 0.5 * (n * n)  # 1 for n = 0, -1 for n = ±2
    odd = n * n == 1.0
    return (n * cs if odd else flip * sn), (-n * sn if odd else flip * cs)


def needs_libm(x):
    """Whether ``x`` is a finite angle past ``REDUCTION_LIMIT``, which the loops recompute by libm.

    :func:`sincos_reduced` is exact only up to ``REDUCTION_LIMIT`` = 2**20 pi/2 (about 1.65e6 rad); the loops
    count the larger finite angles and give them ``math.sin``/``math.cos`` in a second pass.  NaN and +-inf
    are not counted (they give NaN either way).

    Parameters
    ----------
    x : float
        Angle [rad].

    Returns
    -------
    bool
        ``REDUCTION_LIMIT < |x| < inf``.

    Examples
    --------
    >>> needs_libm(3.0), needs_libm(-1e7), needs_libm(math.inf), needs_libm(math.nan)
    (False, True, False, False)
    """
    ax = abs(x)
    return (ax > REDUCTION_LIMIT) and (ax < _INF)


def atan2_poly(y, x):
    """atan2(y, x) [rad] in [-pi, pi] by the polynomial of fdlibm's atan [2] (within 2 ulp).

    The octant by selects (no branch on the data); the signs of zeros as in ``math.atan2`` (``x = -0.0``
    counts as negative, the result takes the sign of ``y``).  NaN when both are zero or both infinite (where
    ``math.atan2`` gives 0, +-pi, +-pi/4 or +-3pi/4: the IK blanks those targets anyway) and when either is NaN.

    Parameters
    ----------
    y, x : float
        The point's coordinates (any unit, the same for both).

    Returns
    -------
    float
        The angle of (x, y) from the +x axis [rad].

    Examples
    --------
    >>> abs(atan2_poly(1.0, -1.0) - 3 * math.pi / 4) <= 2 * math.ulp(3 * math.pi / 4)
    True
    >>> atan2_poly(-0.0, -1.0), atan2_poly(0.0, 0.0)
    (-3.141592653589793, nan)
    """
    ax, ay = abs(x), abs(y)
    swap = ay > ax
    hi = ay if swap else ax
    lo = ax if swap else ay
    # u = t or (t - 1)/(t + 1) of t = lo/hi, by one division: (lo - hi)/(lo + hi) above tan(pi/8), halved
    # near the top of the range so that lo + hi cannot overflow (exact: lo > 0.4 hi is not subnormal there)
    big = lo > _TAN_PI_8 * hi
    half = 0.5 if hi > 1e300 else 1.0
    num = (half * lo - half * hi) if big else lo
    den = (half * lo + half * hi) if big else hi
    u = (num / den) if den > 0.0 else math.nan  # 0/0 (and NaN): NaN
    z = u * u
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    base = _ATAN1_HI if big else 0.0
    base_lo = _ATAN1_LO if big else 0.0
    ang = base - ((u * (s1 + s2) - base_lo) - u)
    # the octant: pi/2 - ang (|y| > |x|), pi/2 + ang (and x < 0), pi - ang (x < 0), each with one
    # rounding before the low part of pi/2 or pi is added (x = -0.0 counts as negative, as in atan2)
    neg = math.copysign(1.0, x) < 0.0
    sg = -1.0 if swap != neg else 1.0
    base = _PIO2_HI if swap else (_PI_HI if neg else 0.0)
    base_lo = _PIO2_LO if swap else (_PI_LO if neg else 0.0)
    ang = (base + sg * ang) + base_lo
    return math.copysign(ang, y)


def sincos_loop(x, s, c):
    """``s[i], c[i] = sin x[i], cos x[i]`` for every angle: the loop of :func:`scaralab.kernels.kinematics.sincos`.

    Parameters
    ----------
    x : sequence of float, shape (n,)
        Angles [rad] (a contiguous 1-D float64 array compiled, a list interpreted).
    s, c : sequence of float, shape (n,)
        Outputs, written in place: sin x and cos x [-] (within about 1 ulp for every finite angle, NaN for
        NaN and +-inf).

    Returns
    -------
    int
        How many angles were past ``REDUCTION_LIMIT`` and recomputed by libm (:func:`needs_libm`).

    Examples
    --------
    >>> s, c = [0.0, 0.0], [0.0, 0.0]
    >>> sincos_loop([0.0, 1e7], s, c), s[0], c[0]
    (1, 0.0, 1.0)
    """
    nbig = 0
    for i in range(len(x)):
        s[i], c[i] = sincos_reduced(x[i])
        nbig += 1 if needs_libm(x[i]) else 0
    if nbig:
        for i in range(len(x)):
            if needs_libm(x[i]):
                s[i], c[i] = math.sin(x[i]), math.cos(x[i])
    return nbig


def atan2_loop(y, x, out):
    """``out[i] = atan2(y[i], x[i])`` [rad] by :func:`atan2_poly`, per element.

    The loop of :func:`scaralab.kernels.kinematics.atan2`.

    Parameters
    ----------
    y, x : sequence of float, shape (n,)
        Coordinates (any unit, the same for both; contiguous 1-D float64 arrays compiled, lists interpreted).
    out : sequence of float, shape (n,)
        Output, written in place: the angles [rad] in [-pi, pi] (NaN where both are zero or both infinite).
    """
    for i in range(len(x)):
        out[i] = atan2_poly(y[i], x[i])


def fk_loop(q1, q2, a, b, x, y):
    """Forward kinematics, x = a cos q1 + b cos(q1 + q2), y = a sin q1 + b sin(q1 + q2), per pose.

    The loop of :func:`scaralab.kernels.kinematics.fk` (:func:`scaralab.kinematics.closed_form.forward`).

    Parameters
    ----------
    q1, q2 : sequence of float, shape (n,)
        Shoulder and (relative) elbow joint angles [rad] (contiguous 1-D float64 arrays compiled, lists
        interpreted).
    a, b : float
        Lengths of link 1 and link 2 [m].
    x, y : sequence of float, shape (n,)
        Outputs, written in place: the tip position [m] (NaN for a NaN or infinite angle).

    Returns
    -------
    int
        How many poses had q1 or q1 + q2 past ``REDUCTION_LIMIT`` and were recomputed by libm.
    """
    nbig = 0
    for i in range(len(q1)):
        t2 = q1[i] + q2[i]
        s1, c1 = sincos_reduced(q1[i])
        s12, c12 = sincos_reduced(t2)
        x[i] = a * c1 + b * c12
        y[i] = a * s1 + b * s12
        nbig += 1 if (needs_libm(q1[i]) or needs_libm(t2)) else 0
    if nbig:
        for i in range(len(q1)):
            t2 = q1[i] + q2[i]
            if needs_libm(q1[i]) or needs_libm(t2):
                x[i] = a * math.cos(q1[i]) + b * math.cos(t2)
                y[i] = a * math.sin(q1[i]) + b * math.sin(t2)
    return nbig


def jacobian_loop(q1, q2, a, b, jac):
    """The tip Jacobians d(x, y)/d(q1, q2) per pose: ``[[-a s1 - b s12, -b s12], [a c1 + b c12, b c12]]``.

    The loop of :func:`scaralab.kernels.kinematics.jacobian` (:func:`scaralab.kinematics.closed_form.jacobian`);
    s1 = sin q1, s12 = sin(q1 + q2), c1, c12 the cosines.

    Parameters
    ----------
    q1, q2 : sequence of float, shape (n,)
        Shoulder and (relative) elbow joint angles [rad] (contiguous 1-D float64 arrays compiled, lists
        interpreted).
    a, b : float
        Lengths of link 1 and link 2 [m].
    jac : sequence of float, shape (4 n,)
        Output, written in place: the Jacobian of pose i [m/rad], row-major, in ``jac[4 i:4 i + 4]``
        (J11, J12, J21, J22).

    Returns
    -------
    int
        How many poses had q1 or q1 + q2 past ``REDUCTION_LIMIT`` and were recomputed by libm.
    """
    nbig = 0
    for i in range(len(q1)):
        t2 = q1[i] + q2[i]
        s1, c1 = sincos_reduced(q1[i])
        s12, c12 = sincos_reduced(t2)
        jac[4 * i] = -a * s1 - b * s12
        jac[4 * i + 1] = -b * s12
        jac[4 * i + 2] = a * c1 + b * c12
        jac[4 * i + 3] = b * c12
        nbig += 1 if (needs_libm(q1[i]) or needs_libm(t2)) else 0
    if nbig:
        for i in range(len(q1)):
            t2 = q1[i] + q2[i]
            if needs_libm(q1[i]) or needs_libm(t2):
                s1, c1, s12, c12 = math.sin(q1[i]), math.cos(q1[i]), math.sin(t2), math.cos(t2)
                jac[4 * i] = -a * s1 - b * s12
                jac[4 * i + 1] = -b * s12
                jac[4 * i + 2] = a * c1 + b * c12
                jac[4 * i + 3] = b * c12
    return nbig


def ik_loop(x, y, a, b, sign, tol, check, lo1, hi1, lo2, hi2, q1, q2, status):
    """Closed-form inverse kinematics of one branch per target: angles, status code and joint-limit test.

    The loop of :func:`scaralab.kernels.kinematics.ik` (:func:`scaralab.kinematics.closed_form.inverse`, whose
    docstring has the formulas): r = |(x, y)| clipped onto [|a - b|, a + b], sin q2 in the factored form,
    q2 = atan2(sin q2, cos q2) and q1 as one angle, wrapped to [-pi, pi).

    Parameters
    ----------
    x, y : sequence of float, shape (n,)
        Tip targets [m] (contiguous 1-D float64 arrays compiled, lists interpreted).
    a, b : float
        Lengths of link 1 and link 2 [m].
    sign : float
        The branch: +1.0 elbow-down (q2 >= 0), -1.0 elbow-up (q2 <= 0).
    tol : float
        Radius tolerance [m]: targets within ``tol`` of the workspace's rims |a - b| and a + b are reachable
        (status BOUNDARY, clipped onto the rim), and within ``tol`` of the base axis with |a - b| <= ``tol``
        they are ORIGIN.
    check : bool
        Test the valid solutions against the joint limits.
    lo1, hi1, lo2, hi2 : float
        Joint limits [rad] of q1 and q2 (ignored unless ``check``); a solution counts as inside within
        1e-12 rad.
    q1, q2 : sequence of float, shape (n,)
        Outputs, written in place: shoulder angle [rad] in [-pi, pi) and elbow angle [rad] in [-pi, pi]; NaN
        where the status is neither OK nor BOUNDARY.
    status : sequence of int, shape (n,)
        Output (int8 compiled), written in place: the ``IKStatus`` code of each target (OK 0, BOUNDARY 1,
        UNREACHABLE 2, ORIGIN 3, NOT_FINITE 5), plus ``LIMIT_PENDING`` for a valid solution outside the
        limits that the caller still has to test (its angles may be a turn away from inside them).

    Returns
    -------
    int
        How many entries have ``LIMIT_PENDING`` added (0 unless ``check``).
    """
    outer = a + b
    inner = abs(a - b)
    two_ab = 2.0 * a * b
    aa, bb = a * a, b * b
    pending = 0
    for i in range(len(x)):
        xi, yi = x[i], y[i]
        finite = (abs(xi) < _INF) and (abs(yi) < _INF)
        r = math.sqrt(xi * xi + yi * yi)  # inf when x^2 + y^2 overflows: unreachable, as it is
        rc = min(max(r, inner), outer)
        reachable = finite and (r <= outer + tol) and (r >= inner - tol)
        boundary = reachable and ((r >= outer - tol) or (r <= inner + tol))
        origin = reachable and (r <= tol) and (inner <= tol)
        # the factored sin q2 (accurate at the boundary) and cos q2, as the textbook expressions
        sq = (outer - rc) * (outer + rc) * (rc - inner) * (rc + inner)
        s2 = sign * (math.sqrt(max(sq, 0.0)) / two_ab)
        c2 = ((rc * rc - aa) - bb) / two_ab
        qq2 = atan2_poly(s2, c2)
        # q1 = atan2(y, x) - atan2(b s2, a + b c2) as one angle: arg((x + jy) conj(a + b c2 + j b s2))
        den = b * c2 + a
        num = b * s2
        qq1 = atan2_poly(yi * den - xi * num, xi * den + yi * num)
        qq1 = (qq1 - _TWO_PI) if qq1 >= math.pi else qq1  # [-pi, pi), as wrap_angle
        st = _BOUNDARY if boundary else _OK
        st = st if reachable else _UNREACHABLE
        st = _ORIGIN if origin else st
        st = st if finite else _NOT_FINITE
        valid = st <= _BOUNDARY
        inside = (qq1 >= lo1 - 1e-12) and (qq1 <= hi1 + 1e-12) and (qq2 >= lo2 - 1e-12) and (qq2 <= hi2 + 1e-12)
        later = check and valid and not inside
        q1[i] = qq1 if valid else math.nan
        q2[i] = qq2 if valid else math.nan
        status[i] = st + LIMIT_PENDING if later else st
        pending += 1 if later else 0
    return pending
