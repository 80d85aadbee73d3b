"""``robacc calibrate`` and ``fit``: from measurements to a corrected robot, and to error distributions."""

from __future__ import annotations

from pathlib import Path

import click

from robacc.cli._common import parse_numbers, resolve_robot, user_errors
from robacc.exceptions import InputError

__all__ = ["calibrate_cmd", "fit_cmd"]


@click.command("calibrate")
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
@user_errors
def calibrate_cmd(
    robot: str, measurements: str, out_file: str, length_unit: str, angle_unit: str, report_file: str | None
) -> None:
    """Identify ROBOT's geometric errors from MEASUREMENTS.csv (q1..qn, x, y, z) and write the corrected robot."""
    from robacc._files import write_atomic
    from robacc.analysis.calibration import calibrate
    from robacc.io import read_measurements, robot_to_toml
    from robacc.report.text import calibration_summary, calibration_text, json_text
    from robacc.units import Units

    arm = resolve_robot(robot)
    u = Units(length_unit, angle_unit)
    kinds = ["angle" if r else "length" for r in arm.revolute]
    q, p = read_measurements(Path(measurements), arm.n, u, kinds)
    cal = calibrate(arm, q, p)
    info = calibration_summary(cal, u)
    click.echo(calibration_text(cal, info, u, q.shape[0]))
    write_atomic(out_file, robot_to_toml(cal.robot, u, comment=f"{cal.robot.source}\nby robacc calibrate"))
    if report_file:
        write_atomic(report_file, json_text(info))
    click.echo(f"wrote {Path(out_file).resolve()}")


@click.command("fit")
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
@user_errors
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
    edge_values = None if edges is None else parse_numbers(edges, "--regions")
    fits = fit_by_region(data[column], selector, edge_values, lo=lo, hi=hi, method=method)
    joints = joints_from_columns(by_cols) if by_cols else None
    click.echo(f"# fitted by robacc fit ({method}) from {samples}, column {column}; paste into a study file")
    click.echo(format_study_toml(fits, target, joints))
    if plot_path:
        out = plot_fits(fits, plot_path, f"{Path(samples).name}: {column}", unit)
        click.echo(f"# goodness-of-fit figure: {out}")
