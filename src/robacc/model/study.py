"""A study: the question being asked, as data (robot, workspace, error model, output)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robacc.exceptions import InputError
from robacc.kinematics import COMPONENTS, SerialArm
from robacc.model.error_model import ErrorModel
from robacc.model.workspace import Workspace
from robacc.units import Units

__all__ = ["DEFAULT_QUANTILES", "Output", "Study"]

DEFAULT_QUANTILES: tuple[float, ...] = (0.00135, 0.5, 0.99865)


@dataclass(frozen=True)
class Output:
    """What to report: components, quantile levels, and the envelope radius (m) if asked for."""

    components: tuple[str, ...] = COMPONENTS
    quantiles: tuple[float, ...] = DEFAULT_QUANTILES
    envelope: float | None = None

    def __post_init__(self) -> None:
        unknown = [c for c in self.components if c not in COMPONENTS]
        if unknown or not self.components:
            raise InputError(
                f"must be some of {', '.join(COMPONENTS)}", key="components", value=list(self.components)
            )
        bad = [p for p in self.quantiles if not (isinstance(p, int | float) and 0.0 < p < 1.0)]
        if bad or not self.quantiles:
            raise InputError(
                "quantile levels must lie strictly between 0 and 1",
                key="quantiles",
                value=list(self.quantiles),
            )
        if self.envelope is not None and not (
            isinstance(self.envelope, int | float) and math.isfinite(self.envelope) and self.envelope > 0
        ):
            raise InputError(
                "must be a positive radius in m", key="envelope", value=self.envelope, has_value=True
            )


@dataclass(frozen=True)
class Study:
    """One accuracy analysis: robot, workspace, error model and output, SI inside."""

    robot: SerialArm
    workspace: Workspace
    errors: ErrorModel
    output: Output = field(default_factory=Output)
    units: Units = field(default_factory=Units)
    path: Path | None = None

    def describe(self) -> str:
        """A short human-readable account of the study, in its units."""
        u = self.units
        lines = [f"robot: {self.robot.name} ({self.robot.n} joints)"]
        if self.workspace.q is not None:
            lines.append(f"configuration: q = {self._joint_text(self.workspace.q)}")
        else:
            assert self.workspace.ranges is not None
            lines.append(
                "configuration: uniform over "
                + " x ".join(
                    f"[{self._jv(lo, j)}, {self._jv(hi, j)}]"
                    for j, (lo, hi) in enumerate(self.workspace.ranges)
                )
                + f" ({u.angle} / {u.length})"
            )
            for r in self.workspace.restrictions:
                lines.append(
                    f"  restricted to {u.from_si(r.lo, 'angle'):g} <= {r.label()} < "
                    f"{u.from_si(r.hi, 'angle'):g} {u.angle}"
                )
        lines.append(
            f"errors ({len(self.errors.active)} of {self.robot.n_parameters} parameters nonzero, SI units):"
        )
        lines += [f"  {label}: {text}" for label, text in self.errors.describe()]
        return "\n".join(lines)

    def _jv(self, v: float, j: int) -> str:
        kind = "angle" if self.robot.links[j].joint == "revolute" else "length"
        return f"{self.units.from_si(v, kind):g}"

    def _joint_text(self, q: np.ndarray) -> str:
        return "[" + ", ".join(self._jv(v, j) for j, v in enumerate(q)) + "]"
