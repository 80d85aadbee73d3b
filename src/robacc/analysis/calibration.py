"""Calibration: identify the geometric parameter errors from measured tool positions.

Measurements: configurations q_i and measured positions p_i (M of them). The model is
p_i = P(q_i, T0 + E) + noise, T0 the nominal link table and E the (n, 5) errors. The identification is
the Gauss-Newton/Levenberg-Marquardt fit of E through the nonlinear kinematics (scipy's
least_squares), with the error Jacobian linearized about the current estimate at every step and a
robust loss (soft L1) against outliers.

Identifiability: the stacked position rows of the error Jacobian at the nominal table, A (3M x 5n),
with columns scaled to unit norm, has singular values s_1 >= ...; directions with
s_i < ``rcond`` s_1 cannot be seen in position measurements (for instance theta_1 and beta_1 of an
arm whose first joint is vertical act alike). They are named (their largest coefficients) and held at
zero; the fit runs in the identifiable subspace. The covariance of the estimate is
sigma^2 (A_r^T A_r)^-1 mapped back, sigma estimated from the residuals (3M - r degrees of freedom).
What remains after calibration is that covariance, propagated to the tool: J Cov J^T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import optimize

from robacc.exceptions import InputError
from robacc.kinematics import SerialArm
from robacc.model import parameter_label

FloatArray = NDArray[np.float64]

__all__ = ["Calibration", "calibrate"]


@dataclass(frozen=True)
class Calibration:
    """The identified errors ``errors`` (5n,), their covariance (5n, 5n), the identifiable rank, the
    unidentifiable combinations (text), the corrected robot, residual RMS before and after (m), the
    noise estimate sigma (m) and the predicted position-error std left at the measured poses (M,)."""

    errors: FloatArray
    covariance: FloatArray
    rank: int
    unidentifiable: list[str]
    robot: SerialArm
    rms_before: float
    rms_after: float
    sigma: float
    remaining_std: FloatArray
    iterations: int


def _positions(robot: SerialArm, q: FloatArray, errors: FloatArray) -> FloatArray:
    params = robot.params + errors.reshape(robot.params.shape)
    return robot.fkine(q, np.broadcast_to(params, (q.shape[0], *params.shape)))[:, :3, 3]


def calibrate(
    robot: SerialArm, q: FloatArray, measured: FloatArray, *, rcond: float = 1e-6, robust: bool = True
) -> Calibration:
    """Identify the link-parameter errors of ``robot`` from configurations q (M, n) and measured tool
    positions (M, 3), SI units."""
    qa, pm = np.asarray(q, dtype=float), np.asarray(measured, dtype=float)
    if qa.ndim != 2 or qa.shape[1] != robot.n:
        raise InputError(f"needs {robot.n} joint columns", key="q", value=list(qa.shape))
    if pm.shape != (qa.shape[0], 3):
        raise InputError(
            "needs one measured position (x, y, z) per configuration", key="x,y,z", value=list(pm.shape)
        )
    if not (np.all(np.isfinite(qa)) and np.all(np.isfinite(pm))):
        raise InputError("measurements must be finite numbers", key="measurements")
    n5 = robot.n_parameters
    a = robot.error_jacobian(qa)[:, :3, :].reshape(-1, n5)
    scale = np.linalg.norm(a, axis=0)
    seen = scale > 1e-12 * max(scale.max(), 1e-300)
    scale = np.where(seen, scale, 1.0)
    _, s, vt = np.linalg.svd(a / scale, full_matrices=True)
    rank = int(np.sum(s > rcond * s[0])) if s.size else 0
    basis = vt[:rank].T / scale[:, None]  # e = basis @ z, (5n, r)
    hidden = vt[rank:] / scale[None, :]  # directions no position sees
    names = [_combination(v, robot.parameters) for v in hidden]
    if qa.shape[0] * 3 <= rank:
        raise InputError(
            f"{qa.shape[0]} measured positions cannot identify {rank} parameters; measure more poses",
            key="measurements",
            value=qa.shape[0],
        )

    def residual(z: FloatArray) -> FloatArray:
        return (_positions(robot, qa, basis @ z) - pm).ravel()

    def jacobian(z: FloatArray) -> FloatArray:
        params = robot.params + (basis @ z).reshape(robot.params.shape)
        jz = robot.error_jacobian(qa, np.broadcast_to(params, (qa.shape[0], *params.shape)))[:, :3, :]
        return jz.reshape(-1, n5) @ basis

    r0 = residual(np.zeros(rank))
    f_scale = max(1.4826 * float(np.median(np.abs(r0 - np.median(r0)))), 1e-12)
    first = optimize.least_squares(
        residual, np.zeros(rank), jac=jacobian, method="lm" if not robust else "trf"
    )
    sol = first
    if robust:  # a robust refit around the least-squares answer, scale from its residuals
        res = first.fun
        f_scale = max(1.4826 * float(np.median(np.abs(res))), 1e-15)
        sol = optimize.least_squares(residual, first.x, jac=jacobian, loss="soft_l1", f_scale=f_scale)
    z = sol.x
    res = residual(z)
    dof = max(res.size - rank, 1)
    jr = jacobian(z)
    if robust:
        inlier = np.abs(res) < 3 * f_scale * 1.5
        sigma = math.sqrt(float(np.sum(res[inlier] ** 2)) / max(int(inlier.sum()) - rank, 1))
    else:
        sigma = math.sqrt(float(res @ res) / dof)
    cov_z = sigma**2 * np.linalg.pinv(jr.T @ jr)
    errors = basis @ z
    cov = basis @ cov_z @ basis.T
    corrected = robot.with_params(
        robot.params + errors.reshape(robot.params.shape),
        name=f"{robot.name} (calibrated)",
        source=f"{robot.name} calibrated from {qa.shape[0]} measured positions",
    )
    jn = robot.error_jacobian(qa)[:, :3, :]
    remaining = np.sqrt(np.einsum("mij,jk,mik->mi", jn, cov, jn).sum(axis=1))
    return Calibration(
        errors,
        cov,
        rank,
        names,
        corrected,
        float(np.sqrt(np.mean(r0**2)) * math.sqrt(3)),
        float(np.sqrt(np.mean(res**2)) * math.sqrt(3)),
        sigma,
        remaining,
        int(sol.nfev),
    )


def _combination(v: FloatArray, names: tuple[str, ...]) -> str:
    """An unidentifiable direction as text: its largest coefficients, normalized to the first."""
    order = np.argsort(-np.abs(v))
    top = [i for i in order[:4] if abs(v[i]) > 0.05 * abs(v[order[0]])]
    lead = v[top[0]]
    terms = [
        f"{'+' if v[i] / lead >= 0 else '-'} {abs(v[i] / lead):.3g} {parameter_label(int(i), names)}"
        for i in top
    ]
    return " ".join(terms).removeprefix("+ ")
