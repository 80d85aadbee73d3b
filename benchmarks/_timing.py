"""Timing helpers shared by the benchmarks: best of several runs, in one process."""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable


def best_time(func: Callable[[], object], repeat: int = 5, min_time: float = 0.2) -> float:
    """Best wall time of ``func()`` in seconds, over ``repeat`` rounds of at least ``min_time``."""
    func()  # warm-up (JIT compilation, caches)
    best = float("inf")
    for _ in range(repeat):
        n, start = 0, time.perf_counter()
        while True:
            func()
            n += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_time:
                break
        best = min(best, elapsed / n)
    return best


def machine() -> str:
    import numba
    import numpy

    return (
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, numpy {numpy.__version__}, numba {numba.__version__}, "
        f"NUMBA_NUM_THREADS={numba.config.NUMBA_NUM_THREADS}"
    )
