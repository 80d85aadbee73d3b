"""robacc against a peer, in one process: OpenTURNS, the uncertainty library that can add up scaled
inputs of any family exactly (``LinearCombinationDistribution``), on the demo
study's fixed-pose density.

The demo study (PUMA 560 at its nominal pose, all 30 link parameters wrong: 24 normal, three betas, a
mirrored beta, a triangular and a uniform) gives dX = sum_k J_0k e_k in the first-order model. Both
libraries compute its density on robacc's 401 points:

- robacc: ``robacc.propagation.exact.density`` (best of several runs, as in bench_propagation.py);
- OpenTURNS: ``LinearCombinationDistribution`` of the same 30 scaled inputs (a mirrored beta is its base with the
  weight negated), timed for its first PDF on a fresh object and for a second one (cached).

They are also compared as numbers: robacc's values are cell averages, so OpenTURNS' cdf at the cell
edges gives the same quantity, (F(x + dx/2) - F(x - dx/2)) / dx; the largest difference is given
relative to the peak.

Needs OpenTURNS, which is not a robacc dependency: ``.venv/bin/pip install openturns``.
"""

from __future__ import annotations

import time
from importlib.resources import files

import numpy as np

from _timing import best_time, machine
from robacc.distributions import Beta, Distribution, Mirrored, Normal, Triangular, Uniform
from robacc.io import load_study
from robacc.propagation.exact import LinearCombination, density
from robacc.propagation.quadrature import configuration_nodes


def to_openturns(dist: Distribution, weight: float):  # type: ignore[no-untyped-def]
    """(OpenTURNS distribution, weight) of one scaled input."""
    import openturns as ot

    if isinstance(dist, Mirrored):
        return to_openturns(dist.base, -weight)
    if isinstance(dist, Normal):
        return ot.Normal(dist.mu, dist.sigma), weight
    if isinstance(dist, Uniform):
        return ot.Uniform(dist.lo, dist.hi), weight
    if isinstance(dist, Beta):
        return ot.Beta(dist.r, dist.s, dist.lo, dist.hi), weight
    if isinstance(dist, Triangular):
        return ot.Triangular(dist.lo, dist.mode, dist.hi), weight
    raise TypeError(f"no OpenTURNS counterpart here for {dist!r}")


def main() -> None:
    import openturns as ot

    print(machine(), f"OpenTURNS {ot.__version__}")
    study = load_study(str(files("robacc") / "studies" / "puma560_mixed.toml"))
    nodes = configuration_nodes(study.workspace)
    jac = study.robot.error_jacobian(nodes.q)
    lin = LinearCombination.from_model(jac[:, 0, :], study.errors, nodes)
    ours = density(lin, "dX", points=401)
    t_ours = best_time(lambda: density(lin, "dX", points=401))

    pairs = [to_openturns(d, float(jac[0, 0, k])) for k, d in study.errors.entries.items()]
    points = ot.Sample(ours.x[:, None])

    def fresh():  # type: ignore[no-untyped-def]
        return ot.LinearCombinationDistribution([p[0] for p in pairs], [p[1] for p in pairs], 0.0)

    t0 = time.perf_counter()
    mixture = fresh()
    pdf_ot = np.array(mixture.computePDF(points)).ravel()
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    mixture.computePDF(points)
    t_cached = time.perf_counter() - t0

    dx = ours.x[1] - ours.x[0]
    edges = np.concatenate([ours.x - dx / 2, [ours.x[-1] + dx / 2]])
    cdf_ot = np.array(fresh().computeCDF(ot.Sample(edges[:, None]))).ravel()
    cells_ot = np.diff(cdf_ot) / dx
    peak = ours.pdf.max()
    print("\nPUMA 560, fixed pose, 30 mixed parameters: density of dX on 401 points")
    print(f"   robacc exact:          {t_ours * 1e3:8.2f} ms")
    print(
        f"   OpenTURNS LinearCombinationDistribution: first PDF {t_first * 1e3:.0f} ms ({t_first / t_ours:.0f}x), "
        f"cached {t_cached * 1e3:.1f} ms ({t_cached / t_ours:.1f}x)"
    )
    print(
        f"   the two as cell averages: largest difference {np.abs(ours.pdf - cells_ot).max() / peak:.1e} of the peak; "
        f"OpenTURNS' point values differ from its own cell averages by {np.abs(pdf_ot - cells_ot).max() / peak:.1e}"
    )


if __name__ == "__main__":
    main()
