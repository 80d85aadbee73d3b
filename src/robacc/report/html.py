"""``report.html``: one self-contained page per ``robacc run``: the study, the robot's table, a table
per component (exact vs Gaussian, and Monte Carlo when checked), the figures embedded, the envelope
probability, versions and timings. No scripts, no external resources: it opens anywhere, offline."""

from __future__ import annotations

import base64
import html
import platform
from importlib.metadata import version
from pathlib import Path
from typing import Any

from robacc.model import Study

__all__ = ["report_html"]

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 70em; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 1.6em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.6em 0; } td, th { padding: 0.2em 0.7em; text-align: right; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; } tr:nth-child(even) td { background: #fafafa; }
pre { background: #f6f6f6; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
figure { display: inline-block; margin: 0.5em; } figure img { max-width: 32em; border: 1px solid #ddd; }
.note { color: #555; font-size: 0.9em; }
"""


def _table(header: list[str], rows: list[list[Any]], cls: str = "") -> str:
    head = "".join(f'<th class="{"l" if i == 0 else ""}">{html.escape(h)}</th>' for i, h in enumerate(header))

    def cells(r: list[Any]) -> str:
        return "".join(
            f'<td class="{"l" if i == 0 else ""}">{html.escape(_fmt(v))}</td>' for i, v in enumerate(r)
        )

    body = "".join(f"<tr>{cells(r)}</tr>" for r in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return "" if v is None else str(v)


def _with_se(figures: dict[str, Any] | None, key: str) -> str | None:
    """A sampled figure as 'value +- standard error' (its JSON's ``standard_error``)."""
    if not figures or figures.get(key) is None:
        return None
    se = figures.get("standard_error")
    se = se.get(key) if isinstance(se, dict) else se
    return _fmt(figures[key]) + (f" +- {se:.2g}" if isinstance(se, float) else "")


def _image(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    name = html.escape(path.stem)
    return f'<figure><img alt="{name}" src="data:image/png;base64,{data}"><figcaption>{name}</figcaption></figure>'


def report_html(study: Study, summary: dict[str, Any], figures: list[Path], seconds: float) -> str:
    """The page's text, from the study, the run's summary (``summary.json``'s content) and figures."""
    u = study.units
    parts = [
        f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>robacc report: '
        f"{html.escape(study.robot.name)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>robacc report: {html.escape(study.robot.name)}</h1>",
    ]
    src = f" from {html.escape(str(study.path))}" if study.path else ""
    parts.append(
        f'<p class="note">Accuracy analysis{src}. Lengths in {u.length}, angles in {u.angle}. Exact: the '
        "first-order model without sampling error; Gaussian: every error replaced by a normal of the "
        "same mean and variance (Wu).</p>"
    )
    parts.append('<h2 id="study">Study</h2><pre>' + html.escape(study.describe()) + "</pre>")
    parts.append(
        '<h2 id="robot">Robot</h2><pre>' + html.escape(study.robot.table(u.length, u.angle)) + "</pre>"
    )
    parts.append('<h2 id="components">Components</h2>')
    gauss = summary.get("gaussian", {})
    comparison = summary.get("comparison", {})
    mc = summary.get("montecarlo", {}).get("components", {})
    rows = []
    levels: list[str] = []
    for name, comp in summary["components"].items():
        q = comp.get("quantiles", {})
        levels = sorted(q, key=float)
        lo, hi = (levels[0], levels[-1]) if levels else ("", "")
        g = gauss.get(name, {})
        gq = g.get("quantiles", {})
        rows.append(
            [
                name,
                u.of_component(name),
                comp.get("mean"),
                g.get("mean"),
                comp.get("std"),
                g.get("std"),
                q.get(lo),
                gq.get(lo),
                q.get(hi),
                gq.get(hi),
                comparison.get(name, {}).get("ks"),
                _with_se(mc.get(name), "mean"),
                _with_se(mc.get(name), "std"),
            ]
        )
    lo_label, hi_label = (levels[0], levels[-1]) if levels else ("", "")
    parts.append(
        _table(
            [
                "component",
                "unit",
                "mean",
                "mean (Gaussian)",
                "std",
                "std (Gaussian)",
                f"q {lo_label}",
                f"q {lo_label} (Gaussian)",
                f"q {hi_label}",
                f"q {hi_label} (Gaussian)",
                "KS exact vs Gaussian",
                "mean (Monte Carlo)",
                "std (Monte Carlo)",
            ],
            rows,
            "components",
        )
    )
    env = summary.get("envelope")
    if env:
        parts.append('<h2 id="envelope">Envelope</h2>')
        row = [
            f"{env.get('radius')} {u.length}",
            env.get("probability"),
            env.get("error"),
            _with_se(summary.get("montecarlo", {}).get("envelope"), "probability"),
        ]
        parts.append(_table(["radius", "P(|dP| <= radius)", "error", "Monte Carlo"], [row], "envelope"))
    if figures:
        parts.append(
            '<h2 id="figures">Figures</h2><div class="figures">'
            + "".join(_image(p) for p in figures)
            + "</div>"
        )
    versions = {p: _version(p) for p in ("robacc", "numpy", "scipy", "numba", "matplotlib")}
    parts.append('<h2 id="run">Run</h2>')
    parts.append(
        _table(
            ["item", "value"],
            [
                ["total time [s]", seconds],
                ["python", platform.python_version()],
                ["machine", platform.machine()],
                *[[k, v] for k, v in versions.items()],
            ],
            "run",
        )
    )
    parts.append("</body></html>\n")
    return "\n".join(parts)


def _version(package: str) -> str:
    try:
        return version(package)
    except Exception:
        return "not installed"
