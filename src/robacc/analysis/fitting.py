"""Fitting measured joint errors, one beta per sub-workvolume (the thesis' proposal, 3.2 and ch. 7).

Measure a joint's error at many configurations, split the measurements by the angle that decides the
sub-workvolume (a joint angle, or a sum of angles), fit a beta to each group (eqs 3.14-3.15 or maximum
likelihood), and paste the result into a study file. Values stay in the units of the measurements.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from robacc.distributions import Beta, fit_beta
from robacc.exceptions import InputError

__all__ = ["RegionFit", "fit_by_region", "format_study_toml"]


@dataclass(frozen=True)
class RegionFit:
    """One region's fit: [lo, hi) of the selector, the fitted beta, its data and KS goodness of fit."""

    lo: float
    hi: float
    dist: Beta
    samples: np.ndarray
    ks_statistic: float
    ks_pvalue: float


def fit_by_region(
    values: ArrayLike,
    selector: ArrayLike | None = None,
    edges: ArrayLike | None = None,
    *,
    lo: float | None = None,
    hi: float | None = None,
    method: str = "moments",
    half_turn: float = 180.0,
) -> list[RegionFit]:
    """Fit a beta to the measurements in each region [edges[i], edges[i+1]) of the selector.

    Parameters
    ----------
    values : array_like, shape (m,)
        Measured errors.
    selector : array_like, shape (m,), optional
        The selector angle of each measurement (a joint angle or a sum), wrapped here into
        [-half_turn, half_turn). Without it, one fit over all measurements.
    edges : array_like, optional
        Increasing region edges in the selector's units.
    lo, hi : float, optional
        Known bounds of the error (e.g. the 5-sigma band); else estimated per region.
    """
    v = np.asarray(values, dtype=float)
    if selector is None or edges is None:
        groups = [(-np.inf, np.inf, v)]
    else:
        s = np.mod(np.asarray(selector, dtype=float) + half_turn, 2 * half_turn) - half_turn
        e = np.asarray(edges, dtype=float)
        if e.size < 2 or np.any(np.diff(e) <= 0):
            raise InputError(
                "region edges must be at least two increasing values", key="--regions", value=e.tolist()
            )
        groups = [(a, b, v[(s >= a) & (s < b)]) for a, b in itertools.pairwise(e)]
    fits = []
    for a, b, x in groups:
        if x.size < 3:
            raise InputError(
                f"only {x.size} measurements fall in [{a:g}, {b:g}); a beta needs at least 3",
                key="--regions",
            )
        try:
            dist = fit_beta(x, lo, hi, method)
        except InputError as exc:
            raise InputError(f"region [{a:g}, {b:g}): {exc.message}", key=exc.key, value=exc.value) from None
        ks = stats.kstest(x, dist.cdf)
        fits.append(RegionFit(a, b, dist, x, float(ks.statistic), float(ks.pvalue)))
    return fits


def format_study_toml(fits: list[RegionFit], target: str, by: list[int] | None) -> str:
    """The fits in study-file syntax, e.g. target = "errors.link.2.theta"."""

    def body(d: Beta) -> str:
        return f'dist = "beta"\nr = {d.r:.6g}\ns = {d.s:.6g}\nlo = {d.lo:.6g}\nhi = {d.hi:.6g}\n'

    if by is None or (len(fits) == 1 and not np.isfinite(fits[0].lo)):
        d = fits[0].dist
        return f"[{target}]\n{body(d)}"
    out = [f'[{target}]\ndist = "regions"\nby = [{", ".join(map(str, by))}]\n']
    for f in fits:
        out.append(
            f"\n[[{target}.region]]   # n = {f.samples.size}, KS = {f.ks_statistic:.3f} (p = {f.ks_pvalue:.2g})"
        )
        out.append(f"\nfrom = {f.lo:g}\nto = {f.hi:g}\n{body(f.dist)}")
    return "".join(out)
