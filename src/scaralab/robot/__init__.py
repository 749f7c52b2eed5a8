"""The SCARA robot model: parameters only, in SI units, validated on construction.

The public names are importable from the package itself (``from scaralab.robot import Scara``).
"""

from __future__ import annotations

from scaralab.robot.scara import (DEFAULTED_FIELDS, DEFAULTED_UNITS, DRIVE_PIECES, FIELD_UNITS, LIMIT_MAX_DEG,
                                  MAX_FILE_BYTES, RANGES, SERVO_KINDS, TABLE1_INERTIA, Drives, Inertia, JointLimits,
                                  Joints, Link, Motor, Payload, PresetInfo, Quill, Reducer, Scara, Tool,
                                  check_numeric_path, curve_torque, default_values, describe_defaults, load_preset,
                                  load_robot, preset_info, preset_names, read_text_file, robot_from_dict,
                                  robot_to_dict, save_robot)
from scaralab.robot.scara import __all__ as __all__
