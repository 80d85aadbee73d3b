"""Built-in robot models, stored as robot files (TOML) beside this module, each citing its source.

Examples
--------
>>> from robacc import models
>>> "puma560" in models.names()
True
>>> models.get("thesis2dof").n
2
"""

from __future__ import annotations

from functools import cache
from importlib.resources import files

from robacc.kinematics import SerialArm

__all__ = ["get", "names"]


def names() -> list[str]:
    """Names of the built-in models, sorted."""
    return sorted(p.name[: -len(".toml")] for p in files(__name__).iterdir() if p.name.endswith(".toml"))


@cache
def get(name: str) -> SerialArm:
    """The built-in model ``name`` (see :func:`names`); raises KeyError for an unknown one."""
    from robacc.robotfile import load_robot

    if name not in names():
        raise KeyError(name)
    return load_robot(str(files(__name__) / f"{name}.toml"))
