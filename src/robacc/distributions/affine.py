"""A distribution moved and scaled, X -> shift + scale X, and its mirror image about zero (a joint
whose gravity load pulls the other way): one wrapper for both."""

from __future__ import annotations

from dataclasses import field
from typing import Any

import numpy as np

from robacc.distributions.base import ComplexArray, Distribution, FloatArray, _check
from robacc.distributions.declaration import DISTRIBUTION, NONZERO, SHAPE, parameter

__all__ = ["Affine", "Mirrored"]


class Affine(Distribution, family="affine", wrapper=True):
    """Y = shift + scale X for X ~ ``base``: f_Y(y) = f_X((y - shift) / scale) / |scale|,
    cf_Y(w) = exp(i w shift) cf_X(scale w), kappa_n(Y) = scale^n kappa_n(X) (plus shift in the mean).

    A zero ``shift`` is never added, so that the mirror image (scale -1) negates every number exactly,
    signed zeros included.

    >>> from robacc.distributions import Uniform
    >>> Affine(Uniform(0.0, 1.0), scale=2.0, shift=-1.0).support()
    (-1.0, 1.0)
    """

    base: Distribution = parameter(kind=DISTRIBUTION, positional=True)
    scale: float = parameter(NONZERO, kind=SHAPE, default=1.0)
    shift: float = parameter(default=0.0)

    def __post_init__(self) -> None:
        _check(
            isinstance(self.base, Distribution), "base", type(self.base).__name__, "must be a distribution"
        )
        super().__post_init__()
        self._keep(discrete=self.base.discrete)

    def _forward(self, v: Any) -> Any:
        """shift + scale v (a number or an array)."""
        out = v * self.scale
        return out + self.shift if self.shift else out

    def _backward(self, y: FloatArray) -> FloatArray:
        return (y - self.shift if self.shift else y) / self.scale

    def mean(self) -> float:
        return float(self._forward(self.base.mean()))

    def var(self) -> float:
        return self.scale**2 * self.base.var()

    def support(self) -> tuple[float, float]:
        a, b = (float(self._forward(v)) for v in self.base.support())
        return (a, b) if self.scale > 0 else (b, a)

    def _pdf(self, x: FloatArray) -> FloatArray:
        return self.base.pdf(self._backward(x)) / abs(self.scale)

    def _cdf(self, x: FloatArray) -> FloatArray:
        c = self.base.cdf(self._backward(x))
        return c if self.scale > 0 else 1.0 - c

    def _ppf(self, p: FloatArray) -> FloatArray:
        return self._forward(self.base.ppf(p if self.scale > 0 else 1.0 - p))

    def _cf(self, w: FloatArray) -> ComplexArray:
        c = self.base.cf(self.scale * w)
        return c * np.exp(1j * w * self.shift) if self.shift else c

    def cf_cutoff(self) -> float:
        return self.base.cf_cutoff() / abs(self.scale)

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        return self._forward(self.base.sample(rng, size))

    def sample_into(self, rng: np.random.Generator, out: FloatArray) -> None:
        self.base.sample_into(rng, out)
        np.multiply(out, self.scale, out=out)
        if self.shift:
            out += self.shift

    def _cumulants(self) -> tuple[float, float, float, float]:
        k1, k2, k3, k4 = self.base.cumulants()
        a = self.scale
        return (float(self._forward(k1)), a**2 * k2, a**3 * k3, a**4 * k4)


class Mirrored(Affine, family="mirrored", wrapper=True):
    """The mirror image x -> -x of a distribution (gravity pulling the other way, thesis 3.2): the
    affine map with scale -1.

    >>> from robacc.distributions import Beta
    >>> b = Beta(2, 10, -0.5, 0.5)
    >>> Mirrored(b).mean() == -b.mean()
    True
    >>> Mirrored(b)
    Mirrored(Beta(r=2.0, s=10.0, lo=-0.5, hi=0.5))
    """

    base: Distribution = parameter(kind=DISTRIBUTION, positional=True)
    scale: float = field(default=-1.0, init=False)
    shift: float = field(default=0.0, init=False)
