"""robacc fit: per-region beta fits, printed in study-file syntax that loads as it is."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from robacc.cli import main
from robacc.distributions import Beta, Uniform
from robacc.io import load_study
from robacc.model import Regions, parameter_index


def measured(tmp_path: Path, n: int = 4000) -> Path:
    """Synthetic joint-2 errors of a planar arm: beta(2, 10) near horizontal, beta(2, 4) between,
    uniform near vertical (the thesis' assumptions, 5.3), by the link's absolute angle q1 + q2."""
    rng = np.random.default_rng(11)
    q1, q2 = rng.uniform(-90, 90, n), rng.uniform(-90, 90, n)
    s = np.mod(q1 + q2 + 180, 360) - 180
    flat, mid, up = (
        d.sample(rng, n) for d in (Beta(2, 10, -0.5, 0.5), Beta(2, 4, -0.5, 0.5), Uniform(-0.5, 0.5))
    )
    err = np.where(np.abs(s) < 15, flat, np.where(np.abs(s) < 75, mid, up))
    path = tmp_path / "joint2.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["q1", "q2", "err"])
        w.writerows(zip(q1, q2, err, strict=True))
    return path


def test_fit_prints_a_pasteable_regions_table(tmp_path: Path) -> None:
    data = measured(tmp_path)
    fig = tmp_path / "fit.png"
    result = CliRunner().invoke(
        main,
        [
            "fit",
            str(data),
            "--column",
            "err",
            "--by",
            "q1,q2",
            "--regions",
            "-180,-75,-15,15,75,180",
            "--lo",
            "-0.5",
            "--hi",
            "0.5",
            "--target",
            "errors.link.2.theta",
            "--plot",
            str(fig),
        ],
    )
    assert result.exit_code == 0, result.output
    assert fig.stat().st_size > 20_000
    study = tmp_path / "study.toml"
    study.write_text(
        '[robot]\nmodel = "thesis2dof"\n[configuration]\nranges = [[-90, 90], [-90, 90]]\n' + result.stdout
    )
    regions = load_study(study).errors.entries[parameter_index(2, "theta")]
    assert isinstance(regions, Regions) and regions.by == (0, 1)
    fitted = [(r.dist.r, r.dist.s) for r in regions.regions]  # type: ignore[attr-defined]
    # beta(2, 10) in [-15, 15) and beta(2, 4) in the 15-75 bands; near-uniform beyond 75 deg.
    assert fitted[2] == pytest.approx((2, 10), rel=0.2)
    assert fitted[1] == pytest.approx((2, 4), rel=0.2) and fitted[3] == pytest.approx((2, 4), rel=0.2)
    assert fitted[0] == pytest.approx((1, 1), rel=0.2) and fitted[4] == pytest.approx((1, 1), rel=0.2)


def test_fit_without_regions_and_its_mistakes(tmp_path: Path) -> None:
    data = measured(tmp_path, 500)
    ok = CliRunner().invoke(main, ["fit", str(data), "--column", "err"])
    assert ok.exit_code == 0 and 'dist = "beta"' in ok.stdout
    for args, message in [
        (["--column", "error"], "no such column"),
        (["--column", "err", "--by", "q1"], "go together"),
        (["--column", "err", "--by", "q1", "--regions", "0,-10"], "increasing"),
        (["--column", "err", "--by", "q1", "--regions", "-90,-89.99"], "at least 3"),
    ]:
        bad = CliRunner().invoke(main, ["fit", str(data), *args])
        assert bad.exit_code == 2, args
        assert message in bad.stderr
