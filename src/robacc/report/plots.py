"""Figures. Numbers never depend on matplotlib: it is imported here, lazily, with the Agg backend."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def component_figure(
    path: str | Path,
    name: str,
    unit: str,
    x: np.ndarray,
    exact: np.ndarray,
    gaussian: np.ndarray | None = None,
    check: tuple[np.ndarray, np.ndarray, int] | None = None,
    title: str = "",
    quantiles: dict[str, float] | None = None,
) -> Path:
    """The exact density, its Gaussian twin and, optionally, a Monte Carlo histogram (x, density, n)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    if check is not None:
        cx, cy, n = check
        ax.fill_between(cx, cy, step="mid", color="0.85", label=f"Monte Carlo, nonlinear (n = {n:,})")
    ax.plot(x, exact, color="C0", lw=2, label="exact (mixed distributions)")
    if gaussian is not None:
        ax.plot(x, gaussian, color="C3", lw=1.5, ls="--", label="Gaussian (same mean and variance)")
    for label, value in (quantiles or {}).items():
        ax.axvline(value, color="0.4", lw=0.8, ls=":")
        ax.annotate(
            label, (value, 0), xytext=(2, 4), textcoords="offset points", fontsize=7, color="0.3", rotation=90
        )
    ax.set_xlabel(f"{name} [{unit}]")
    ax.set_ylabel(f"probability density [1/{unit}]")
    ax.set_ylim(bottom=0)
    ax.set_title(title or f"Distribution of {name}", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.part.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(out)
    return out
