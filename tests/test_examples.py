"""examples/: every study file is read; the URDF example runs end to end and its exact answer agrees
with Monte Carlo through the nonlinear kinematics. The commands run in this process (a real process's
exit status is checked in tests/cli). (The thesis and PUMA examples run in test_thesis.py
and test_analysis.py.)"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from robacc import models
from robacc.cli import main
from robacc.io import load_study
from robacc.propagation import propagate

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.name)
def test_every_example_study_is_read(path):
    run = CliRunner().invoke(main, ["check", str(path)], catch_exceptions=False)
    assert run.exit_code == 0, run.stderr
    assert run.stdout.startswith(f"{path}: ok")


def test_the_urdf_example_is_the_ur5_and_runs(tmp_path):
    s = load_study(EXAMPLES / "ur5_urdf_placements.toml")
    ur5 = models.get("ur5")
    q = np.random.default_rng(0).uniform(-3, 3, size=(50, 6))
    np.testing.assert_allclose(s.robot.fkine(q), ur5.fkine(q), atol=1e-12)
    run = CliRunner().invoke(
        main,
        [
            "run",
            str(EXAMPLES / "ur5_urdf_placements.toml"),
            "--out",
            str(tmp_path),
            "--check",
            "200000",
            "--quiet",
        ],
        catch_exceptions=False,
    )
    assert run.exit_code == 0, run.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary["components"]) == {"dX", "dY", "dZ", "deltaX", "deltaY", "deltaZ"}
    exact = propagate(s, twin=False)
    mc = propagate(s, "montecarlo", samples=200_000, seed=0)
    for c, e in exact.components.items():
        m = mc[c]
        x = np.linspace(e.x[0], e.x[-1], 400)
        assert float(np.abs(e.cdf(x) - np.interp(x, m.edges, m.cdf_edges)).max()) < 1.95 / np.sqrt(200_000), c
