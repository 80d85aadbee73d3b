"""robacc: stochastic accuracy analysis of serial robot manipulators.

The public API, SI units and radians throughout:

>>> import numpy as np, robacc
>>> puma = robacc.models.get("puma560")
>>> robacc.Robot.error_jacobian(puma, puma.configurations["nominal"]).shape
(6, 30)
"""

from robacc import models
from robacc.exceptions import InputError
from robacc.kinematics import COMPONENTS, PARAMETERS, Link, PoseError, Robot, pose_error
from robacc.robotfile import load_robot
from robacc.units import Units

__all__ = [
    "COMPONENTS",
    "PARAMETERS",
    "InputError",
    "Link",
    "PoseError",
    "Robot",
    "Units",
    "load_robot",
    "models",
    "pose_error",
]

__version__ = "0.1.0"
