"""URDF robots: written from the built-in models and read back, a real URDF against its maker's DH
table, the placement chain's error Jacobian against finite differences, safe parsing, studies."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import robacc
from robacc import models
from robacc.cli import main
from robacc.exceptions import InputError
from robacc.io import load_study
from robacc.io.urdf import load_urdf, robot_to_urdf
from robacc.kinematics import Chain, Joint, Robot, pose_error, transform_from_xyz_rpy
from robacc.kinematics._reference import fkine_numpy


def _example_robot_data(rel: str) -> Path:
    """A URDF shipped by the PyPI package example-robot-data (a test dependency)."""
    for f in importlib.metadata.files("example-robot-data") or []:
        if str(f).endswith(rel):
            return Path(str(f.locate()))
    raise FileNotFoundError(rel)


def _random_q(arm: robacc.kinematics.SerialArm, rng: np.random.Generator, m: int = 64) -> np.ndarray:
    lim = np.where(np.isfinite(arm.limits), arm.limits, [-1.0, 1.0])
    return rng.uniform(lim[:, 0], lim[:, 1], size=(m, arm.n))


@pytest.mark.parametrize("name", models.names())
@pytest.mark.parametrize("form", ["links", "placements"])
def test_round_trip_of_every_built_in_model(tmp_path, name, form):
    robot = models.get(name)
    path = tmp_path / f"{name}.urdf"
    path.write_text(robot_to_urdf(robot))
    arm = robacc.load_robot(path, form=form)
    assert isinstance(arm, Robot if form == "links" else Chain)
    assert arm.n == robot.n
    assert np.array_equal(arm.revolute, robot.revolute)
    np.testing.assert_allclose(arm.limits, robot.limits, atol=1e-15)
    q = _random_q(robot, np.random.default_rng(1))
    np.testing.assert_allclose(arm.fkine(q), robot.fkine(q), atol=1e-12)


def test_the_link_form_of_a_one_link_arm_is_its_table(tmp_path):
    """Frame N goes to the tip: the thesis' 1-DOF arm comes back as a1 = 1 m, nothing else."""
    path = tmp_path / "one.urdf"
    path.write_text(robot_to_urdf(models.get("thesis1dof")))
    np.testing.assert_allclose(load_urdf(path).params, models.get("thesis1dof").params, atol=1e-15)


def test_a_real_urdf_matches_its_makers_dh_table():
    """example-robot-data's panda.urdf (link0 to link8, the flange) against Franka's published
    modified-DH table (our built-in panda): same poses, same limits."""
    path = _example_robot_data("panda_description/urdf/panda.urdf")
    panda = models.get("panda")
    q = _random_q(panda, np.random.default_rng(2), 200)
    for form in ("links", "placements"):
        arm = load_urdf(path, base="panda_link0", tip="panda_link8", form=form)
        np.testing.assert_allclose(arm.fkine(q), panda.fkine(q), atol=1e-12)
        np.testing.assert_allclose(arm.limits, panda.limits, atol=1e-12)


def test_a_real_urdf_with_branches_needs_a_tip():
    path = _example_robot_data("panda_description/urdf/panda.urdf")
    with pytest.raises(InputError, match="several leaf links") as err:
        load_urdf(path)
    assert err.value.key == "tip"
    arm = load_urdf(path, tip="panda_hand_tcp")  # fixed joints fold into the tool
    assert arm.n == 7


def _random_chain(rng: np.random.Generator) -> Chain:
    kinds = ["revolute", "revolute", "prismatic", "revolute", "revolute"]
    joints = [
        Joint(k, tuple(rng.normal(size=3) * 0.3), tuple(rng.normal(size=3)), tuple(rng.normal(size=3)))
        for k in kinds
    ]
    return Chain.from_joints(
        joints,
        base=transform_from_xyz_rpy([0.1, 0.2, 0.3], [0.3, -0.2, 1.0]),
        tool=transform_from_xyz_rpy([0.05, 0, 0.1], [0.1, 0.2, 0.3]),
    )


def test_placement_jacobian_against_finite_differences_of_the_exact_kinematics():
    rng = np.random.default_rng(3)
    chain = _random_chain(rng)
    for q in rng.normal(size=(4, chain.n)):
        jac = chain.error_jacobian(q)
        h = 1e-6
        num = np.empty_like(jac)
        for k in range(chain.n_parameters):
            e = np.zeros(chain.n_parameters)
            e[k] = h
            num[:, k] = (pose_error(chain, q, e).nonlinear - pose_error(chain, q, -e).nonlinear) / (2 * h)
        np.testing.assert_allclose(jac, num, atol=1e-8)


def test_compiled_chain_kinematics_equal_the_numpy_reference():
    rng = np.random.default_rng(6)
    chain = _random_chain(rng)
    q = rng.normal(size=(7, chain.n))
    tables = chain.params + rng.normal(size=(7, chain.n, 6)) * 0.01
    np.testing.assert_allclose(chain.fkine(q, tables), fkine_numpy(chain, q, tables), atol=1e-14)
    np.testing.assert_allclose(chain.fkine(q[:3, None, :]), fkine_numpy(chain, q[:3, None, :]), atol=1e-14)
    assert chain.fkine(q[0]).shape == (4, 4)
    with pytest.raises(InputError, match="q needs shape"):
        chain.fkine(q[:, :2])


def test_placement_jacobian_at_gimbal_lock_and_batches():
    rng = np.random.default_rng(4)
    chain = Chain.from_joints(
        [Joint(rpy=(0.3, np.pi / 2, -0.2), xyz=(0.1, 0, 0.2)), Joint(xyz=(0.4, 0, 0))],
        tool=transform_from_xyz_rpy([0.3, 0, 0]),
    )
    q = rng.normal(size=(3, 2))
    jac = chain.error_jacobian(q)
    assert jac.shape == (3, 6, 12)
    for i in range(3):
        np.testing.assert_allclose(jac[i], chain.error_jacobian(q[i]), atol=1e-15)
        e = np.zeros(12)
        e[4] = 1e-7  # pitch of joint 1, at pitch = 90 deg
        lin = pose_error(chain, q[i], e)
        np.testing.assert_allclose(lin.linear, lin.nonlinear, atol=1e-12)


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_entities_and_dtds_are_refused(tmp_path):
    secret = _write(tmp_path / "secret.txt", "password")
    bombs = {
        "laughs": '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;&a;">]>'
        '<robot name="&b;"><link name="l"/></robot>',
        "external": f'<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file://{secret}">]>'
        '<robot name="&x;"><link name="l"/></robot>',
        "dtd": '<?xml version="1.0"?><!DOCTYPE robot SYSTEM "http://example.com/robot.dtd"><robot name="r"/>',
    }
    for name, text in bombs.items():
        with pytest.raises(InputError, match="refused") as err:
            load_urdf(_write(tmp_path / f"{name}.urdf", text))
        assert err.value.file == str(tmp_path / f"{name}.urdf")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("not xml at all", "not well-formed XML"),
        ('<?xml version="1.0"?><robot name="r"><link name="a"/></robot', "not well-formed XML"),
        ('<xacro:robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="r"/>', "xacro"),
        (
            '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="floating"><parent link="a"/>'
            '<child link="b"/></joint></robot>',
            "floating",
        ),
        (
            '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="fixed"><parent link="a"/>'
            '<child link="b"/></joint></robot>',
            "no moving joint",
        ),
        (
            '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/>'
            "</joint></robot>",
            "not a valid URDF",
        ),
    ],
)
def test_malformed_urdf_gets_a_message_naming_the_file(tmp_path, text, match):
    path = _write(tmp_path / "bad.urdf", text)
    with pytest.raises(InputError, match=match) as err:
        load_urdf(path)
    assert str(path) in str(err.value)


def test_unknown_links_are_named(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(robot_to_urdf(models.get("thesis2dof")))
    with pytest.raises(InputError, match="no link named 'hand'") as err:
        load_urdf(path, tip="hand")
    assert err.value.key == "tip"
    with pytest.raises(InputError, match="not an ancestor"):
        load_urdf(path, base="link2", tip="link1")
    assert load_urdf(path, base="link1").n == 1  # a sub-chain


STUDY = """
[units]
length = "mm"
angle = "deg"

[robot]
file = "urdf/arm.urdf"
base = "base_link"
tip = "tool0"
form = "{form}"

[configuration]
q = [20, -40, 30, 10, 50, -20]

[errors]
{errors}
"""


def _urdf_study(tmp_path: Path, form: str, errors: str) -> Path:
    (tmp_path / "urdf").mkdir(exist_ok=True)
    (tmp_path / "urdf" / "arm.urdf").write_text(robot_to_urdf(models.get("puma560")))
    study = tmp_path / "study.toml"
    study.write_text(STUDY.format(form=form, errors=errors))
    return study


def test_a_study_names_a_urdf_relative_to_itself(tmp_path):
    path = _urdf_study(tmp_path, "links", 'theta = { dist = "normal", sigma = 0.01 }')
    s = load_study(path)
    assert isinstance(s.robot, Robot) and s.robot.n == 6
    np.testing.assert_allclose(
        s.robot.fkine(s.workspace.q), models.get("puma560").fkine(s.workspace.q), atol=1e-12
    )


def test_placement_errors_propagate_exactly_and_match_monte_carlo(tmp_path):
    """Errors on a URDF's origins: the exact density against Monte Carlo of the nonlinear kinematics
    (small errors, so first order holds), within the KS band."""
    errors = (
        'x = { dist = "uniform", lo = -0.05, hi = 0.05 }\n'
        'yaw = { dist = "normal", sigma = 0.01 }\n'
        '[errors.link.2]\npitch = { dist = "beta", r = 2, s = 5, lo = -0.02, hi = 0.03 }\n'
    )
    s = load_study(_urdf_study(tmp_path, "placements", errors))
    assert isinstance(s.robot, Chain)
    assert s.errors.label(s.errors.active[-1]) == "yaw6"
    from robacc.propagation import propagate

    exact = propagate(s, "exact", components=("dX", "dY", "deltaZ"))
    mc = propagate(s, "montecarlo", samples=200_000, seed=5, components=("dX", "dY", "deltaZ"))
    for c in ("dX", "dY", "deltaZ"):
        e, m = exact.components[c], mc.components[c]
        x = np.linspace(e.x[0], e.x[-1], 400)
        ks = float(np.abs(e.cdf(x) - np.interp(x, m.edges, m.cdf_edges)).max())
        assert ks < 1.95 / np.sqrt(200_000), (c, ks)
        assert abs(e.mean - m.mean) < 4.5 * m.error["standard_error"]["mean"]


def test_placement_study_key_errors(tmp_path):
    with pytest.raises(InputError, match="unknown key; parameter names are x, y, z, roll, pitch, yaw") as err:
        load_study(_urdf_study(tmp_path, "placements", 'theta = { dist = "normal", sigma = 0.01 }'))
    assert err.value.key == "errors.theta"
    with pytest.raises(InputError, match="must be one of") as err:
        load_study(_urdf_study(tmp_path, "dh", 'x = { dist = "normal", sigma = 0.01 }'))
    assert err.value.key == "robot.form"


def test_cli_reports_a_urdf_mistake_with_status_2(tmp_path):
    path = _urdf_study(tmp_path, "links", 'theta = { dist = "normal", sigma = 0.01 }')
    (tmp_path / "urdf" / "arm.urdf").write_text('<!DOCTYPE r [<!ENTITY a "b">]><robot name="&a;"/>')
    run = CliRunner().invoke(main, ["summary", str(path), "--json"], catch_exceptions=False)
    assert run.exit_code == 2
    assert "Traceback" not in run.stderr
    assert "arm.urdf" in run.stderr and "refused" in run.stderr
