"""The ``robacc`` command line: parse, call the library, print. Nothing is computed here.

A user's mistake (an :class:`~robacc.exceptions.InputError`) is printed as one line on stderr and exits
with status 2, without a traceback.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click
import numpy as np

from robacc.exceptions import InputError

F = TypeVar("F", bound=Callable[..., Any])


def _user_errors(func: F) -> F:
    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except InputError as exc:
            click.echo(f"robacc: error: {exc}", err=True)
            sys.exit(2)

    return wrapper  # type: ignore[return-value]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="robacc")
def main() -> None:
    """robacc: stochastic accuracy analysis of serial robot manipulators."""


def resolve_robot(spec: str) -> Any:
    """A built-in model name, or the path of a robot file."""
    from robacc import models
    from robacc.robotfile import load_robot

    if spec in models.names():
        return models.get(spec)
    path = Path(spec)
    if path.suffix.lower() == ".toml" or path.exists():
        return load_robot(path)
    raise InputError(
        f"not a built-in model nor a robot file; built-in models are {', '.join(models.names())}",
        key="ROBOT",
        value=spec,
    )


@main.command("models")
def models_cmd() -> None:
    """List the built-in robot models."""
    from robacc import models

    for name in models.names():
        robot = models.get(name)
        kinds = "".join("R" if j == "revolute" else "P" for j in (lk.joint for lk in robot.links))
        click.echo(f"{name:<12} {robot.n} joints ({kinds})  {robot.source.split(';')[0][:70]}")


@main.command("show")
@click.argument("robot")
@click.option("--length-unit", type=click.Choice(["m", "mm"]), default="m", show_default=True)
@click.option("--angle-unit", type=click.Choice(["deg", "rad"]), default="deg", show_default=True)
@_user_errors
def show_cmd(robot: str, length_unit: str, angle_unit: str) -> None:
    """Show ROBOT's link table (a built-in model or a robot file), its units and its source."""
    r = resolve_robot(robot)
    click.echo(f"{r.name} ({r.n} joints)")
    click.echo(r.table(length_unit, angle_unit))
    for label, m in (("base", r.base), ("tool", r.tool)):
        if not np.allclose(m, np.eye(4)):
            scaled = m.copy()
            scaled[:3, 3] *= 1000.0 if length_unit == "mm" else 1.0
            click.echo(
                f"{label} [{length_unit}] =\n{np.array2string(scaled, precision=5, suppress_small=True)}"
            )
    if r.configurations:
        click.echo("configurations:")
        for key, q in r.configurations.items():
            vals = [
                v
                * (180 / np.pi if (lk.joint == "revolute" and angle_unit == "deg") else 1.0)
                * (1000.0 if (lk.joint == "prismatic" and length_unit == "mm") else 1.0)
                for v, lk in zip(q, r.links, strict=True)
            ]
            click.echo(f"  {key:<10} [{', '.join(f'{v:g}' for v in vals)}]")
    if r.source:
        click.echo(f"source: {r.source}")


def parse_q(text: str, robot: Any, units: Any) -> np.ndarray:
    """Joint values from ``"30,30,30"`` (file units) or a named configuration of the robot."""
    if text in robot.configurations:
        return np.array(robot.configurations[text])
    try:
        vals = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise InputError(
            "must be numbers separated by commas, or a named configuration "
            f"({', '.join(robot.configurations) or 'none defined'})",
            key="--q",
            value=text,
        ) from None
    if len(vals) != robot.n:
        raise InputError(f"{robot.name} has {robot.n} joints, got {len(vals)} values", key="--q", value=text)
    if not all(np.isfinite(vals)):
        raise InputError("joint values must be finite", key="--q", value=text)
    kinds = ["angle" if lk.joint == "revolute" else "length" for lk in robot.links]
    return np.array([units.to_si(v, k) for v, k in zip(vals, kinds, strict=True)])


@main.command("pose-error")
@click.argument("robot")
@click.option(
    "--q",
    "q_text",
    required=True,
    help="joint values, e.g. 30,30,30 (errors file units), or a configuration name",
)
@click.option(
    "--errors",
    "errors_file",
    required=True,
    type=click.Path(dir_okay=False),
    help="TOML file of fixed parameter errors",
)
@_user_errors
def pose_error_cmd(robot: str, q_text: str, errors_file: str) -> None:
    """First-order and exact pose errors for fixed parameter errors (thesis program B.1)."""
    from robacc.fixed_errors import load_fixed_errors
    from robacc.kinematics import COMPONENTS, pose_error
    from robacc.units import Units

    r = resolve_robot(robot)
    errors, units = load_fixed_errors(errors_file, r)
    q = parse_q(q_text, r, units)
    res = pose_error(r, q, errors)
    click.echo(f"{r.name} at q = {q_text}  (errors from {errors_file})")
    click.echo(f"{'component':<10} {'unit':<5} {'first-order':>14} {'nonlinear':>14} {'difference':>12}")
    for i, c in enumerate(COMPONENTS):
        kind = Units.kind_of_component(c)
        lin, non = units.from_si(res.linear[i], kind), units.from_si(res.nonlinear[i], kind)
        click.echo(f"{c:<10} {units.of_component(c):<5} {lin:>14.6g} {non:>14.6g} {non - lin:>12.3g}")


@main.command("check")
@click.argument("study", type=click.Path(dir_okay=False))
@_user_errors
def check_cmd(study: str) -> None:
    """Read and check STUDY, and say what it describes."""
    from robacc.study import load_study

    s = load_study(study)
    click.echo(f"{study}: ok")
    click.echo(s.describe())


@main.command("fit")
@click.argument("samples", type=click.Path(dir_okay=False))
@click.option("--column", required=True, help="the column of measured errors")
@click.option("--by", "by", default=None, help="selector columns, summed, e.g. q1,q2 (joint angles)")
@click.option(
    "--regions", "edges", default=None, help="region edges of the selector, e.g. -90,-75,-15,15,75,90"
)
@click.option("--lo", type=float, default=None, help="known lower bound of the error (else estimated)")
@click.option("--hi", type=float, default=None, help="known upper bound of the error (else estimated)")
@click.option("--method", type=click.Choice(["moments", "mle"]), default="moments", show_default=True)
@click.option("--target", default="errors.link.N.theta", show_default=True, help="the study key to print")
@click.option("--unit", default="deg", show_default=True, help="unit of the errors, for the figure's axes")
@click.option(
    "--plot", "plot_path", default=None, type=click.Path(dir_okay=False), help="goodness-of-fit figure (PNG)"
)
@_user_errors
def fit_cmd(
    samples: str,
    column: str,
    by: str | None,
    edges: str | None,
    lo: float | None,
    hi: float | None,
    method: str,
    target: str,
    unit: str,
    plot_path: str | None,
) -> None:
    """Fit a beta to measured errors in SAMPLES.csv, one per region, and print study-file syntax."""
    from robacc.fitting import (
        fit_by_region,
        format_study_toml,
        joints_from_columns,
        plot_fits,
        read_csv_columns,
    )

    if (by is None) != (edges is None):
        raise InputError("--by and --regions go together", key="--by" if by is None else "--regions")
    by_cols = [c.strip() for c in by.split(",")] if by else []
    data = read_csv_columns(samples, [column, *by_cols])
    selector = sum(data[c] for c in by_cols) if by_cols else None
    edge_values = None
    if edges is not None:
        try:
            edge_values = [float(v) for v in edges.split(",")]
        except ValueError:
            raise InputError("must be numbers separated by commas", key="--regions", value=edges) from None
    fits = fit_by_region(data[column], selector, edge_values, lo=lo, hi=hi, method=method)
    joints = joints_from_columns(by_cols) if by_cols else None
    click.echo(f"# fitted by robacc fit ({method}) from {samples}, column {column}; paste into a study file")
    click.echo(format_study_toml(fits, target, joints))
    if plot_path:
        out = plot_fits(fits, plot_path, f"{Path(samples).name}: {column}", unit)
        click.echo(f"# goodness-of-fit figure: {out}")


METHOD = click.option(
    "--method", type=click.Choice(["exact", "gaussian", "montecarlo"]), default="exact", show_default=True,
    help="exact: first-order model, no sampling error; gaussian: Wu's normal model; montecarlo: nonlinear",
)  # fmt: skip
SAMPLES = click.option(
    "--samples", type=click.IntRange(min=2), default=1_000_000, show_default=True, help="Monte Carlo samples"
)
SEED = click.option("--seed", type=int, default=0, show_default=True, help="random seed (Monte Carlo, QMC)")


@main.command("pdf")
@click.argument("study", type=click.Path(dir_okay=False))
@click.option(
    "--component", required=True, type=click.Choice(["dX", "dY", "dZ", "deltaX", "deltaY", "deltaZ"])
)
@METHOD
@click.option("--points", type=click.IntRange(min=3), default=201, show_default=True)
@click.option(
    "--out", "out_file", type=click.Path(dir_okay=False), default=None, help="CSV file (default: stdout)"
)
@SAMPLES
@SEED
@_user_errors
def pdf_cmd(
    study: str, component: str, method: str, points: int, out_file: str | None, samples: int, seed: int
) -> None:
    """The density of one COMPONENT of STUDY as CSV (x,pdf) in the study's units."""
    from robacc.propagation import propagate
    from robacc.report.files import write_atomic
    from robacc.report.run import pdf_csv
    from robacc.study import load_study

    s = load_study(study)
    r = propagate(s, method, points=points, samples=samples, seed=seed, twin=False, components=(component,))
    text = pdf_csv(r, component, s.units)
    if out_file:
        write_atomic(out_file, text)
    else:
        click.echo(text, nl=False)


@main.command("summary")
@click.argument("study", type=click.Path(dir_okay=False))
@METHOD
@click.option("--json", "as_json", is_flag=True, help="print the spec's JSON object")
@SAMPLES
@SEED
@_user_errors
def summary_cmd(study: str, method: str, as_json: bool, samples: int, seed: int) -> None:
    """Mean, standard deviation and quantiles of each component (and the envelope probability)."""
    from robacc.propagation import propagate
    from robacc.report.files import json_text
    from robacc.report.run import format_table
    from robacc.study import load_study

    s = load_study(study)
    r = propagate(s, method, samples=samples, seed=seed, twin=not as_json and method == "exact")
    click.echo(json_text(r.summary()) if as_json else format_table(r), nl=not as_json)


@main.command("run")
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False))
@click.option(
    "--check", type=click.IntRange(min=0), default=0, help="also run N nonlinear Monte Carlo samples"
)
@click.option("--points", type=click.IntRange(min=3), default=401, show_default=True)
@SEED
@_user_errors
def run_cmd(study: str, out_dir: str, check: int, points: int, seed: int) -> None:
    """Everything for STUDY: summary.json, a CSV (x, exact, gaussian) and a figure per component."""
    from robacc.report.run import run_study
    from robacc.study import load_study

    files = run_study(
        load_study(study), Path(out_dir), check=check, points=points, seed=seed, echo=click.echo
    )
    click.echo(f"wrote {len(files)} files to {Path(out_dir).resolve()}/")


@main.command("demo")
@click.option("--out", "out_dir", default="demo-output", show_default=True, type=click.Path(file_okay=False))
@click.option("--check", type=click.IntRange(min=0), default=400_000, show_default=True)
@_user_errors
def demo_cmd(out_dir: str, check: int) -> None:
    """Run robacc's main job on the built-in PUMA 560 study and write its results to OUT."""
    from importlib.resources import files

    from robacc.report.run import run_study
    from robacc.study import load_study

    path = files("robacc") / "studies" / "puma560_mixed.toml"
    study = load_study(str(path))
    click.echo(f"study: {path}\n{study.describe()}\n")
    written = run_study(study, Path(out_dir), check=check, echo=click.echo)
    click.echo(
        f"\nwrote {len(written)} files to {Path(out_dir).resolve()}/ (summary.json, a CSV and a PNG per component)"
    )


if __name__ == "__main__":  # pragma: no cover
    main()
