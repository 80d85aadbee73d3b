"""The ``robacc`` command line: parse, call the library, print. Nothing is computed here.

A user's mistake (an :class:`~robacc.exceptions.InputError`) is printed as one line on stderr and exits
with status 2, without a traceback.
"""

from __future__ import annotations

import functools
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click
import numpy as np

from robacc.exceptions import InputError

__all__ = ["main"]

F = TypeVar("F", bound=Callable[..., Any])


class Interrupted(Exception):
    """SIGTERM, raised where the program is, so that cleanup runs as for Ctrl-C."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _terminate(signum: int, frame: Any) -> None:
    raise Interrupted(signum)


def _user_errors(func: F) -> F:
    """A user's mistake: one line on stderr, status 2. An interruption (Ctrl-C, SIGTERM): a line
    saying what was kept, status 128 + the signal. Files are written atomically and the finished chunks
    of a long job are kept, so nothing complete is lost and nothing incomplete looks complete."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        previous = signal.signal(signal.SIGTERM, _terminate)
        try:
            return func(*args, **kwargs)
        except InputError as exc:
            click.echo(f"robacc: error: {exc}", err=True)
            sys.exit(2)
        except (KeyboardInterrupt, Interrupted) as exc:
            signum = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
            click.echo(
                f"\nrobacc: interrupted ({signal.Signals(signum).name}); finished chunks of a map or "
                "Monte Carlo run are kept: run the same command with --resume to continue",
                err=True,
            )
            sys.exit(128 + signum)
        finally:
            signal.signal(signal.SIGTERM, previous)

    return wrapper  # type: ignore[return-value]


SCHEDULER = click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="run the chunks on Dask: 'local' (a LocalCluster on this machine) or a scheduler address "
    "like tcp://host:8786 (needs robacc[dask]); default: this process",
)
RESUME = click.option(
    "--resume",
    is_flag=True,
    help="continue an interrupted run with the same options from its finished chunks",
)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="robacc")
def main() -> None:
    """robacc: stochastic accuracy analysis of serial robot manipulators."""


def resolve_robot(spec: str, **urdf: Any) -> Any:
    """A built-in model name, or the path of a robot file (``urdf``: base, tip, form for a URDF)."""
    from robacc import models
    from robacc.io import load_robot

    if spec in models.names():
        return models.get(spec)
    path = Path(spec)
    if path.suffix.lower() in (".toml", ".urdf") or path.exists():
        return load_robot(path, **(urdf if path.suffix.lower() == ".urdf" else {}))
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
@click.option("--base", default=None, help="URDF: the base link (default the root)")
@click.option("--tip", default=None, help="URDF: the tip link (default the only leaf)")
@click.option(
    "--form",
    type=click.Choice(["links", "placements"]),
    default="links",
    show_default=True,
    help="URDF: as five-parameter links, or the URDF's joint placements",
)
@_user_errors
def show_cmd(
    robot: str, length_unit: str, angle_unit: str, base: str | None, tip: str | None, form: str
) -> None:
    """Show ROBOT's link table (a built-in model, a robot file or a URDF), its units and its source."""
    r = resolve_robot(robot, base=base, tip=tip, form=form)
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
    from robacc.io import load_fixed_errors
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
    from robacc.io import load_study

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
    from robacc.analysis.fitting import fit_by_region, format_study_toml
    from robacc.io import read_csv_columns
    from robacc.io.csv import joints_from_columns
    from robacc.report.plots import plot_fits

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
    "--method",
    type=click.Choice(["exact", "gaussian", "montecarlo"]),
    default="exact",
    show_default=True,
    help="exact: first-order model, no sampling error; gaussian: Wu's normal model; montecarlo: nonlinear",
)
SAMPLES = click.option(
    "--samples", type=click.IntRange(min=2), default=1_000_000, show_default=True, help="Monte Carlo samples"
)
SEED = click.option("--seed", type=int, default=0, show_default=True, help="random seed (Monte Carlo, QMC)")
LINEAR = click.option(
    "--linear",
    is_flag=True,
    help="with --method montecarlo: sample the first-order model instead of the nonlinear kinematics "
    "(what separates linearization error from sampling error)",
)


def _linear_needs_montecarlo(method: str, linear: bool) -> None:
    if linear and method != "montecarlo":
        raise InputError(
            f"needs --method montecarlo (the {method} method does not sample; exact is "
            "the first-order model already)",
            key="--linear",
        )


def _propagate_with_bar(
    study: Any,
    method: str,
    samples: int,
    *,
    seed: int = 0,
    linear: bool = False,
    twin: bool = True,
    points: int = 401,
    components: tuple[str, ...] | None = None,
) -> Any:
    """propagate() with the options of ``method`` only, and a progress bar on stderr (a terminal only)
    when it samples."""
    from robacc.progress import Bar
    from robacc.propagation import Exact, Gaussian, MonteCarlo, propagate

    if method == "exact":
        return propagate(study, Exact(points=points, seed=seed, twin=twin), components=components)
    if method == "gaussian":
        return propagate(study, Gaussian(points=points, seed=seed), components=components)
    with Bar(samples, "Monte Carlo") as update:
        options = MonteCarlo(samples=samples, seed=seed, linear=linear, points=points)
        return propagate(study, options, components=components, progress=update)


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
@LINEAR
@_user_errors
def pdf_cmd(
    study: str,
    component: str,
    method: str,
    points: int,
    out_file: str | None,
    samples: int,
    seed: int,
    linear: bool,
) -> None:
    """The density of one COMPONENT of STUDY as CSV (x,pdf) in the study's units."""
    from robacc._files import write_atomic
    from robacc.io import load_study
    from robacc.report.run import pdf_csv

    _linear_needs_montecarlo(method, linear)
    s = load_study(study)
    r = _propagate_with_bar(
        s, method, samples, points=points, seed=seed, linear=linear, twin=False, components=(component,)
    )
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
@LINEAR
@_user_errors
def summary_cmd(study: str, method: str, as_json: bool, samples: int, seed: int, linear: bool) -> None:
    """Mean, standard deviation and quantiles of each component (and the envelope probability)."""
    from robacc.io import load_study
    from robacc.report.run import format_table
    from robacc.report.text import json_text

    _linear_needs_montecarlo(method, linear)
    s = load_study(study)
    r = _propagate_with_bar(
        s, method, samples, seed=seed, linear=linear, twin=not as_json and method == "exact"
    )
    click.echo(json_text(r.summary()) if as_json else format_table(r), nl=not as_json)


@main.command("run")
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False))
@click.option(
    "--check", type=click.IntRange(min=0), default=0, help="also run N nonlinear Monte Carlo samples"
)
@click.option("--points", type=click.IntRange(min=3), default=401, show_default=True)
@SEED
@click.option("--quiet", is_flag=True, help="no progress bar")
@SCHEDULER
@RESUME
@click.option(
    "--chunk",
    type=click.IntRange(min=1),
    default=16,
    show_default=True,
    help="Monte Carlo blocks of 65536 samples per chunk (does not change the numbers)",
)
@_user_errors
def run_cmd(
    study: str,
    out_dir: str,
    check: int,
    points: int,
    seed: int,
    quiet: bool,
    scheduler: str | None,
    resume: bool,
    chunk: int,
) -> None:
    """Everything for STUDY: report.html, summary.json, a CSV (x, exact, gaussian) and a figure per component."""
    from robacc.io import load_study
    from robacc.report.run import run_study

    files = run_study(
        load_study(study),
        Path(out_dir),
        check=check,
        points=points,
        seed=seed,
        echo=click.echo,
        quiet=quiet,
        scheduler=scheduler,
        resume=resume,
        chunk_blocks=chunk,
    )
    click.echo(f"wrote {len(files)} files to {Path(out_dir).resolve()}/")


@main.command("demo")
@click.option("--out", "out_dir", default="demo-output", show_default=True, type=click.Path(file_okay=False))
@click.option("--check", type=click.IntRange(min=0), default=400_000, show_default=True)
@click.option("--quiet", is_flag=True, help="no progress bar")
@_user_errors
def demo_cmd(out_dir: str, check: int, quiet: bool) -> None:
    """Run robacc's main job on the built-in PUMA 560 study and write its results to OUT."""
    from importlib.resources import files

    from robacc.io import load_study
    from robacc.report.run import run_study

    path = files("robacc") / "studies" / "puma560_mixed.toml"
    study = load_study(str(path))
    click.echo(f"study: {path}\n{study.describe()}\n")
    written = run_study(study, Path(out_dir), check=check, echo=click.echo, quiet=quiet)
    click.echo(
        f"\nwrote {len(written)} files to {Path(out_dir).resolve()}/ (report.html, summary.json, a CSV and a PNG per component)"
    )


@main.command("reproduce")
@click.argument("work", type=click.Choice(["thesis"]))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False))
@click.option(
    "--chapter",
    "chapters",
    type=click.Choice(["4", "5", "6"]),
    multiple=True,
    help="only these chapters (repeatable; default all three)",
)
@click.option(
    "--domain",
    "domains",
    type=click.Choice(["horizontal", "inclined", "vertical", "whole"]),
    multiple=True,
    help="only these sub-domains (repeatable; default all four)",
)
@click.option("--points", type=click.IntRange(min=3), default=401, show_default=True)
@click.option("--quiet", is_flag=True, help="no progress bar or per-study lines")
@_user_errors
def reproduce_cmd(
    work: str, out_dir: str, chapters: tuple[str, ...], domains: tuple[str, ...], points: int, quiet: bool
) -> None:
    """Recompute the thesis' figures 4.3-4.14, 5.4-5.15 and chapter 6 (fig6_<component>_<domain>):
    a CSV (x, mixed, normal) and a PNG each, with figures.json and figures.md."""
    from robacc.report.reproduce import reproduce_thesis

    chosen = tuple(sorted(int(c) for c in chapters)) or (4, 5, 6)
    rows = reproduce_thesis(
        out_dir,
        chosen,
        points=points,
        quiet=quiet,
        echo=None if quiet else click.echo,
        domains=domains or None,
    )
    if not quiet:
        click.echo(f"wrote {2 * len(rows) + 2} files to {Path(out_dir).resolve()}/")


def _wrote(files: list[Path], out_dir: str | None) -> None:
    if files and out_dir is not None:
        click.echo(f"wrote {len(files)} files to {Path(out_dir).resolve()}/")


def parse_joints(text: str, key: str) -> list[int]:
    """``q2,q3`` or ``2,3`` to 0-based joint indices."""
    out = []
    for part in text.split(","):
        t = part.strip().lower().removeprefix("q")
        if not t.isdigit() or int(t) < 1:
            raise InputError("must be joints like q2 or q2,q3", key=key, value=text)
        out.append(int(t) - 1)
    return out


@main.command("map")
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--over", required=True, help="one or two joints to sweep, e.g. q2 or q2,q3")
@click.option(
    "--steps", type=click.IntRange(min=2), default=25, show_default=True, help="grid values per joint"
)
@click.option("--level", type=float, default=0.99865, show_default=True, help="the quantile to map")
@click.option(
    "--envelope", type=float, default=None, help="also map P(|dP| <= R), R in the study's length unit"
)
@click.option(
    "--average", is_flag=True, help="the other joints random over the study's ranges, not mid-range"
)
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False))
@click.option("--quiet", is_flag=True)
@SCHEDULER
@RESUME
@click.option(
    "--chunk",
    type=click.IntRange(min=1),
    default=8,
    show_default=True,
    help="configurations per chunk (does not change the numbers)",
)
@_user_errors
def map_cmd(
    study: str,
    over: str,
    steps: int,
    level: float,
    envelope: float | None,
    average: bool,
    out_dir: str,
    quiet: bool,
    scheduler: str | None,
    resume: bool,
    chunk: int,
) -> None:
    """Mean, std and a quantile of each component (and the envelope probability) over a grid of one or
    two joints, the others at the study's configuration, mid-range, or (--average) averaged over their
    ranges: map.csv and heat maps."""
    from robacc.io import load_study
    from robacc.report.analyses import write_map

    s = load_study(study)
    r = None if envelope is None else s.units.to_si(envelope, "length")
    files = write_map(
        s,
        parse_joints(over, "--over"),
        steps,
        Path(out_dir),
        level=level,
        envelope=r,
        quiet=quiet,
        average=average,
        scheduler=scheduler,
        resume=resume,
        chunk=chunk,
    )
    _wrote(files, out_dir)


@main.command("trajectory")
@click.argument("study", type=click.Path(dir_okay=False))
@click.option(
    "--waypoints",
    type=click.Path(dir_okay=False, exists=True),
    default=None,
    help="CSV with columns q1..qn (study units), one row per waypoint",
)
@click.option(
    "--to", "to_q", default=None, help="end of a straight joint path from the study's q, e.g. 0,30,-60"
)
@click.option("--steps", type=click.IntRange(min=2), default=50, show_default=True)
@click.option(
    "--level", type=float, default=0.9973, show_default=True, help="central probability of the band"
)
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False))
@click.option("--quiet", is_flag=True)
@_user_errors
def trajectory_cmd(
    study: str, waypoints: str | None, to_q: str | None, steps: int, level: float, out_dir: str, quiet: bool
) -> None:
    """The error distribution along a joint path: trajectory.csv and a quantile band per component."""
    from robacc.io import load_study, read_waypoints
    from robacc.report.analyses import joint_kinds, write_trajectory

    s = load_study(study)
    if (waypoints is None) == (to_q is None):
        raise InputError("give either --waypoints FILE or --to Q", key="--waypoints")
    if waypoints is not None:
        path = read_waypoints(Path(waypoints), s.robot.n, s.units, joint_kinds(s))
    else:
        if s.workspace.q is None:
            raise InputError("--to needs a study with a fixed configuration q as the start", key="--to")
        end = parse_q(str(to_q), s.robot, s.units)
        path = np.stack([np.asarray(s.workspace.q), end])
    if not 0 < level < 1:
        raise InputError("must lie strictly between 0 and 1", key="--level", value=level)
    files = write_trajectory(s, path, steps, Path(out_dir), level=level, quiet=quiet)
    _wrote(files, out_dir)


@main.command("sensitivity")
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--no-tails", is_flag=True, help="skip the quantile change (one propagation per parameter)")
@click.option("--level", type=float, default=0.99865, show_default=True)
@click.option(
    "--out", "out_dir", default=None, type=click.Path(file_okay=False), help="sensitivity.csv and bar charts"
)
@_user_errors
def sensitivity_cmd(study: str, no_tails: bool, level: float, out_dir: str | None) -> None:
    """Each parameter's share of each component's variance (its first-order Sobol index) and of its tail."""
    from robacc.io import load_study
    from robacc.report.analyses import write_sensitivity

    text, files = write_sensitivity(
        load_study(study), Path(out_dir) if out_dir else None, tails=not no_tails, level=level
    )
    click.echo(text)
    _wrote(files, out_dir)


@main.command("compensate")
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--by", default=None, help="joints whose intervals make the sub-workvolumes, e.g. q2,q3")
@click.option("--cells", type=click.IntRange(min=1), default=4, show_default=True, help="intervals per joint")
@click.option("--out", "out_dir", default=None, type=click.Path(file_okay=False))
@_user_errors
def compensate_cmd(study: str, by: str | None, cells: int, out_dir: str | None) -> None:
    """The mean error of each sub-workvolume (compensation.csv) and the accuracy before and after."""
    from robacc.io import load_study
    from robacc.report.analyses import write_compensation

    joints = tuple(parse_joints(by, "--by")) if by else None
    text, files = write_compensation(load_study(study), joints, cells, Path(out_dir) if out_dir else None)
    click.echo(text)
    _wrote(files, out_dir)


@main.command("allocate")
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--parameters", required=True, help="the parameters to tolerance, e.g. a2,d3,alpha2")
@click.option(
    "--envelope", type=float, default=None, help="radius R (study length unit) of P(|dP| <= R) >= P"
)
@click.option("--probability", type=float, default=0.9973, show_default=True)
@click.option(
    "--limit", "limit_list", multiple=True, help="3-sigma limit of a component, e.g. dZ=0.2 (repeatable)"
)
@click.option(
    "--poses",
    type=click.IntRange(min=1),
    default=12,
    show_default=True,
    help="configurations drawn from a random workspace to hold the requirement at",
)
@click.option("--out", "out_file", default=None, type=click.Path(dir_okay=False), help="allocation.json")
@_user_errors
def allocate_cmd(
    study: str,
    parameters: str,
    envelope: float | None,
    probability: float,
    limit_list: tuple[str, ...],
    poses: int,
    out_file: str | None,
) -> None:
    """The cheapest normal tolerances (cost sum 1 / sigma) that meet an accuracy requirement."""
    from robacc._files import write_atomic
    from robacc.analysis.tolerance import allocate
    from robacc.io import load_study
    from robacc.model import ErrorModel
    from robacc.report.text import json_text

    s = load_study(study)
    names = [p.strip() for p in parameters.split(",") if p.strip()]
    idx = list(ErrorModel.from_names(s.robot.n, dict.fromkeys(names, None), s.robot.parameters).entries)  # type: ignore[arg-type]
    limits = {}
    for item in limit_list:
        comp, _, value = item.partition("=")
        try:
            v = float(value)
        except ValueError:
            raise InputError("must be COMPONENT=VALUE", key="--limit", value=item) from None
        limits[comp.strip()] = s.units.to_si(v, s.units.kind_of_component(comp.strip()))
    env = None if envelope is None else (s.units.to_si(envelope, "length"), probability)
    a = allocate(s, idx, envelope=env, limits=limits, poses=poses)
    u = s.units
    for label, sig in a.sigmas.items():
        kind = u.kind_of_parameter(label.rstrip("0123456789"))
        click.echo(
            f"  {label:<8} sigma = {u.from_si(sig, kind):.4g} {u.of_parameter(label.rstrip('0123456789'))}"
        )
    if a.worst_probability is not None:
        click.echo(
            f"verified: worst P(|dP| <= {envelope:g} {u.length}) = {a.worst_probability:.6f} over "
            f"{a.configurations.shape[0]} configurations (required {probability:g})"
        )
    for comp, v in a.worst_three_sigma.items():
        click.echo(
            f"verified: worst 3 std of {comp} = {u.from_si(v, u.kind_of_component(comp)):.4g} {u.of_component(comp)}"
        )
    click.echo("requirement met" if a.success else "requirement NOT met: " + a.message)
    if out_file:
        write_atomic(
            out_file,
            json_text(
                {
                    "sigmas": {
                        k: u.from_si(v, u.kind_of_parameter(k.rstrip("0123456789")))
                        for k, v in a.sigmas.items()
                    },
                    "cost": a.cost,
                    "worst_probability": a.worst_probability,
                    "success": a.success,
                    "optimal": a.optimal,
                    "units": {"length": u.length, "angle": u.angle},
                }
            ),
        )
    if not a.success:
        sys.exit(1)


@main.command("iso9283")
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--centre", required=True, help="cube centre x,y,z in the base frame (study length unit)")
@click.option("--edge", type=float, required=True, help="cube edge length (study length unit)")
@click.option("--samples", type=click.IntRange(min=100), default=200_000, show_default=True)
@click.option(
    "--linear", is_flag=True, help="sample the first-order model instead of the nonlinear kinematics"
)
@SEED
@click.option("--out", "out_file", default=None, type=click.Path(dir_okay=False), help="iso9283.json")
@_user_errors
def iso9283_cmd(
    study: str, centre: str, edge: float, samples: int, linear: bool, seed: int, out_file: str | None
) -> None:
    """Predicted ISO 9283 pose accuracy AP and repeatability RP at the test-cube poses P1-P5."""
    from robacc._files import write_atomic
    from robacc.analysis.iso9283 import iso9283
    from robacc.io import load_study
    from robacc.report.text import json_text

    s = load_study(study)
    u = s.units
    try:
        c = np.array([u.to_si(float(v), "length") for v in centre.split(",")])
    except ValueError:
        raise InputError("must be three numbers x,y,z", key="--centre", value=centre) from None
    if c.shape != (3,):
        raise InputError("must be three numbers x,y,z", key="--centre", value=centre)
    poses = iso9283(s, c, u.to_si(edge, "length"), samples=samples, seed=seed, linear=linear)
    click.echo(
        f"ISO 9283 figures PREDICTED from the error model ({'first-order' if linear else 'nonlinear'} Monte "
        f"Carlo, {samples:,} samples per pose), not measured; {u.length}"
    )
    click.echo("pose        x          y          z         AP        RP")
    rows = []
    for p in poses:
        x, y, z = (u.from_si(v, "length") for v in p.position)
        ap, rp = u.from_si(p.ap, "length"), u.from_si(p.rp, "length")
        click.echo(f"{p.name:<4} {x:10.4g} {y:10.4g} {z:10.4g} {ap:9.4g} {rp:9.4g}")
        rows.append(
            {
                "pose": p.name,
                "position": [x, y, z],
                "AP": ap,
                "RP": rp,
                "AP_xyz": [u.from_si(v, "length") for v in p.ap_xyz],
                "l_mean": u.from_si(p.l_mean, "length"),
                "S_l": u.from_si(p.l_std, "length"),
                "AP_standard_error": u.from_si(p.ap_se, "length"),
                "RP_standard_error": u.from_si(p.rp_se, "length"),
            }
        )
    if out_file:
        write_atomic(
            out_file,
            json_text(
                {
                    "predicted": True,
                    "samples": samples,
                    "linear": linear,
                    "poses": rows,
                    "units": {"length": u.length, "angle": u.angle},
                }
            ),
        )


@main.command("calibrate")
@click.argument("robot")
@click.argument("measurements", type=click.Path(dir_okay=False, exists=True))
@click.option(
    "--out", "out_file", required=True, type=click.Path(dir_okay=False), help="the corrected robot file"
)
@click.option("--length-unit", type=click.Choice(["m", "mm"]), default="m", show_default=True)
@click.option("--angle-unit", type=click.Choice(["deg", "rad"]), default="deg", show_default=True)
@click.option(
    "--report", "report_file", default=None, type=click.Path(dir_okay=False), help="calibration.json"
)
@_user_errors
def calibrate_cmd(
    robot: str, measurements: str, out_file: str, length_unit: str, angle_unit: str, report_file: str | None
) -> None:
    """Identify ROBOT's geometric errors from MEASUREMENTS.csv (q1..qn, x, y, z) and write the corrected robot."""
    from robacc._files import write_atomic
    from robacc.analysis.calibration import calibrate
    from robacc.io import read_measurements, robot_to_toml
    from robacc.report.analyses import calibration_summary
    from robacc.report.text import json_text
    from robacc.units import Units

    arm = resolve_robot(robot)
    u = Units(length_unit, angle_unit)
    kinds = ["angle" if r else "length" for r in arm.revolute]
    q, p = read_measurements(Path(measurements), arm.n, u, kinds)
    cal = calibrate(arm, q, p)
    info = calibration_summary(cal, u)
    click.echo(
        f"{q.shape[0]} measured positions; {cal.rank} of {arm.n_parameters} parameter combinations identifiable"
    )
    click.echo(
        f"RMS |dP|: before {info['rms_before']:.4g} {u.length}, after {info['rms_after']:.4g} {u.length} "
        f"(noise sigma {info['noise_sigma']:.3g} {u.length})"
    )
    click.echo(
        f"position error left by the calibration (propagated covariance), RMS over the poses: "
        f"{info['remaining_position_std_rms']:.3g} {u.length}"
    )
    for combo in cal.unidentifiable:
        click.echo(f"  not identifiable (held at zero): {combo}")
    write_atomic(out_file, robot_to_toml(cal.robot, u, comment=f"{cal.robot.source}\nby robacc calibrate"))
    if report_file:
        write_atomic(report_file, json_text(info))
    click.echo(f"wrote {Path(out_file).resolve()}")


if __name__ == "__main__":  # pragma: no cover
    main()
