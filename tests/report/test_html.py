"""report.html in a real browser: headless Chromium (Debian's chromium, installed by `make test`)
loads the page, finds the expected elements, logs no console errors, and its screenshot is not blank."""

from __future__ import annotations

import shutil
import subprocess
from importlib.resources import files
from pathlib import Path

import pytest

from robacc.io import load_study
from robacc.report.run import run_study

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-dev-shm-usage",
    "--no-first-run",
    "--allow-file-access-from-files",
]


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run")
    study = load_study(str(files("robacc") / "studies" / "puma560_mixed.toml"))
    run_study(study, out, check=50_000, echo=lambda _: None, quiet=True)
    return out / "report.html"


def test_report_is_self_contained(report: Path) -> None:
    text = report.read_text()
    assert "<script" not in text and "http://" not in text and "https://" not in text
    assert text.count('src="data:image/png;base64,') == 6
    for anchor in (
        'id="study"',
        'id="robot"',
        'id="components"',
        'id="envelope"',
        'id="figures"',
        'id="run"',
    ):
        assert anchor in text
    assert "mean (Monte Carlo)" in text and "puma560" in text
    # the Monte Carlo check's figures come with their standard errors: 6 means, 6 stds, the envelope
    assert text.count(" +- ") == 13


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed (make test installs it)")
def test_report_in_headless_chromium(report: Path, tmp_path: Path) -> None:
    url = report.resolve().as_uri()
    dom = subprocess.run(
        [CHROMIUM, *FLAGS, "--enable-logging=stderr", "--v=0", "--dump-dom", url],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert dom.returncode == 0, dom.stderr[-2000:]
    html = dom.stdout
    assert html.count("<img") == 6 and html.count('<table class="components">') == 1
    rows = html.split('<table class="components">')[1].split("</table>")[0].count("<tr>")
    assert rows == 1 + 6  # the header and one row per component
    console = [line for line in dom.stderr.splitlines() if "CONSOLE" in line]
    assert not [line for line in console if "error" in line.lower() or "uncaught" in line.lower()], console
    shot = tmp_path / "shot.png"
    r = subprocess.run(
        [CHROMIUM, *FLAGS, "--window-size=1280,1600", f"--screenshot={shot}", url],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert r.returncode == 0 and shot.exists(), r.stderr[-2000:]
    from matplotlib import image

    pixels = image.imread(shot)[..., :3]
    assert pixels.std() > 0.05  # text, tables and figures, not a blank page
    assert (pixels.mean(axis=2) < 0.5).mean() > 0.005  # some dark ink
