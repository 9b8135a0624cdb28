"""Simulation results: named time series with units, run metadata, and atomic CSV/JSON writing.

``timeseries.csv`` has one header row of column names (the report's symbols: ``t, r, theta, phi, q11, …``,
rates ``r_dot, …``, integrator states ``z_r, …``, control efforts ``F_c, T_c_theta, T_c_phi``, energies);
the unit of every column is in ``run.json`` under ``"columns"``.  ``run.json`` is written last, so a
folder whose ``run.json`` is missing holds an unfinished run; every file is written atomically.
"""

from __future__ import annotations

import csv
import io
import json
import math
import platform
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .fileio import atomic_write_text


def result_labels(n: int) -> list[str]:
    """Result column names of the coordinates: the report's r, theta, phi, q11, q12, …, q21, q22, …

    For ten or more modes an underscore separates direction and mode (q1_10) to stay unambiguous.
    """
    sep = "_" if n >= 10 else ""
    return ["r", "theta", "phi"] + [f"q1{sep}{i + 1}" for i in range(n)] + [f"q2{sep}{i + 1}" for i in range(n)]



@dataclass
class SimulationResult:
    """A simulated run: sampled columns (SI units), status, events, warnings and solver statistics.

    Attributes
    ----------
    data : dict[str, numpy.ndarray]
        Column name -> samples (all of equal length; ``"t"`` is time in s).
    units : dict[str, str]
        Column name -> SI unit.
    status : {"completed", "failed"}
    message : str
        Why the run ended (with the time, for a failure).
    events : list of dict
        ``{"kind", "time", "message", "state"}`` for geometry exits, failures, singular mass matrix.
    warnings : list of str
    solver_stats : dict
        Method, tolerances, steps, RHS/Jacobian evaluations, LU decompositions, wall time (s).
    metadata : dict
        Configuration, controller description, versions.
    """

    data: dict
    units: dict
    status: str = "completed"
    message: str = ""
    events: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    solver_stats: dict = field(default_factory=dict)
    metadata: dict = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        return self.data["t"]

    @property
    def columns(self) -> list[str]:
        return list(self.data)

    @property
    def ok(self) -> bool:
        return self.status == "completed"

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[name]
        except KeyError:
            raise KeyError(f"no column {name!r}; columns are: {', '.join(self.data)}") from None

    def final(self) -> dict:
        """Last sample of every column."""
        return {k: float(v[-1]) for k, v in self.data.items() if len(v)}

    # -------------------------------------------------------------- writing
    def csv_text(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        names = self.columns
        w.writerow(names)
        for row in zip(*(self.data[n] for n in names)):
            w.writerow([repr(float(v)) for v in row])
        return buf.getvalue()

    def run_record(self) -> dict:
        """Everything about the run except the samples (the content of run.json)."""
        return {
            "flexarm_run": 1,
            "status": self.status,
            "message": self.message,
            "warnings": list(self.warnings),
            "events": jsonable(self.events),
            "solver": jsonable(self.solver_stats),
            "samples": len(self.t),
            "columns": dict(self.units),
            **jsonable(self.metadata),
            "versions": package_versions(),
        }

    def save(self, directory) -> dict:
        """Write ``timeseries.csv`` then ``run.json`` (both atomically) into ``directory``; return their paths."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        paths = {"timeseries": directory / "timeseries.csv", "run": directory / "run.json"}
        atomic_write_text(paths["timeseries"], self.csv_text())
        self.write_record(paths["run"])
        return paths

    def write_record(self, path, extra: dict | None = None) -> None:
        """Write :meth:`run_record` (plus ``extra`` entries) as strict JSON, atomically."""
        record = {**self.run_record(), **jsonable(extra or {})}
        atomic_write_text(path, json.dumps(record, indent=2, allow_nan=False) + "\n")

    @classmethod
    def load(cls, directory) -> "SimulationResult":
        """Read a result written by :meth:`save`."""
        directory = Path(directory)
        record = json.loads((directory / "run.json").read_text(encoding="utf-8"))
        with open(directory / "timeseries.csv", newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
        names = rows[0]
        values = np.array(rows[1:], dtype=float).reshape(len(rows) - 1, len(names))
        data = {n: values[:, k] for k, n in enumerate(names)}
        meta = {k: v for k, v in record.items() if k not in
                {"flexarm_run", "status", "message", "warnings", "events", "solver", "samples", "columns", "versions"}}
        return cls(data=data, units=record["columns"], status=record["status"], message=record["message"],
                   events=record["events"], warnings=record["warnings"], solver_stats=record["solver"], metadata=meta)

    # -------------------------------------------------------------- text
    def table(self, columns=None, every: int = 1) -> str:
        """Report-style table: time and coordinates at every ``every``-th output step."""
        columns = columns or [c for c in self.columns if c == "t" or c in self.metadata.get("coordinates", [])]
        header = "".join(f"{c + ' [' + self.units.get(c, '') + ']':>18}" for c in columns)
        lines = [header]
        for k in range(0, len(self.t), every):
            lines.append("".join(f"{self.data[c][k]:18.8e}" if c != "t" else f"{self.data[c][k]:18.4f}"
                                 for c in columns))
        return "\n".join(lines)


def jsonable(obj, nonfinite: str = "string"):
    """``obj`` as plain JSON types (dicts, lists, floats, ints, str, bool, None), for strict JSON.

    Non-finite floats become the strings "inf", "-inf", "nan" (``nonfinite="string"``: the value is kept, e.g.
    a settling time that is infinite) or ``None`` (``nonfinite="null"``: the quantity does not exist).
    NumPy scalars and arrays become Python numbers and lists; anything else its ``str``.
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v, nonfinite) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, nonfinite) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else (str(v) if nonfinite == "string" else None)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), nonfinite)
    if isinstance(obj, (str, int, bool)) or obj is None:
        return obj
    return str(obj)


def package_versions() -> dict:
    """Versions of Python, flexarm and the libraries that shape the numbers (numba and llvmlite compile the
    closed loop the numbers come from)."""
    from importlib import metadata

    from . import __version__

    out = {"python": sys.version.split()[0], "platform": platform.platform(), "flexarm": __version__}
    for pkg in ("numpy", "scipy", "sympy", "control", "matplotlib", "numba", "llvmlite"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out
