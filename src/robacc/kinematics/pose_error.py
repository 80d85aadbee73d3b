"""The pose error of fixed link-parameter errors, first order beside exact (thesis Appendix B.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from robacc.exceptions import InputError
from robacc.kinematics.geometry import rotation_vectors
from robacc.kinematics.robot import FloatArray, SerialArm

__all__ = ["PoseError", "pose_error"]


@dataclass(frozen=True)
class PoseError:
    """First-order and exact pose errors for one set of parameter errors (thesis Appendix B.1).

    Attributes
    ----------
    linear : ndarray, shape (6,)
        J_e(q) e (thesis eqs 2.60-2.61): [dX, dY, dZ] in m, [deltaX, deltaY, deltaZ] in rad, base frame.
    nonlinear : ndarray, shape (6,)
        The same six from the exact kinematics: the tool point's displacement T_actual - T_nominal
        (m), and the rotation vector (axis times angle, rad) of R_actual R_nominal^T
        (:func:`robacc.kinematics.rotation_vectors`, as in Monte Carlo), which agrees with delta to
        first order.

    Examples
    --------
    >>> import numpy as np, robacc
    >>> arm = robacc.Robot.from_links([robacc.Link(a=1.0)])
    >>> e = robacc.pose_error(arm, [0.0], [0.01, 0, 0, 0, 0])  # theta1 off by 10 mrad
    >>> e.linear.round(6).tolist()  # dY = a dtheta, deltaZ = dtheta
    [0.0, 0.01, 0.0, 0.0, 0.0, 0.01]
    >>> e.nonlinear.round(6).tolist()  # the arc: dX = cos(0.01) - 1, dY = sin(0.01)
    [-5e-05, 0.01, 0.0, 0.0, 0.0, 0.01]
    """

    linear: FloatArray
    nonlinear: FloatArray


def pose_error(robot: SerialArm, q: ArrayLike, errors: ArrayLike) -> PoseError:
    """Pose error of ``robot`` at ``q`` for fixed link-parameter errors (thesis Appendix B.1).

    The first-order error J_e(q) e (thesis eqs 2.60-2.61, with dP = delta x P + d, eq 2.58) beside the
    exact one, the difference of the nominal pose and the pose with ``errors`` added to the link table.

    Parameters
    ----------
    robot : Robot or Chain
    q : array_like, shape (n,)
        Joint values, rad (revolute) or m (prismatic).
    errors : array_like, shape (n, 5) or (5n,)
        Parameter errors [dtheta, dd, da, dalpha, dbeta] per link, rad and m (for a
        :class:`robacc.kinematics.Chain`, (n, 6): [dx, dy, dz, droll, dpitch, dyaw] per joint).

    Returns
    -------
    PoseError
        ``linear`` and ``nonlinear``, each shape (6,): [dX, dY, dZ] in m, [deltaX, deltaY, deltaZ] in rad.

    Examples
    --------
    >>> from robacc.kinematics import Link, Robot
    >>> arm = Robot.from_links([Link(a=1.0)])
    >>> e = pose_error(arm, [0.0], [1e-6, 0, 0, 0, 0])
    >>> bool(np.allclose(e.linear, e.nonlinear, atol=1e-12))
    True
    """
    e = np.asarray(errors, dtype=np.float64)
    if e.shape not in (robot.params.shape, (robot.params.size,)):
        n, width = robot.params.shape
        raise InputError(f"needs shape ({n}, {width}) or ({n * width},)", key="errors", value=e.shape)
    if not np.all(np.isfinite(e)):
        raise InputError("must be finite numbers", key="errors", value="nan/inf", has_value=True)
    e = e.reshape(robot.params.shape)
    qa = np.asarray(q, dtype=np.float64)
    linear = robot.error_jacobian(qa) @ e.reshape(-1)
    t0 = robot.fkine(qa)
    t1 = robot.fkine(qa, robot.params + e)
    rotvec = rotation_vectors(t1[:3, :3] @ t0[:3, :3].T)
    nonlinear = np.concatenate([t1[:3, 3] - t0[:3, 3], rotvec])
    return PoseError(linear=linear, nonlinear=nonlinear)
