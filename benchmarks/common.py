"""Small helpers shared by the benchmarks: timing, peak memory, figure lines."""
from __future__ import annotations

import resource
import sys
import time


def timed(fn, *args, **kwargs):
    """``(fn(*args, **kwargs), seconds)`` measured with ``time.perf_counter``."""
    t0 = time.perf_counter()
    result = fn(*args, **kwargs)
    return result, time.perf_counter() - t0


def peak_rss_mb() -> float:
    """Peak resident set size of this process so far, in MB (2**20 bytes).

    ``ru_maxrss`` is in KiB on Linux and in bytes on macOS.
    """
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / 2**20 if sys.platform == "darwin" else rss / 2**10


def fmt(value) -> str:
    """A number for a figure line: thousands separators, ~3 significant digits."""
    if isinstance(value, str):
        return value
    if isinstance(value, int) or abs(value) >= 100:
        return f"{round(value):,}"
    if abs(value) >= 10:
        return f"{value:.1f}"
    return f"{value:.3g}"


def print_figure(name: str, value, unit: str = "", note: str = "") -> str:
    """Print and return one line ``name: value unit (note)``."""
    line = f"{name}: {fmt(value)}" + (f" {unit}" if unit else "") + (f" ({note})" if note else "")
    print(line, flush=True)
    return line
