"""Atomic file writes: a reader (or a crash) never sees a half-written file under the final name."""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = ["csv_text", "json_text"]


def csv_text(header: Sequence[str], columns: Iterable[Any]) -> str:
    """CSV with a header row; numbers with 12 significant digits."""
    rows = [",".join(header)]
    for row in zip(*columns, strict=True):
        rows.append(",".join(f"{v:.12g}" for v in row))
    return "\n".join(rows) + "\n"


def json_text(obj: Any) -> str:
    return json.dumps(obj, indent=2, allow_nan=False, default=float) + "\n"
