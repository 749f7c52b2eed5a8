"""Rigid-arm dynamics: the textbook formula, skew-symmetry, energy balance, inverse = forward^-1."""

import numpy as np
import pytest

from scaralab.models import rigid_arm as dyn
from scaralab.robot import Payload, Quill, Scara, Tool, load_preset

LOADED = (
    Scara(
        quill=Quill(mass=0.4, inertia_zz=1e-4),
        tool=Tool(mass=0.3, inertia_zz=2e-4),
        payload=Payload(mass=0.5, inertia_zz=1e-3, offset=0.05),
    )
    .replace_path("link2.length", 0.7)
    .replace_path("link2.com", 0.3)
)


def test_textbook_two_link_formula():
    # Spong et al. §7.4 with I1 = I2 = 0.083, m = 1, a = 1, lc1 = lc2 = 0.5 (Table 1 of the paper).
    q2 = np.linspace(-np.pi, np.pi, 13)
    m = dyn.mass_matrix(Scara.paper(), q2)
    i, lc, a = 0.083, 0.5, 1.0
    assert np.allclose(m[:, 0, 0], i + i + lc**2 + (a**2 + lc**2 + 2 * a * lc * np.cos(q2)), atol=1e-15)
    assert np.allclose(m[:, 0, 1], i + (lc**2 + a * lc * np.cos(q2)), atol=1e-15)
    assert np.allclose(m[:, 1, 1], i + lc**2, atol=1e-15)


def test_mass_matrix_spd_and_skew_property():
    rng = np.random.default_rng(0)
    q2 = rng.uniform(-np.pi, np.pi, 200)
    dq = rng.normal(size=(200, 2))
    m = dyn.mass_matrix(LOADED, q2)
    assert np.allclose(m, np.swapaxes(m, -1, -2))
    assert (np.linalg.eigvalsh(m) > 0).all()
    h = 1e-6
    mdot = (dyn.mass_matrix(LOADED, q2 + h * dq[:, 1]) - dyn.mass_matrix(LOADED, q2 - h * dq[:, 1])) / (2 * h)
    n = mdot - 2 * dyn.coriolis_matrix(LOADED, q2, dq[:, 0], dq[:, 1])
    assert np.allclose(n, -np.swapaxes(n, -1, -2), atol=1e-8)
    cv = np.einsum("...ij,...j->...i", dyn.coriolis_matrix(LOADED, q2, dq[:, 0], dq[:, 1]), dq)
    assert np.allclose(cv, dyn.coriolis_vector(LOADED, q2, dq[:, 0], dq[:, 1]), atol=1e-14)


def test_forward_inverse_dynamics_consistent():
    rng = np.random.default_rng(1)
    q2 = rng.uniform(-3, 3, (4, 5))
    dq = rng.normal(size=(4, 5, 2))
    ddq = rng.normal(size=(4, 5, 2))
    tau = dyn.inverse_dynamics(LOADED, q2, dq, ddq)
    assert np.allclose(dyn.forward_dynamics(LOADED, q2, dq, tau), ddq, atol=1e-12)


def test_free_motion_conserves_energy():
    from scipy.integrate import solve_ivp

    def rhs(t, x):
        return np.concatenate([x[2:], dyn.forward_dynamics(LOADED, x[1], x[2:], np.zeros(2))])

    x0 = np.array([0.1, 0.7, 2.0, -1.5])
    sol = solve_ivp(rhs, (0, 3), x0, rtol=1e-11, atol=1e-12)
    e = dyn.kinetic_energy(LOADED, sol.y[1], sol.y[2:].T)
    assert np.ptp(e) <= 1e-8 * e[0]


def test_lumped_constants_by_hand():
    arm = dyn.lumped_arm(LOADED)
    b = 0.7
    assert arm.m2 == pytest.approx(1.0 + 0.4 + 0.3 + 0.5)
    assert arm.s2 == pytest.approx(1.0 * 0.3 + 0.7 * b + 0.5 * (b + 0.05))
    assert arm.j2 == pytest.approx(0.083 + 0.09 + 1e-4 + 2e-4 + 1e-3 + 0.7 * b * b + 0.5 * (b + 0.05) ** 2)


@pytest.mark.parametrize("n", [1, 5, 16, 17, 2000])
def test_forward_dynamics_loop_gives_the_bits_of_the_numpy_expressions(n):
    # the loop (interpreted up to 16 poses, compiled by numba above) against M^-1 (tau - C q') written in numpy
    from scaralab.control.plant import ArmPlant
    from scaralab.models.rigid_arm import coriolis_vector, forward_dynamics, mass_matrix

    robot = load_preset("scara-600")
    rng = np.random.default_rng(n)
    q2, dq, tau = rng.uniform(-7.0, 7.0, n), rng.normal(0.0, 5.0, (n, 2)), rng.normal(0.0, 50.0, (n, 2))
    rhs = tau - coriolis_vector(robot, q2, dq[:, 0], dq[:, 1])
    m = mass_matrix(robot, q2)
    det = m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] ** 2
    expected = np.stack(
        [
            (m[..., 1, 1] * rhs[:, 0] - m[..., 0, 1] * rhs[:, 1]) / det,
            (-m[..., 0, 1] * rhs[:, 0] + m[..., 0, 0] * rhs[:, 1]) / det,
        ],
        axis=-1,
    )
    assert forward_dynamics(robot, q2, dq, tau).tobytes() == expected.tobytes()
    # the servo-driven arm's right-hand side calls the loop on its state columns: the same bits
    plant = ArmPlant([robot] * n)
    st = np.hstack([rng.normal(size=(n, 1)), q2[:, None], rng.normal(size=(n, 2)), dq, rng.normal(size=(n, 2))])
    f = plant.spring(st)
    assert plant.link_dynamics(st, f).tobytes() == forward_dynamics(plant.arm, st[:, 1], st[:, 4:6], f).tobytes()
