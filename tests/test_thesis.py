"""``robacc reproduce thesis``: the thesis' figures recomputed, checked against an independent port of
the thesis' own brute-force programs (tests/thesis_bruteforce.py, Appendix B.2-B.4) and against Monte
Carlo of the same first-order model.

Chapters 4 and 5 are written in full; chapter 6 for two sub-domains (the whole workspace takes about a
minute, run by ``robacc reproduce thesis``)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from robacc import thesis
from robacc.cli import main
from robacc.propagation import propagate
from robacc.report.reproduce import reproduce_thesis

sys.path.insert(0, str(Path(__file__).parent))
import thesis_bruteforce as bf

CH6 = ("horizontal", "inclined")


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("thesis")
    reproduce_thesis(d, (4, 5), quiet=True)
    reproduce_thesis(d / "ch6", (6,), quiet=True, domains=CH6)
    return d


def _read(out: Path, fig: thesis.Figure) -> np.ndarray:
    d = out / "ch6" if fig.chapter == 6 else out
    path = d / f"{fig.name}.csv"
    assert path.read_text().splitlines()[0] == "x,mixed,normal"
    return np.loadtxt(path, delimiter=",", skiprows=1)


def test_every_figure_is_written_with_the_thesis_names(out: Path) -> None:
    names = {p.stem for p in out.glob("fig*.csv")}
    assert names == {f"fig4_{i}" for i in range(3, 15)} | {f"fig5_{i}" for i in range(4, 16)}
    ch6 = {p.stem for p in (out / "ch6").glob("fig6_*.png")}
    assert ch6 == {f"fig6_{c}_{d}" for c in ("dX", "dY", "dZ", "deltaX", "deltaY", "deltaZ") for d in CH6}
    for png in out.glob("fig*.png"):
        assert png.stat().st_size > 10_000  # a real figure, not an empty canvas
    rows = json.loads((out / "figures.json").read_text())
    assert [r["figure"] for r in rows][:4] == ["fig4_3", "fig4_4", "fig4_5", "fig4_6"]
    assert rows[0]["component"] == "dX" and rows[0]["domain"] == "horizontal"
    assert rows[4]["component"] == "dY"  # 4.7: dY near horizontal


def test_figure_order_follows_the_thesis() -> None:
    figs = {f.name: f for f in thesis.figures()}
    assert (figs["fig4_6"].component, figs["fig4_6"].domain) == ("dX", "whole")
    assert (figs["fig4_7"].component, figs["fig4_7"].domain) == ("dY", "horizontal")
    assert (figs["fig5_15"].component, figs["fig5_15"].domain) == ("deltaZ", "whole")
    assert len([f for f in figs.values() if f.chapter == 6]) == 24


#: figures whose density has an integrable singularity at 0 (a coefficient passes through zero)
SINGULAR = {
    "fig4_3",
    "fig4_6",
    "fig4_9",
    "fig4_10",
    "fig5_10",
    "fig5_11",
    "fig5_6",
    "fig5_7",
    "fig6_dZ_vertical",
    "fig6_dZ_whole",
}


def _points(x: np.ndarray, name: str) -> np.ndarray:
    idx = np.linspace(15, x.size - 16, 11).astype(int)
    if name in SINGULAR:  # compared away from the singular point, as the thesis' programs allow
        half = 0.5 * (x[-1] - x[0])
        idx = idx[np.abs(x[idx] - 0.5 * (x[0] + x[-1])) > 0.3 * half]
    return idx


@pytest.mark.parametrize("fig", [f for f in thesis.figures((4,))], ids=lambda f: f.name)
def test_chapter4_against_the_ported_program_b2(out: Path, fig: thesis.Figure) -> None:
    d = _read(out, fig)
    x, mixed = d[:, 0], d[:, 1]
    peak = mixed.max()
    for i in _points(x, fig.name):
        assert bf.one_dof(x[i], fig.component, thesis.DOMAINS[fig.domain]) == pytest.approx(
            mixed[i], abs=1e-3 * peak
        )


@pytest.mark.parametrize(
    "name", ["fig5_8", "fig5_9", "fig5_10", "fig5_11", "fig6_dZ_horizontal", "fig6_dZ_inclined"]
)
def test_dy_2dof_and_dz_3dof_against_the_ported_programs_b3_b4(out: Path, name: str) -> None:
    # The ported programs are midpoint rules over (theta, theta, error) with 240 x 240 x 160 cells; their
    # own error is O(1/n) near a vanishing coefficient (it halves when n doubles), hence 1.5% of the peak.
    fig = next(f for f in thesis.figures() if f.name == name)
    d = _read(out, fig)
    x, mixed = d[:, 0], d[:, 1]
    peak = mixed.max()
    brute = bf.two_dof_dy if fig.chapter == 5 else bf.three_dof_dz
    for i in _points(x, name)[::2]:
        assert brute(x[i], thesis.DOMAINS[fig.domain]) == pytest.approx(mixed[i], abs=1.5e-2 * peak)


def test_the_ported_programs_converge_towards_robacc(out: Path) -> None:
    # Near the singular point of fig 5.10 the brute force is far off at 240 cells and closes in on
    # robacc's value as its grid is refined: robacc is the converged answer, not the coarse one.
    fig = next(f for f in thesis.figures() if f.name == "fig5_10")
    d = _read(out, fig)
    i = d.shape[0] // 2 - 40
    x, target = d[i, 0], d[i, 1]
    errs = [abs(bf.two_dof_dy(x, (75, 90), n_q=n) - target) for n in (120, 240, 480)]
    assert errs[0] > errs[1] > errs[2]


@pytest.mark.parametrize("key", [(4, "whole"), (5, "inclined"), (5, "vertical"), (6, "horizontal")], ids=str)
def test_mixed_and_normal_against_first_order_monte_carlo(out: Path, key: tuple[int, str]) -> None:
    chapter, domain = key
    n = 400_000
    band = 1.95 / np.sqrt(n)  # KS 99.9% band
    for model, column in zip(thesis.studies(chapter, domain), (1, 2), strict=True):
        mc = propagate(model, method="montecarlo", linear=True, samples=n, seed=7)
        for fig in (f for f in thesis.figures((chapter,)) if f.domain == domain):
            d = _read(out, fig)
            x, pdf = d[:, 0], d[:, column]
            dx = x[1] - x[0]
            cdf = np.cumsum(pdf) * dx  # cdf at the right edge of each cell
            edges = x + dx / 2
            r = mc[fig.component]
            ks = np.abs(cdf - r.cdf(edges))
            # Monte Carlo's cdf interpolates its histogram: at a spike (deltaX near q1 = 0) that is off
            # by up to one bin's mass. The normal model's tails beyond the 5-sigma band hold 6e-7.
            binning = float(np.diff(r.cdf_edges).max())
            assert np.nanmax(ks) < band + binning + 1e-4, (fig.name, column)


def test_figures_table_shows_the_bias_the_normal_model_misses(out: Path) -> None:
    rows = {r["figure"]: r for r in json.loads((out / "figures.json").read_text())}
    # 4.7: dY of the 1-DOF arm near horizontal: beta(2, 10) on [-0.5, 0.5] deg has mean -1/3 deg, so
    # E dY = a cos(theta) E e averaged over theta in [0, 15] deg (exactly sin(15 deg) / (15 deg)).
    expect = np.sin(np.radians(15)) / np.radians(15) * np.radians(-0.5 + 1 / 6)
    assert rows["fig4_7"]["mixed"]["mean"] == pytest.approx(expect, rel=1e-6)
    assert abs(rows["fig4_7"]["normal"]["mean"]) < 1e-12
    assert "| fig4_7 | dY (m) | horizontal |" in (out / "figures.md").read_text()


def test_cli_reproduce_one_chapter(out: Path, tmp_path: Path) -> None:
    # in process (the command line's exit status as a real process is checked in tests/cli): the
    # command writes one chapter and domain, the same bytes as reproduce_thesis for those figures
    r = CliRunner().invoke(
        main,
        ["reproduce", "thesis", "--out", str(tmp_path), "--chapter", "4", "--domain", "vertical", "--quiet"],
    )
    assert r.exit_code == 0, r.output
    written = sorted(p.name for p in tmp_path.glob("*.csv"))
    assert written == ["fig4_13.csv", "fig4_5.csv", "fig4_9.csv"]
    for name in written:
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name


@pytest.mark.parametrize("name", ["thesis3dof_all15.toml", "puma560_workspace.toml"])
def test_beyond_the_thesis_studies_against_monte_carlo(name: str) -> None:
    # The two studies the thesis could not run: exact (default rules) against first-order Monte Carlo.
    from robacc.io import load_study

    s = load_study(str(Path(__file__).resolve().parent.parent / "examples" / name))
    comps = ("dX", "dZ")
    ex = propagate(s, twin=False, components=comps)
    n = 300_000
    mc = propagate(s, method="montecarlo", linear=True, samples=n, seed=3, components=comps)
    for c in comps:
        g = np.linspace(ex[c].x[0], ex[c].x[-1], 801)
        ks = float(np.max(np.abs(ex[c].cdf(g) - mc[c].cdf(g))))
        assert ks < 1.95 / np.sqrt(n) + 1e-3, (c, ks)  # + the exact rule's own configuration error
        assert ex[c].std == pytest.approx(mc[c].std, rel=0.01)
