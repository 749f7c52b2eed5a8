"""Numeric paper and pendulum models: the printed eq. (27), the correction, the physical pendulum."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scaralab.errors import InvalidSystemError
from scaralab.models.loads import generalized_force
from scaralab.models.registry import ModelOptions, build_system
from scaralab.models.paper import _paper_matrices, pendulum_system
from scaralab.robot import TABLE1_INERTIA, Link, Payload, Scara, Tool

G = 9.81


def test_eq27_as_printed_with_table1():
    # tier 2, eq (27) of [1] evaluated with Table 1 (m = 1 kg, L = 1 m): exact to 1e-12
    s = build_system(Scara.paper(), "paper", ModelOptions(printed=True))
    np.testing.assert_allclose(s.mass_matrix, [[2.25, 0.5], [0.5, 1.25]], rtol=1e-12)
    np.testing.assert_allclose(s.stiffness_matrix, [[1.5 * G, 0.0], [0.0, 0.5 * G]], rtol=1e-12)
    # the printed right-hand side [0, F0]
    np.testing.assert_allclose(generalized_force(s, 2.0, printed=True), [0.0, 2.0])


def test_corrected_differs_from_printed_only_in_m22_when_l1_ne_l2():
    robot = Scara.paper().replace_path("link2.length", 0.6).replace_path("link2.com", 0.3)
    printed = build_system(robot, "paper", ModelOptions(printed=True))
    corrected = build_system(robot, "paper")
    diff = printed.mass_matrix - corrected.mass_matrix
    # closed form: 5/4 m2 (L1^2 - L2^2) = 1.25 * (1 - 0.36) = 0.8
    np.testing.assert_allclose(diff, [[0.0, 0.0], [0.0, 0.8]], atol=1e-12)
    np.testing.assert_array_equal(printed.stiffness_matrix, corrected.stiffness_matrix)
    assert corrected.mass_matrix[1, 1] == pytest.approx(1.25 * 0.36)


def test_printed_mass_matrix_is_indefinite_for_a_long_link2():
    # Table 1 masses, L2 = 4 L1: det of the printed M = 2.25 * 1.25 L1^4 - 0.25 L1^2 L2^2 < 0
    robot = Scara.paper().replace_path("link1.com", 0.1).replace_path("link1.length", 0.25)
    with pytest.raises(InvalidSystemError, match="positive definite"):
        build_system(robot, "paper", ModelOptions(printed=True))
    s = build_system(robot, "paper")
    assert np.linalg.eigvalsh(s.mass_matrix).min() > 0


def test_tip_matrix_and_corrected_forcing():
    robot = Scara.paper().replace_path("link1.length", 1.2)
    s = build_system(robot, "paper")
    np.testing.assert_allclose(s.tip_matrix, [[1.2, 1.0], [0.0, 0.0]])
    # virtual work of a horizontal tip force F0: Q = [F0 L1, F0 L2] [N m]
    np.testing.assert_allclose(generalized_force(s, 3.0), [3.6, 3.0])
    assert s.dof_names == ("theta1", "theta2") and s.dof_units == ("rad", "rad")


def test_paper_matrices_broadcast():
    m, k = _paper_matrices(np.array([1.0, 2.0]), 1.0, 1.0, np.array([[1.0], [2.0]]), G)
    assert m.shape == (2, 2, 2, 2) and k.shape == (2, 2, 2, 2)
    assert m[1, 0, 1, 1] == pytest.approx(1.25 * 4.0)
    assert m[0, 1, 0, 0] == pytest.approx((1.25 * 2.0 + 1.0) * 1.0)  # m1 = 2, L1 = 1


def test_pendulum_with_table1():
    # closed form: M = [[m1 lc1^2 + I1 + m2 L1^2, m2 L1 lc2], [., m2 lc2^2 + I2]], Table 1: lc = 0.5, I = 0.083
    s = build_system(Scara.paper(), "pendulum")
    np.testing.assert_allclose(s.mass_matrix, [[0.25 + 0.083 + 1.0, 0.5], [0.5, 0.25 + 0.083]], rtol=1e-12)
    np.testing.assert_allclose(s.stiffness_matrix, np.diag([1.5 * G, 0.5 * G]), rtol=1e-12)


def test_pendulum_carries_tool_and_payload():
    base = Scara.paper()
    robot = base.replace_path("tool", Tool(mass=0.4, inertia_zz=0.01)).replace_path(
        "payload", Payload(mass=0.3, inertia_zz=0.002, offset=0.1)
    )
    s = pendulum_system(robot, ModelOptions())
    s0 = pendulum_system(base, ModelOptions())
    # closed form of the additions: tool at L2 = 1, payload at 1.1
    dm11 = (0.4 + 0.3) * 1.0
    dm12 = 1.0 * (0.4 * 1.0 + 0.3 * 1.1)
    dm22 = 0.4 * 1.0 + 0.3 * 1.21 + 0.01 + 0.002
    np.testing.assert_allclose(s.mass_matrix - s0.mass_matrix, [[dm11, dm12], [dm12, dm22]], rtol=1e-12)
    np.testing.assert_allclose(
        np.diag(s.stiffness_matrix - s0.stiffness_matrix), [0.7 * G, (0.4 + 0.33) * G], rtol=1e-12
    )


def test_pendulum_single_link_limit():
    # link 2 nearly massless: the first mode is the compound pendulum sqrt(m g lc / (I + m lc^2))
    robot = Scara.paper().replace_path("link2.mass", 1e-9).replace_path("link2.inertia_zz", 1e-12)
    from scaralab.vibration.modal import modal_analysis

    w = modal_analysis(build_system(robot, "pendulum")).natural_frequencies[0]
    assert w == pytest.approx(np.sqrt(1.0 * G * 0.5 / (0.083 + 0.25)), rel=1e-6)


def test_registry_names():
    from scaralab.models.registry import MODELS

    assert MODELS["paper"] == "scaralab.models.paper:paper_system"
    assert MODELS["pendulum"] == "scaralab.models.paper:pendulum_system"


pos = st.floats(0.05, 5.0)


@settings(max_examples=40, deadline=None)
@given(
    pos,
    pos,
    pos,
    pos,
    st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
    st.floats(0.0, 0.5),
    st.floats(0.0, 2.0),
    st.booleans(),
)
def test_property_mass_matrix_spd_and_stiffness_psd(m1, m2, l1, l2, c1, c2, izz, payload, printed):
    robot = Scara(
        link1=Link(m1, l1, c1 * l1, ((izz, 0, 0), (0, 0, 0), (0, 0, izz)), "link1"),
        link2=Link(m2, l2, c2 * l2, TABLE1_INERTIA, "link2"),
        payload=Payload(mass=payload),
    )
    ratio = (l2 / l1) ** 2 / ((25 * m1 + 20 * m2) / (4 * m2))
    if printed and ratio > 1 + 1e-6:
        # erratum: the printed M of eq (27) is indefinite when L2^2/L1^2 > (25 m1 + 20 m2)/(4 m2)
        with pytest.raises(InvalidSystemError, match="not positive definite"):
            build_system(robot, "paper", ModelOptions(printed=True))
        printed = False
    if printed and ratio > 1 - 1e-6:
        return  # on the boundary: singular to rounding
    for s in (build_system(robot, "paper", ModelOptions(printed=printed)), build_system(robot, "pendulum")):
        assert np.linalg.eigvalsh(s.mass_matrix).min() > 0
        assert np.linalg.eigvalsh(s.stiffness_matrix).min() >= 0
        np.testing.assert_array_equal(s.mass_matrix, s.mass_matrix.T)
