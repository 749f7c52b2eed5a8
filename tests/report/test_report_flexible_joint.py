"""The report section "A horizontal SCARA on compliant joints"."""

import json

import numpy as np

from scaralab.report import SECTIONS, ReportOptions
from scaralab.report.flexible_joint import flexible_section
from scaralab.robot import Scara
from scaralab.vibration.pose_maps import pose_frequencies_hz


def test_section_is_listed_and_complete():
    assert "scaralab.report.flexible_joint:flexible_section" in SECTIONS
    sec = flexible_section(Scara.paper(), ReportOptions(quick=True))
    assert sec.title == "A horizontal SCARA on compliant joints"
    for name in sec.figures:
        assert "{{figure:" + name + "}}" in sec.html
    assert {"flexible_frequency_vs_q2", "flexible_modal_map", "flexible_payload", "flexible_tip_frf"} <= set(sec.figures)
    assert "1000 N m/rad" in sec.html and "docs/models.md" in sec.html
    rows = np.loadtxt(sec.data["flexible_frequency_vs_q2.csv"].splitlines(), delimiter=",", skiprows=1)
    assert np.allclose(np.sort(rows[:, 1:], axis=1), pose_frequencies_hz(Scara.paper(), np.radians(rows[:, 0])),
                       rtol=1e-7)
    worst = json.loads(sec.data["flexible_worst_pose.json"])
    assert abs(worst["flexible-joint"]["frequency_hz"] - pose_frequencies_hz(Scara.paper(), 0.0)[0]) < 1e-9
