"""Golden check for the re-layout (issue 15): every example study gives byte-identical CSV and JSON
through the command line before and after a move. The files under tests/golden/ were written by the
code as it stood before the move (``ROBACC_WRITE_GOLDEN=1 pytest tests/test_golden.py`` writes them
anew, for a change that is meant to change the numbers); a timing key (``seconds``) is the one thing
left out of the comparison, since it is not a result."""

from __future__ import annotations

import difflib
import json
import os
from pathlib import Path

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
        if text != golden:
            diff = difflib.unified_diff(
                golden.splitlines(), text.splitlines(), "golden", "now", n=0, lineterm=""
            )
            pytest.fail(f"{folder.name}/{name} differs from the golden file:\n" + "\n".join(list(diff)[:12]))
