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
