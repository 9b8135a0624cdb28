"""The tidy table of a sweep: ``metrics.csv`` (one row per point) and its column description ``metrics.json``.

Both are rebuilt from the record (:mod:`flexarm.sweep.record`) at the end of every sweep, also an
interrupted one.  ``metrics.csv`` is plain CSV with one header row: ``point``, ``run_id``, the swept
variables (or the labels of :func:`flexarm.sweep.run_configs`), ``status``, ``error``, ``warning_kinds`` (the
kinds of the run's warnings, :mod:`flexarm.run_warnings`, separated by spaces, each once: ``sample_time
angle_turns``; their sentences are in the record, ``records.jsonl``), then the metrics
(:mod:`flexarm.analysis.metrics`).  ``inf`` means "did not settle within the horizon", ``nan`` "undefined";
a variable that a point does not set is an empty cell.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.metrics import metric_description, metric_unit
from ..fileio import atomic_write_text
from ..input_files import read_text
from ..json_values import jsonable
from .spec import variable_doc

__all__ = ["metric_names", "point_warning_kinds", "read_metrics_csv", "warning_summary", "write_tables"]

#: Largest metrics.csv that :func:`read_metrics_csv` reads (a row is ~0.5 kB: 10^6 points fit).
MAX_METRICS_BYTES = 1 << 30

_FIXED_COLUMNS = ("point", "run_id")
_STATUS_COLUMNS = ("status", "error", "warning_kinds")


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))  # 'inf', 'nan' read back by float() and pandas
    if isinstance(value, str):  # records store non-finite floats as the strings "inf"/"nan" (strict JSON)
        return value
    return json.dumps(jsonable(value))


def metric_names(points, records: dict) -> list[str]:
    """Metric columns of the recorded points, in order of first appearance."""
    names: list[str] = []
    seen: set = set()
    for p in points:
        rec = records.get(p.run_id)
        for k in (rec or {}).get("metrics", {}):
            if k not in seen and k not in ("status", "message"):
                seen.add(k)
                names.append(k)
    return names


def point_warning_kinds(record: dict | None) -> list[str]:
    """The kinds of a recorded run's warnings, each once, in the order they first occur.

    Parameters
    ----------
    record : dict or None
        The run's record (:func:`flexarm.sweep.worker.run_task`); None: not run.

    Returns
    -------
    list of str
        Its ``warning_kinds`` without repeats; empty for no record, a run without warnings, a run that raised
        or a record of a flexarm that did not keep them.
    """
    kinds = (record or {}).get("warning_kinds") or []
    return list(dict.fromkeys(str(k) for k in kinds))


def warning_summary(plan, records: dict) -> str:
    """One line on the points whose run warned: ``3 of 12 points warned: sample_time (3), angle_turns (1) ...``.

    Parameters
    ----------
    plan : flexarm.sweep.plan.Plan
        The sweep's plan (its points).
    records : dict
        run_id -> record.

    Returns
    -------
    str
        The count of points whose run warned of anything, the number of points of each kind, and where to
        read them (metrics.csv's ``warning_kinds``, the sentences in records.jsonl); '' when none warned.
    """
    per_point = [point_warning_kinds(records.get(p.run_id)) for p in plan.points]
    warned = sum(1 for kinds in per_point if kinds)
    if not warned:
        return ""
    counts: dict[str, int] = {}
    for kinds in per_point:
        for k in kinds:
            counts[k] = counts.get(k, 0) + 1
    shown = ", ".join(f"{k} ({n})" for k, n in counts.items())
    return (f"{warned} of {len(plan.points)} points warned: {shown} (see the warning_kinds column of metrics.csv; "
            "the sentences in records.jsonl)")


def failure_summary(plan, records: dict) -> str:
    """One line on the points whose run failed: how many, and the first one's point and reason.

    Parameters
    ----------
    plan : flexarm.sweep.plan.Plan
        The sweep's plan (its points).
    records : dict
        run_id -> record.

    Returns
    -------
    str
        ``2 of 12 points failed; the first, point 3 (arm.EI=1e-3): <its error> (every reason: the error column
        of metrics.csv)``; '' when none failed.
    """
    failed = [p for p in plan.points if p.run_id in records and records[p.run_id].get("status") != "completed"]
    if not failed:
        return ""
    first = failed[0]
    shown = ", ".join(f"{k}={v}" for k, v in first.values.items())
    where = f"point {first.index}" + (f" ({shown})" if shown else "")
    reason = records[first.run_id].get("error") or "no reason recorded"
    return (f"{len(failed)} of {len(plan.points)} points failed; the first, {where}: {reason} (every reason: the "
            "error column of metrics.csv)")


def write_tables(directory, plan, records: dict) -> Path:
    """Write ``metrics.csv`` (one row per point with a record) and ``metrics.json`` (every column's unit and
    description) into ``directory``, atomically; returns the path of the CSV."""
    directory = Path(directory)
    points = plan.points
    variables = plan.variables()
    metrics = metric_names(points, records)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*_FIXED_COLUMNS, *variables, *_STATUS_COLUMNS, *metrics])
    rows = 0
    for p in points:
        rec = records.get(p.run_id)
        if rec is None:
            continue
        m = rec.get("metrics", {})
        row = [p.index, p.run_id, *(p.values.get(k) for k in variables), rec.get("status", ""),
               rec.get("error", ""), " ".join(point_warning_kinds(rec)), *(m.get(k, math.nan) for k in metrics)]
        w.writerow([_cell(v) for v in row])
        rows += 1
    atomic_write_text(directory / "metrics.csv", buf.getvalue())
    columns = [{"name": "point", "unit": "", "description": "index of the point in the sweep (0-based)"},
               {"name": "run_id", "unit": "", "description": "fingerprint of the resolved configuration (12 hex "
                                                             "digits of its SHA-256)"}]
    for k in variables:
        unit, desc = variable_doc(k)
        columns.append({"name": k, "unit": unit, "description": ("swept: " + desc) if desc else "label"})
    columns += [{"name": "status", "unit": "", "description": "completed or failed"},
                {"name": "error", "unit": "", "description": "why a failed run failed (exception, solver message, "
                                                             "time limit, worker died)"},
                {"name": "warning_kinds", "unit": "", "description": "the kinds of the run's warnings, each once, "
                                                                     "separated by spaces (flexarm.run_warnings; the "
                                                                     "sentences in records.jsonl)"}]
    columns += [{"name": k, "unit": metric_unit(k), "description": metric_description(k)} for k in metrics]
    sidecar = {"table": "metrics.csv", "rows": rows, "points": len(points), "columns": columns,
               "notes": "plain CSV, one header row; inf = did not settle within the horizon, nan = undefined; "
                        "definitions in docs/sweeps.md and flexarm.analysis.metrics"}
    atomic_write_text(directory / "metrics.json", json.dumps(sidecar, indent=2, ensure_ascii=False) + "\n")
    return directory / "metrics.csv"


def read_metrics_csv(path) -> list[dict]:
    """Rows of a ``metrics.csv`` as dicts, numbers converted to float where they parse (no pandas needed)."""
    rows = list(csv.DictReader(io.StringIO(read_text(path, "metrics table", MAX_METRICS_BYTES), newline="")))
    out = []
    for row in rows:
        conv = {}
        for k, v in row.items():
            try:
                conv[k] = float(v) if k not in ("run_id", "status", "error", "warning_kinds", "label") else v
            except ValueError:
                conv[k] = v
        out.append(conv)
    return out
