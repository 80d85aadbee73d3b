"""Progress bars for long work: tqdm on a terminal, silent otherwise or with ``quiet``."""

from __future__ import annotations

import shutil
import sys
from collections.abc import Callable, Iterable, Iterator
from typing import TypeVar

__all__ = ["Bar", "progress"]

T = TypeVar("T")


def progress(
    items: Iterable[T], *, total: int | None = None, desc: str = "", quiet: bool = False
) -> Iterator[T]:
    """Iterate over ``items`` with a progress bar on stderr when it is a terminal and not ``quiet``."""
    if quiet or not sys.stderr.isatty():
        yield from items
        return
    from tqdm import tqdm

    yield from tqdm(
        items,
        total=total,
        desc=desc,
        unit="step",
        leave=False,
        file=sys.stderr,
        ncols=_width(),
        ascii=_ascii(),
    )


def _width() -> int:
    """The terminal's width, 80 where it reports none (a bare pseudo-terminal reports 0)."""
    return shutil.get_terminal_size((80, 20)).columns or 80


def _ascii() -> bool:
    """Plain ASCII bars where the terminal cannot encode tqdm's block characters (tqdm would
    otherwise fail to write and silently switch itself off)."""
    return not (sys.stderr.encoding or "").lower().replace("-", "").startswith("utf")


class Bar:
    """A counting progress bar (``with Bar(total, "Monte Carlo") as update: update(n)``), silent off a
    terminal or with ``quiet``."""

    def __init__(self, total: int, desc: str = "", *, quiet: bool = False, unit: str = "sample") -> None:
        self._bar = None
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm

            self._bar = tqdm(
                total=total,
                desc=desc,
                unit=unit,
                unit_scale=True,
                leave=False,
                file=sys.stderr,
                ncols=_width(),
                ascii=_ascii(),
            )

    def __enter__(self) -> Callable[[int], None]:
        return self.update

    def update(self, n: int) -> None:
        if self._bar is not None:
            self._bar.update(n)

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.close()
