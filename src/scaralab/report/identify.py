"""Report section: "From measurement to model", present when the report is given measurements.

``scaralab report --measurements MANIFEST`` adds it: the report's robot gives
the start values, the manifest's FRFs the data (``docs/identification.md``).
"""

from __future__ import annotations

import json
import math
from typing import Any

from scaralab.report import ReportOptions, Section, escape, table_html
import numpy as np
from scaralab.vibration.identify import identify, load_manifest

__all__ = ["IDENTIFY_SECTION", "identify_section"]

#: the section's "module:function", appended to the report's sections when it is given measurements
IDENTIFY_SECTION = "scaralab.report.identify:identify_section"


def _plain(obj: Any) -> Any:
    """JSON-ready values: arrays as lists, non-finite numbers as null."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_plain(v) for v in (obj.tolist() if isinstance(obj, np.ndarray) else obj)]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def identify_section(robot: Any, options: ReportOptions) -> Section:
    """Identified joint stiffness and damping with their uncertainty, and the fit at every measured pose.

    Parameters
    ----------
    robot : Scara
        Start values (the report's robot).
    options : ReportOptions
        ``measurements``: the manifest.

    Returns
    -------
    Section
    """
    if options.measurements is None:
        return Section(title="From measurement to model", html="<p>No measurements given (use "
                       "<code>scaralab report --measurements MANIFEST</code>).</p>")
    data = load_manifest(options.measurements)
    result = identify(robot, data.poses)
    d = result.to_dict()
    params = table_html(
        ["parameter", "start", "estimate", "standard deviation", "relative"],
        [[f"{n} [{u}]", float(s), float(e), float(sd), f"{sd / abs(e):.2%}" if e else "-"]
         for n, u, s, e, sd in zip(result.names, result.units, result.start, result.estimate, result.std)],
        "Updated parameters (standard deviations from the Jacobian at the optimum, scaled by the residual variance)")
    rows = []
    for i, c in enumerate(result.poses):
        for r in range(c.measured_freq_hz.size):
            rows.append([i + 1, f"{math.degrees(c.q2):.4g}", r + 1, float(c.measured_freq_hz[r]),
                         float(c.before_freq_hz[r]), float(c.after_freq_hz[r]), float(c.measured_damping_ratio[r]),
                         float(c.before_damping_ratio[r]), float(c.after_damping_ratio[r]),
                         "n/a" if not math.isfinite(c.mac_after[r]) else float(c.mac_after[r])])
    poses = table_html(["pose", "q2 [deg]", "mode", "measured f [Hz]", "model f before [Hz]", "model f after [Hz]",
                        "measured ζ", "model ζ before", "model ζ after", "MAC"], rows,
                       "Measured and model modes at every pose, before and after updating")
    notes = "".join(f"<li>{escape(n)}</li>" for n in result.notes) or "<li>none</li>"
    figures = {"identify_frequency_vs_q2": result.plot(kind="frequency_vs_q2")}
    for i in range(len(result.stage1)):
        figures[f"identify_stability_pose_{i + 1:02d}"] = result.plot(kind="stability", pose=i)
        figures[f"identify_frf_pose_{i + 1:02d}"] = result.plot(kind="frf", pose=i)
    captions = {"identify_frequency_vs_q2": "Identified natural frequencies [Hz] against the elbow angle q2 [deg], "
                                            "with the updated model's curves."}
    for i in range(len(figures) // 2):
        captions[f"identify_stability_pose_{i + 1:02d}"] = f"Stabilisation diagram of pose {i + 1}: poles [Hz] against "\
            "the model order; stable poles marked."
        captions[f"identify_frf_pose_{i + 1:02d}"] = f"Measured and fitted tool-point FRF of pose {i + 1} [m/N]."
    per_pose = "".join(f"{{{{figure:identify_stability_pose_{i + 1:02d}}}}}{{{{figure:identify_frf_pose_{i + 1:02d}}}}}"
                       for i in range(len(result.stage1)))
    body = f"""
<p>Measured tool-point FRFs at {len(data.poses)} poses (manifest <code>{escape(data.source)}</code>) turned into
the joint stiffness and damping of the <code>{escape(result.model)}</code> model. Stage 1 finds each pose's poles
with the LSCF estimator and a stability diagram, and their residues with LSFD; Stage 2 fits
{escape(', '.join(result.names))} to the poles and tool-point residues of every pose at once
(scipy.optimize.least_squares, modes paired by MAC). Method, pole-selection rule and uncertainty:
<code>docs/identification.md</code>.</p>
<p>Pole selection: {escape(result.stage1[0].rule)}</p>
{params}
<p>Updated joint stiffness k = [{d['stiffness_n_m_rad'][0]:.6g}, {d['stiffness_n_m_rad'][1]:.6g}] N m/rad,
joint damping c = [{d['damping_n_m_s_rad'][0]:.6g}, {d['damping_n_m_s_rad'][1]:.6g}] N m s/rad; weighted residual
RMS {result.residual_rms:.3g} over {result.n_residuals} residuals; condition number of J<sup>T</sup>J
{result.condition_number:.3g}.</p>
<p>Notes:</p><ul>{notes}</ul>
{poses}
{{{{figure:identify_frequency_vs_q2}}}}
{per_pose}
"""
    out = Section(title="From measurement to model: identified joint stiffness and damping", html=body,
                  figures=figures, captions=captions,
                  data={"identification.json": json.dumps(_plain(d), indent=2),
                        "identification_modes.csv": result.to_csv(),
                        "identification_parameters.csv": result.parameters_csv()},
                  summary={"stiffness_n_m_rad": d["stiffness_n_m_rad"],
                           "stiffness_std_n_m_rad": d["stiffness_std_n_m_rad"],
                           "damping_n_m_s_rad": d["damping_n_m_s_rad"],
                           "damping_std_n_m_s_rad": d["damping_std_n_m_s_rad"], "poses": len(result.poses),
                           "residual_rms": result.residual_rms})
    return out
