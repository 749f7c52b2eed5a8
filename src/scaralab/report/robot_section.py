"""Report section: the robot's parameters (Table 1 of the paper for the default)."""

from __future__ import annotations

import math

from scaralab.outputs.serialize import strict_dumps
from scaralab.robot import Scara, describe_defaults, robot_to_dict
from scaralab.report import ReportOptions, Section, escape, table_html

__all__ = ["robot_section"]


def robot_section(robot: Scara, options: ReportOptions) -> Section:
    """Table of every robot parameter in SI units, with Table 1 of [1] for comparison.

    Parameters
    ----------
    robot : Scara
        The robot the report is about.
    options : ReportOptions
        Not used (the common section signature).

    Returns
    -------
    Section
        No figures; data file ``robot.json`` (the robot file's mapping, SI units
        and limits in degrees).
    """
    rows = []
    for nm in ("link1", "link2"):
        lk = getattr(robot, nm)
        rows.append([nm.replace("link", "link "), lk.mass, lk.length, lk.com, str([list(r) for r in lk.inertia])])
    links = table_html(["link", "mass [kg]", "length [m]", "centre of mass from joint [m]", "inertia about CoM [kg m²]"],
                       rows, "Links (Table 1 of [1] for the default robot)")
    other = table_html(
        ["quantity", "value"],
        [
            ["quill stroke [m]", robot.quill.stroke], ["quill moving mass [kg]", robot.quill.mass],
            ["tool mass [kg]", robot.tool.mass], ["tool inertia about z [kg m²]", robot.tool.inertia_zz],
            ["payload mass [kg]", robot.payload.mass], ["payload inertia [kg m²]", robot.payload.inertia_zz],
            ["payload radial offset [m]", robot.payload.offset],
            ["q1 limits [deg]", str([round(math.degrees(x), 3) for x in robot.limits.q1])],
            ["q2 limits [deg]", str([round(math.degrees(x), 3) for x in robot.limits.q2])],
            ["joint stiffness k1, k2 [N m/rad]", str(list(robot.joints.stiffness))],
            ["joint damping c1, c2 [N m s/rad]", str(list(robot.joints.damping))],
            ["rotor inertia [kg m²]", str(list(robot.drives.rotor_inertia))],
            ["gear ratio", str(list(robot.drives.gear_ratio))],
            ["servo kp, kd (link side)", f"{list(robot.drives.kp)}, {list(robot.drives.kd)}"],
            ["gravity [m/s²]", robot.gravity],
        ],
        "Quill, tool, payload, joints and drives",
    )

    note = describe_defaults(robot)
    given = (f"<p class='erratum'><strong>Defaults used:</strong> {escape(note)}.</p>" if note else
             "<p>Defaults used: none (every parameter is given by the robot file or the preset).</p>")
    return Section(
        title="Robot parameters",
        html=given + links + other,
        data={"robot.json": strict_dumps(robot_to_dict(robot))},
        summary={"reach_m": robot.link1.length + robot.link2.length, "payload_mass_kg": robot.payload.mass,
                 "defaults_used": list(robot.defaults_used)},
    )
