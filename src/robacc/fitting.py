"""Fitting measured joint errors, one beta per sub-workvolume (the thesis' proposal, 3.2 and ch. 7).

Measure a joint's error at many configurations, split the measurements by the angle that decides the
sub-workvolume (a joint angle, or a sum of angles), fit a beta to each group (eqs 3.14-3.15 or maximum
likelihood), and paste the result into a study file. Values stay in the units of the measurements.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from robacc.distributions import Beta, fit_beta
from robacc.exceptions import InputError

__all__ = ["RegionFit", "fit_by_region", "format_study_toml", "plot_fits", "read_csv_columns"]


@dataclass(frozen=True)
class RegionFit:
    """One region's fit: [lo, hi) of the selector, the fitted beta, its data and KS goodness of fit."""

    lo: float
    hi: float
    dist: Beta
    samples: np.ndarray
    ks_statistic: float
    ks_pvalue: float


def read_csv_columns(path: str | Path, columns: list[str]) -> dict[str, np.ndarray]:
    """Numeric columns of a CSV file with a header row; mistakes name the file, column and line."""
    import csv

    p = Path(path)
    try:
        with p.open(newline="") as fh:
            rows = [r for r in csv.reader(fh) if r and any(c.strip() for c in r)]
    except FileNotFoundError:
        raise InputError("file not found", file=p) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the file: {exc}", file=p) from None
    if len(rows) < 2:
        raise InputError("needs a header row and at least one data row", file=p)
    header = [h.strip() for h in rows[0]]
    out = {}
    for col in columns:
        if col not in header:
            raise InputError(f"no such column (the columns are {', '.join(header)})", file=p, key=col)
        i = header.index(col)
        vals = []
        for line, row in enumerate(rows[1:], start=2):
            try:
                v = float(row[i])
            except (ValueError, IndexError):
                raise InputError(
                    "must be a number",
                    file=p,
                    key=f"{col}, line {line}",
                    value=row[i] if i < len(row) else "",
                ) from None
            if not np.isfinite(v):
                raise InputError("must be finite", file=p, key=f"{col}, line {line}", value=row[i])
            vals.append(v)
        out[col] = np.array(vals)
    return out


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


def joints_from_columns(columns: list[str]) -> list[int]:
    """Joint numbers from column names such as q1, theta2 (the trailing digits)."""
    out = []
    for c in columns:
        m = re.search(r"(\d+)$", c)
        if not m:
            raise InputError(
                "name the selector columns with their joint number, e.g. q2", key="--by", value=c
            )
        out.append(int(m.group(1)))
    return out


def plot_fits(fits: list[RegionFit], path: str | Path, title: str, unit: str) -> Path:
    """Histogram of each region's measurements with its fitted density (goodness of fit at a glance)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(3, len(fits))
    rows = -(-len(fits) // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False, layout="constrained"
    )
    for ax, f in zip(axes.flat, fits, strict=False):
        ax.hist(
            f.samples,
            bins="auto",
            density=True,
            color="0.8",
            edgecolor="0.5",
            label=f"measured (n = {f.samples.size})",
        )
        x = np.linspace(f.dist.lo, f.dist.hi, 400)
        ax.plot(x, f.dist.pdf(x), "C0", lw=2, label=f"beta({f.dist.r:.3g}, {f.dist.s:.3g})")
        where = "all" if not np.isfinite(f.lo) else f"[{f.lo:g}, {f.hi:g})"
        ax.set_title(f"{where}: KS = {f.ks_statistic:.3f}, p = {f.ks_pvalue:.2g}", fontsize=9)
        ax.set_xlabel(f"error [{unit}]")
        ax.set_ylabel(f"density [1/{unit}]")
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(fits) :]:
        ax.set_visible(False)
    fig.suptitle(title)
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
