"""Distribution families for link-parameter errors (thesis 3.2), with characteristic functions.

Every family offers the same vectorized methods: ``pdf``, ``cdf``, ``ppf``, ``sample(rng, size)``,
``mean``, ``var``, ``std``, ``support`` and the characteristic function ``cf(w) = E[exp(i w X)]``,
which is what exact propagation multiplies. The base class :class:`Distribution` owns the public
methods; a family implements a few hooks. Where scipy.stats has the family, its pdf, cdf and ppf are
used; the characteristic functions are closed forms, except the beta's, which is Gauss-Jacobi
quadrature (exact to machine precision while |w| (hi - lo) stays below about 2.5 times the node count,
which :meth:`Beta.cf` ensures).

All values are in the API's units (m or rad); the study file's units are applied by its reader.

Examples
--------
>>> b = Beta(2, 10, -0.5, 0.5)
>>> round(b.mean(), 6)
-0.333333
>>> bool(abs(b.cf(0.0) - 1) < 1e-15)
True
>>> Mirrored(b).mean() == -b.mean()
True
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special, stats

from robacc import _kernels
from robacc.exceptions import InputError

__all__ = [
    "Beta",
    "Distribution",
    "Empirical",
    "Fixed",
    "Mirrored",
    "Mixture",
    "Normal",
    "Tabulated",
    "Triangular",
    "Uniform",
    "fit_beta",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[Any]  # numpy stubs type complex arithmetic loosely


def _check(ok: bool, key: str, value: Any, message: str) -> None:
    if not ok:
        raise InputError(message, key=key, value=value, has_value=True)


def _finite(key: str, value: Any) -> float:
    _check(
        isinstance(value, (int, float, np.floating)) and not isinstance(value, bool),
        key,
        value,
        "must be a number",
    )
    _check(math.isfinite(value), key, value, "must be finite")
    return float(value)


#: exp(-z^2 / 2) < 1e-17 for z beyond this
_GAUSS_CUTOFF = math.sqrt(2 * math.log(1e17))


class Distribution(ABC):
    """A univariate distribution of one parameter error.

    Subclasses implement ``_pdf``, ``_cdf``, ``_cf``, ``_sample``, ``mean``, ``var`` and ``support``;
    ``ppf`` defaults to bisection on the cdf.
    """

    #: True for a distribution with a point mass (no density), e.g. :class:`Fixed`.
    discrete: bool = False

    def pdf(self, x: ArrayLike) -> FloatArray:
        """Probability density at x (1 / unit of x)."""
        return np.asarray(self._pdf(np.asarray(x, dtype=np.float64)), dtype=np.float64)

    def cdf(self, x: ArrayLike) -> FloatArray:
        """P(X <= x)."""
        return np.asarray(self._cdf(np.asarray(x, dtype=np.float64)), dtype=np.float64)

    def ppf(self, p: ArrayLike) -> FloatArray:
        """Quantile: the smallest x with cdf(x) >= p."""
        pa = np.asarray(p, dtype=np.float64)
        if np.any((pa < 0) | (pa > 1)):
            raise InputError("probabilities must lie in [0, 1]", key="p", value=pa.tolist())
        return np.asarray(self._ppf(pa), dtype=np.float64)

    def cf(self, w: ArrayLike) -> ComplexArray:
        """Characteristic function E[exp(i w X)] at angular frequency w (rad / unit of x)."""
        return np.asarray(self._cf(np.asarray(w, dtype=np.float64)), dtype=np.complex128)

    def sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        """Independent draws using the given Generator."""
        if not isinstance(rng, np.random.Generator):
            raise TypeError("rng must be a numpy.random.Generator (np.random.default_rng(seed))")
        return np.asarray(self._sample(rng, size), dtype=np.float64)

    def sample_into(self, rng: np.random.Generator, out: FloatArray) -> None:
        """Fill the C-contiguous float64 array ``out`` with independent draws, in place (what Monte
        Carlo uses: the common families write straight into their row of the error block). The
        same draws as ``sample(rng, out.shape)``."""
        out[...] = self.sample(rng, out.shape)

    def std(self) -> float:
        return math.sqrt(self.var())

    def cf_cutoff(self) -> float:
        """|w| beyond which |cf(w)| < 1e-17 everywhere (inf when the cf decays only algebraically)."""
        return math.inf

    def cumulants(self) -> tuple[float, float, float, float]:
        """(kappa1, kappa2, kappa3, kappa4): mean, variance, and the third and fourth cumulants.

        Cumulants of independent terms add, and kappa_n(a X) = a^n kappa_n(X), which is how propagation
        gets the skewness and kurtosis of a linear combination exactly. Computed once per distribution
        (they are immutable) and kept.
        """
        cached = self.__dict__.get("_cumulants_cache")
        if cached is None:
            cached = tuple(float(v) for v in self._cumulants())
            object.__setattr__(self, "_cumulants_cache", cached)
        return cached

    def _cumulants(self) -> tuple[float, float, float, float]:
        # default: central moments of the density by quadrature (families override with closed forms)
        from scipy import integrate

        m, v = self.mean(), self.var()
        lo, hi = self.support()
        s = math.sqrt(v)
        a, b = max(lo, m - 40 * s), min(hi, m + 40 * s)
        m3 = integrate.quad(lambda x: (x - m) ** 3 * float(self.pdf(x)), a, b, limit=400)[0]
        m4 = integrate.quad(lambda x: (x - m) ** 4 * float(self.pdf(x)), a, b, limit=400)[0]
        return (m, v, m3, m4 - 3 * v * v)

    @abstractmethod
    def mean(self) -> float: ...

    @abstractmethod
    def var(self) -> float: ...

    @abstractmethod
    def support(self) -> tuple[float, float]:
        """(lo, hi), possibly infinite."""

    @abstractmethod
    def _pdf(self, x: FloatArray) -> FloatArray: ...

    @abstractmethod
    def _cdf(self, x: FloatArray) -> FloatArray: ...

    @abstractmethod
    def _cf(self, w: FloatArray) -> ComplexArray: ...

    @abstractmethod
    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray: ...

    def _ppf(self, p: FloatArray) -> FloatArray:
        lo, hi = self.support()
        m, s = self.mean(), max(self.std(), 1e-300)
        a = np.full(p.shape, lo if math.isfinite(lo) else m - 40 * s)
        b = np.full(p.shape, hi if math.isfinite(hi) else m + 40 * s)
        for _ in range(200):  # bisection to machine precision
            mid = 0.5 * (a + b)
            below = self._cdf(mid) < p
            a = np.where(below, mid, a)
            b = np.where(below, b, mid)
            if np.all(b - a <= 4 * np.finfo(float).eps * np.maximum(1.0, np.abs(b))):
                break
        return b

    def scaled_cf(self, w: ArrayLike, scale: ArrayLike) -> ComplexArray:
        """cf(scale * w): the characteristic function of scale * X (used by propagation)."""
        return self.cf(np.multiply(scale, w))

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={v!r}" for k, v in self._params().items())
        return f"{type(self).__name__}({fields})"

    def _params(self) -> dict[str, Any]:
        return {k: v for k, v in vars(self).items() if not k.startswith("_")}


# --- helper series, stable at small arguments ----------------------------------------------------
def _ramp(z: FloatArray, power: int) -> ComplexArray:
    """int_0^1 u^power exp(i z u) du for power 0 or 1: the series sum (iz)^k / (k! (k + power + 1)) for
    |z| < 1 (stable where the closed forms cancel), the closed forms beyond."""
    z = np.asarray(z, dtype=np.float64)
    out = np.empty(z.shape, dtype=np.complex128)
    small = np.abs(z) < 1.0
    zs = z[small]
    term: ComplexArray = np.ones_like(zs, dtype=np.complex128)
    acc = term / (power + 1)
    for k in range(1, 25):
        term = term * (1j * zs) / k
        acc += term / (k + power + 1)
    out[small] = acc
    zl = z[~small]
    e = np.exp(1j * zl)
    out[~small] = np.expm1(1j * zl) / (1j * zl) if power == 0 else e / (1j * zl) - (e - 1) / (1j * zl) ** 2
    return out


def _g0(z: FloatArray) -> ComplexArray:
    """int_0^1 exp(i z u) du = (exp(iz) - 1) / (iz)."""
    return _ramp(z, 0)


def _g1(z: FloatArray) -> ComplexArray:
    """int_0^1 u exp(i z u) du."""
    return _ramp(z, 1)


# --- the families --------------------------------------------------------------------------------
class _Scipy(Distribution):
    """Families whose pdf, cdf, ppf and sampling come from a frozen scipy.stats distribution."""

    _frozen: Any

    def _pdf(self, x: FloatArray) -> FloatArray:
        return self._frozen.pdf(x)

    def _cdf(self, x: FloatArray) -> FloatArray:
        return self._frozen.cdf(x)

    def _ppf(self, p: FloatArray) -> FloatArray:
        return self._frozen.ppf(p)

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        return self._frozen.rvs(size=size, random_state=rng)

    def _cumulants(self) -> tuple[float, float, float, float]:
        _m, v, skew, exkurt = (float(x) for x in self._frozen.stats(moments="mvsk"))
        return (self.mean(), self.var(), skew * v**1.5, exkurt * v * v)


class Normal(_Scipy):
    """Gaussian N(mean, sigma^2); cf = exp(i mean w - sigma^2 w^2 / 2).

    >>> Normal(sigma=0.1).var()
    0.010000000000000002
    """

    def __init__(self, sigma: float, mean: float = 0.0) -> None:
        self.sigma = _finite("sigma", sigma)
        self.mu = _finite("mean", mean)
        _check(self.sigma > 0, "sigma", sigma, "must be positive (use a fixed value for no spread)")
        self._frozen = stats.norm(self.mu, self.sigma)

    def _params(self) -> dict[str, Any]:
        return {"sigma": self.sigma, "mean": self.mu}

    def mean(self) -> float:
        return self.mu

    def var(self) -> float:
        return self.sigma**2

    def support(self) -> tuple[float, float]:
        return (-math.inf, math.inf)

    def _cf(self, w: FloatArray) -> ComplexArray:
        return np.exp(1j * self.mu * w - 0.5 * (self.sigma * w) ** 2)

    def cf_cutoff(self) -> float:
        return _GAUSS_CUTOFF / self.sigma

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        return rng.normal(self.mu, self.sigma, size)  # numpy's sampler directly: one pass, no scipy overhead

    def sample_into(self, rng: np.random.Generator, out: FloatArray) -> None:
        # numpy's normal(mu, sigma) is mu + sigma z of this same stream, drawn by numba's port of
        # numpy's ziggurat: the same numbers, 2.5x faster (the Monte Carlo's largest cost)
        if not out.flags.c_contiguous:  # a reshaped copy would take the draws; numpy's fill refuses too
            raise ValueError("sample_into needs a C-contiguous output array")
        _kernels.normal_fill_kernel(rng, out.reshape(-1), self.mu, self.sigma)


class Uniform(_Scipy):
    """Flat on [lo, hi]; cf = exp(i w (lo + hi) / 2) sin(w h) / (w h), h = (hi - lo) / 2."""

    def __init__(self, lo: float, hi: float) -> None:
        self.lo, self.hi = _finite("lo", lo), _finite("hi", hi)
        _check(self.lo < self.hi, "hi", hi, f"must be greater than lo = {lo}")
        self._frozen = stats.uniform(self.lo, self.hi - self.lo)

    def mean(self) -> float:
        return 0.5 * (self.lo + self.hi)

    def var(self) -> float:
        return (self.hi - self.lo) ** 2 / 12

    def support(self) -> tuple[float, float]:
        return (self.lo, self.hi)

    def _cf(self, w: FloatArray) -> ComplexArray:
        h = 0.5 * (self.hi - self.lo)
        return np.exp(1j * w * self.mean()) * np.sinc(w * h / np.pi)

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        return rng.uniform(self.lo, self.hi, size)

    def sample_into(self, rng: np.random.Generator, out: FloatArray) -> None:
        rng.random(out=out)  # numpy's uniform(lo, hi) is lo + (hi - lo) u of this same stream
        out *= self.hi - self.lo
        out += self.lo


@lru_cache(maxsize=256)
def _jacobi_rule(n: int, r: float, s: float) -> tuple[FloatArray, FloatArray]:
    """Gauss-Jacobi nodes u in (0, 1) and normalized weights for the beta(r, s) weight."""
    t, wts = special.roots_jacobi(n, s - 1.0, r - 1.0)  # weight (1 - t)^(s-1) (1 + t)^(r-1)
    u = 0.5 * (1.0 + t)
    return u, wts / wts.sum()


class Beta(_Scipy):
    """beta(r, s) scaled onto [lo, hi] (thesis eqs 3.6, 3.16-3.19).

    Y = lo + (hi - lo) X with X ~ beta(r, s): f_Y(y) = f_X((y - lo) / (hi - lo)) / (hi - lo).
    The characteristic function, exp(i w lo) 1F1(r; r + s; i w (hi - lo)), is evaluated by Gauss-Jacobi
    quadrature of the beta density with enough nodes for the largest |w| asked for.

    >>> round(Beta.from_moments(mean=0.0, sigma=0.1, lo=-0.5, hi=0.5).r, 9)
    12.0
    """

    def __init__(self, r: float, s: float, lo: float = 0.0, hi: float = 1.0) -> None:
        self.r, self.s = _finite("r", r), _finite("s", s)
        self.lo, self.hi = _finite("lo", lo), _finite("hi", hi)
        _check(self.r > 0, "r", r, "must be positive")
        _check(self.s > 0, "s", s, "must be positive")
        _check(self.lo < self.hi, "hi", hi, f"must be greater than lo = {lo}")
        self._frozen = stats.beta(self.r, self.s, loc=self.lo, scale=self.hi - self.lo)

    @classmethod
    def from_moments(cls, mean: float, sigma: float, lo: float, hi: float) -> Beta:
        """The beta on [lo, hi] with this mean and standard deviation (thesis eqs 3.14-3.15).

        With m = (mean - lo) / (hi - lo) and v = (sigma / (hi - lo))^2:
        r = m (m (1 - m) / v - 1), s = (1 - m) (m (1 - m) / v - 1).
        """
        mean, sigma = _finite("mean", mean), _finite("sigma", sigma)
        lo, hi = _finite("lo", lo), _finite("hi", hi)
        _check(lo < hi, "hi", hi, f"must be greater than lo = {lo}")
        _check(lo < mean < hi, "mean", mean, f"must lie strictly inside [lo, hi] = [{lo}, {hi}]")
        m = (mean - lo) / (hi - lo)
        _check(sigma > 0, "sigma", sigma, "must be positive")
        ratio = sigma / (hi - lo)
        _check(math.isfinite(ratio) and ratio < 0.5, "sigma", sigma,
               f"is too large for a beta on [{lo}, {hi}] (at most half its width)")  # fmt: skip
        v = ratio * ratio
        _check(v > 0, "sigma", sigma, f"is too small against the width of [{lo}, {hi}]")
        _check(
            v < m * (1 - m),
            "sigma",
            sigma,
            f"is too large for a beta on [{lo}, {hi}] with mean {mean} "
            f"(at most {math.sqrt(m * (1 - m)) * (hi - lo):.6g})",
        )
        k = m * (1 - m) / v - 1
        return cls(m * k, (1 - m) * k, lo, hi)

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        out = np.empty(size)
        self.sample_into(rng, out)
        return out

    def sample_into(self, rng: np.random.Generator, out: FloatArray) -> None:
        """With an integer shape up to :data:`BETA_PRODUCT_TERMS` (the thesis' beta(2, 10), beta(2, 4)),
        the exact product of powers of uniforms (:func:`_beta_product`), about 4x faster than numpy's
        beta sampler; else numpy's."""
        r, s = self.r, self.s
        if r == int(r) and r <= BETA_PRODUCT_TERMS and (r <= s or s != int(s)):
            _beta_product(rng, s, int(r), out)  # Beta(s, r)
            np.subtract(1.0, out, out=out)  # 1 - Beta(s, r) ~ Beta(r, s)
        elif s == int(s) and s <= BETA_PRODUCT_TERMS:
            _beta_product(rng, r, int(s), out)
        else:
            out[...] = rng.beta(r, s, out.shape)
        out *= self.hi - self.lo
        out += self.lo

    def mean(self) -> float:
        return self.lo + (self.hi - self.lo) * self.r / (self.r + self.s)  # eq 3.12

    def var(self) -> float:
        rs = self.r + self.s
        return (self.hi - self.lo) ** 2 * self.r * self.s / (rs**2 * (rs + 1))  # eq 3.13

    def support(self) -> tuple[float, float]:
        return (self.lo, self.hi)

    def _cf(self, w: FloatArray) -> ComplexArray:
        width = self.hi - self.lo
        flat = w.reshape(-1)
        out = np.empty(flat.shape, dtype=np.complex128)
        z = np.abs(flat) * width
        far = z > _beta_asymptotic_threshold(self.r, self.s)
        if np.any(far):
            out[far] = _beta_cf_asymptotic(flat[far] * width, self.r, self.s, _beta_terms(self.r, self.s)) * np.exp(
                1j * flat[far] * self.lo
            )
        near = np.flatnonzero(~far)
        # Gauss-Jacobi in chunks of increasing |w|, each with the node count its own largest |w| needs.
        order = near[np.argsort(z[near])]
        start = 0
        while start < order.size:
            zmax = float(z[order[min(start + 4095, order.size - 1)]])
            n = int(min(max(24, math.ceil(zmax / 2.0) + 24), 8192))
            stop = min(order.size, start + max(1, min(4096, 4_000_000 // n)))
            idx = order[start:stop]
            u, wts = _jacobi_rule(n, self.r, self.s)
            wi = flat[idx, None]
            out[idx] = np.exp(1j * wi[:, 0] * self.lo) * np.einsum("fp,p->f", np.exp(1j * wi * (width * u)), wts)
            start = stop
        return out.reshape(w.shape)


#: the largest integer beta shape sampled as a product of powers of uniforms (see :func:`_beta_product`)
BETA_PRODUCT_TERMS = 8


def _beta_product(rng: np.random.Generator, a: float, terms: int, out: FloatArray) -> None:
    """out = prod_{j < terms} U_j^(1 / (a + j)) ~ Beta(a, terms), U_j uniform, in place.

    U^(1/c) ~ Beta(c, 1), and a Beta(a, b) times an independent Beta(a + b, 1) is a Beta(a, b + 1)
    (the r-th largest of a + r - 1 uniforms when a is an integer), so the product is exactly
    Beta(a, terms) for any real a > 0. numpy's power is vectorized: a term costs about 5 ns."""
    rng.random(out=out)
    np.power(out, 1.0 / a, out=out)
    if terms > 1:
        tmp = np.empty_like(out)
        for j in range(1, terms):
            rng.random(out=tmp)
            np.power(tmp, 1.0 / (a + j), out=tmp)
            out *= tmp


def _beta_asymptotic_threshold(r: float, s: float) -> float:
    """|t| beyond which the asymptotic series of 1F1(r; r + s; i t) is used (accurate to ~1e-15).

    For integer r and s both sums terminate and the series is the exact closed form; it is then used
    wherever its cancellation is harmless, |t| > 2 (r + s) (checked against Gauss-Jacobi in the tests)."""
    if _integers(r, s):
        return max(8.0, 2.0 * (r + s))
    return max(80.0, 6.0 * (r + s) ** 2)


def _integers(r: float, s: float) -> bool:
    return float(r).is_integer() and float(s).is_integer()


def _beta_terms(r: float, s: float) -> int:
    """Terms of the series of :func:`_beta_cf_asymptotic`: all of them when it terminates."""
    return int(max(r, s)) + 1 if _integers(r, s) else 40


def _beta_cf_asymptotic(t: FloatArray, r: float, s: float, terms: int = 40) -> ComplexArray:
    """1F1(a; b; i t), a = r, b = r + s, for large |t| (DLMF 13.7.2, upper sign for arg(i t) = pi/2):

    Gamma(b) [ e^{it} (it)^{a-b} / Gamma(a) sum_k (1-a)_k (b-a)_k / k! (it)^{-k}
             + e^{i pi a} (it)^{-a} / Gamma(b-a) sum_k (a)_k (a-b+1)_k / k! (-it)^{-k} ].
    The first sum is the upper end point's contribution, the second the lower one's; both terminate
    for integer r or s. Negative t by conjugate symmetry.
    """
    a, b = r, r + s
    ta = np.abs(t)
    z = 1j * ta
    s1 = np.ones_like(z)
    s2 = np.ones_like(z)
    c1 = np.ones_like(z)
    c2 = np.ones_like(z)
    for k in range(terms):
        c1 = c1 * (1 - a + k) * (b - a + k) / ((k + 1) * z)
        c2 = c2 * (a + k) * (a - b + 1 + k) / ((k + 1) * (-z))
        s1 = s1 + c1
        s2 = s2 + c2
    log_g = special.gammaln(b)
    term1 = np.exp(log_g - special.gammaln(a)) * np.exp(1j * ta) * np.exp((a - b) * np.log(z)) * s1
    term2 = np.exp(log_g - special.gammaln(b - a)) * np.exp(1j * math.pi * a) * np.exp(-a * np.log(z)) * s2
    out = term1 + term2
    return np.where(t < 0, np.conj(out), out)


class Triangular(_Scipy):
    """Triangular on [lo, hi] with its peak at mode.

    The cf is the mixture of its two ramps, each with a closed form that is stable at small w.
    """

    def __init__(self, lo: float, mode: float, hi: float) -> None:
        self.lo, self.mode, self.hi = _finite("lo", lo), _finite("mode", mode), _finite("hi", hi)
        _check(self.lo < self.hi, "hi", hi, f"must be greater than lo = {lo}")
        _check(self.lo <= self.mode <= self.hi, "mode", mode, f"must lie in [lo, hi] = [{lo}, {hi}]")
        width = self.hi - self.lo
        self._frozen = stats.triang((self.mode - self.lo) / width, loc=self.lo, scale=width)

    def mean(self) -> float:
        return (self.lo + self.mode + self.hi) / 3

    def var(self) -> float:
        a, c, b = self.lo, self.mode, self.hi
        return (a * a + b * b + c * c - a * b - a * c - b * c) / 18

    def support(self) -> tuple[float, float]:
        return (self.lo, self.hi)

    def _cf(self, w: FloatArray) -> ComplexArray:
        a, c, b = self.lo, self.mode, self.hi
        # up-ramp on [a, c] with weight (c - a) / (b - a), down-ramp on [c, b] with (b - c) / (b - a);
        # a ramp 2u on [0, 1] has cf 2 g1(z).
        up = 2 * np.exp(1j * w * a) * _g1(w * (c - a))
        down = 2 * np.exp(1j * w * b) * _g1(-w * (b - c))
        return ((c - a) * up + (b - c) * down) / (b - a)

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        return rng.triangular(self.lo, self.mode, self.hi, size)


class Fixed(Distribution):
    """A known, deterministic error (a bias): X = value with probability 1."""

    discrete = True

    def __init__(self, value: float) -> None:
        self.value = _finite("value", value)

    def mean(self) -> float:
        return self.value

    def var(self) -> float:
        return 0.0

    def support(self) -> tuple[float, float]:
        return (self.value, self.value)

    def _pdf(self, x: FloatArray) -> FloatArray:
        return np.where(x == self.value, np.inf, 0.0)

    def _cdf(self, x: FloatArray) -> FloatArray:
        return (x >= self.value).astype(np.float64)

    def _ppf(self, p: FloatArray) -> FloatArray:
        return np.full(p.shape, self.value)

    def _cf(self, w: FloatArray) -> ComplexArray:
        return np.exp(1j * w * self.value)

    def _cumulants(self) -> tuple[float, float, float, float]:
        return (self.value, 0.0, 0.0, 0.0)

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        return np.full(size, self.value)


class Empirical(Distribution):
    """Measured errors, as they are, smoothed into a density.

    The measurements are smoothed by a variance-preserving Gaussian kernel estimate (Jones, 1991):
    the density of Y = m + (X* - m + h Z) / sqrt(1 + h^2 / s^2), X* a resampled measurement and Z
    standard normal, i.e. kernels of width h / sqrt(1 + h^2 / s^2) on the points shrunk towards the
    mean, with Silverman's bandwidth h = 0.9 min(s, IQR / 1.34) n^(-1/5). So the density has exactly
    the sample mean m and variance s^2 (``mean``, ``var``, population form), as the raw samples and
    the Gaussian comparison do. :meth:`sample` draws Y by that formula (the smoothed bootstrap), so
    Monte Carlo samples the same distribution that pdf, cdf and cf describe and the exact method
    propagates.
    """

    def __init__(self, samples: ArrayLike, bandwidth: float | None = None) -> None:
        x = np.asarray(samples, dtype=np.float64).ravel()
        _check(x.size >= 2, "samples", f"{x.size} values", "needs at least 2 measurements")
        _check(bool(np.all(np.isfinite(x))), "samples", "nan/inf", "must all be finite numbers")
        self.samples = x
        with np.errstate(over="ignore", invalid="ignore"):
            m, s = float(x.mean()), float(x.std())
        _check(math.isfinite(m) and math.isfinite(s * s), "samples", "huge values", "are too large to compute with")
        _check(s > 0, "samples", "all equal", "must not all be equal (use a fixed value instead)")
        if bandwidth is None:
            iqr = float(np.subtract(*np.percentile(x, [75, 25])))
            spread = min(s, iqr / 1.34) if iqr > 0 else s
            bandwidth = 0.9 * spread * x.size ** (-0.2)
        self.bandwidth = _finite("bandwidth", bandwidth)
        _check(self.bandwidth > 0, "bandwidth", bandwidth, "must be positive")
        self._m, self._s2 = m, s * s
        shrink = 1.0 / math.sqrt(1 + self.bandwidth**2 / self._s2)
        self._centres = m + (x - m) * shrink
        self._h = self.bandwidth * shrink  # the kernel width actually used

    def _params(self) -> dict[str, Any]:
        return {"n": self.samples.size, "bandwidth": self.bandwidth}

    def mean(self) -> float:
        return self._m

    def var(self) -> float:
        return self._s2

    def support(self) -> tuple[float, float]:
        return (-math.inf, math.inf)

    def _chunks(self, x: FloatArray, func: Any) -> FloatArray:
        flat = x.reshape(-1)
        out = np.empty(flat.shape, dtype=np.result_type(func(flat[:1]), np.float64))
        step = max(1, 4_000_000 // self._centres.size)
        for i in range(0, flat.size, step):
            out[i : i + step] = func(flat[i : i + step])
        return out.reshape(x.shape)

    def _pdf(self, x: FloatArray) -> FloatArray:
        h, c = self._h, self._centres
        return self._chunks(x, lambda v: stats.norm.pdf((v[:, None] - c) / h).mean(axis=1) / h)

    def _cdf(self, x: FloatArray) -> FloatArray:
        h, c = self._h, self._centres
        return self._chunks(x, lambda v: special.ndtr((v[:, None] - c) / h).mean(axis=1))

    def _cf(self, w: FloatArray) -> ComplexArray:
        c = self._centres
        ecf = self._chunks(w, lambda v: np.exp(1j * v[:, None] * c).mean(axis=1))
        return ecf * np.exp(-0.5 * (self._h * w) ** 2)

    def cf_cutoff(self) -> float:
        return _GAUSS_CUTOFF / self._h  # |ecf| <= 1 times the kernel's Gaussian factor

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        out = rng.choice(self._centres, size=size, replace=True)  # a shrunk measurement ...
        out += self._h * rng.standard_normal(size)  # ... plus its kernel's spread
        return np.asarray(out, dtype=np.float64)

    def _cumulants(self) -> tuple[float, float, float, float]:
        # the shrunk points carry kappa3 and kappa4; the normal kernel adds only to kappa2
        d = self._centres - self._m
        m2, m3, m4 = (float(np.mean(d**k)) for k in (2, 3, 4))
        return (self._m, self._s2, m3, m4 - 3 * m2 * m2)


class Tabulated(Distribution):
    """A density given on a grid (a measured histogram), linear between the grid points.

    Parameters
    ----------
    x : array_like, shape (m,)
        Increasing grid points; the density is zero outside [x[0], x[-1]].
    density : array_like, shape (m,)
        Non-negative values at the grid points; normalized here to integrate to one.
    """

    def __init__(self, x: ArrayLike, density: ArrayLike) -> None:
        xa = np.asarray(x, dtype=np.float64).ravel()
        fa = np.asarray(density, dtype=np.float64).ravel()
        _check(xa.size >= 2 and xa.size == fa.size, "density", f"{fa.size} values for {xa.size} points",
               "needs one value per grid point, at least 2")  # fmt: skip
        _check(bool(np.all(np.isfinite(xa)) and np.all(np.diff(xa) > 0)), "x", xa.tolist()[:5],
               "must be finite and strictly increasing")  # fmt: skip
        _check(bool(np.all(np.isfinite(fa)) and np.all(fa >= 0)), "density", fa.tolist()[:5],
               "must be finite and non-negative")  # fmt: skip
        dx = np.diff(xa)
        area = float(np.sum(0.5 * (fa[1:] + fa[:-1]) * dx))
        _check(area > 0, "density", "all zero", "must have a positive integral")
        self.x, self.density = xa, fa / area
        f0, f1 = self.density[:-1], self.density[1:]
        self._cum = np.concatenate([[0.0], np.cumsum(0.5 * (f0 + f1) * dx)])
        # moments of each linear piece: int x^k f(x) dx, exactly
        x0 = xa[:-1]
        m1 = dx * (f0 * (x0 + dx / 3) + f1 * (x0 + 2 * dx / 3)) / 2
        m2 = dx * (
            f0 * (x0**2 / 2 + x0 * dx / 3 + dx**2 / 12) + f1 * (x0**2 / 2 + 2 * x0 * dx / 3 + dx**2 / 4)
        )
        self._mean = float(m1.sum())
        self._var = float(m2.sum()) - self._mean**2

    def _params(self) -> dict[str, Any]:
        return {"points": self.x.size, "support": self.support()}

    def mean(self) -> float:
        return self._mean

    def var(self) -> float:
        return self._var

    def support(self) -> tuple[float, float]:
        return (float(self.x[0]), float(self.x[-1]))

    def _pdf(self, x: FloatArray) -> FloatArray:
        return np.interp(x, self.x, self.density, left=0.0, right=0.0)

    def _cdf(self, x: FloatArray) -> FloatArray:
        k = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, self.x.size - 2)
        t = x - self.x[k]
        f0 = self.density[k]
        slope = (self.density[k + 1] - f0) / (self.x[k + 1] - self.x[k])
        inside = self._cum[k] + f0 * t + 0.5 * slope * t * t
        return np.where(x < self.x[0], 0.0, np.where(x >= self.x[-1], 1.0, inside))

    def _cf(self, w: FloatArray) -> ComplexArray:
        # sum over pieces of dx exp(i w x0) [f0 g0(w dx) + (f1 - f0) g1(w dx)]
        x0, dx = self.x[:-1], np.diff(self.x)
        f0, df = self.density[:-1], np.diff(self.density)
        flat = w.reshape(-1)
        out = np.empty(flat.shape, dtype=np.complex128)
        step = max(1, 2_000_000 // x0.size)
        for i in range(0, flat.size, step):
            wi = flat[i : i + step, None]
            z = wi * dx
            out[i : i + step] = np.sum(dx * np.exp(1j * wi * x0) * (f0 * _g0(z) + df * _g1(z)), axis=1)
        return out.reshape(w.shape)

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        return self._ppf(rng.random(size))


class Mixture(Distribution):
    """sum_k weights_k components_k: with probability weights_k the error follows component k."""

    def __init__(self, weights: Sequence[float], components: Sequence[Distribution]) -> None:
        w = np.asarray([_finite(f"weights[{i}]", v) for i, v in enumerate(weights)])
        _check(len(w) == len(components) and len(w) > 0, "weights", list(weights),
               f"needs one weight per component ({len(components)})")  # fmt: skip
        _check(bool(np.all(w >= 0)) and w.sum() > 0, "weights", list(weights),
               "must be non-negative with a positive sum")  # fmt: skip
        self.weights = w / w.sum()
        self.components = tuple(components)
        self.discrete = any(c.discrete for c in components)

    def mean(self) -> float:
        return float(sum(w * c.mean() for w, c in zip(self.weights, self.components, strict=True)))

    def var(self) -> float:
        m = self.mean()
        return float(
            sum(
                w * (c.var() + (c.mean() - m) ** 2)
                for w, c in zip(self.weights, self.components, strict=True)
            )
        )

    def support(self) -> tuple[float, float]:
        sup = [c.support() for c in self.components]
        return (min(s[0] for s in sup), max(s[1] for s in sup))

    def _pdf(self, x: FloatArray) -> FloatArray:
        return sum(w * c.pdf(x) for w, c in zip(self.weights, self.components, strict=True))

    def _cdf(self, x: FloatArray) -> FloatArray:
        return sum(w * c.cdf(x) for w, c in zip(self.weights, self.components, strict=True))

    def _cf(self, w: FloatArray) -> ComplexArray:
        return sum(wk * c.cf(w) for wk, c in zip(self.weights, self.components, strict=True))

    def cf_cutoff(self) -> float:
        return max(c.cf_cutoff() for c in self.components)

    def _cumulants(self) -> tuple[float, float, float, float]:
        raw = np.zeros(5)
        for w, c in zip(self.weights, self.components, strict=True):
            raw += w * raw_moments(c.cumulants())
        return cumulants_from_raw(raw)

    def _sample(self, rng: np.random.Generator, size: int | tuple[int, ...]) -> FloatArray:
        which = rng.choice(len(self.components), size=size, p=self.weights)
        out = np.empty(which.shape)
        for k, comp in enumerate(self.components):
            mask = which == k
            out[mask] = comp.sample(rng, int(mask.sum()))
        return out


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


def raw_moments(kappa: ArrayLike) -> FloatArray:
    """(1, E X, E X^2, E X^3, E X^4) from the first four cumulants: kappa (4,) gives (5,), and
    kappa (4, M), the cumulants of M distributions, gives (5, M)."""
    k1, k2, k3, k4 = np.asarray(kappa, dtype=np.float64)
    return np.stack([
        np.ones_like(k1),
        k1,
        k2 + k1**2,
        k3 + 3 * k2 * k1 + k1**3,
        k4 + 4 * k3 * k1 + 3 * k2**2 + 6 * k2 * k1**2 + k1**4,
    ])  # fmt: skip


def cumulants_from_raw(raw: ArrayLike) -> tuple[float, float, float, float]:
    """The first four cumulants from raw moments (m0 = 1, m1, m2, m3, m4)."""
    m0, m1, m2, m3, m4 = (float(v) for v in np.asarray(raw, dtype=float))
    m1, m2, m3, m4 = m1 / m0, m2 / m0, m3 / m0, m4 / m0
    k2 = m2 - m1**2
    k3 = m3 - 3 * m2 * m1 + 2 * m1**3
    k4 = m4 - 4 * m3 * m1 - 3 * m2**2 + 12 * m2 * m1**2 - 6 * m1**4
    return (m1, k2, k3, k4)


# --- fitting -------------------------------------------------------------------------------------
def fit_beta(
    samples: ArrayLike,
    lo: float | None = None,
    hi: float | None = None,
    method: str = "moments",
) -> Beta:
    """Fit a beta distribution to measured errors (the thesis' proposal, eqs 3.14-3.15).

    Parameters
    ----------
    samples : array_like
        Measurements of one error.
    lo, hi : float, optional
        The bounds, when known (e.g. a 5-sigma band); otherwise estimated from the data: the sample
        range widened by one average spacing at each end, (max - min) / (n - 1).
    method : {"moments", "mle"}
        "moments" solves eqs 3.14-3.15 with the sample mean and variance; "mle" maximizes the
        likelihood of r and s (and of lo, hi when they are not given) with scipy, started from the
        moments fit.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> fit = fit_beta(Beta(2, 10, -0.5, 0.5).sample(rng, 20000), lo=-0.5, hi=0.5)
    >>> round(fit.r, 1), round(fit.s, 0)
    (2.0, 10.0)
    """
    x = np.asarray(samples, dtype=np.float64).ravel()
    _check(x.size >= 3, "samples", f"{x.size} values", "needs at least 3 measurements to fit a beta")
    _check(bool(np.all(np.isfinite(x))), "samples", "nan/inf", "must all be finite numbers")
    _check(method in ("moments", "mle"), "method", method, "must be 'moments' or 'mle'")
    pad = (x.max() - x.min()) / (x.size - 1)
    a = float(x.min() - pad) if lo is None else float(lo)
    b = float(x.max() + pad) if hi is None else float(hi)
    _check(a < b, "hi", b, f"must be greater than lo = {a}")
    _check(bool(np.all((x > a) & (x < b))), "samples", f"[{x.min():g}, {x.max():g}]",
           f"must lie strictly inside [lo, hi] = [{a:g}, {b:g}]")  # fmt: skip
    sd = float(x.std(ddof=1))
    _check(sd > 0, "samples", "all equal", "must not all be equal")
    moments = Beta.from_moments(float(x.mean()), sd, a, b)
    if method == "moments":
        return moments
    kwargs: dict[str, float] = {}
    if lo is not None:
        kwargs["floc"] = a
    if hi is not None and lo is not None:
        kwargs["fscale"] = b - a
    r, s, loc, scale = stats.beta.fit(x, moments.r, moments.s, loc=a, scale=b - a, **kwargs)
    return Beta(r, s, loc, loc + scale)
