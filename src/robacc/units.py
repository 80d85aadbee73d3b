"""Units at the file and command-line edge: a study or robot file declares them, the API uses SI.

Lengths are "m" (default) or "mm"; angles "deg" (default) or "rad". :class:`Units` converts a link
parameter, a joint value or an error component between file units and SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from robacc.exceptions import InputError

__all__ = ["Units"]

_LENGTH = {"m": 1.0, "mm": 1e-3}
_ANGLE = {"rad": 1.0, "deg": math.pi / 180.0}


@dataclass(frozen=True)
class Units:
    """A pair of units for lengths and angles.

    Examples
    --------
    >>> u = Units("mm", "deg")
    >>> u.to_si(90.0, "angle"), u.to_si(1000.0, "length")
    (1.5707963267948966, 1.0)
    >>> u.of_component("deltaX"), u.of_parameter("a")
    ('deg', 'mm')
    """

    length: str = "m"
    angle: str = "deg"

    def __post_init__(self) -> None:
        if self.length not in _LENGTH:
            raise InputError("length unit must be 'm' or 'mm'", key="units.length", value=self.length)
        if self.angle not in _ANGLE:
            raise InputError("angle unit must be 'deg' or 'rad'", key="units.angle", value=self.angle)

    def scale(self, kind: str) -> float:
        """SI value of one file unit of ``kind`` ("length" or "angle")."""
        return _LENGTH[self.length] if kind == "length" else _ANGLE[self.angle]

    def to_si(self, value: Any, kind: str) -> Any:
        """``value`` (a number or an array) in SI units."""
        return value * self.scale(kind)

    def from_si(self, value: Any, kind: str) -> Any:
        """``value`` (a number or an array) from SI into these units."""
        return value / self.scale(kind)

    @staticmethod
    def kind_of_parameter(name: str) -> str:
        """ "length" for d and a (and a placement's x, y, z), "angle" for theta, alpha and beta (and
        roll, pitch, yaw)."""
        return "length" if name in ("d", "a", "x", "y", "z") else "angle"

    @staticmethod
    def kind_of_component(name: str) -> str:
        """ "length" for dX, dY, dZ; "angle" for deltaX, deltaY, deltaZ."""
        return "length" if name.startswith("d") and not name.startswith("delta") else "angle"

    def of_parameter(self, name: str) -> str:
        return self.length if self.kind_of_parameter(name) == "length" else self.angle

    def of_component(self, name: str) -> str:
        return self.length if self.kind_of_component(name) == "length" else self.angle

    def of_joint(self, joint: str) -> str:
        return self.angle if joint == "revolute" else self.length
