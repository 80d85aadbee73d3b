"""The error distribution's figures at many configurations: workspace maps and trajectories.

At each configuration q (a fixed pose) the exact first-order distribution of each component gives
its mean, std and quantile; the envelope probability P(|dP| <= r) is the exact 3D Parseval sum.
Means and stds are the closed forms J mu and sqrt(J^2 var) (cumulants); quantiles need the density.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robacc.exceptions import InputError
from robacc.progress import progress
from robacc.study import Output, Study
from robacc.units import Units
from robacc.workspace import Workspace

FloatArray = NDArray[np.float64]

__all__ = ["PointwiseResult", "grid_configurations", "line_configurations", "pointwise"]


@dataclass(frozen=True)
class PointwiseResult:
    """Figures at configurations ``q`` (M, n), SI units.

    ``mean``, ``std``: dicts component -> (M,); ``quantiles``: level -> component -> (M,), one per
    requested level (``level`` and ``quantile`` are the first's); ``position``: tool positions
    (M, 3); ``envelope``: (M,) P(|dP| <= radius) or None."""

    q: FloatArray
    position: FloatArray
    levels: tuple[float, ...]
    mean: dict[str, FloatArray]
    std: dict[str, FloatArray]
    quantiles: dict[float, dict[str, FloatArray]]
    envelope: FloatArray | None
    radius: float | None

    @property
    def level(self) -> float:
        return self.levels[0]

    @property
    def quantile(self) -> dict[str, FloatArray]:
        return self.quantiles[self.levels[0]]


def pointwise(
    study: Study,
    q: FloatArray,
    *,
    levels: tuple[float, ...] = (0.99865,),
    components: tuple[str, ...] | None = None,
    envelope: float | None = None,
    points: int = 201,
    quiet: bool = True,
    desc: str = "configurations",
    average: tuple[int, ...] = (),
) -> PointwiseResult:
    """Exact first-order figures of ``study``'s error model at each configuration of ``q`` (M, n):
    mean, std and the quantile at each of ``levels``, from one propagation per configuration.

    With ``average`` (0-based joints), those joints are not held at q's values but random over the
    study's ranges (its restrictions kept): each point is then a random-configuration propagation, the
    distribution averaged over them (thesis eq 3.34)."""
    from robacc.propagation import propagate

    qa = np.atleast_2d(np.asarray(q, dtype=float))
    if qa.shape[1] != study.robot.n:
        raise InputError(f"configurations need {study.robot.n} joint values", key="q", value=list(qa.shape))
    for level in levels:
        if not 0 < level < 1:
            raise InputError("must lie strictly between 0 and 1", key="level", value=level)
    comps = components or study.output.components
    m = qa.shape[0]
    mean = {c: np.zeros(m) for c in comps}
    std = {c: np.zeros(m) for c in comps}
    quant = {lvl: {c: np.zeros(m) for c in comps} for lvl in levels}
    env = np.zeros(m) if envelope is not None else None
    out = Output(components=comps, quantiles=tuple(levels), envelope=envelope)
    if average and study.workspace.ranges is None:
        raise InputError("averaging over joints needs a study with configuration ranges", key="--average")
    for i in progress(range(m), total=m, desc=desc, quiet=quiet):
        if average:
            assert study.workspace.ranges is not None
            ranges = np.array(study.workspace.ranges, dtype=float)
            pinned = [j for j in range(qa.shape[1]) if j not in average]
            ranges[pinned] = qa[i, pinned][:, None]
            ws = Workspace.box(ranges, study.workspace.restrictions)
        else:
            ws = Workspace.fixed(qa[i])
        s = replace(study, workspace=ws, output=out)
        r = propagate(s, twin=False, points=points)
        for c in comps:
            mean[c][i] = r[c].mean
            std[c][i] = r[c].std
            for lvl in levels:
                quant[lvl][c][i] = float(r[c].ppf(lvl))
        if env is not None and r.envelope is not None:
            env[i] = r.envelope.probability
    pos = study.robot.fkine(qa)[:, :3, 3]
    return PointwiseResult(qa, pos, tuple(levels), mean, std, quant, env, envelope)


def grid_configurations(study: Study, over: list[int], steps: int) -> tuple[FloatArray, list[FloatArray]]:
    """Configurations on a grid of ``steps`` values of each joint in ``over`` (0-based, one or two),
    spanning the study's ranges (or the joint limits at a fixed configuration); the other joints at
    the study's fixed values or the middle of their ranges. Returns (q (M, n), axes)."""
    robot, ws = study.robot, study.workspace
    if not 1 <= len(over) <= 2 or len(set(over)) != len(over):
        raise InputError("give one or two distinct joints", key="--over", value=[j + 1 for j in over])
    for j in over:
        if not 0 <= j < robot.n:
            raise InputError(f"joints are 1 to {robot.n}", key="--over", value=j + 1)
    if steps < 2:
        raise InputError("needs at least 2 steps", key="--steps", value=steps)
    if ws.q is not None:
        base = np.array(ws.q, dtype=float)
        ranges = robot.limits
    else:
        assert ws.ranges is not None
        ranges = ws.ranges
        base = ranges.mean(axis=1)
    axes = []
    for j in over:
        lo, hi = ranges[j]
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
            lo, hi = -math.pi, math.pi
        axes.append(np.linspace(lo, hi, steps))
    mesh = np.meshgrid(*axes, indexing="ij")
    q = np.tile(base, (mesh[0].size, 1))
    for j, grid in zip(over, mesh, strict=True):
        q[:, j] = grid.ravel()
    return q, axes


def line_configurations(start: Any, stop: Any, steps: int) -> FloatArray:
    """A straight joint-space path from ``start`` to ``stop`` in ``steps`` configurations."""
    a, b = np.asarray(start, dtype=float), np.asarray(stop, dtype=float)
    if a.shape != b.shape:
        raise InputError("start and end need the same number of joints", key="--to", value=b.tolist())
    if steps < 2:
        raise InputError("needs at least 2 steps", key="--steps", value=steps)
    return a + np.linspace(0.0, 1.0, steps)[:, None] * (b - a)


def table_columns(res: PointwiseResult, units: Any, joint_kinds: list[str]) -> tuple[list[str], list[Any]]:
    """CSV header and columns: q1..qn, x, y, z, then per component mean, std and quantile, then the
    envelope probability, in the study's units."""
    header: list[str] = []
    cols: list[Any] = []
    for j, kind in enumerate(joint_kinds):
        header.append(f"q{j + 1}")
        cols.append(units.from_si(res.q[:, j], kind))
    for i, axis in enumerate("xyz"):
        header.append(axis)
        cols.append(units.from_si(res.position[:, i], "length"))
    for c in res.mean:
        kind = Units.kind_of_component(c)
        header += [f"{c}_mean", f"{c}_std", f"{c}_q{res.level:g}"]
        cols += [units.from_si(v, kind) for v in (res.mean[c], res.std[c], res.quantile[c])]
    if res.envelope is not None:
        header.append(f"P(|dP|<={units.from_si(res.radius, 'length'):g})")
        cols.append(res.envelope)
    return header, cols
