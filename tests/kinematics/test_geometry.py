"""robacc.kinematics.geometry against independent references: the link transform (eq A.3) against
the product of its elementary transforms, URDF's roll-pitch-yaw against scipy's Euler angles and
elementary rotations, the rotation vector against scipy's and against closed forms, over random
inputs with small angles, angles near pi and pi itself."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from robacc import models
from robacc.exceptions import InputError
from robacc.kinematics import (
    link_transforms,
    pose_error,
    rotation_vectors,
    rpy_from_matrix,
    transform_from_xyz_rpy,
)


def rot(axis: int, t: float) -> np.ndarray:
    """Elementary rotation about x (0), y (1) or z (2), 4x4."""
    c, s = np.cos(t), np.sin(t)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = x, y, z
    return m


def unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    u = rng.normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def test_link_transform_is_the_product_of_its_elementary_transforms(rng: np.random.Generator) -> None:
    params = rng.uniform(-np.pi, np.pi, size=(4, 3, 5))
    params[..., 1:3] = rng.normal(size=(4, 3, 2))  # d, a in m
    out = link_transforms(params)
    assert out.shape == (4, 3, 4, 4)
    for idx in np.ndindex(4, 3):
        theta, d, a, alpha, beta = params[idx]
        expect = rot(2, theta) @ trans(z=d) @ trans(x=a) @ rot(0, alpha) @ rot(1, beta)
        np.testing.assert_allclose(out[idx], expect, atol=1e-15)
    np.testing.assert_array_equal(link_transforms(params[1, 2]), out[1, 2])
    assert link_transforms(np.zeros((0, 5))).shape == (0, 4, 4)


def test_rpy_is_urdfs_convention(rng: np.random.Generator) -> None:
    rpy = rng.uniform(-np.pi, np.pi, size=(50, 3))
    xyz = rng.normal(size=(50, 3))
    out = transform_from_xyz_rpy(xyz, rpy)
    # scipy's lowercase "xyz": rotations about the fixed axes x, then y, then z, R = Rz Ry Rx
    np.testing.assert_allclose(out[:, :3, :3], Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-15)
    for i in range(50):
        roll, pitch, yaw = rpy[i]
        expect = trans(*xyz[i]) @ rot(2, yaw) @ rot(1, pitch) @ rot(0, roll)
        np.testing.assert_allclose(out[i], expect, atol=1e-15)
        np.testing.assert_array_equal(transform_from_xyz_rpy(xyz[i], rpy[i]), out[i])
    # broadcasting: (2, 1, 3) translations against (5, 3) angles
    both = transform_from_xyz_rpy(xyz[:2, None], rpy[:5])
    assert both.shape == (2, 5, 4, 4)
    np.testing.assert_array_equal(both[1, 3], transform_from_xyz_rpy(xyz[1], rpy[3]))
    np.testing.assert_array_equal(transform_from_xyz_rpy(), np.eye(4))


def test_rpy_from_matrix_inverts_the_placement(rng: np.random.Generator) -> None:
    rpy = np.column_stack(
        [
            rng.uniform(-np.pi, np.pi, 500),
            rng.uniform(-np.pi / 2 + 1e-6, np.pi / 2 - 1e-6, 500),
            rng.uniform(-np.pi, np.pi, 500),
        ]
    )
    mats = transform_from_xyz_rpy(np.zeros(3), rpy)[:, :3, :3]
    back = rpy_from_matrix(mats.reshape(5, 100, 3, 3))
    assert back.shape == (5, 100, 3)
    # the angles' own conditioning near gimbal lock is 1 / cos(pitch)
    tol = 4e-16 / np.cos(rpy[:, 1])[:, None]
    assert np.all(np.abs(back.reshape(500, 3) - rpy) <= tol + 1e-15)
    np.testing.assert_allclose(back.reshape(500, 3), Rotation.from_matrix(mats).as_euler("xyz"), atol=1e-9)
    assert rpy_from_matrix(mats[0]).shape == (3,)


@pytest.mark.parametrize("pitch", [np.pi / 2, -np.pi / 2])
def test_rpy_from_matrix_at_gimbal_lock(pitch: float) -> None:
    mat = transform_from_xyz_rpy(rpy=[0.4, pitch, -0.3])[:3, :3]
    roll, p, yaw = rpy_from_matrix(mat)
    assert yaw == 0.0 and p == pytest.approx(pitch, abs=1e-15)
    np.testing.assert_allclose(transform_from_xyz_rpy(rpy=[roll, p, yaw])[:3, :3], mat, atol=1e-15)


def test_rotation_vectors_against_scipy_and_closed_forms(rng: np.random.Generator) -> None:
    """Random axes; angles log-uniform from 1e-12 to 1e-2 (pose errors), uniform on [0, pi), and at
    pi - 10^-k; each vector against scipy's for the same matrix and against the vector the matrix was
    made from."""
    n = 4000
    angles = np.concatenate(
        [
            10.0 ** rng.uniform(-12, -2, n),
            rng.uniform(0, np.pi, n),
            np.pi - 10.0 ** rng.uniform(-9, -1, n),
            [0.0, 2 * np.pi / 3, np.nextafter(2 * np.pi / 3, 0), np.nextafter(2 * np.pi / 3, 4)],
        ]
    )
    v = unit_vectors(rng, angles.size) * angles[:, None]
    mats = Rotation.from_rotvec(v).as_matrix()
    ours = rotation_vectors(mats.reshape(-1, 4, 3, 3))
    assert ours.shape == (angles.size // 4, 4, 3)
    ours = ours.reshape(-1, 3)
    # a matrix's entries carry ~1e-16 of rounding, which moves its rotation vector by as much
    np.testing.assert_allclose(ours, Rotation.from_matrix(mats).as_rotvec(), rtol=1e-14, atol=2e-15)
    np.testing.assert_allclose(ours, v, rtol=1e-14, atol=2e-15)
    small = angles < 1e-2
    np.testing.assert_allclose(ours[small], v[small], rtol=5e-16 * 4, atol=0)
    # closed forms: a turn about a coordinate axis, up to and including pi
    for axis in range(3):
        for t in [1e-9, 0.3, 2.0, 2.1, 3.0, np.pi - 1e-12, np.pi]:
            expect = np.zeros(3)
            expect[axis] = t
            np.testing.assert_allclose(rotation_vectors(rot(axis, t)[:3, :3]), expect, atol=1e-15)


def test_rotation_vectors_at_pi_give_the_rotation(rng: np.random.Generator) -> None:
    """At pi the axis' sign is free; the vector must still be a rotation by pi about +-u."""
    u = unit_vectors(rng, 1000)
    mats = 2 * u[:, :, None] * u[:, None, :] - np.eye(3)  # Rodrigues at pi: 2 u u^T - I
    out = rotation_vectors(mats)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), np.pi, rtol=1e-15)
    np.testing.assert_allclose(np.abs(out / np.pi), np.abs(u), atol=1e-15)
    np.testing.assert_allclose(Rotation.from_rotvec(out).as_matrix(), mats, atol=2e-15)


def test_pose_error_rotation_is_scipys_rotation_vector(rng: np.random.Generator) -> None:
    robot = models.get("puma560")
    q = robot.configurations["ready"]
    for scale in (1e-9, 1e-4, 0.05, 1.0):
        e = rng.normal(size=(robot.n, 5)) * scale
        t0, t1 = robot.fkine(q), robot.fkine(q, robot.params + e)
        expect = Rotation.from_matrix(t1[:3, :3] @ t0[:3, :3].T).as_rotvec()
        np.testing.assert_allclose(pose_error(robot, q, e).nonlinear[3:], expect, rtol=1e-13, atol=1e-16)


def test_shapes_are_checked() -> None:
    with pytest.raises(InputError, match=r"params.*\(\.\.\., 5\)"):
        link_transforms(np.zeros(4))
    with pytest.raises(InputError, match=r"rpy"):
        transform_from_xyz_rpy([0, 0, 0], [0, 0])
    with pytest.raises(InputError, match=r"rot.*\(\.\.\., 3, 3\)"):
        rotation_vectors(np.eye(4))
    with pytest.raises(InputError, match=r"rot"):
        rpy_from_matrix(np.zeros(3))
