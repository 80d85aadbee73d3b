"""Progress reporting: callbacks count every sample; bars stay off pipes and with --quiet."""

from __future__ import annotations

import io
import sys
from importlib.resources import files
from pathlib import Path

from robacc.io import load_study
from robacc.progress import Bar, progress
from robacc.propagation import propagate

PUMA = str(files("robacc") / "studies" / "puma560_mixed.toml")


def test_monte_carlo_reports_every_sample() -> None:
    seen: list[int] = []
    propagate(
        load_study(PUMA),
        "montecarlo",
        samples=150_000,
        components=("dX",),
        progress=seen.append,
        chunk_blocks=1,
    )
    assert seen == [65_536, 65_536, 150_000 - 2 * 65_536]  # one call per chunk, here one block of 65,536
    seen.clear()
    propagate(
        load_study(PUMA),
        "montecarlo",
        samples=150_000,
        components=("dX",),
        progress=seen.append,
        chunk_blocks=16,
    )
    assert seen == [150_000]  # one chunk of 16 blocks
    seen.clear()
    propagate(load_study(PUMA), "montecarlo", samples=150_000, components=("dX",), progress=seen.append)
    assert seen == [65_536, 65_536, 150_000 - 2 * 65_536]  # in process, one chunk: a call per block


def test_exact_reports_every_component() -> None:
    seen: list[int] = []
    s = load_study(PUMA)
    propagate(s, progress=seen.append)  # with its Gaussian twin
    assert sum(seen) == 2 * len(s.output.components)


def test_bars_are_silent_off_a_terminal(capsys) -> None:  # type: ignore[no-untyped-def]
    assert list(progress(range(3), total=3, desc="x")) == [0, 1, 2]
    with Bar(10, "y") as update:
        update(10)
    assert capsys.readouterr().err == ""


class _Terminal(io.StringIO):
    encoding = "utf-8"

    def isatty(self) -> bool:
        return True


def test_run_shows_a_bar_on_a_terminal_and_not_with_quiet(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from robacc.report.run import run_study

    for quiet in (False, True):
        term = _Terminal()
        monkeypatch.setattr(sys, "stderr", term)
        run_study(load_study(PUMA), tmp_path, check=200_000, echo=lambda _: None, quiet=quiet)
        monkeypatch.undo()
        shown = term.getvalue()
        assert ("Monte Carlo check" in shown) is not quiet, shown[:200]
        if not quiet:
            assert "/200k" in shown  # the bar counts samples against the requested total


def test_summary_and_pdf_show_a_monte_carlo_bar_on_a_terminal(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from robacc.cli.study import propagate_with_bar

    shown = {}
    for method in ("montecarlo", "exact"):
        term = _Terminal()
        monkeypatch.setattr(sys, "stderr", term)
        propagate_with_bar(load_study(PUMA), method, 150_000, twin=False)
        monkeypatch.undo()
        shown[method] = term.getvalue()
    assert "Monte Carlo" in shown["montecarlo"] and "/150k" in shown["montecarlo"], shown["montecarlo"][:200]
    assert shown["exact"] == ""  # no sampling, no bar
