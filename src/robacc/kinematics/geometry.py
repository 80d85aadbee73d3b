"""Rigid-body geometry written once: the five-parameter link transform (thesis eq A.3), roll-pitch-yaw
matrices and their inverse, rotation vectors."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from robacc.kinematics.robot import FloatArray

__all__ = ["link_transforms", "rotation_vectors", "rpy_from_matrix", "transform_from_xyz_rpy"]


# --- plain numpy implementations: the reference the kernels are tested against, and the baseline
#     the benchmarks measure them against -----------------------------------------------------------
def link_transforms(params: FloatArray) -> FloatArray:
    """A_n for a stack of parameter rows, shape (..., 5) -> (..., 4, 4) (eq A.3)."""
    theta, d, a, alpha, beta = np.moveaxis(params, -1, 0)
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    cb, sb = np.cos(beta), np.sin(beta)
    out = np.zeros((*params.shape[:-1], 4, 4))
    out[..., 0, 0] = ct * cb - st * sa * sb
    out[..., 0, 1] = -st * ca
    out[..., 0, 2] = ct * sb + st * sa * cb
    out[..., 0, 3] = a * ct
    out[..., 1, 0] = st * cb + ct * sa * sb
    out[..., 1, 1] = ct * ca
    out[..., 1, 2] = st * sb - ct * sa * cb
    out[..., 1, 3] = a * st
    out[..., 2, 0] = -ca * sb
    out[..., 2, 1] = sa
    out[..., 2, 2] = ca * cb
    out[..., 2, 3] = d
    out[..., 3, 3] = 1.0
    return out


# --- helpers ----------------------------------------------------------------------------------
def transform_from_xyz_rpy(xyz: ArrayLike = (0, 0, 0), rpy: ArrayLike = (0, 0, 0)) -> FloatArray:
    """4x4 transform Trans(xyz) Rot(z, yaw) Rot(y, pitch) Rot(x, roll), as in URDF. m, rad.

    Examples
    --------
    >>> transform_from_xyz_rpy([1, 2, 3])[:3, 3]
    array([1., 2., 3.])
    """
    roll, pitch, yaw = (float(v) for v in np.asarray(rpy, dtype=float))
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    out = np.eye(4)
    out[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    out[:3, 3] = np.asarray(xyz, dtype=float)
    return out


def rpy_from_matrix(rot: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll), the inverse of
    :func:`~robacc.kinematics.transform_from_xyz_rpy` (pitch in [-pi/2, pi/2])."""
    r = np.asarray(rot, dtype=float)
    cos_pitch = math.hypot(float(r[0, 0]), float(r[1, 0]))
    pitch = math.atan2(-float(r[2, 0]), cos_pitch) + 0.0  # no -0.0
    if cos_pitch < 1e-12:  # gimbal lock: only roll - yaw (or roll + yaw) is defined; take yaw = 0
        return math.atan2(-float(r[1, 2]), float(r[1, 1])), pitch, 0.0
    return math.atan2(float(r[2, 1]), float(r[2, 2])), pitch, math.atan2(float(r[1, 0]), float(r[0, 0]))


def rotation_vectors(r: FloatArray) -> FloatArray:
    """Rotation vectors (axis times angle) of rotation matrices (..., 3, 3); stable at small angles."""
    vee = 0.5 * np.stack(
        [r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]], -1
    )
    s = np.linalg.norm(vee, axis=-1)
    c = 0.5 * (np.trace(r, axis1=-2, axis2=-1) - 1.0)
    angle = np.arctan2(s, c)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 1e-8, angle / s, 1.0 + s * s / 6.0)
    return vee * scale[..., None]
