"""The servo-driven arm's joint law, defined once in plain Python: compiled by numba or interpreted.

The one definition of the law of :class:`scaralab.control.plant.ArmPlant` on the joint side, per joint and
per arm, as scalar helpers:

* :func:`joint_command` -- the servo cascade: velocity command q_ref' + (kp/kd)(q_ref - θm) (with a
  velocity-loop integrator: q_ref' + kpos (q_ref - θm)), speed limiting (the command clipped at the joint's
  maximum speed), the torque kd e_v + k_i z + τ_ff saturated at the motor's peak torque, and the
  integrator's rate with conditional integration (the anti-windup rule);
* :func:`joint_spring` -- the joint spring and damper: K φ + D φ', or the reducer's three-segment catalogue
  curve (k1 φ up to t1, slope k2 up to t2, slope k3 beyond; odd in φ) plus D φ';
* :func:`motor_rates` -- the motor side B θm'' = τ - f and the current loop τ' = w_c (τ_cmd - τ);
* :func:`arm_rates` -- the rates of one arm under given torque commands: the springs (with quasi-static
  bending vectors the springs in series with the links' compliance,
  :func:`scaralab.kernels.series.series_row`), the links' accelerations (rigid:
  :func:`scaralab.kernels.arm.rigid_accel`; with dynamic bending vectors
  :func:`scaralab.kernels.bending.bending_accel`) and the motor side;
* :func:`closed_loop_rows` -- the whole right-hand side of B arms at one time (every plant but one with both
  quasi-static and dynamic bending vectors): the reference rows interpolated as
  :class:`scaralab.control.plant.ReferenceTable` does, the servo command and :func:`arm_rates`.

The array methods of ``ArmPlant`` (its servo command, springs and motor side, for every plant model) run the
row loops :func:`command_rows`, :func:`spring_rows`, :func:`motor_rows` and :func:`derivative_rows` on these
helpers, and the compiled integrator (:mod:`scaralab.kernels.dopri`) calls :func:`closed_loop_rows`: one
source, its interpreted and compiled forms the same IEEE operations in the same order without fast-math (the
same bits; tested).  The loops work on numpy arrays (compiled) and on Python lists (interpreted:
:mod:`scaralab.kernels.engine`).  Importing this module does not import numba.

Per-joint constants are rows of ``NP`` values, :data:`PARAMETERS` in order, flat per arm and joint (index
``(b * 2 + j) * NP + p``).
"""

from __future__ import annotations

import math

from scaralab.kernels import series as series_module
from scaralab.kernels.arm import rigid_accel
from scaralab.kernels.bending import bending_accel, weighted_pair  # noqa: F401 (the compiled namespace)
from scaralab.kernels.series import SEGMENT, STEPS, curve_segment, series_row  # noqa: F401 (the compiled namespace)

__all__ = [
    "HELPERS",
    "LOOPS",
    "PARAMETERS",
    "NP",
    "grid_point",
    "clip_abs",
    "joint_command",
    "joint_spring",
    "motor_rates",
    "arm_rates",
    "closed_loop_rows",
    "derivative_rows",
    "hold_rows",
    "rk4_rows",
    "command_rows",
    "spring_rows",
    "motor_rows",
]

#: the scalar helpers (inlined into the compiled loops, but for CALLED) and the row loops of this module
HELPERS = (
    "grid_point",
    "rigid_accel",
    "clip_abs",
    "joint_command",
    "joint_spring",
    "motor_rates",
    "weighted_pair",
    "curve_segment",
    "series_row",
    "bending_accel",
    "arm_rates",
)
#: the helpers compiled as functions of their own and called, not inlined by numba: inlined, these large bodies
#: would be compiled again in every loop that reaches them (the first compilation after an install, 3x longer)
CALLED = ("series_row", "bending_accel", "arm_rates")
#: the series springs' compiled helpers are reused from their module (compiled once)
BUILT_ON = (series_module,)
LOOPS = (
    "closed_loop_rows",
    "derivative_rows",
    "hold_rows",
    "rk4_rows",
    "command_rows",
    "spring_rows",
    "motor_rows",
)

#: the per-joint constants, in their order in a parameter row: servo gains kp [N m/rad], kd [N m s/rad],
#: the integrator's k_i [N m/rad], the integrator cascade's position gain kpos [1/s], kp/kd [1/s] (0 without
#: kd), peak torque and maximum speed (link side; inf: none), stiffness K [N m/rad], damping D [N m s/rad],
#: reflected rotor inertia B [kg m^2], current-loop bandwidth w_c [rad/s] (inf: ideal), and the catalogue
#: curve's k1, k2, k3 [N m/rad], t1, t2 [N m] and the torsions phi1, phi2 [rad] where its segments end
PARAMETERS = (
    "kp",
    "kd",
    "ki",
    "kpos",
    "kp_over_kd",
    "tau_max",
    "speed_max",
    "k",
    "c",
    "b",
    "wc",
    "k1",
    "k2",
    "k3",
    "t1",
    "t2",
    "phi1",
    "phi2",
)
NP = len(PARAMETERS)


def clip_abs(x, m):  # noqa: ANN001, ANN201 (numba-typed)
    """x within ±m, NaN kept (np.clip's result for m >= 0).

    Parameters
    ----------
    x : float
        Value.
    m : float
        Bound, >= 0 (inf: none).

    Returns
    -------
    float
        min(max(x, −m), m), NaN for a NaN ``x``.
    """
    if x > m:
        return m
    if x < -m:
        return -m
    return x


def joint_command(qr, dqr, tff, th, dth, z, kp, kd, ki, kpos, kp_over_kd, tau_max, speed_max, pi, limited, aw):  # noqa: ANN001, ANN201, E501
    """The servo's torque command and integrator rate of one joint.

    τ = kp (q_ref − θm) + kd (q_ref' − θm') + τ_ff (+ k_i z with the integrator); with limits the velocity
    command ω = q_ref' + g (q_ref − θm) (g = kp/kd, or kpos with the integrator) is clipped at ± the maximum
    speed, where it is the torque becomes kd (ω_lim − θm') (+ k_i z) + τ_ff, and the torque is saturated at
    ± the peak torque.  z' = e_v = ω_lim − θm', held at 0 while the command saturates in the direction e_v
    pushes it (``aw``).  Without limits and integrator: the plain PD law.

    Parameters
    ----------
    qr, dqr, tff : float
        Reference angle [rad], rate [rad/s] and feedforward torque [N m].
    th, dth : float
        Motor angle and rate, link side [rad, rad/s].
    z : float
        Velocity-loop integrator [rad] (unused without ``pi``).
    kp, kd, ki, kpos, kp_over_kd, tau_max, speed_max : float
        The joint's constants (:data:`PARAMETERS`).
    pi, limited, aw : bool
        With the integrator, with limits, with conditional integration.

    Returns
    -------
    u : float
        Torque command [N m], link side.
    zdot : float
        Integrator rate [rad/s] (0 without ``pi``).
    """
    tau = kp * (qr - th) + kd * (dqr - dth) + tff
    if not pi:
        if limited:
            w_cmd = dqr + kp_over_kd * (qr - th)
            if abs(w_cmd) > speed_max:
                tau = kd * (clip_abs(w_cmd, speed_max) - dth) + tff
            tau = clip_abs(tau, tau_max)
        return tau, 0.0
    tau = tau + ki * z
    if not limited:
        return tau, dqr + kpos * (qr - th) - dth
    w_cmd = dqr + kpos * (qr - th)
    w_lim = clip_abs(w_cmd, speed_max)
    ev = w_lim - dth
    if w_lim != w_cmd:
        tau = kd * ev + ki * z + tff
    u = clip_abs(tau, tau_max)
    if aw and u != tau and ev * tau > 0:
        return u, 0.0
    return u, ev


def joint_spring(phi, dphi, k, c, curved, k1, k2, k3, t1, t2, phi1, phi2):  # noqa: ANN001, ANN201
    """The joint spring and damper torque f = spring(φ) + D φ' [N m] of one joint.

    Parameters
    ----------
    phi, dphi : float
        Torsion θm − q [rad] and its rate [rad/s].
    k, c : float
        Linear stiffness [N m/rad] and damping [N m s/rad].
    curved : bool
        The reducer's catalogue curve instead of the linear spring.
    k1, k2, k3, t1, t2, phi1, phi2 : float
        The curve's segment stiffnesses [N m/rad], the torques where they meet [N m] and the torsions where
        they end [rad] (a linear joint in a curved batch: k1 = k2 = k3 = K, the ends at inf).

    Returns
    -------
    float
        [N m]: k1 |φ| up to phi1, then t1 + k2 (|φ| − phi1) up to phi2, then t2 + k3 (|φ| − phi2), times
        sign(φ), plus D φ'.
    """
    if not curved:
        return k * phi + c * dphi
    a = abs(phi)
    if a <= phi1:
        e = k1 * a
    elif a <= phi2:
        e = t1 + k2 * (a - phi1)
    else:
        e = t2 + k3 * (a - phi2)
    if phi > 0.0:
        s = 1.0
    elif phi < 0.0:
        s = -1.0
    elif phi == 0.0:
        s = 0.0
    else:
        s = phi  # NaN
    return s * e + c * dphi


def motor_rates(u, f, tq, b, wc, cl):  # noqa: ANN001, ANN201
    """The motor side of one joint: θm'' = (τ − f) / B and the current loop's τ' [N m/s].

    Parameters
    ----------
    u : float
        Torque command [N m] (link side).
    f : float
        Joint spring and damper torque [N m].
    tq : float
        Current-loop torque state [N m] (unused without ``cl``).
    b : float
        Reflected rotor inertia [kg m^2].
    wc : float
        Current-loop bandwidth [rad/s] (inf: ideal, τ = u).
    cl : bool
        The plant has current-loop states.

    Returns
    -------
    ddth : float
        θm'' [rad/s^2].
    dtq : float
        τ' = w_c (u − τ) [N m/s] (0 for an ideal loop).
    applied : float
        The torque acting on the rotor [N m].
    """
    if cl and math.isfinite(wc):
        return (tq - f) / b, wc * (u - tq), tq
    return (u - f) / b, 0.0, u


def arm_rates(
    y, o, b, u1, zd1, u2, zd2, ns, iz, itau, pi, cl, curved, energy, ie, nq, sparts, kinv, seg, nf, mparts, kbend,
    cbend, sc, par, fd, out,
):  # noqa: ANN001, ANN201, E501  # fmt: skip
    """The rates of arm ``b`` (its state at ``y[o:o + ns]``) under the torque commands ``u1, u2``, written to ``out``.

    The joint springs (:func:`joint_spring`, or with quasi-static bending vectors the springs in series with the
    links' compliance, :func:`scaralab.kernels.series.series_row`), the rigid links'
    :func:`~scaralab.kernels.arm.rigid_accel` under the spring torques and :func:`motor_rates`.

    Parameters
    ----------
    y : sequence of float
        States, arm after arm (q, θm, q', θm') [rad, rad/s], the integrators z at ``iz``, the current-loop
        torques at ``itau``.
    o, b : int
        Where the arm's state starts in ``y``; the arm (into the constants).
    u1, zd1, u2, zd2 : float
        Torque commands [N m] (link side) and integrator rates [rad/s] of the two joints.
    ns, iz, itau : int
        States per arm, where the integrators and current-loop torques are in it.
    pi, cl, curved, energy : bool
        Integrator states, current-loop states, catalogue curves; the energy rates written at ``ie``.
    ie : int
        Where the energy rates of arm 0 go (two per arm: input power [W], dissipation [W]).
    nq : int
        Quasi-static bending vectors (0: the springs alone).
    sparts, kinv, seg : sequence of float
        The series springs' constants (:func:`~scaralab.kernels.series.series_row`; unused for ``nq = 0``).
    nf : int
        Dynamic bending vectors (0: the links' accelerations are the rigid ones).
    mparts, kbend, cbend : sequence of float
        The bending links' constants (:func:`~scaralab.kernels.bending.bending_accel`; unused for ``nf = 0``).
    sc : sequence of float
        Scratch for either.
    par : sequence of float, shape (B * 2 * NP,)
        The joints' constants (:data:`PARAMETERS`).
    fd : sequence of float, shape (B * 4,)
        The rigid links' constants per arm (:func:`scaralab.kernels.arm.arm_constants`).
    out : sequence of float
        The rates, written in place at ``out[o:o + ns]`` (and the energy rates).
    """
    q1, q2, th1, th2 = y[o], y[o + 1], y[o + 2], y[o + 3]
    dq1, dq2, dth1, dth2 = y[o + 4], y[o + 5], y[o + 6], y[o + 7]
    p1 = b * 2 * NP
    p2 = p1 + NP
    de1 = dth1 - dq1
    de2 = dth2 - dq2
    if nq:
        f1, f2 = series_row(
            q2, dq1, dq2, th1 - q1, th2 - q2, de1, de2, b, nq, sparts, kinv, par[p1 + 7], par[p2 + 7],
            par[p1 + 8], par[p2 + 8], curved, seg, sc,
        )  # fmt: skip
    else:
        f1 = joint_spring(
            th1 - q1, de1, par[p1 + 7], par[p1 + 8], curved, par[p1 + 11], par[p1 + 12], par[p1 + 13],
            par[p1 + 14], par[p1 + 15], par[p1 + 16], par[p1 + 17],
        )  # fmt: skip
        f2 = joint_spring(
            th2 - q2, de2, par[p2 + 7], par[p2 + 8], curved, par[p2 + 11], par[p2 + 12], par[p2 + 13],
            par[p2 + 14], par[p2 + 15], par[p2 + 16], par[p2 + 17],
        )  # fmt: skip
    if nf:
        bending_accel(y, o, b, nf, f1, f2, mparts, kbend, cbend, sc, out)
        for j in range(nf):
            out[o + 8 + j] = y[o + 8 + nf + j]
    else:
        out[o + 4], out[o + 5] = rigid_accel(
            q2, dq1, dq2, f1, f2, fd[b * 4], fd[b * 4 + 1], fd[b * 4 + 2], fd[b * 4 + 3]
        )
    tq1, tq2 = (y[o + itau], y[o + itau + 1]) if cl else (0.0, 0.0)
    m1, dtq1, ap1 = motor_rates(u1, f1, tq1, par[p1 + 9], par[p1 + 10], cl)
    m2, dtq2, ap2 = motor_rates(u2, f2, tq2, par[p2 + 9], par[p2 + 10], cl)
    out[o], out[o + 1], out[o + 2], out[o + 3] = dq1, dq2, dth1, dth2
    out[o + 6], out[o + 7] = m1, m2
    if pi:
        out[o + iz], out[o + iz + 1] = zd1, zd2
    if cl:
        out[o + itau], out[o + itau + 1] = dtq1, dtq2
    if energy:
        e = ie + 2 * b
        out[e] = ap1 * dth1 + ap2 * dth2
        out[e + 1] = par[p1 + 8] * de1 * de1 + par[p2 + 8] * de2 * de2


def grid_point(t, t0, dt, last):  # noqa: ANN001, ANN201
    """Where time ``t`` [s] falls on the reference grid ``t0 + i dt``, i = 0 ... ``last``, as
    :class:`scaralab.control.plant.ReferenceTable` interpolates it.

    Parameters
    ----------
    t : float
        Time [s].
    t0, dt : float
        The grid's start and step [s].
    last : int
        Index of the grid's last sample.

    Returns
    -------
    i0 : int
        The sample at or before ``t`` (0 before the grid or for a NaN time, ``last`` after it).
    w : float
        The weight of sample ``i0 + 1`` (0 where the grid holds its first or last sample).
    between : bool
        Whether ``t`` lies strictly inside the grid (interpolated); else the sample ``i0`` is held.
    """
    s = (t - t0) / dt
    if s <= 0.0 or s != s:  # before the grid (a NaN time: the first row, never an index from NaN)
        return 0, 0.0, False
    if s >= last:
        return last, 0.0, False
    i0 = int(s)
    return i0, s - i0, True


def closed_loop_rows(
    t, y, rows, t0, dt, last, nb, ns, iz, itau, servo, pi, cl, limited, aw, curved, energy, par, fd, nq, sparts,
    kinv, seg, nf, mparts, kbend, cbend, sc, out,
):  # noqa: ANN001, ANN201, E501  # fmt: skip
    """d(state)/dt of B servo-driven arms at time ``t``: the right-hand side of the plant.

    Rigid links (the ``flexible-joint`` plant); the ``flexible-link`` plant whose bending vectors are all
    quasi-static (``nq`` > 0: the links' accelerations are the rigid ones, the springs act in series with the
    links' compliance) or all dynamic (``nf`` > 0: the bending links' accelerations).  The reference rows at ``t`` as :class:`scaralab.control.plant.ReferenceTable`
    interpolates them (held at the first and last rows), then per arm :func:`joint_command` and
    :func:`arm_rates`.

    Parameters
    ----------
    t : float
        Time [s].
    y : sequence of float, shape (nb * ns [+ 2 nb],)
        States, arm after arm: (q, θm, q', θm') [rad, rad/s], the bending coordinates η and rates η' (``nf``
        each), the integrators z at ``iz``, the current-loop torques at ``itau``; with ``energy`` then (input
        work, dissipated energy) [J] per arm.
    rows : sequence of float, shape ((last + 1) * nb * 6,)
        Reference rows (q_ref [rad], q_ref' [rad/s], τ_ff [N m]) per sample and arm, on the grid t0 + i dt.
    t0, dt : float
        The grid's start and step [s].
    last : int
        Index of the last sample.
    nb, ns, iz, itau : int
        Arms, states per arm, and where the integrators and current-loop torques are in an arm's state.
    servo, pi, cl, limited, aw, curved, energy : bool
        With the servo (False: zero torque commands), integrators, current loops, limits, conditional
        integration, catalogue curves; the energy rates appended.
    par : sequence of float, shape (nb * 2 * NP,)
        The joints' constants (:data:`PARAMETERS`).
    fd : sequence of float, shape (nb * 4,)
        Per arm the rigid links' constants of :func:`scaralab.kernels.arm.arm_constants` (−a s2, a s2,
        J1 + J2 + m2 a², J2).
    nq : int
        Quasi-static bending vectors (0: rigid links).
    sparts, kinv, seg, nf, mparts, kbend, cbend, sc
        The series springs' and bending links' constants and scratch (:func:`arm_rates`).
    out : sequence of float, shape like ``y``
        The rates, written in place.
    """
    i0, w, between = grid_point(t, t0, dt, last)
    held = not between
    v = 1.0 - w
    for b in range(nb):
        o = b * ns
        p1 = b * 2 * NP
        p2 = p1 + NP
        u1, zd1, u2, zd2 = 0.0, 0.0, 0.0, 0.0
        if servo:
            r = (i0 * nb + b) * 6
            if held:
                r0, r1, r2, r3, r4, r5 = rows[r], rows[r + 1], rows[r + 2], rows[r + 3], rows[r + 4], rows[r + 5]
            else:
                n = r + nb * 6
                r0 = rows[r] * v + rows[n] * w
                r1 = rows[r + 1] * v + rows[n + 1] * w
                r2 = rows[r + 2] * v + rows[n + 2] * w
                r3 = rows[r + 3] * v + rows[n + 3] * w
                r4 = rows[r + 4] * v + rows[n + 4] * w
                r5 = rows[r + 5] * v + rows[n + 5] * w
            z1, z2 = (y[o + iz], y[o + iz + 1]) if pi else (0.0, 0.0)
            u1, zd1 = joint_command(
                r0, r2, r4, y[o + 2], y[o + 6], z1, par[p1], par[p1 + 1], par[p1 + 2], par[p1 + 3], par[p1 + 4],
                par[p1 + 5], par[p1 + 6], pi, limited, aw,
            )  # fmt: skip
            u2, zd2 = joint_command(
                r1, r3, r5, y[o + 3], y[o + 7], z2, par[p2], par[p2 + 1], par[p2 + 2], par[p2 + 3], par[p2 + 4],
                par[p2 + 5], par[p2 + 6], pi, limited, aw,
            )  # fmt: skip
        arm_rates(
            y, o, b, u1, zd1, u2, zd2, ns, iz, itau, pi, cl, curved, energy, nb * ns, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc,
            par, fd, out,
        )  # fmt: skip


def derivative_rows(
    y, u, zd, nb, ns, iz, itau, pi, cl, curved, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc, par, fd, out
):  # noqa: ANN001, ANN201, E501
    """d(state)/dt of B arms under given torque commands: :func:`arm_rates` arm after arm.

    Parameters
    ----------
    y : sequence of float, shape (nb * ns,)
        States, arm after arm (as :func:`closed_loop_rows`).
    u, zd : sequence of float, shape (nb * 2,)
        Torque commands [N m] (link side) and integrator rates [rad/s], joints interleaved.
    nb, ns, iz, itau : int
        As :func:`closed_loop_rows`.
    pi, cl, curved : bool
        As :func:`closed_loop_rows`.
    nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc, par, fd
        As :func:`closed_loop_rows`.
    out : sequence of float, shape (nb * ns,)
        The rates, written in place.
    """
    # no energy rates: run-time values, not literals, so that the compiled loop calls the arm's rates compiled
    # for the closed loop's argument types instead of compiling them once more for the literals
    energy = nb < 0
    ie = nb * 0
    for b in range(nb):
        arm_rates(
            y, b * ns, b, u[2 * b], zd[2 * b], u[2 * b + 1], zd[2 * b + 1], ns, iz, itau, pi, cl, curved, energy,
            ie, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc, par, fd, out,
        )  # fmt: skip


def hold_rows(
    y, u, zd, h, substeps, nb, ns, iz, itau, pi, cl, curved, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc,
    par, fd, ks, yt, out,
):  # noqa: ANN001, ANN201, E501  # fmt: skip
    """Classical RK4 steps of B arms with the torque commands held (zero-order hold): :func:`derivative_rows` per stage.

    The elementwise operations of :meth:`scaralab.control.plant.ArmPlant.rk4_hold` in its order (the same bits).

    Parameters
    ----------
    y : sequence of float, shape (nb * ns,)
        States at the start, arm after arm (as :func:`closed_loop_rows`).
    u, zd : sequence of float, shape (nb * 2,)
        Torque commands [N m] (link side) and integrator rates [rad/s] held over the steps.
    h : sequence of float, shape (nb,)
        Each arm's step [s].
    substeps : int
        Steps.
    nb, ns, iz, itau, pi, cl, curved, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc, par, fd
        As :func:`derivative_rows`.
    ks : sequence of sequences of float, shape (4, nb * ns)
        Scratch: the four stages.
    yt : sequence of float, shape (nb * ns,)
        Scratch: the stage state.
    out : sequence of float, shape (nb * ns,)
        The states at the end, written in place.
    """
    n = nb * ns
    for j in range(n):
        out[j] = y[j]
    for _ in range(substeps):
        for s in range(4):  # k_s at out + c_s h k_(s-1); c = 0, 1/2, 1/2, 1
            at = out if s == 0 else yt
            k = ks[s]
            derivative_rows(at, u, zd, nb, ns, iz, itau, pi, cl, curved, nq, sparts, kinv, seg, nf, mparts, kbend,
                            cbend, sc, par, fd, k)  # fmt: skip
            if s < 3:
                c = 0.5 if s < 2 else 1.0
                for j in range(n):
                    yt[j] = out[j] + c * h[j // ns] * k[j]
        k1, k2, k3, k4 = ks[0], ks[1], ks[2], ks[3]
        for j in range(n):
            out[j] = out[j] + h[j // ns] / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


def rk4_rows(
    y, rows, t0, dt, last, lasts, h, n_steps, every, nb, ns, iz, itau, servo, pi, cl, limited, aw, curved, par,
    fd, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc, ks, cur, yt, ref, out,
):  # noqa: ANN001, ANN201, E501  # fmt: skip
    """Classical fixed-step RK4 of B servo-driven arms following their reference rows: :func:`closed_loop_rows` per stage.

    The elementwise operations of :func:`scaralab.control.batch.simulate_moves` in its order (the same bits): at
    each stage's time the reference rows are interpolated on the grid as
    :class:`scaralab.control.plant.ReferenceTable` does (held at the first and last rows), and each arm's are held
    at its own last sample from that sample on.

    Parameters
    ----------
    y : sequence of float, shape (nb * ns,)
        States at ``t0``, arm after arm (as :func:`closed_loop_rows`).
    rows : sequence of float, shape ((last + 1) * nb * 6,)
        Reference rows per sample and arm on the grid ``t0 + i dt``.
    t0, dt : float
        The grid's start and step [s]; the integration starts at ``t0``.
    last : int
        Index of the grid's last sample.
    lasts : sequence of float, shape (nb,)
        Each arm's own last sample (an index, as a float): from it on the arm's rows are that sample's.
    h : float
        Step [s].
    n_steps, every : int
        Steps, and the steps between two output states.
    nb, ns, iz, itau, servo, pi, cl, limited, aw, curved, par, fd, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc
        As :func:`closed_loop_rows` (without the energy rates).
    ks : sequence of sequences of float, shape (4, nb * ns)
        Scratch: the four stages.
    cur, yt : sequence of float, shape (nb * ns,)
        Scratch: the state and the stage state.
    ref : sequence of float, shape (nb * 6,)
        Scratch: the reference rows at a stage's time.
    out : sequence of float, shape ((n_steps // every + 1) * nb * ns,)
        The states at ``t0`` and after every ``every`` steps, written in place.
    """
    n = nb * ns
    # the energy rates are not integrated, and the stage's rows are one sample (last index 0): run-time values, not
    # literals, so that the compiled loop calls the closed loop compiled for the plant's own argument types
    # instead of compiling it once more for the literals
    energy = nb < 0
    one_row = nb * 0
    for j in range(n):
        cur[j] = y[j]
        out[j] = y[j]
    for k in range(n_steps):
        t = t0 + k * h
        for st in range(4):  # k_s at cur + c_s h k_(s-1) and t + c_s h; c = 0, 1/2, 1/2, 1
            ts = t if st == 0 else (t + h if st == 3 else t + 0.5 * h)
            s = (ts - t0) / dt
            i0, w, between = grid_point(ts, t0, dt, last)
            v = 1.0 - w
            for b in range(nb):
                o = b * 6
                if s >= lasts[b]:
                    r = (int(lasts[b]) * nb + b) * 6
                    for c in range(6):
                        ref[o + c] = rows[r + c]
                elif between:
                    r = (i0 * nb + b) * 6
                    q = r + nb * 6
                    for c in range(6):
                        ref[o + c] = rows[r + c] * v + rows[q + c] * w
                else:
                    r = (i0 * nb + b) * 6
                    for c in range(6):
                        ref[o + c] = rows[r + c]
            at = cur if st == 0 else yt
            kk = ks[st]
            closed_loop_rows(0.0, at, ref, 0.0, 1.0, one_row, nb, ns, iz, itau, servo, pi, cl, limited, aw, curved, energy,
                             par, fd, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc, kk)  # fmt: skip
            if st < 3:
                c = 0.5 if st < 2 else 1.0
                for j in range(n):
                    yt[j] = cur[j] + c * h * kk[j]
        k1, k2, k3, k4 = ks[0], ks[1], ks[2], ks[3]
        for j in range(n):
            cur[j] = cur[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        if (k + 1) % every == 0:
            o = ((k + 1) // every) * n
            for j in range(n):
                out[o + j] = cur[j]


def command_rows(qr, dqr, tff, th, dth, z, ib, par, pi, limited, aw, u, zdot):  # noqa: ANN001, ANN201
    """:func:`joint_command` on n rows of joint values (row i: the constants of arm ``ib[i]``, joint i % 2).

    Parameters
    ----------
    qr, dqr, tff, th, dth, z : sequence of float, shape (n,)
        Per row (joint values, joints interleaved): reference angle [rad], rate [rad/s], feedforward [N m],
        motor angle [rad] and rate [rad/s], integrator [rad].
    ib : sequence of int, shape (n,)
        The arm of each row.
    par : sequence of float, shape (B * 2 * NP,)
        The joints' constants.
    pi, limited, aw : bool
        As :func:`joint_command`.
    u, zdot : sequence of float, shape (n,)
        Outputs: torque command [N m] and integrator rate [rad/s].
    """
    for i in range(len(u)):
        p = (ib[i] * 2 + i % 2) * NP
        u[i], zdot[i] = joint_command(
            qr[i], dqr[i], tff[i], th[i], dth[i], z[i], par[p], par[p + 1], par[p + 2], par[p + 3], par[p + 4],
            par[p + 5], par[p + 6], pi, limited, aw,
        )  # fmt: skip


def spring_rows(phi, dphi, ib, par, curved, out):  # noqa: ANN001, ANN201
    """:func:`joint_spring` on n rows of joint values (row i: arm ``ib[i]``, joint i % 2) [N m].

    Parameters
    ----------
    phi, dphi : sequence of float, shape (n,)
        Torsion [rad] and its rate [rad/s] (joints interleaved).
    ib : sequence of int, shape (n,)
        The arm of each row.
    par : sequence of float, shape (B * 2 * NP,)
        The joints' constants.
    curved : bool
        Catalogue curves.
    out : sequence of float, shape (n,)
        The torques, written in place.
    """
    for i in range(len(out)):
        p = (ib[i] * 2 + i % 2) * NP
        out[i] = joint_spring(
            phi[i], dphi[i], par[p + 7], par[p + 8], curved, par[p + 11], par[p + 12], par[p + 13], par[p + 14],
            par[p + 15], par[p + 16], par[p + 17],
        )  # fmt: skip


def motor_rows(u, f, tq, ib, par, cl, ddth, dtq):  # noqa: ANN001, ANN201
    """:func:`motor_rates` on n rows of joint values (row i: arm ``ib[i]``, joint i % 2).

    Parameters
    ----------
    u, f, tq : sequence of float, shape (n,)
        Torque command, spring torque, current-loop torque [N m] (joints interleaved).
    ib : sequence of int, shape (n,)
        The arm of each row.
    par : sequence of float, shape (B * 2 * NP,)
        The joints' constants.
    cl : bool
        Current-loop states.
    ddth, dtq : sequence of float, shape (n,)
        Outputs: θm'' [rad/s^2] and τ' [N m/s].
    """
    for i in range(len(ddth)):
        p = (ib[i] * 2 + i % 2) * NP
        ddth[i], dtq[i], _ = motor_rates(u[i], f[i], tq[i], par[p + 9], par[p + 10], cl)
