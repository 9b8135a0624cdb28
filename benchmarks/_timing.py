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


def record_text(script: str, data: dict, report: str, checked_by: str, units: str, also: str = "") -> str:
    """A dated benchmark record (benchmarks/records/): the report ``script`` printed and, under it, the
    measurements ``data`` it rendered it from (JSON; ``data`` has the date, commit and load average).
    ``checked_by`` names the test that renders the report again from them, ``units`` what the numbers are."""
    import json

    return (f"# benchmarks/{script}: a dated record\n\n"
            f"Written by `PYTHONPATH=src python3 benchmarks/{script} --record` on {data['date']} (commit "
            f"{data['commit']}, load average {data['load']:.2f} on a shared machine: one measurement, read the "
            f"ratios, not the absolute figures). {checked_by} checks that the report below is what the script "
            f"renders of the measurements under it{also}.\n\n"
            "```text\n" + report + "```\n\n"
            f"Measurements ({units}; the script's `measure()`):\n\n"
            "```json\n" + json.dumps(data, indent=1, sort_keys=True) + "\n```\n")


def read_record(text: str) -> tuple[str, dict]:
    """(the report, the measurements) of a record (:func:`record_text`)."""
    import json

    report = text.split("```text\n", 1)[1].split("```", 1)[0]
    data = json.loads(text.split("```json\n", 1)[1].split("\n```", 1)[0])
    return report, data


def commit(folder) -> str:
    """``git describe --always --dirty`` of the tree holding ``folder`` ("unknown" outside git)."""
    import subprocess

    try:
        out = subprocess.run(["git", "-C", str(folder), "describe", "--always", "--dirty"], capture_output=True,
                             text=True, timeout=10)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"
