"""Quantiles of laws with gaps, atoms and several modes, in every method, against brute force.

The reported quantile is the generalized inverse Q(p) = inf{x : F(x) >= p} resolved to the lattice on
which the cdf is known: it must lie in the lattice cell that holds the true quantile (within one cell
width of it), never in a gap between modes, and never outside the support. The references are the
inputs' own quantile functions (the 1-DOF thesis arm at q = 0 maps its a1 error one to one onto dX).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import robacc
from robacc.distributions import Beta, Empirical, Fixed, Mixture, Normal
from robacc.exceptions import InputError

LEVELS = np.array([0.00135, 0.01, 0.1, 0.25, 0.4, 0.5, 0.6, 0.75, 0.9, 0.99, 0.99865])


def _one_to_one(dist: robacc.distributions.Distribution) -> robacc.Study:
    """dX of the 1-DOF thesis arm at q = 0 is its a1 error (link length along x)."""
    arm = robacc.models.get("thesis1dof")
    return robacc.Study(arm, robacc.Workspace.fixed([0.0]), robacc.ErrorModel.from_names(1, {"a1": dist}))


def _cell(comp: robacc.propagation.ComponentResult, x: np.ndarray) -> np.ndarray:
    """The width of the lattice cell around each x (the resolution of the quantiles)."""
    k = np.clip(np.searchsorted(comp.edges, x), 1, comp.edges.size - 1)
    return comp.edges[k] - comp.edges[k - 1]


def _mixture_ppf(p: np.ndarray) -> np.ndarray:
    """Quantiles of 0.5 N(-1, 1e-12) + 0.5 N(1, 1e-12) (bisection on its cdf)."""

    def cdf(x: np.ndarray) -> np.ndarray:
        return 0.5 * stats.norm.cdf(x, -1.0, 1e-6) + 0.5 * stats.norm.cdf(x, 1.0, 1e-6)

    lo, hi = np.full(p.shape, -2.0), np.full(p.shape, 2.0)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        below = cdf(mid) < p
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return hi


@pytest.mark.parametrize("method", ["exact", "montecarlo"])
def test_quantiles_of_two_narrow_modes_lie_at_the_modes_not_in_the_gap(method):
    """The issue's case: 50/50 of N(-1, 1e-6) and N(+1, 1e-6) gave q0.00135 = -12.018 m."""
    study = _one_to_one(Mixture([0.5, 0.5], [Normal(1e-6, mean=-1.0), Normal(1e-6, mean=1.0)]))
    if method == "exact":
        comp = robacc.propagate(study, robacc.Exact(twin=False))["dX"]
    else:
        comp = robacc.propagate(study, robacc.MonteCarlo(samples=200_000, seed=3))["dX"]
    q = comp.ppf(LEVELS)
    # a sampled answer may put p = 0.5 on either side of the gap: the band is five binomial standard
    # errors in p (none for the exact method), one lattice cell in x
    band = 5 * np.sqrt(LEVELS * (1 - LEVELS) / 200_000) if method == "montecarlo" else 0 * LEVELS
    lo, hi = _mixture_ppf(np.clip(LEVELS - band, 0, 1)), _mixture_ppf(np.clip(LEVELS + band, 0, 1))
    assert np.all((q >= lo - _cell(comp, lo) - 1e-9) & (q <= hi + _cell(comp, hi) + 1e-9)), (q, lo, hi)
    in_gap = (q > -1 + 1e-3 + _cell(comp, q)) & (q < 1 - 1e-3 - _cell(comp, q))
    assert not in_gap.any(), q


def test_quantiles_of_atoms_are_the_atoms():
    """Three measurements with a bandwidth of 1e-9: three atoms of 1/3 each (gave q0.00135 = -0.78)."""
    comp = robacc.propagate(_one_to_one(Empirical([0.1, 0.2, 0.3], bandwidth=1e-9)), twin=False)["dX"]
    q = comp.ppf(LEVELS)
    truth = np.select([LEVELS <= 1 / 3, LEVELS <= 2 / 3], [0.1, 0.2], 0.3)
    assert np.all(np.abs(q - truth) <= _cell(comp, truth) + 1e-12), (q, truth)


def test_monte_carlo_quantiles_of_a_u_shaped_beta_stay_in_its_support():
    """beta(0.01, 0.01) on [0.1, 0.3] (gave q0.00135 = -0.983): against scipy's quantiles, with a band of
    five binomial standard errors in p and one histogram bin in x."""
    n = 400_000
    beta = Beta(0.01, 0.01, 0.1, 0.3)
    comp = robacc.propagate(_one_to_one(beta), robacc.MonteCarlo(samples=n, seed=5))["dX"]
    q = comp.ppf(LEVELS)
    assert np.all((q >= 0.1 - 1e-12) & (q <= 0.3 + 1e-12)), q
    band = 5 * np.sqrt(LEVELS * (1 - LEVELS) / n)
    ref = stats.beta(0.01, 0.01, loc=0.1, scale=0.2)
    lo = ref.ppf(np.clip(LEVELS - band, 0, 1)) - _cell(comp, q)
    hi = ref.ppf(np.clip(LEVELS + band, 0, 1)) + _cell(comp, q)
    assert np.all((q >= lo) & (q <= hi)), (q, lo, hi)


def test_an_identically_zero_component_has_quantiles_zero():
    """Only a fixed error on a1 at q = 0: dY does not move; its quantiles are 0, not -5e-13."""
    study = _one_to_one(Fixed(1e-3))
    for result in (robacc.propagate(study), robacc.propagate(study, "gaussian")):
        q = result["dY"].ppf(LEVELS)
        assert np.all(q == 0.0), q
    assert robacc.propagate(study).comparison()["dY"]["tail_ratio_0.00135"] == 1.0


def test_smooth_laws_keep_their_smooth_quantiles():
    """Where the cdf rises everywhere the cell constraint changes nothing: a normal's quantiles within
    1e-5 of its std (the lattice's interpolation error, 1.2e-6 std at the worst level), against scipy."""
    comp = robacc.propagate(_one_to_one(Normal(1e-3, mean=2e-4)), twin=False)["dX"]
    np.testing.assert_allclose(comp.ppf(LEVELS), stats.norm.ppf(LEVELS, 2e-4, 1e-3), rtol=0, atol=1e-5 * 1e-3)


@pytest.mark.parametrize("level", [1.5, -1.0, float("nan")])
def test_a_level_outside_0_1_is_an_input_error(level):
    comp = robacc.propagate(_one_to_one(Normal(1e-3)), twin=False)["dX"]
    with pytest.raises(InputError, match="quantile levels"):
        comp.ppf(level)


def _puma_with(theta2: robacc.distributions.Distribution) -> robacc.Study:
    puma = robacc.models.get("puma560")
    errors = {f"a{k}": Normal(5e-5) for k in range(1, 7)} | {"theta2": theta2}
    q = np.radians([0, 45, -90, 0, 45, 0])
    return robacc.Study(puma, robacc.Workspace.fixed(q), robacc.ErrorModel.from_names(6, errors))


@pytest.mark.parametrize(
    "theta2",
    [
        Mixture(
            [0.5, 0.5],
            [
                Normal(np.radians(0.002), mean=np.radians(-0.02)),
                Normal(np.radians(0.002), mean=np.radians(0.02)),
            ],
        ),
        Empirical(np.random.default_rng(1).normal(0.0, np.radians(0.01), 60)),
    ],
    ids=["backlash mixture", "60 gaussian-like measurements"],
)
def test_quantiles_where_the_cdf_rises_by_rounding_noise(theta2):
    """Backlash (two normals at +-0.02 deg) and an empirical error of 60 measurements crashed summary and
    run with scipy's "`dydx` must contain only finite values": tail steps of the cdf of 6e-198 overflowed
    PCHIP's slopes. Every component's quantiles are now finite, ordered, and agree with first-order
    Monte Carlo within its band (five binomial standard errors in p, one cell and one bin in x)."""
    study = _puma_with(theta2)
    exact = robacc.propagate(study)
    mc = robacc.propagate(study, robacc.MonteCarlo(samples=200_000, seed=2, linear=True))
    levels = np.array([0.00135, 0.5, 0.99865])
    band = 5 * np.sqrt(levels * (1 - levels) / 200_000)
    assert exact.twin is not None
    for name, comp in [*exact.components.items(), *exact.twin.components.items()]:
        q = comp.ppf(levels)  # the tails of deltaY and deltaZ held the 6e-198 steps
        assert np.all(np.isfinite(q)) and np.all(np.diff(q) >= 0), (name, q)
    for name in ("dX", "dY", "dZ"):
        q = exact[name].ppf(levels)
        slack = _cell(exact[name], q) + _cell(mc[name], q)
        lo, hi = mc[name].ppf(np.clip(levels - band, 0, 1)), mc[name].ppf(np.clip(levels + band, 0, 1))
        assert np.all((q >= lo - slack) & (q <= hi + slack)), (name, q, lo, hi)


BACKLASH = """
[units]
length = "mm"
angle = "deg"
[robot]
model = "puma560"
[configuration]
q = [0, 45, -90, 0, 45, 0]
[errors]
a = { dist = "normal", sigma = 0.05 }
[errors.link.2]
theta = { dist = "mixture", weights = [0.5, 0.5], of = [
  { dist = "normal", mean = -0.02, sigma = 0.002 }, { dist = "normal", mean = 0.02, sigma = 0.002 } ] }
"""


def test_summary_of_a_backlash_study_runs(tmp_path):
    """The issue's backlash study through the command line (it exited with a traceback)."""
    import json

    from click.testing import CliRunner

    from robacc.cli import main

    path = tmp_path / "backlash.toml"
    path.write_text(BACKLASH)
    run = CliRunner().invoke(main, ["summary", str(path), "--json"])
    assert run.exit_code == 0, run.output
    dx = json.loads(run.stdout)["components"]["dX"]
    assert dx["quantiles"]["0.00135"] < dx["quantiles"]["0.5"] < dx["quantiles"]["0.99865"]
