"""Writing files safely: atomically (a reader never sees half a file), with interrupts deferred while a
file is replaced."""

from __future__ import annotations

import os
import signal
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["interrupts_deferred", "write_atomic"]


@contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Hold Ctrl-C and SIGTERM until the block is done, then deliver them.

    A signal raised in the middle of writing a file can surface as another error (zipfile's close
    fails while an entry is open, say), which would hide the interruption; short writes are therefore
    finished first. Outside the main thread (where handlers cannot be set) this does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[signal.Signals] = []

    def hold(signum: int, frame: object) -> None:
        held.append(signal.Signals(signum))

    previous = {s: signal.signal(s, hold) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if held:
            handler = previous[held[0]]
            if callable(handler):
                handler(held[0], None)
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), held[0])


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` (text, or bytes as they are) to ``path`` via a temporary file in the same folder
    and an atomic rename, holding Ctrl-C and SIGTERM until it is done."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with interrupts_deferred():
        return _write(p, data)


def _write(p: Path, data: str | bytes) -> Path:
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".part")
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; results are ordinary files
        raw = data if isinstance(data, bytes) else data.encode()
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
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
