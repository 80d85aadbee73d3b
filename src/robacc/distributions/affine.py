"""A distribution mirrored about zero: a joint whose gravity load pulls the other way."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robacc.distributions.base import ComplexArray, Distribution, FloatArray

__all__ = ["Mirrored"]


@dataclass(frozen=True, repr=False)
class Mirrored(Distribution):
    """The mirror image x -> -x of a distribution (gravity pulling the other way, thesis 3.2)."""

    base: Distribution = field()

    def __post_init__(self) -> None:
        object.__setattr__(self, "discrete", self.base.discrete)

    def __repr__(self) -> str:
        return f"Mirrored({self.base!r})"

    def mean(self) -> float:
        return -self.base.mean()

    def var(self) -> float:
        return self.base.var()

    def support(self) -> tuple[float, float]:
        lo, hi = self.base.support()
        return (-hi, -lo)

    def _pdf(self, x: FloatArray) -> FloatArray:
        return self.base.pdf(-x)

    def _cdf(self, x: FloatArray) -> FloatArray:
        return 1.0 - self.base.cdf(-x)

    def _ppf(self, p: FloatArray) -> FloatArray:
        return -self.base.ppf(1.0 - p)

    def _cf(self, w: FloatArray) -> ComplexArray:
        return self.base.cf(-w)

    def cf_cutoff(self) -> float:
        return self.base.cf_cutoff()

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        return -self.base.sample(rng, size)

    def sample_into(self, rng: np.random.Generator, out: FloatArray) -> None:
        self.base.sample_into(rng, out)
        np.negative(out, out=out)

    def _cumulants(self) -> tuple[float, float, float, float]:
        k1, k2, k3, k4 = self.base.cumulants()
        return (-k1, k2, -k3, k4)
