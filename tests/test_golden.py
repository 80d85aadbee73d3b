"""Golden check for the re-layout (issue 15): every example study gives the same CSV and JSON through
the command line before and after a move. The files under tests/golden/ were written by the code as it
stood before the move (``ROBACC_WRITE_GOLDEN=1 pytest tests/test_golden.py`` writes them anew, for a
change that is meant to change the numbers); a timing key (``seconds``) is left out, since it is not
a result.

Text, keys, headers and row counts must be identical, and every number equal to within 1e-11 of the
largest magnitude in its CSV column or JSON component entry. Not byte for byte: in a process whose
numba cache was cold (every CI run), the Gaussian twin's density over a random configuration differs in
its last bits (6e-16 of its peak, the exact density not at all) from a process that loaded the
kernels from the cache. It comes from the characteristic-function lattice kernel
(``mixture_cf_lattice_kernel``, compiled with ``parallel`` and ``fastmath``): freshly compiled and loaded
from the cache, it rounds the all-normal (Gaussian twin) sums differently; with either option off the two
agree. With the history of the run that wrote the files, the outputs are byte-identical (checked when
they were written and after each move)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from robacc.cli import main

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).resolve().parent / "golden"
STUDIES = sorted(
    p
    for p in [
        *ROOT.glob("examples/*.toml"),
        *ROOT.glob("src/robacc/studies/*.toml"),
        *ROOT.glob("tests/fixtures/spec/*.toml"),
    ]
    if "[errors" in p.read_text()  # a study, not a robot file
)
WRITE = os.environ.get("ROBACC_WRITE_GOLDEN") == "1"


def _without_timings(text: str) -> str:
    """JSON text with every key that starts with ``seconds`` removed, re-serialized as robacc does."""

    def strip(node: object) -> object:
        if isinstance(node, dict):
            return {k: strip(v) for k, v in node.items() if not k.startswith("seconds")}
        if isinstance(node, list):
            return [strip(v) for v in node]
        return node

    return json.dumps(strip(json.loads(text)), indent=2)


TOL = 1e-11  # of the largest magnitude in a CSV column or a JSON component entry


def _numbers(node: object) -> list[float]:
    if isinstance(node, bool) or node is None or isinstance(node, str):
        return []
    if isinstance(node, int | float):
        return [float(node)]
    values = node.values() if isinstance(node, dict) else node
    return [x for v in values for x in _numbers(v)]  # type: ignore[union-attr]


def _same_json(golden: object, now: object, scale: float, where: str) -> list[str]:
    """Where ``now`` differs from ``golden``: structure and text exactly, numbers to TOL * scale; a
    component's entry (its mean, std, quantiles, ...) sets the scale of the numbers inside it."""
    if isinstance(golden, dict) and isinstance(now, dict):
        if list(golden) != list(now):
            return [f"{where}: keys {list(golden)} != {list(now)}"]
        out = []
        for k in golden:
            inner = scale
            if where.endswith("components") or where == "":
                inner = max([abs(x) for x in _numbers(golden[k])], default=0.0) or scale
            out += _same_json(golden[k], now[k], inner, f"{where}/{k}")
        return out
    if isinstance(golden, list) and isinstance(now, list):
        if len(golden) != len(now):
            return [f"{where}: {len(golden)} items != {len(now)}"]
        return [
            d
            for i, (g, n) in enumerate(zip(golden, now, strict=True))
            for d in _same_json(g, n, scale, f"{where}[{i}]")
        ]
    if isinstance(golden, int | float) and isinstance(now, int | float) and not isinstance(golden, bool):
        ok = abs(float(golden) - float(now)) <= TOL * max(scale, abs(float(golden)))
        return [] if ok else [f"{where}: {golden!r} != {now!r}"]
    return [] if golden == now else [f"{where}: {golden!r} != {now!r}"]


def _same_csv(golden: str, now: str) -> list[str]:
    g_lines, n_lines = golden.splitlines(), now.splitlines()
    if g_lines[:1] != n_lines[:1] or len(g_lines) != len(n_lines):
        return [f"header or row count: {g_lines[:1]} {len(g_lines)} != {n_lines[:1]} {len(n_lines)}"]
    g = np.array([[float(v) for v in line.split(",")] for line in g_lines[1:]])
    n = np.array([[float(v) for v in line.split(",")] for line in n_lines[1:]])
    scale = np.abs(g).max(axis=0) if g.size else np.zeros(0)
    bad = np.abs(g - n) > TOL * np.maximum(scale, 1e-300)
    return [f"row {i + 2}, column {j + 1}: {g[i, j]!r} != {n[i, j]!r}" for i, j in np.argwhere(bad)[:5]]


def _outputs(study: Path, tmp: Path) -> dict[str, str]:
    """What the CLI writes for ``study``: summary --json, pdf --component dX, and run's CSV and JSON."""
    runner = CliRunner()
    out: dict[str, str] = {}
    r = runner.invoke(main, ["summary", str(study), "--json"], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    out["summary.json"] = _without_timings(r.stdout)
    r = runner.invoke(
        main, ["pdf", str(study), "--component", "dX", "--out", str(tmp / "pdf.csv")], catch_exceptions=False
    )
    assert r.exit_code == 0, r.output
    out["pdf-dX.csv"] = (tmp / "pdf.csv").read_text()
    r = runner.invoke(main, ["run", str(study), "--out", str(tmp / "run"), "--quiet"], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    for f in sorted((tmp / "run").iterdir()):
        if f.suffix == ".csv":
            out[f"run-{f.name}"] = f.read_text()
        elif f.suffix == ".json":
            out[f"run-{f.name}"] = _without_timings(f.read_text())
    return out


@pytest.mark.parametrize("study", STUDIES, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_cli_outputs_are_byte_identical_to_the_golden_files(study, tmp_path):
    folder = GOLDEN / f"{study.parent.name}-{study.stem}"
    outputs = _outputs(study, tmp_path)
    if WRITE:
        folder.mkdir(parents=True, exist_ok=True)
        for name, text in outputs.items():
            (folder / name).write_text(text)
    stored = sorted(p.name for p in folder.iterdir())
    assert sorted(outputs) == stored
    for name, text in outputs.items():
        golden = (folder / name).read_text()
        if name.endswith(".json"):
            diffs = _same_json(json.loads(golden), json.loads(text), 0.0, "")
        else:
            diffs = _same_csv(golden, text)
        assert not diffs, f"{folder.name}/{name} differs from the golden file: " + "; ".join(diffs[:5])


def test_the_comparison_catches_a_change_in_the_twelfth_digit():
    """The tolerance is not vacuous: a density value or a quantile moved by 1e-10 of its scale fails."""
    csv = "x,pdf\n0.0,1.0\n1.0,2.0\n"
    assert _same_csv(csv, csv) == []
    assert _same_csv(csv, "x,pdf\n0.0,1.0\n1.0,2.0000000002\n")
    summary = {"components": {"dX": {"mean": 1.0, "std": 2.0, "quantiles": {"0.5": 1e-17}}}}
    moved = {"components": {"dX": {"mean": 1.0, "std": 2.0, "quantiles": {"0.5": 2e-10}}}}
    assert _same_json(summary, summary, 0.0, "") == []
    assert _same_json(summary, moved, 0.0, "")
