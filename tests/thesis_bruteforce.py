"""An independent implementation of the thesis' own method: the marginal-distribution programs of
Appendix B.2-B.4, rewritten as vectorized numpy (midpoint rules in every variable, as the Fortran).

Nothing here uses robacc: the joint-error densities are the Fortran's polynomials (beta(2, 10):
110 x (1 - x)^9, beta(2, 4): 20 x (1 - x)^3, uniform; mirrored beyond 105 deg, ``X5 = 1 - X5``) and
the error coefficients are the thesis' closed forms (eqs 4.13-4.14, 5.20, 6.31).
"""

from __future__ import annotations

import numpy as np

SIG = np.radians(0.1)
LO, HI = -5 * SIG, 5 * SIG
TT = HI - LO


def gravity_pdf(e: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Density of a joint error e (rad) whose link's absolute angle is ``angle`` (rad), broadcast."""
    t = np.degrees((np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi)
    a = np.abs(t)
    x = (np.asarray(e) - LO) / TT
    x = np.where(a > 105, 1 - x, x)  # the mirror image beyond the vertical
    inside = (x >= 0) & (x <= 1)
    near = 110 * x * (1 - x) ** 9
    mid = 20 * x * (1 - x) ** 3
    f = np.where((a <= 15) | (a >= 165), near, np.where(a >= 75, np.where(a <= 105, 1.0, mid), mid))
    return np.where(inside, f / TT, 0.0)


def _mask(angles: list[np.ndarray], domain: tuple[float, float] | None) -> np.ndarray:
    if domain is None:
        return np.ones(np.broadcast(*angles).shape, dtype=bool)
    lo, hi = np.radians(domain)
    m = np.ones(np.broadcast(*angles).shape, dtype=bool)
    for a in angles:
        m &= (a >= lo) & (a <= hi)
    return m


def _grid(lo: float, hi: float, n: int) -> tuple[np.ndarray, float]:
    h = (hi - lo) / n
    return lo + h * (np.arange(n) + 0.5), h


def one_dof(y: float, component: str, domain: tuple[float, float] | None, n: int = 20_000) -> float:
    """Program B.2 (and its dX, deltaZ siblings): f(y) = E_theta[f_e(y / c(theta)) / |c(theta)|],
    c = -a sin(theta) (dX), a cos(theta) (dY), 1 (deltaZ); a = 1 m; theta uniform over the domain."""
    lo, hi = np.radians(domain) if domain is not None else (-np.pi / 2, np.pi / 2)
    th, _ = _grid(lo, hi, n)
    c = {"dX": -np.sin(th), "dY": np.cos(th), "deltaZ": np.ones_like(th)}[component]
    ok = np.abs(c) > 1e-9
    return float(
        np.mean(np.where(ok, gravity_pdf(y / np.where(ok, c, 1), th) / np.abs(np.where(ok, c, 1)), 0))
    )


def two_dof_dy(y: float, domain: tuple[float, float] | None, n_q: int = 240, n_e: int = 160) -> float:
    """Program B.3: dY = (a1 C1 + a2 C12) e1 + a2 C12 e2, a1 = a2 = 1 m; integrate over theta1,
    theta2 and e1, with e2 solved: f(y) = E[f_1(e1) f_2((y - A e1) / B) / |B|]."""
    t1, _ = _grid(-np.pi / 2, np.pi / 2, n_q)
    t2, _ = _grid(-np.pi / 2, np.pi / 2, n_q)
    e1, he = _grid(LO, HI, n_e)
    T1, T2 = np.meshgrid(t1, t2, indexing="ij", sparse=True)
    keep = _mask([T1, T1 + T2], domain)
    a, b = np.cos(T1) + np.cos(T1 + T2), np.cos(T1 + T2)
    return _cells(y, keep, np.abs(b) > 1e-9, a, b, t1, T1 + T2, e1, he)


def three_dof_dz(y: float, domain: tuple[float, float] | None, n_q: int = 240, n_e: int = 160) -> float:
    """Program B.4: dZ = -(a2 C2 + a3 C23) e2 - a3 C23 e3 (Table 6.1: a2 = 0.4318, a3 = 0.43307 m);
    joint 1 does not move Z, so the integral runs over theta2, theta3 and e2, with e3 solved."""
    a2, a3 = 0.4318, 0.43307
    t2, _ = _grid(-np.pi / 2, np.pi / 2, n_q)
    t3, _ = _grid(-np.pi / 2, np.pi / 2, n_q)
    e2, he = _grid(LO, HI, n_e)
    T2, T3 = np.meshgrid(t2, t3, indexing="ij", sparse=True)
    keep = _mask([T2, T2 + T3], domain)
    a, b = -(a2 * np.cos(T2) + a3 * np.cos(T2 + T3)), -a3 * np.cos(T2 + T3)
    return _cells(y, keep, np.abs(b) > 1e-9, a, b, t2, T2 + T3, e2, he)


def _cells(
    y: float,
    keep: np.ndarray,
    ok: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    t: np.ndarray,
    angle2: np.ndarray,
    e: np.ndarray,
    he: float,
) -> float:
    """The midpoint rule of programs B.3 and B.4 for dY or dZ = a e1 + b e2 at y, e2 solved: the mean
    over the (theta, theta') cells of the domain (``keep``, rows by the first angle ``t``) of
    sum_e f_1(e) f_2((y - a e) / b) / |b| he. A cell outside the domain or with b = 0 (``ok`` false)
    adds zero, as in the Fortran, so only the others are evaluated, each over the whole e grid."""
    shape = np.broadcast(keep, ok, a, b, angle2).shape
    rows, cols = np.nonzero(np.broadcast_to(keep & ok, shape))
    pick = lambda v: np.broadcast_to(v, shape)[rows, cols][:, None]  # noqa: E731
    a_, b_ = pick(a), pick(b)
    f1 = gravity_pdf(e[None, :], t[:, None])[rows]  # the first error's density depends on t alone
    f = f1 * gravity_pdf((y - a_ * e[None, :]) / b_, pick(angle2)) / np.abs(b_)
    return float((f.sum(axis=1) * he).sum() / np.broadcast_to(keep, shape).sum())
