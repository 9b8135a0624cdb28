"""Timing helper shared by the benchmarks (imported as a sibling module: the scripts run from benchmarks/)."""

from __future__ import annotations

import os
import resource
import statistics
import time


def cpu_with_children() -> float:
    """User + system CPU seconds of this process and of its children it has waited for."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def load_average() -> str:
    """The machine's load average as text (the benchmarks run on a shared machine)."""
    try:
        return "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:  # pragma: no cover
        return "load average unknown"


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


def write_generated_block(path, name: str, script: str, argv, lines) -> None:
    """Replace the block ``<!-- begin generated NAME -->`` ... ``<!-- end generated NAME -->`` of the document
    ``path`` with ``lines``, dated and with the command that made them (``script`` and its arguments ``argv``)."""
    import sys

    begin, end = f"<!-- begin generated {name} -->", f"<!-- end generated {name} -->"
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    if begin not in text or end not in text:
        raise SystemExit(f"{path}: no {begin} ... {end} block")
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    command = " ".join([script, *(argv if argv is not None else sys.argv[1:])])
    block = "\n".join([begin, f"Measured {stamp} by `{command}` (generated: do not edit).", "", *lines, end])
    head, rest = text.split(begin, 1)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(head + block + rest.split(end, 1)[1])
