"""Propagating link-parameter errors to the end effector: ``propagate(study, method)``.

- ``exact`` (default): the first-order model without sampling error (:mod:`.exact`), with its
  Gaussian twin attached (``result.twin``) for comparison.
- ``gaussian``: Wu's model, every error normal with the same mean and variance (:mod:`.gaussian`).
- ``montecarlo``: the full nonlinear kinematics, sampled (:mod:`.montecarlo`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robacc.errors import ErrorModel
from robacc.exceptions import InputError
from robacc.propagation.exact import propagate_exact
from robacc.propagation.gaussian import covariance, ellipsoid
from robacc.propagation.montecarlo import propagate_montecarlo
from robacc.propagation.result import ComponentResult, Envelope, Result
from robacc.quadrature import Boundary, configuration_nodes, default_order
from robacc.study import Study

__all__ = ["METHODS", "ComponentResult", "Envelope", "Result", "propagate"]

METHODS = ("exact", "gaussian", "montecarlo")


def propagate(
    study: Study,
    method: str = "exact",
    *,
    points: int = 401,
    samples: int = 1_000_000,
    seed: int = 0,
    linear: bool = False,
    order: int | None = None,
    qmc_points: int | None = None,
    twin: bool = True,
    components: tuple[str, ...] | None = None,
) -> Result:
    """The distribution of each requested end-effector error component of ``study``.

    Parameters
    ----------
    method : {"exact", "gaussian", "montecarlo"}
    points : int
        Grid points per density (default 401).
    samples, seed, linear
        Monte Carlo only: sample count, seed, and whether to sample the first-order model instead of
        the nonlinear kinematics.
    order, qmc_points
        Configuration quadrature for a random configuration: Gauss-Legendre points per smooth piece
        (up to three free joints), or scrambled Sobol points (more joints).
    twin
        With ``exact``, also compute the Gaussian twin (``result.twin``) for comparison.

    Returns
    -------
    Result
        SI units inside; ``result.summary()`` gives the spec's JSON in the study's units.

    Examples
    --------
    >>> import robacc
    >>> from robacc.distributions import Uniform
    >>> from robacc.errors import ErrorModel
    >>> from robacc.study import Study
    >>> from robacc.workspace import Workspace
    >>> arm = robacc.models.get("thesis1dof")
    >>> s = Study(arm, Workspace.fixed([0.0]), ErrorModel.from_names(1, {"a1": Uniform(-1e-3, 1e-3)}))
    >>> r = propagate(s)
    >>> round(float(r["dX"].std) * 1e3, 6)  # a uniform of half-width 1 mm: 1 / sqrt(3) mm
    0.57735
    """
    if method not in METHODS:
        raise InputError(f"must be one of {', '.join(METHODS)}", key="method", value=method)
    if points < 3:
        raise InputError("needs at least 3 points", key="points", value=points)
    comps = components or study.output.components
    robot, ws = study.robot, study.workspace
    if method == "montecarlo":
        if samples < 2:
            raise InputError("needs at least 2 samples", key="samples", value=samples)
        res, env, info = propagate_montecarlo(
            robot, ws, study.errors, comps, samples=samples, seed=seed, linear=linear,
            points=points, envelope=study.output.envelope,
        )  # fmt: skip
        return Result("montecarlo", res, env, study.units, study.output.quantiles, info)

    boundaries = [Boundary(j, v) for j, v in study.errors.boundaries()]
    nodes = configuration_nodes(ws, boundaries, order=order, points=qmc_points, seed=seed)
    jac = robot.error_jacobian(nodes.q)
    coarse = coarse_jac = None
    if not ws.is_fixed and nodes.size > 1:
        coarse = configuration_nodes(ws, boundaries, order=max(2, (order or _default_order(ws)) // 2),
                                     points=(qmc_points or 2**13) // 4, seed=seed + 1)  # fmt: skip
        coarse_jac = robot.error_jacobian(coarse.q)

    def on_nodes(label: str, model: ErrorModel) -> Result:
        """One first-order answer for ``model`` on the configuration nodes and Jacobians above."""
        res, env, info = propagate_exact(
            jac, model, nodes, comps, points=points, envelope=study.output.envelope,
            coarse_nodes=coarse, coarse_jac=coarse_jac,
        )  # fmt: skip
        if ws.is_fixed:
            mean6, cov6 = covariance(jac[0], model, nodes.q[0])
            info["mean"] = mean6.tolist()
            info["covariance"] = cov6.tolist()
            info["ellipsoid"] = ellipsoid(cov6)
        return Result(label, res, env, study.units, study.output.quantiles, info)

    if method == "gaussian":
        return on_nodes("gaussian", study.errors.gaussian_twin())
    result = on_nodes("exact", study.errors)
    if twin:
        g = on_nodes("gaussian", study.errors.gaussian_twin())
        result = Result(
            "exact",
            result.components,
            result.envelope,
            study.units,
            study.output.quantiles,
            result.info,
            twin=g,
        )
    return result


def _default_order(ws: Any) -> int:
    return default_order(int(np.sum(ws.ranges[:, 1] > ws.ranges[:, 0])))
