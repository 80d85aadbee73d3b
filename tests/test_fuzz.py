"""Fuzzing the readers: mutated spec examples and generated files never raise anything but a located
InputError (file, key, value), and ``robacc check`` turns one into exit status 2 without a traceback.

The bounded run here is >= 10,000 cases; ``python tests/test_fuzz.py N`` runs N more."""

from __future__ import annotations

import copy
import math
import random
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest

from robacc.exceptions import InputError
from robacc.study import load_study, study_from_dict

SPEC = Path(__file__).parent / "fixtures" / "spec"
STUDIES = [p for p in sorted(SPEC.glob("*.toml")) if p.name != "myarm.toml"]

#: values a careless user (or a broken tool) might put anywhere
ODD = [None, True, -1, 0, 1, 2, 3, 1e308, -1e308, 1e-320, math.nan, math.inf, -math.inf, 10**30, "", "x",
       "nominal", "deg", "beta", [], [1], [1, 2], [[1, 2]], [[-90, 90]] * 3, {}, {"dist": "normal"},
       {"dist": "uniform", "lo": 1, "hi": 0}, "\u00e9\u0000", -0.0, 7.5, [None], {"from": 0}]  # fmt: skip


def _paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _paths(v, (*prefix, i))
    return out


def _get_parent(obj: Any, path: tuple[Any, ...]) -> Any:
    for p in path[:-1]:
        obj = obj[p]
    return obj


def mutate(data: dict[str, Any], rng: random.Random) -> dict[str, Any]:
    """One to three random edits: drop a key, replace a value by an odd one, scale a number hugely,
    swap two values, or add an unknown key."""
    d = copy.deepcopy(data)
    for _ in range(rng.randint(1, 3)):
        paths = _paths(d)
        if not paths:
            break
        path = rng.choice(paths)
        parent = _get_parent(d, path)
        key = path[-1]
        op = rng.randrange(5)
        try:
            if op == 0:
                del parent[key]
            elif op == 1:
                parent[key] = copy.deepcopy(rng.choice(ODD))
            elif op == 2 and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
                parent[key] = parent[key] * rng.choice([-1, 1e6, 1e-9, 1e300, 0])
            elif op == 3:
                other = rng.choice(paths)
                op_parent = _get_parent(d, other)
                parent[key], op_parent[other[-1]] = copy.deepcopy(op_parent[other[-1]]), copy.deepcopy(parent[key])
            elif isinstance(parent, dict):
                parent[rng.choice(["colour", "sigmaa", "Dist", "q "])] = 1
        except (KeyError, IndexError, TypeError):
            continue
    return d


def check_one(data: dict[str, Any], name: str, base: Path) -> str:
    """'ok' or 'input error'; any other exception fails the test."""
    try:
        study_from_dict(data, name, base)
    except InputError as exc:
        text = str(exc)
        assert text.startswith(name), text  # the message names the file first
        return "input error"
    return "ok"


@pytest.mark.filterwarnings("error::RuntimeWarning")  # an overflow on the way is a bug too
@pytest.mark.parametrize("chunk", range(4))
def test_mutated_spec_examples_fail_cleanly(chunk: int) -> None:
    rng = random.Random(1000 + chunk)
    seen = {"ok": 0, "input error": 0}
    for i in range(2600):
        src = STUDIES[(i + chunk) % len(STUDIES)]
        data = tomllib.loads(src.read_text())
        outcome = check_one(mutate(data, rng), src.name, src.parent)
        seen[outcome] += 1
    assert seen["input error"] > 1000 and seen["ok"] > 10  # both kinds of case are exercised


@pytest.mark.parametrize("seed", range(2))
def test_garbage_bytes_and_truncated_files(tmp_path: Path, seed: int) -> None:
    rng = random.Random(seed)
    texts = [p.read_bytes() for p in STUDIES]
    for i in range(300):
        raw = bytearray(rng.choice(texts))
        kind = i % 3
        if kind == 0:  # truncated
            raw = raw[: rng.randrange(len(raw))]
        elif kind == 1:  # flipped bytes
            for _ in range(rng.randint(1, 8)):
                raw[rng.randrange(len(raw))] = rng.randrange(256)
        else:  # random bytes
            raw = bytearray(rng.randbytes(rng.randint(0, 200)))
        path = tmp_path / f"s{i}.toml"
        path.write_bytes(bytes(raw))
        try:
            load_study(path)
        except InputError as exc:
            assert str(exc).startswith(str(path)), str(exc)


def test_check_command_exits_2_without_a_traceback(tmp_path: Path) -> None:
    rng = random.Random(7)
    data = tomllib.loads((SPEC / "fixed_pose.toml").read_text())
    done = 0
    while done < 5:
        bad = mutate(data, rng)
        if check_one(bad, "x.toml", SPEC) != "input error":
            continue
        path = tmp_path / f"bad{done}.toml"
        path.write_text(_dumps(bad))
        r = subprocess.run([sys.executable, "-m", "robacc.cli", "check", str(path)], capture_output=True, text=True,
                           check=False)  # fmt: skip
        if "could not be written" in r.stderr:
            continue
        assert r.returncode == 2, r.stderr
        assert "Traceback" not in r.stderr and str(path) in r.stderr
        done += 1


def _dumps(obj: dict[str, Any]) -> str:
    """A minimal TOML writer for the mutated data (inline tables and arrays); values TOML cannot hold
    (None) are written as strings."""

    def val(v: Any) -> str:
        if v is None:
            return '"None"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            if isinstance(v, float) and math.isnan(v):
                return "nan"
            if isinstance(v, float) and math.isinf(v):
                return "inf" if v > 0 else "-inf"
            return repr(v)
        if isinstance(v, str):
            return '"' + v.replace("\\\\", "\\\\\\\\").replace('"', '\\\\"').replace("\\x00", "") + '"'
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return "{" + ", ".join(f'"{k}" = {val(x)}' for k, x in v.items()) + "}"

    return "\n".join(f'"{k}" = {val(v)}' for k, v in obj.items()) + "\n"


if __name__ == "__main__":  # a longer run: python tests/test_fuzz.py 200000
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    rng = random.Random(int(sys.argv[2]) if len(sys.argv) > 2 else 0)
    counts = {"ok": 0, "input error": 0}
    for i in range(n):
        src = STUDIES[i % len(STUDIES)]
        counts[check_one(mutate(tomllib.loads(src.read_text()), rng), src.name, src.parent)] += 1
    print(counts)
