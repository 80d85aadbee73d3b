"""Every reader and writer of files: TOML tables, CSV columns, robot files, URDF, study files, fixed
errors and measurements. The only layer that applies units on the way in: what leaves it is in SI
units and radians. See docs/study-format.md.
"""

from robacc.io.csv import read_csv_columns, read_measurements, read_numbers, read_waypoints
from robacc.io.fixed_errors import load_fixed_errors
from robacc.io.robot_file import builtin_names, builtin_robot, load_robot, robot_from_table, robot_to_toml
from robacc.io.study_file import load_study, study_from_dict

__all__ = [
    "builtin_names",
    "builtin_robot",
    "load_fixed_errors",
    "load_robot",
    "load_study",
    "read_csv_columns",
    "read_measurements",
    "read_numbers",
    "read_waypoints",
    "robot_from_table",
    "robot_to_toml",
    "study_from_dict",
]
