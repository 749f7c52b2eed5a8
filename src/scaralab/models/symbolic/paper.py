"""Symbolic derivation (sympy) of the paper's vibration model and of the physical pendulum.

The equations of motion are *derived*, not transcribed: the energies of eqs.
(13)-(16) in [1] go through Lagrange's equation, eq. (24), and are linearised
about the hanging equilibrium θ1 = θ2 = 0 (absolute link angles measured from
the downward vertical).  The result -- mass matrix M, stiffness matrix K and
the generalized forces of a horizontal force F0 at the free end of link 2
obtained by virtual work -- is what :mod:`scaralab.models.paper` evaluates
numerically; the tests prove the two agree.  :func:`printed_equations` holds
eqs. (17)-(27) exactly as printed so that every printed step can be checked
against the derivation (:func:`check_printed_steps`).

This module is used by the tests and the report only, never by an analysis at
run time.  Its generic part (:func:`lagrange_equations`,
:func:`linearize_equations`, :class:`Derivation`) is meant to be reused by
other models' derivation modules.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs. (13)-(27).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

__all__ = [
    "t",
    "Derivation",
    "lagrange_equations",
    "linearize_equations",
    "coordinates",
    "paper_symbols",
    "paper_energies",
    "paper_derivation",
    "pendulum_symbols",
    "pendulum_derivation",
    "printed_equations",
    "check_printed_steps",
    "matrix_latex",
]

t = sp.Symbol("t", real=True)


def coordinates(n: int = 2, name: str = "theta") -> list[sp.Function]:
    """Generalized coordinates ``name1(t) ... name_n(t)`` (real functions of time :data:`t`).

    Parameters
    ----------
    n : int
        Number of coordinates.
    name : str
        Base name; the paper's absolute link angles are ``theta`` [rad].

    Returns
    -------
    list of sympy.Function, length n
        ``name1(t)``, ..., ``name<n>(t)``.

    Examples
    --------
    >>> coordinates(2)
    [theta1(t), theta2(t)]
    """
    return [sp.Function(f"{name}{i + 1}", real=True)(t) for i in range(n)]


def lagrange_equations(
    kinetic: sp.Expr, potential: sp.Expr, q: list, forces: list | None = None, dissipation: sp.Expr = sp.Integer(0)
) -> sp.Matrix:
    """Residuals of Lagrange's equation, eq. (24) in [1], one per coordinate.

    ``d/dt(∂T/∂q̇_i) - ∂T/∂q_i + ∂V/∂q_i + ∂D/∂q̇_i - Q_i`` (zero on the motion).

    Parameters
    ----------
    kinetic, potential : sympy expressions
        T [J] and V [J] in q(t), q̇(t).
    q : list of sympy functions of :data:`t`, length n
        The generalized coordinates (e.g. from :func:`coordinates`).
    forces : list of sympy expressions, optional
        Generalized forces Q_i [N m for an angle]; zero if omitted.
    dissipation : sympy expression
        The Rayleigh dissipation function D [W] in q̇(t); zero by default.
    """
    forces = forces or [sp.Integer(0)] * len(q)
    rows = []
    for qi, fi in zip(q, forces):
        qd = sp.diff(qi, t)
        rows.append(
            sp.diff(sp.diff(kinetic, qd), t)
            - sp.diff(kinetic, qi)
            + sp.diff(potential, qi)
            + sp.diff(dissipation, qd)
            - fi
        )
    return sp.Matrix(rows)


def linearize_equations(residuals: sp.Matrix, q: list) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
    """Linearise ``residuals`` about q = q̇ = q̈ = 0 (the step from eqs. (24) to (25)-(27) of [1]).

    Parameters
    ----------
    residuals : sympy.Matrix, shape (n, 1)
        Lagrange residuals of :func:`lagrange_equations`.
    q : list of sympy functions of :data:`t`, length n
        The coordinates they are written in.

    Returns
    -------
    M, C, K : sympy Matrix, shape (n, n)
        ∂r/∂q̈, ∂r/∂q̇, ∂r/∂q at the equilibrium.
    Q : sympy Matrix, shape (n, 1)
        The generalized forces there (``-r`` at q = q̇ = q̈ = 0), so that
        ``M q̈ + C q̇ + K q = Q``.
    """
    n = len(q)
    x = sp.symbols(f"x1:{n + 1}")
    v = sp.symbols(f"v1:{n + 1}")
    a = sp.symbols(f"a1:{n + 1}")
    subs = {}
    for i, qi in enumerate(q):
        subs[sp.diff(qi, t, 2)] = a[i]
    r = residuals.subs(subs)
    subs = {sp.diff(qi, t): v[i] for i, qi in enumerate(q)}
    r = r.subs(subs)
    r = r.subs({qi: x[i] for i, qi in enumerate(q)})
    zero = {s: 0 for s in (*x, *v, *a)}
    m = _tidy(r.jacobian(a).subs(zero))
    c = _tidy(r.jacobian(v).subs(zero))
    k = _tidy(r.jacobian(x).subs(zero))
    force = _tidy(-r.subs(zero))
    return m, c, k, force


def _tidy(mat: sp.Matrix) -> sp.Matrix:
    return mat.applyfunc(lambda e: sp.factor(sp.expand(e)))


def _jacobian_at_zero(expr: sp.Matrix, q: list) -> sp.Matrix:
    x = sp.symbols(f"x1:{len(q) + 1}")
    e = expr.subs({qi: x[i] for i, qi in enumerate(q)})
    return _tidy(e.jacobian(x).subs({s: 0 for s in x}))


def matrix_latex(mat: sp.Matrix, name: str) -> str:
    """``name = \\begin{bmatrix}...\\end{bmatrix}`` for the report.

    Parameters
    ----------
    mat : sympy.Matrix
        The matrix to typeset.
    name : str
        LaTeX of its left-hand side, e.g. ``"M"``.

    Returns
    -------
    str
        LaTeX source (no math delimiters).
    """
    return f"{name} = {sp.latex(mat, mat_delim='', mat_str='bmatrix')}"


@dataclass(frozen=True)
class Derivation:
    """A linearised Lagrangian model, symbolic.

    Attributes
    ----------
    name : str
    q : list of sympy functions
        Generalized coordinates.
    kinetic, potential : sympy expressions
        T and V [J].
    residuals : sympy Matrix
        Nonlinear Lagrange residuals (eq. (24) of [1]).
    mass_matrix, damping_matrix, stiffness_matrix : sympy Matrix
        Linearised M [kg m^2], C, K [N m/rad].
    forces : sympy Matrix
        Generalized forces of the load, linearised [N m].
    tip_matrix : sympy Matrix, shape (2, n)
        d(tip x, tip y)/dq at the equilibrium [m/rad].
    symbols : dict
        Name -> sympy symbol of every parameter.
    """

    name: str
    q: list
    kinetic: sp.Expr
    potential: sp.Expr
    residuals: sp.Matrix
    mass_matrix: sp.Matrix
    damping_matrix: sp.Matrix
    stiffness_matrix: sp.Matrix
    forces: sp.Matrix
    tip_matrix: sp.Matrix
    symbols: dict = field(default_factory=dict)

    def numeric(self, **values: float) -> dict:
        """M, K, Q and the tip matrix evaluated for parameter values.

        Parameters
        ----------
        **values : float
            Value of each parameter by its symbol name in :attr:`symbols`, in SI
            units (e.g. ``m1`` [kg], ``L1`` [m], ``g`` [m/s^2]); every symbol
            must be given for the result to be numeric.

        Returns
        -------
        dict of str to list of list of float
            ``mass_matrix`` [kg m^2], ``stiffness_matrix`` [N m/rad] (n x n),
            ``forces`` [N m] (n x 1) and ``tip_matrix`` [m/rad] (2 x n).
        """
        subs = {self.symbols[k]: v for k, v in values.items()}
        out = {}
        for nm in ("mass_matrix", "stiffness_matrix", "forces", "tip_matrix"):
            out[nm] = [[float(x) for x in row] for row in getattr(self, nm).subs(subs).tolist()]
        return out

    def latex(self) -> dict[str, str]:
        """LaTeX of T, V, M, K, Q and the equation of motion (for the report)."""
        theta = sp.Matrix(sp.symbols(f"\\theta_1:{len(self.q) + 1}"))
        dots = {sp.diff(qi, t): sp.Symbol(f"\\dot{{\\theta}}_{i + 1}") for i, qi in enumerate(self.q)}
        plain = {qi: sp.Symbol(f"\\theta_{i + 1}") for i, qi in enumerate(self.q)}
        return {
            "T": "T = " + sp.latex(self.kinetic.subs(dots).subs(plain)),
            "V": "V = " + sp.latex(self.potential.subs(plain)),
            "M": matrix_latex(self.mass_matrix, "M"),
            "K": matrix_latex(self.stiffness_matrix, "K"),
            "Q": matrix_latex(self.forces, "Q"),
            "tip": matrix_latex(self.tip_matrix, "T_{tip}"),
            "eom": f"M \\ddot{{\\theta}} + K \\theta = Q, \\quad \\theta = {sp.latex(theta.T)}^T",
        }


# --------------------------------------------------------------------------- paper, eqs (13)-(27)


def paper_symbols() -> dict[str, sp.Symbol]:
    """m1, m2 [kg], L1, L2 [m], g [m/s^2], F0 [N] (positive reals)."""
    return dict(zip(("m1", "m2", "L1", "L2", "g", "F0"), sp.symbols("m1 m2 L1 L2 g F0", positive=True)))


def paper_energies(exact_v2: bool = False) -> tuple[sp.Expr, sp.Expr, list, dict]:
    """Kinetic energy eq. (13) with v2^2 of eq. (14), and potential energy eq. (16) of [1].

    Parameters
    ----------
    exact_v2 : bool
        Use the exact squared speed of link 2's centre,
        ``L1²θ̇1² + ¼L2²θ̇2² + L1 L2 θ̇1 θ̇2 cos(θ2 - θ1)``, instead of the
        small-angle form of eq. (14).

    Returns
    -------
    T, V : sympy.Expr
        Kinetic and potential energy [J] in θ(t), θ̇(t).
    q : list of sympy.Function
        The coordinates θ1(t), θ2(t) [rad], from the downward vertical.
    symbols : dict
        :func:`paper_symbols`.
    """
    s = paper_symbols()
    m1, m2, l1, l2, g = s["m1"], s["m2"], s["L1"], s["L2"], s["g"]
    q = coordinates(2)
    th1, th2 = q
    w1, w2 = sp.diff(th1, t), sp.diff(th2, t)
    if exact_v2:
        v2sq = l1**2 * w1**2 + l2**2 * w2**2 / 4 + l1 * l2 * w1 * w2 * sp.cos(th2 - th1)
    else:
        v2sq = (l1 * w1 + l2 * w2 / 2) ** 2  # eq (14)
    kinetic = (
        m1 * (l1 * w1 / 2) ** 2 / 2 + m1 * (l1 * w1) ** 2 / 2 + m2 * v2sq / 2 + m2 * (l2 * w2) ** 2 / 2
    )  # eq (13)/(15)
    potential = m1 * g * l1 * (1 - sp.cos(th1)) / 2 + m2 * g * (
        l1 * (1 - sp.cos(th1)) + l2 * (1 - sp.cos(th2)) / 2
    )  # eq (16)
    return kinetic, potential, q, s


def _tip_position(l1, l2, q) -> sp.Matrix:
    """Free end of link 2 in the vertical plane (x horizontal, y up; hanging down at q = 0)."""
    th1, th2 = q
    return sp.Matrix([l1 * sp.sin(th1) + l2 * sp.sin(th2), -l1 * sp.cos(th1) - l2 * sp.cos(th2)])


@lru_cache(maxsize=None)
def paper_derivation(exact_v2: bool = False) -> Derivation:
    """Derive eq. (27) of [1] from its energies (corrected: what the printed energies really give).

    The load is a horizontal force F0 at the free end of link 2; its
    generalized forces come from virtual work, ``Q_i = F0 ∂x_tip/∂θ_i``
    (eq. (23) prints Q2 = F0, a force where a moment belongs).

    Examples
    --------
    >>> d = paper_derivation()
    >>> d.mass_matrix[1, 1]
    5*L2**2*m2/4
    >>> list(d.forces)
    [F0*L1, F0*L2]
    """
    kinetic, potential, q, s = paper_energies(exact_v2)
    tip = _tip_position(s["L1"], s["L2"], q)
    forces = [s["F0"] * sp.diff(tip[0], qi) for qi in q]
    res = lagrange_equations(kinetic, potential, q, forces)
    m, c, k, f = linearize_equations(res, q)
    return Derivation(
        "paper eqs (13)-(16)" + (" with exact v2" if exact_v2 else ""),
        q,
        kinetic,
        potential,
        res,
        m,
        c,
        k,
        f,
        _jacobian_at_zero(tip, q),
        s,
    )


# --------------------------------------------------------------------------- the physical pendulum


def pendulum_symbols() -> dict[str, sp.Symbol]:
    """Link masses, lengths, centre-of-mass distances lc, inertias I about the centre of mass,
    point mass mt at the end of link 2 (quill + tool), payload mp at L2 + e, rotary inertia It
    of everything carried at the end of link 2, g and F0."""
    names = ("m1", "m2", "L1", "L2", "lc1", "lc2", "I1", "I2", "mt", "mp", "e", "It", "g", "F0")
    return dict(zip(names, sp.symbols(" ".join(names), nonnegative=True)))


@lru_cache(maxsize=None)
def pendulum_derivation() -> Derivation:
    """Exact kinetic and potential energy of a double physical pendulum hanging in a vertical plane.

    Link i: mass m_i, centre of mass lc_i from its joint, inertia I_i about
    its centre (about the joint axis).  Carried at the free end of link 2: a
    point mass mt (quill, tool), a payload mp at L2 + e, rotary inertia It.

    Examples
    --------
    >>> d = pendulum_derivation()
    >>> sp.factor(d.stiffness_matrix[0, 0])
    g*(L1*m2 + L1*mp + L1*mt + lc1*m1)
    """
    s = pendulum_symbols()
    q = coordinates(2)
    th1, th2 = q

    def down(r, th):
        return sp.Matrix([r * sp.sin(th), -r * sp.cos(th)])

    elbow = down(s["L1"], th1)
    points = [
        (s["m1"], down(s["lc1"], th1)),
        (s["m2"], elbow + down(s["lc2"], th2)),
        (s["mt"], elbow + down(s["L2"], th2)),
        (s["mp"], elbow + down(s["L2"] + s["e"], th2)),
    ]
    kinetic = sp.Integer(0)
    potential = sp.Integer(0)
    for mass, pos in points:
        vel = sp.diff(pos, t)
        kinetic += mass * (vel.T * vel)[0] / 2
        potential += mass * s["g"] * pos[1]
    w1, w2 = sp.diff(th1, t), sp.diff(th2, t)
    kinetic += s["I1"] * w1**2 / 2 + (s["I2"] + s["It"]) * w2**2 / 2
    tip = _tip_position(s["L1"], s["L2"], q)
    forces = [s["F0"] * sp.diff(tip[0], qi) for qi in q]
    res = lagrange_equations(kinetic, potential, q, forces)
    m, c, k, f = linearize_equations(res, q)
    return Derivation("physical double pendulum", q, kinetic, potential, res, m, c, k, f, _jacobian_at_zero(tip, q), s)


# --------------------------------------------------------------------------- the printed equations


def printed_equations() -> dict[str, sp.Expr | sp.Matrix]:
    """Eqs. (17)-(27) of [1] exactly as printed (θ̈ in eq. (25) is an unsubscripted symbol).

    Keys ``"17"``, ``"18"``, ``"19"``, ``"21"``, ``"22"``, ``"23"`` (Q2), ``"25"``, ``"26"``
    (left side minus right side), ``"27M"``, ``"27K"``, ``"27Q"``.
    """
    s = paper_symbols()
    m1, m2, l1, l2, g, f0 = (s[k] for k in ("m1", "m2", "L1", "L2", "g", "F0"))
    a1, a2, x1, x2, bare = sp.symbols("a1 a2 x1 x2 thetaddot")  # θ̈1, θ̈2, θ1, θ2, "θ̈" of eq (25)
    half = sp.Rational(1, 2)
    five4 = sp.Rational(5, 4)
    return {
        "17": (five4 * m1 + m2) * l1**2 * a1 + half * m2 * l1 * l2 * a2,
        "18": half * m1 * g * l1 * sp.sin(x1) + m2 * g * l1 * sp.sin(x1),
        "19": (half * m1 + m2) * g * l1 * x1,
        "21": half * m2 * l1 * l2 * a1 + five4 * m2 * l2**2 * a2,
        "22": half * m2 * g * l2 * x2,
        "23": f0,
        "25": (five4 * m1 + m2) * l1**2 * a1 + half * m2 * l1 * l2 * bare + (half * m1 + m2) * g * l1 * x1,
        "26": half * m2 * l1 * l2 * a1 + five4 * m2 * l2**2 * a2 + half * m2 * g * l2 * x2 - f0,
        "27M": sp.Matrix([[(five4 * m1 + m2) * l1**2, half * m2 * l1 * l2], [half * m2 * l1 * l2, five4 * m2 * l1**2]]),
        "27K": sp.Matrix([[(half * m1 + m2) * g * l1, 0], [0, half * m2 * g * l2]]),
        "27Q": sp.Matrix([0, f0]),
    }


def check_printed_steps() -> dict[str, bool]:
    """Whether each printed step of eqs. (17)-(27) equals the derivation from eqs. (13)-(16).

    Returns
    -------
    dict
        Equation key (as in :func:`printed_equations`, plus ``"25 with θ̈→θ̈2"``) -> bool.

    Examples
    --------
    >>> checks = check_printed_steps()
    >>> checks["17"], checks["27M"]
    (True, False)
    """
    kinetic, potential, q, s = paper_energies()
    th1, th2 = q
    a1, a2, x1, x2, bare = sp.symbols("a1 a2 x1 x2 thetaddot")
    d = paper_derivation()

    def plain(e):
        e = e.subs({sp.diff(th1, t, 2): a1, sp.diff(th2, t, 2): a2})
        e = e.subs({sp.diff(th1, t): 0, sp.diff(th2, t): 0})
        return e.subs({th1: x1, th2: x2})

    p = printed_equations()
    lin = {x1: 0, x2: 0}

    def small(e):  # first-order Taylor term about 0
        return sum(sp.diff(e, xi).subs(lin) * xi for xi in (x1, x2))

    derived = {
        "17": plain(sp.diff(sp.diff(kinetic, sp.diff(th1, t)), t)),
        "18": plain(sp.diff(potential, th1)),
        "19": small(plain(sp.diff(potential, th1))),
        "21": plain(sp.diff(sp.diff(kinetic, sp.diff(th2, t)), t)),
        "22": small(plain(sp.diff(potential, th2))),
        "23": d.forces[1],
    }
    eom = d.mass_matrix * sp.Matrix([a1, a2]) + d.stiffness_matrix * sp.Matrix([x1, x2]) - d.forces
    out = {k: sp.simplify(sp.expand(p[k] - v)) == 0 for k, v in derived.items()}
    # eq (25)/(26): the printed equations of motion (the printed Q1 = 0, Q2 = F0 are checked in "23")
    out["25"] = sp.simplify(p["25"] - eom[0] - d.forces[0]) == 0
    out["25 with θ̈→θ̈2"] = sp.simplify(p["25"].subs(bare, a2) - eom[0] - d.forces[0]) == 0
    out["26 left side"] = sp.simplify(p["26"] + s["F0"] - eom[1] - d.forces[1]) == 0
    out["27M"] = sp.simplify(p["27M"] - d.mass_matrix) == sp.zeros(2, 2)
    out["27K"] = sp.simplify(p["27K"] - d.stiffness_matrix) == sp.zeros(2, 2)
    out["27Q"] = sp.simplify(p["27Q"] - d.forces) == sp.zeros(2, 1)
    return out
