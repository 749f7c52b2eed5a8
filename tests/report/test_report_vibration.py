"""The report section "Vibration of the paper's model": every analysis present, quick and fast."""


from scaralab.report import SECTIONS, ReportOptions
from scaralab.report.vibration import vibration_section
from scaralab.robot import Scara


def test_section_contents():
    s = vibration_section(Scara.paper(), ReportOptions(quick=True))
    assert s.title == "Vibration of the paper's model"
    for fragment in ("<math display='block'>", "<mtable>", "Errata", "Eigen table", "eqs. (31)-(36)", "Frequency response",
                     "Parameter study", "Resonance check", "Random vibration", "NO (erratum)", "Lyapunov"):
        assert fragment in s.html, fragment
    assert "\\begin" not in s.html and "\\frac" not in s.html  # the derivation is MathML, not raw LaTeX
    assert set(s.figures) == {"vibration_fig12_modes", "vibration_time_response", "vibration_frf",
                              "vibration_sweep_m2", "vibration_interference", "vibration_random"}
    for name in s.figures:
        assert "{{figure:" + name + "}}" in s.html
    assert s.data["vibration_modes.csv"].startswith("model,mode,omega_rad_s,freq_hz")
    assert "scaralab.report.vibration:vibration_section" in SECTIONS


def test_section_for_unequal_links_shows_no_equal_length_note():
    robot = Scara.paper().replace_path("link2.length", 0.6).replace_path("link2.com", 0.3)
    s = vibration_section(robot, ReportOptions(quick=True))
    assert "the M₂₂ erratum is invisible" not in s.html


def test_section_for_a_long_link2_where_the_printed_mass_matrix_is_indefinite():
    # review1: (L2/L1)^2 = 16 > (25 m1 + 20 m2)/(4 m2) = 11.25 makes eq. (27)'s printed M indefinite
    # (docs/errata.md V1); the section used to die with that InvalidSystemError, taking the whole
    # report down for a valid robot. The corrected model is fine and the printed one is explained.
    robot = Scara.paper().replace_path("link2.length", 4.0).replace_path("link2.com", 2.0)
    s = vibration_section(robot, ReportOptions(quick=True))
    assert "not positive definite" in s.html
    assert "paper as printed" not in s.data["vibration_modes.csv"]
    assert "paper (corrected)" in s.data["vibration_modes.csv"]
