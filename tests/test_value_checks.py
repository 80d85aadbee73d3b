"""The Python API's value objects and array arguments refuse what would give a silent wrong answer
(issue 16, item 6): an envelope radius that is not a positive length, quantile levels outside (0, 1),
a transposed error table, non-finite joint values."""

from __future__ import annotations

import numpy as np
import pytest

import robacc
from robacc.exceptions import InputError
from robacc.model import Output


@pytest.mark.parametrize("radius", [-1.0, 0.0, float("nan"), float("inf")])
def test_an_envelope_radius_must_be_a_positive_length(radius):
    with pytest.raises(InputError, match="envelope"):
        Output(envelope=radius)


@pytest.mark.parametrize("levels", [(1.5,), (-1.0,), (0.0, 0.5), (0.5, 1.0), ()])
def test_quantile_levels_lie_strictly_between_0_and_1(levels):
    with pytest.raises(InputError, match="quantile"):
        Output(quantiles=levels)


def test_unknown_components_are_refused():
    with pytest.raises(InputError, match="components"):
        Output(components=("dx",))


def test_a_valid_output_is_kept_as_given():
    out = Output(components=("dX",), quantiles=(0.025, 0.975), envelope=5e-4)
    assert (out.components, out.quantiles, out.envelope) == (("dX",), (0.025, 0.975), 5e-4)


def test_pose_error_refuses_a_transposed_error_table():
    """(5, 6) for the PUMA's (6, 5) table used to be reshaped silently into other parameters' errors."""
    puma = robacc.models.get("puma560")
    q = puma.configurations["nominal"]
    e = np.arange(30, dtype=float).reshape(6, 5) * 1e-6
    np.testing.assert_array_equal(
        robacc.pose_error(puma, q, e).linear, robacc.pose_error(puma, q, e.ravel()).linear
    )
    with pytest.raises(InputError, match=r"needs shape \(6, 5\)"):
        robacc.pose_error(puma, q, e.T)
    with pytest.raises(InputError, match="finite"):
        robacc.pose_error(puma, q, np.full((6, 5), np.nan))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_kinematics_refuse_non_finite_joint_values(bad):
    """fkine returned NaN poses for a NaN joint value; now it says which argument is wrong."""
    puma = robacc.models.get("puma560")
    q = np.zeros((3, 6))
    q[1, 2] = bad
    for f in (puma.fkine, puma.error_jacobian):
        with pytest.raises(InputError, match="q"):
            f(q)


def test_mixture_weights_near_the_float_limit_keep_their_proportions():
    """[1e308, 1e308] summed to inf: check showed weights [0, 0] and propagation failed."""
    from robacc.distributions import Mixture, Normal

    m = Mixture([1e308, 1e308], [Normal(1.0, mean=-1.0), Normal(1.0, mean=1.0)])
    np.testing.assert_array_equal(m.weights, [0.5, 0.5])
    assert m.mean() == 0.0


@pytest.mark.parametrize("radius", ["1e-300", "1e300"])
def test_an_envelope_beyond_what_the_engines_resolve_is_refused_in_the_file_units(tmp_path, radius):
    from robacc.io import load_study

    path = tmp_path / "s.toml"
    path.write_text(
        f'[units]\nlength = "mm"\n[robot]\nmodel = "thesis1dof"\n[configuration]\nq = [0]\n'
        f'[errors]\na = {{ dist = "normal", sigma = 0.1 }}\n[output]\nenvelope = {radius}\n'
    )
    with pytest.raises(
        InputError, match=r"output.envelope = 1e[-+]?300: must lie between 1e-06 and 1e\+06 mm"
    ):
        load_study(path)


@pytest.mark.parametrize(("option", "value"), [("samples", 10**12), ("points", 10**9)])
def test_run_sizes_beyond_the_stated_limits_are_refused_before_work_starts(option, value):
    """summary --samples 1e12 allocated 5.5 GiB at once; --points 1e9 had no cap."""
    from robacc.propagation import MAX_POINTS, MAX_SAMPLES, MonteCarlo

    assert (MAX_SAMPLES, MAX_POINTS) == (10**10, 10**6)
    with pytest.raises(InputError, match="at most"):
        MonteCarlo(**{option: value})
