"""Timing helper shared by the benchmarks (imported as a sibling module: the scripts run from benchmarks/)."""

from __future__ import annotations

import statistics
import time


def medians(fn, repeat: int):
    """(median CPU s, median wall s, last result) of ``repeat`` calls of ``fn``, after one untimed call."""
    out = fn()
    cpu, wall = [], []
    for _ in range(repeat):
        c0, w0 = time.process_time(), time.perf_counter()
        out = fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return statistics.median(cpu), statistics.median(wall), out
