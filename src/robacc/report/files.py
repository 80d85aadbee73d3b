"""Atomic file writes: a reader (or a crash) never sees a half-written file under the final name."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any


def write_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` via a temporary file in the same folder and an atomic rename."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".part")
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; results are ordinary files
        with os.fdopen(fd, "w", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def csv_text(header: Sequence[str], columns: Iterable[Any]) -> str:
    """CSV with a header row; numbers with 12 significant digits."""
    rows = [",".join(header)]
    for row in zip(*columns, strict=True):
        rows.append(",".join(f"{v:.12g}" for v in row))
    return "\n".join(rows) + "\n"


def json_text(obj: Any) -> str:
    return json.dumps(obj, indent=2, allow_nan=False, default=float) + "\n"
