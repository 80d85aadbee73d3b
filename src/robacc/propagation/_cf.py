"""Characteristic functions for propagation, tabulated once and evaluated by a compiled kernel.

The exact method evaluates prod_k phi_k(J_ck(q_m) w) at (nodes x frequencies) points. Each distinct
input distribution gets a table of its centred cf psi(t) = exp(-i t mu) phi(t), smooth and slowly
varying, on t = -h, 0, h, 2h, ... with h = 0.02 / sigma; :func:`robacc._kernels.mixture_cf_kernel`
interpolates it with four-point Lagrange cubics (error about 0.023 h^4 E[(X - mu)^4] <= 1e-8), restores
the phase, multiplies over the inputs and sums over the weighted nodes, in parallel over frequencies.
Tables grow on demand as higher frequencies are asked for.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robacc import _kernels
from robacc.distributions import Distribution

#: table spacing in units of 1 / sigma
SPACING = 0.02


class CFTables:
    """One table per distinct distribution; ``index(dist)`` is its row in :attr:`tables`."""

    def __init__(self, dists: list[Distribution]) -> None:
        self.dists: list[Distribution] = []
        self._ids: dict[int, int] = {}
        for d in dists:
            if id(d) not in self._ids:
                self._ids[id(d)] = len(self.dists)
                self.dists.append(d)
        self.h = np.array([SPACING / max(d.std(), 1e-300) for d in self.dists])
        self.mu = np.array([d.mean() for d in self.dists])
        self.tables = np.zeros((len(self.dists), 0), dtype=np.complex128)
        self.tmax = np.zeros(len(self.dists))

    def index(self, dist: Distribution) -> int:
        return self._ids[id(dist)]

    def ensure(self, tmax: NDArray[np.float64]) -> None:
        """Make every table reach |t| <= tmax[i] (with head-room), extending all to a common length."""
        need = np.ceil(np.asarray(tmax) / self.h).astype(int) + 4
        length = int(need.max()) if need.size else 0
        if length <= self.tables.shape[1]:
            return
        length = max(length, int(1.5 * self.tables.shape[1]))
        old = self.tables
        new = np.zeros((len(self.dists), length), dtype=np.complex128)
        new[:, : old.shape[1]] = old
        start = max(old.shape[1], 0)
        for i, d in enumerate(self.dists):
            t = (np.arange(start, length) - 1) * self.h[i]
            new[i, start:] = np.exp(-1j * t * self.mu[i]) * d.cf(t)
        self.tables = new
        self.tmax = (length - 4) * self.h


def _reach(tables: CFTables, table_of: NDArray[np.intp], scale: NDArray[np.float64], wmax: float) -> None:
    """Extend every table to the largest |t| = scale * |w| its inputs will be asked for."""
    if scale.size:
        reach = np.zeros(len(tables.dists))
        np.maximum.at(reach, table_of.ravel(), scale.ravel() * wmax)
        tables.ensure(reach * 1.01)


def mixture_cf(
    w: NDArray[np.float64],
    weights: NDArray[np.float64],
    coef: NDArray[np.float64],
    table_of: NDArray[np.intp],
    tables: CFTables,
) -> NDArray[np.complex128]:
    """sum_m weights_m prod_k phi_k(coef_mk w) for every w."""
    _reach(tables, table_of, np.abs(coef), float(np.abs(w).max()) if w.size else 0.0)
    out = np.empty(w.shape, dtype=np.complex128)
    _kernels.mixture_cf_kernel(
        np.ascontiguousarray(w, dtype=np.float64), weights, np.ascontiguousarray(coef), np.ascontiguousarray(table_of),
        tables.tables, tables.h, tables.mu, out,
    )  # fmt: skip
    return out


def mixture_cf3(
    w3: NDArray[np.float64],
    weights: NDArray[np.float64],
    coef3: NDArray[np.float64],
    table_of: NDArray[np.intp],
    tables: CFTables,
) -> NDArray[np.complex128]:
    """sum_m weights_m prod_k phi_k(coef3[m, :, k] . w3[f]) for 3D frequencies w3 (F, 3)."""
    _reach(
        tables,
        table_of,
        np.linalg.norm(coef3, axis=1),
        float(np.linalg.norm(w3, axis=1).max()) if w3.size else 0.0,
    )
    out = np.empty(w3.shape[0], dtype=np.complex128)
    _kernels.mixture_cf3_kernel(
        np.ascontiguousarray(w3), weights, np.ascontiguousarray(coef3), np.ascontiguousarray(table_of),
        tables.tables, tables.h, tables.mu, out,
    )  # fmt: skip
    return out
