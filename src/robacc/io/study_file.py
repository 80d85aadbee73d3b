"""Study files (TOML): the robot, where it works, how its parameters can be wrong, what to report.

:func:`load_study` implements ``shared/spec/study-format.md`` in full; ``docs/study-format.md`` repeats
it with this project's extensions (marked there): ``q = "name"`` for a robot's named configuration,
the ``tabulated`` family, an ``empirical`` ``bandwidth``, and robot-file metadata.

Every mistake raises :class:`~robacc.exceptions.InputError` naming the file, the dotted key and the value.
Inside the returned :class:`Study` everything is SI and radians; ``study.units`` says how to print.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

from robacc import distributions as D
from robacc.exceptions import InputError
from robacc.io.robot_file import robot_from_table, units_from
from robacc.io.tables import Table, read_toml
from robacc.kinematics import COMPONENTS, SerialArm
from robacc.model import (
    DEFAULT_QUANTILES,
    ErrorModel,
    Output,
    Region,
    Regions,
    Restriction,
    Study,
    Workspace,
    parameter_index,
)
from robacc.units import Units

__all__ = ["FAMILIES", "FAMILY_KEYS", "load_study", "study_from_dict"]

#: Each family's keys, besides ``dist`` and ``mirror`` (and ``from``, ``to`` inside a region).
FAMILY_KEYS: dict[str, tuple[str, ...]] = {
    "normal": ("sigma", "mean"),
    "uniform": ("lo", "hi"),
    "beta": ("r", "s", "mean", "sigma", "lo", "hi"),
    "triangular": ("lo", "mode", "hi"),
    "fixed": ("value",),
    "empirical": ("samples", "file", "column", "bandwidth"),
    "tabulated": ("x", "density", "file", "x_column", "density_column"),
    "mixture": ("weights", "of"),
    "regions": ("by", "region"),
}
FAMILIES = tuple(FAMILY_KEYS)


def load_study(path: str | Path) -> Study:
    """Read and check a study file; paths inside it resolve relative to its folder.

    The file (docs/study-format.md) names the robot, the configuration (fixed, or uniform over
    restricted ranges: the mixture of thesis eq 3.34) and each link parameter's error distribution
    (normal, uniform, the scaled beta of thesis eqs 3.6 and 3.14-3.19, ..., or one per
    sub-workvolume); its ``[units]`` are applied here, so that the study holds m and rad.

    Parameters
    ----------
    path : str or Path
        The study file (TOML).

    Returns
    -------
    Study
        SI units (m, rad) inside; ``study.units`` are the file's, for printing.

    Raises
    ------
    InputError
        For any mistake, with one line naming the file, the dotted key and the value.

    Examples
    --------
    >>> import tempfile, pathlib, robacc
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "s.toml"
    >>> _ = p.write_text('[robot]\\nmodel = "thesis1dof"\\n[configuration]\\nq = [30]\\n'
    ...                  '[errors]\\na = { dist = "normal", sigma = 0.001 }\\n')
    >>> study = robacc.load_study(p)  # units: m and deg by default
    >>> study.errors.active, round(float(study.workspace.q[0]), 6)  # a1's error; q1 = 30 deg, in rad
    ([2], 0.523599)
    """
    p = Path(path)
    return study_from_dict(read_toml(p), file=p, base_dir=p.parent)


def study_from_dict(
    data: dict[str, Any], file: str | Path | None = None, base_dir: Path | None = None
) -> Study:
    """A study from already-parsed TOML data (what :func:`load_study` reads)."""
    top = Table(data, file)
    units = units_from(top)
    robot = robot_from_table(top.table("robot"), units, base_dir=base_dir)
    workspace = _workspace(top.table("configuration"), robot, units)
    errors = (
        _errors(top.table("errors"), robot, workspace, units, base_dir)
        if "errors" in top
        else ErrorModel(robot.n, {}, robot.parameters)
    )
    if "errors" not in top:
        top.raw("errors", None)
    output = _output(top.table("output"), units) if "output" in top else Output()
    if "output" not in top:
        top.raw("output", None)
    top.done()
    return Study(
        robot=robot,
        workspace=workspace,
        errors=errors,
        output=output,
        units=units,
        path=None if file is None else Path(file),
    )


# --- configuration -------------------------------------------------------------------------------
def _joint_kind(robot: SerialArm, j: int) -> str:
    return "angle" if robot.links[j].joint == "revolute" else "length"


def _check_limits(
    tab: Table, key: str, robot: SerialArm, j: int, value_si: float, raw: Any, u: Units
) -> None:
    lim = robot.links[j].limits
    if lim is not None and not (lim[0] - 1e-12 <= value_si <= lim[1] + 1e-12):
        kind = _joint_kind(robot, j)
        raise tab.error(
            key,
            f"joint {j + 1} lies outside its limits [{u.from_si(lim[0], kind):g}, "
            f"{u.from_si(lim[1], kind):g}] {u.angle if kind == 'angle' else u.length}",
            raw,
        )


def _workspace(tab: Table, robot: SerialArm, units: Units) -> Workspace:
    has_q, has_ranges = "q" in tab, "ranges" in tab
    if has_q == has_ranges:
        raise InputError(
            "give either q (a fixed configuration) or ranges (a random one)",
            file=tab.file,
            key="configuration",
        )
    if has_q:
        raw = tab.raw("q")
        if isinstance(raw, str):  # extension: a named configuration of the robot
            if raw not in robot.configurations:
                raise tab.error(
                    "q",
                    f"{robot.name} has no configuration of that name "
                    f"(it has {', '.join(robot.configurations) or 'none'})",
                )
            q = np.array(robot.configurations[raw])
        else:
            vals = tab.numbers("q", length=robot.n)
            q = np.array([units.to_si(v, _joint_kind(robot, j)) for j, v in enumerate(vals)])
            for j in range(robot.n):
                _check_limits(tab, "q", robot, j, q[j], raw, units)
        if "restrict" in tab:
            raise tab.error("restrict", "restrictions apply to ranges, not to a fixed q")
        tab.done()
        return Workspace.fixed(q)
    raw_ranges = tab.raw("ranges")
    if not isinstance(raw_ranges, list) or len(raw_ranges) != robot.n:
        raise tab.error("ranges", f"must be {robot.n} pairs [lo, hi], one per joint")
    ranges = np.empty((robot.n, 2))
    for j, pair in enumerate(raw_ranges):
        key = f"ranges[{j + 1}]"
        if not isinstance(pair, list) or len(pair) != 2:
            raise tab.error(key, "must be a pair [lo, hi]", pair)
        lo, hi = (tab.check_number(key, v) for v in pair)
        if lo > hi:
            raise tab.error(key, "must have lo <= hi", pair)
        kind = _joint_kind(robot, j)
        ranges[j] = units.to_si(lo, kind), units.to_si(hi, kind)
        for v in ranges[j]:
            _check_limits(tab, key, robot, j, v, pair, units)
    restrictions = []
    for rt in tab.tables("restrict", []):
        joints = _joint_list(rt, "joints", robot)
        lo, hi = rt.number("from"), rt.number("to")
        _check_angle_bounds(rt, units, lo, hi)
        rt.done()
        restrictions.append(Restriction(joints, units.to_si(lo, "angle"), units.to_si(hi, "angle")))
    tab.done()
    ws = Workspace.box(ranges, restrictions)
    if restrictions and ws.acceptance(np.random.default_rng(0), 100_000) == 0.0:
        raise InputError(
            "the restrictions leave no configurations in the ranges",
            file=tab.file,
            key="configuration.restrict",
        )
    return ws


def _joint_list(tab: Table, key: str, robot: SerialArm) -> tuple[int, ...]:
    raw = tab.raw(key)
    if (
        not isinstance(raw, list)
        or not raw
        or not all(isinstance(j, int) and not isinstance(j, bool) for j in raw)
    ):
        raise tab.error(key, "must be a list of joint numbers, e.g. [1, 2]", raw)
    for j in raw:
        if not 1 <= j <= robot.n:
            raise tab.error(key, f"joint numbers must be 1 to {robot.n}", raw)
        if robot.links[j - 1].joint != "revolute":
            raise tab.error(key, f"joint {j} is prismatic; sums are of joint angles", raw)
    if len(set(raw)) != len(raw):
        raise tab.error(key, "lists a joint twice", raw)
    return tuple(j - 1 for j in raw)


def _check_angle_bounds(tab: Table, units: Units, lo: float, hi: float) -> None:
    half = units.from_si(math.pi, "angle")
    if not -half - 1e-9 <= lo < hi <= half + 1e-9:
        raise tab.error(
            "to",
            f"needs -{half:g} <= from < to <= {half:g} {units.angle} (sums of angles are wrapped "
            f"into [-{half:g}, {half:g}))",
            [lo, hi],
        )


# --- errors --------------------------------------------------------------------------------------
def _errors(tab: Table, robot: SerialArm, ws: Workspace, units: Units, base_dir: Path | None) -> ErrorModel:
    names = robot.parameters
    entries: dict[int, Any] = {}
    top_level: dict[str, Any] = {}
    for key in list(tab.keys()):
        if key == "link":
            continue
        if key not in names:
            raise tab.error(key, f"unknown key; parameter names are {', '.join(names)}, or link")
        top_level[key] = _entry(tab, key, robot, ws, units, base_dir)
    for name, entry in top_level.items():
        for link in range(1, robot.n + 1):
            entries[parameter_index(link, name, names)] = entry
    if "link" in tab:
        links = tab.table("link")
        for key in list(links.keys()):
            if not key.isdigit() or not 1 <= int(key) <= robot.n:
                raise links.error(
                    key, f"link number must be 1 to {robot.n}: {robot.name} has {robot.n} links"
                )
            sub = links.table(key)
            for name in list(sub.keys()):
                if name not in names:
                    raise sub.error(name, f"unknown key; parameter names are {', '.join(names)}")
                entries[parameter_index(int(key), name, names)] = _entry(
                    sub, name, robot, ws, units, base_dir
                )
            sub.done()
        links.done()
    tab.done()
    # a known, exactly-zero error is the same as none
    entries = {k: e for k, e in entries.items() if not (isinstance(e, D.Fixed) and e.value == 0.0)}
    return ErrorModel(robot.n, entries, names)


def _entry(tab: Table, key: str, robot: SerialArm, ws: Workspace, units: Units, base_dir: Path | None) -> Any:
    if not isinstance(tab.data.get(key), dict):
        raise tab.error(key, 'must be a distribution table, e.g. { dist = "normal", sigma = 0.1 }')
    kind = Units.kind_of_parameter(key)
    return _distribution(tab.table(key), kind, robot, ws, units, base_dir, allow_regions=True)


def _distribution(
    tab: Table,
    kind: str,
    robot: SerialArm,
    ws: Workspace,
    units: Units,
    base_dir: Path | None,
    allow_regions: bool,
    in_region: bool = False,
) -> Any:
    family = tab.string("dist", choices=FAMILIES)
    allowed = {"dist", "mirror", *FAMILY_KEYS[family], *(("from", "to") if in_region else ())}
    for key in tab.keys():
        if key not in allowed:
            raise tab.error(key, f"unknown key; {family} takes {', '.join(FAMILY_KEYS[family])}")
    scale = units.scale(kind)
    mirror = tab.boolean("mirror", False)

    def val(key: str, default: Any = None, **kw: Any) -> float:
        return tab.number(key, **kw) * scale if default is None else tab.number(key, default, **kw) * scale

    def make(build: Any) -> D.Distribution:
        try:
            dist = build()
        except InputError as exc:
            if exc.file is not None:  # already located by a Table getter
                raise
            raise tab.error(
                exc.key or "dist", exc.message, tab.data.get(exc.key or "dist", exc.value)
            ) from None
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                spread = float(dist.var() + dist.mean() ** 2)
        except (OverflowError, ZeroDivisionError):
            spread = math.inf
        if not math.isfinite(spread) or spread > 1e100:  # a number no link parameter error can be
            raise tab.error("dist", "its values are too large to compute with (mean^2 + variance overflows)")
        return dist

    if family == "regions":
        if not allow_regions:
            raise tab.error("dist", "regions cannot be nested inside a mixture or another region")
        if mirror:
            raise tab.error("mirror", "mirror goes on each region's distribution, not on the regions")
        by = _joint_list(tab, "by", robot)
        regions = []
        for rt in tab.tables("region"):
            lo, hi = rt.number("from"), rt.number("to")
            _check_angle_bounds(rt, units, lo, hi)
            inner = _distribution(rt, kind, robot, ws, units, base_dir, allow_regions=False, in_region=True)
            regions.append(Region(units.to_si(lo, "angle"), units.to_si(hi, "angle"), inner))
        try:
            result: Any = Regions(by, tuple(regions))
        except InputError as exc:
            raise tab.error("region", exc.message) from None
        gap = result.uncovered(ws.selector_intervals(by))
        tab.done()
        if gap is not None:
            a, b = (units.from_si(v, "angle") for v in gap)
            where = f"= {a:.6g}" if gap[0] == gap[1] else f"in [{a:.6g}, {b:.6g})"
            raise tab.error(
                "region",
                f"configurations with {result.label()} {where} {units.angle} fall in no region",
                None,
            )
        return result

    if family == "normal":
        dist: D.Distribution = make(lambda: D.Normal(sigma=val("sigma"), mean=val("mean", 0.0)))
    elif family == "uniform":
        dist = make(lambda: D.Uniform(val("lo"), val("hi")))
    elif family == "beta":
        if "r" in tab or "s" in tab:
            dist = make(lambda: D.Beta(tab.number("r"), tab.number("s"), val("lo"), val("hi")))
        elif "mean" in tab or "sigma" in tab:
            dist = make(lambda: D.Beta.from_moments(val("mean"), val("sigma"), val("lo"), val("hi")))
        else:
            raise tab.error("dist", "a beta needs r, s, lo, hi or mean, sigma, lo, hi")
    elif family == "triangular":
        dist = make(lambda: D.Triangular(val("lo"), val("mode"), val("hi")))
    elif family == "fixed":
        dist = make(lambda: D.Fixed(val("value")))
    elif family == "empirical":
        if ("samples" in tab) == ("file" in tab):
            raise tab.error("dist", "an empirical distribution needs samples = [...] or file + column")
        if "samples" in tab:
            samples = np.array(tab.numbers("samples")) * scale
        else:
            samples = np.array(_csv_column(tab, base_dir, tab.string("column"))) * scale
        bw = val("bandwidth", positive=True) if "bandwidth" in tab else None
        dist = make(lambda: D.Empirical(samples, bandwidth=bw))
    elif family == "tabulated":
        if "file" in tab:
            xs = _csv_column(tab, base_dir, tab.string("x_column"))
            fs = _csv_column(tab, base_dir, tab.string("density_column"))
        else:
            xs, fs = tab.numbers("x"), tab.numbers("density")
        dist = make(lambda: D.Tabulated(np.array(xs) * scale, np.array(fs) / scale))
    elif family == "mixture":
        weights = tab.numbers("weights")
        parts = [
            _distribution(t, kind, robot, ws, units, base_dir, allow_regions=False) for t in tab.tables("of")
        ]
        dist = make(lambda: D.Mixture(weights, parts))
    else:  # pragma: no cover - FAMILIES is exhaustive
        raise tab.error("dist", "unknown family")
    tab.done()
    return D.Mirrored(dist) if mirror else dist


def _csv_column(tab: Table, base_dir: Path | None, column: str) -> list[float]:
    rel = tab.string("file")
    path = Path(rel) if base_dir is None or Path(rel).is_absolute() else base_dir / rel
    try:
        with path.open(newline="") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise tab.error("file", f"no such file: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise tab.error("file", f"cannot read {path}: {exc}") from None
    if not rows:
        raise tab.error("file", f"{path} is empty")
    header = [h.strip() for h in rows[0]]
    if column not in header:
        raise tab.error(
            "column" if "column" in tab else "x_column",
            f"{path} has no column {column!r} (it has {', '.join(header)})",
            column,
        )
    i = header.index(column)
    values = []
    for line, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        try:
            v = float(row[i])
        except (ValueError, IndexError):
            raise InputError(
                f"column {column!r} needs a number on every row",
                file=path,
                key=f"line {line}",
                value=row[i] if i < len(row) else None,
            ) from None
        if not math.isfinite(v):
            raise InputError(f"column {column!r} must be finite", file=path, key=f"line {line}", value=row[i])
        values.append(v)
    return values


# --- output --------------------------------------------------------------------------------------
def _output(tab: Table, units: Units) -> Output:
    comps = tuple(COMPONENTS)
    if "components" in tab:
        raw = tab.raw("components")
        if not isinstance(raw, list) or not raw or not all(isinstance(c, str) for c in raw):
            raise tab.error("components", f"must be a list of names from {', '.join(COMPONENTS)}")
        for c in raw:
            if c not in COMPONENTS:
                raise tab.error("components", f"unknown component {c!r}; they are {', '.join(COMPONENTS)}")
        comps = tuple(raw)
    quantiles = DEFAULT_QUANTILES
    if "quantiles" in tab:
        qs = tab.numbers("quantiles")
        if not qs or not all(0 < p < 1 for p in qs):
            raise tab.error("quantiles", "must be probabilities strictly between 0 and 1")
        quantiles = tuple(qs)
    envelope = None
    if "envelope" in tab:
        envelope = units.to_si(tab.number("envelope", positive=True), "length")
    tab.done()
    return Output(components=comps, quantiles=quantiles, envelope=envelope)
