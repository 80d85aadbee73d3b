"""Fitting a family to measured errors (thesis eqs 3.14-3.15)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from robacc.distributions.base import _check
from robacc.distributions.beta import Beta

__all__ = ["fit_beta"]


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
    _check(
        bool(np.all((x > a) & (x < b))),
        "samples",
        f"[{x.min():g}, {x.max():g}]",
        f"must lie strictly inside [lo, hi] = [{a:g}, {b:g}]",
    )
    sd = float(x.std(ddof=1))
    _check(sd > 0, "samples", "all equal", "must not all be equal")
    moments = Beta.from_moments(float(x.mean()), sd, a, b)
    if method == "moments":
        return moments
    from scipy import stats

    kwargs: dict[str, float] = {}
    if lo is not None:
        kwargs["floc"] = a
    if hi is not None and lo is not None:
        kwargs["fscale"] = b - a
    r, s, loc, scale = stats.beta.fit(x, moments.r, moments.s, loc=a, scale=b - a, **kwargs)
    return Beta(r, s, loc, loc + scale)
