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
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .fileio import atomic_write_text
from .interrupts import deferred
from .json_values import jsonable
from .provenance import package_versions
from .run_warnings import UNKINDED, RunWarning


@dataclass
class SimulationResult:
    """A simulated run: sampled columns (SI units), status, events, warnings and solver statistics.

    Made by :func:`flexarm.runner.run` and :func:`flexarm.simulator.simulate` (or read back by
    ``load_run``); each parameter is also the attribute of that name.  ``result["tip_V"]`` is a column,
    ``result.t`` the time (s).

    Parameters
    ----------
    data : dict[str, numpy.ndarray]
        Column name -> samples (all of equal length; ``"t"`` is time in s).
    units : dict[str, str]
        Column name -> SI unit.
    status : {"completed", "failed", "diverged"}
        "diverged": the tip deflection ran away (:func:`flexarm.validity.record.mark_diverged`); not ``ok`` either.
    message : str
        Why the run ended (with the time, for a failure).
    events : list of dict
        ``{"kind", "time", "message", "state"}`` for geometry exits, failures, singular mass matrix.
    warnings : list of str
        What the run noticed but did not stop for (a model's validity limit passed, a fallback), as sentences;
        each one's kind is in :meth:`warning_records` (a sentence added here directly, without
        :meth:`add_warnings`, is of kind ``"other"``).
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
    #: sentence -> its typed record (:class:`flexarm.run_warnings.RunWarning`), for the sentences of ``warnings``
    #: added by :meth:`add_warnings`
    _typed: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def add_warnings(self, records, first: bool = False) -> None:
        """Add typed warnings: their sentences to ``warnings`` (at the end, or before the others), their kinds kept.

        Parameters
        ----------
        records : iterable of flexarm.run_warnings.RunWarning
            The warnings, in order.
        first : bool
            Put them before the warnings already there (default: after).
        """
        records = list(records)
        for r in records:
            self._typed.setdefault(r.text, r)
        texts = [r.text for r in records]
        if first:
            self.warnings[:0] = texts
        else:
            self.warnings.extend(texts)

    def warning_records(self) -> list[RunWarning]:
        """The warnings as typed records, in the order of ``warnings``.

        Returns
        -------
        list of flexarm.run_warnings.RunWarning
            One per sentence of ``warnings``; kind ``"other"`` for a sentence given as text only.
        """
        return [self._typed.get(w) or RunWarning(UNKINDED, str(w)) for w in self.warnings]

    @property
    def t(self) -> np.ndarray:
        """The sample times, s (the column ``"t"``)."""
        return self.data["t"]

    @property
    def columns(self) -> list[str]:
        """The column names, in the order of ``timeseries.csv`` (``t`` first)."""
        return list(self.data)

    @property
    def ok(self) -> bool:
        """Whether the run completed (``status == "completed"``)."""
        return self.status == "completed"

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[name]
        except KeyError:
            from .errors import closest_name, did_you_mean

            hint = did_you_mean(closest_name(name, self.data)) if isinstance(name, str) else ""  # ('R', 'tipx')
            raise KeyError(f"no column {name!r}{hint}; columns are: {', '.join(self.data)}") from None
        except TypeError:  # (a list of names or a slice was "unhashable type: 'list'")
            raise TypeError(f"result[name] takes one column name (a str), not {type(name).__name__} {name!r:.60}; "
                            "several columns: [result[c] for c in names], or result.table(columns=names)") from None

    def final(self) -> dict:
        """Last sample of every column.

        Returns
        -------
        dict[str, float]
            Column name -> its value at the last sample, in the column's unit (``units``).
        """
        return {k: float(v[-1]) for k, v in self.data.items() if len(v)}

    # -------------------------------------------------------------- writing
    def csv_text(self) -> str:
        """The samples as CSV text: a header of the column names, then one row per sample.

        Returns
        -------
        str
            The content of ``timeseries.csv`` (every value as Python's shortest round-trip repr, SI units).
        """
        buf = io.StringIO()
        names = self.columns
        csv.writer(buf, lineterminator="\n").writerow(names)
        # a float's repr never needs CSV quoting: the rows joined directly (a third less CPU than csv.writer)
        table = np.column_stack([np.asarray(self.data[n], dtype=float) for n in names]).tolist() if names else []
        buf.write("".join(",".join(map(repr, row)) + "\n" for row in table))
        return buf.getvalue()

    def run_record(self) -> dict:
        """Everything about the run except the samples (the content of run.json).

        Returns
        -------
        dict
            Status, message, warnings (the sentences, and their kinds in the same order: ``warning_kinds``),
            events, solver statistics, the number of samples, the columns'
            units, the metadata (configuration, controller) and the package versions; JSON-ready.
        """
        return {
            "flexarm_run": 1,
            "status": self.status,
            "message": self.message,
            "warnings": list(self.warnings),
            "warning_kinds": [w.kind for w in self.warning_records()],
            "events": jsonable(self.events),
            "solver": jsonable(self.solver_stats),
            "samples": len(self.t),
            "columns": dict(self.units),
            **jsonable(self.metadata),
            "versions": package_versions(),
        }

    def save(self, directory, formats=("csv",)) -> dict:
        """Write the samples and ``run.json`` into ``directory``, each file atomically.

        The samples go first (``timeseries.csv`` and/or ``timeseries.nc``, see :func:`write_timeseries`),
        ``run.json`` last, so a folder with a ``run.json`` holds a finished run.

        Parameters
        ----------
        directory : str or os.PathLike
            The run folder (created if needed).
        formats : sequence of {"csv", "netcdf"}
            Which sample files to write (``"netcdf"`` needs the ``data`` extra).

        Returns
        -------
        dict
            ``"timeseries"``: the sample file ``run.json`` names, ``"data"``: every sample file written,
            ``"run"``: the path of ``run.json``.
        """
        if not isinstance(directory, (str, os.PathLike)):  # (None: a TypeError of pathlib's, naming no argument)
            raise TypeError(f"save(directory): directory must be the path of the run folder to write, not "
                            f"{type(directory).__name__} {directory!r:.60}")
        if not os.fspath(directory).strip():  # ("" is Path("."): the samples and run.json went into the working folder)
            from .errors import ParameterError

            raise ParameterError(f"directory = {os.fspath(directory)!r} is empty: must name the run folder to write "
                                 "(e.g. 'out'; '.' for the working folder)")
        directory = Path(directory)
        formats = checked_formats(formats)
        check_save_folder(directory, ["run.json"] + [TIMESERIES_FILES[f] for f in formats if f in TIMESERIES_FILES])
        # Ctrl-C held back while the files are written: one between the samples and run.json left a folder of
        # samples without the record that makes them this run's, which the next save refused to replace
        with deferred():
            paths = write_timeseries(self, directory, formats)
            paths["run"] = directory / "run.json"
            self.write_record(paths["run"], {"files": {"timeseries": paths["timeseries"].name,
                                                       "data": [p.name for p in paths["data"]]}})
        return paths

    def write_record(self, path, extra: dict | None = None) -> None:
        """Write :meth:`run_record` (plus ``extra`` entries) as strict JSON, atomically.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (``run.json``).
        extra : dict, optional
            Entries added to the record (e.g. the files the folder holds).
        """
        record = {**self.run_record(), **jsonable(extra or {})}
        atomic_write_text(path, json.dumps(record, indent=2, allow_nan=False) + "\n")

    @classmethod
    def load(cls, directory) -> "SimulationResult":
        """Read a result written by :meth:`save` or ``flexarm run`` (CSV or NetCDF): :func:`load_run`.

        Parameters
        ----------
        directory : str or os.PathLike
            The run folder.

        Returns
        -------
        SimulationResult
            The run as it was saved.
        """
        return load_run(directory)

    # -------------------------------------------------------------- labelled data
    def to_xarray(self):
        """The run as an :class:`xarray.Dataset` on the time coordinate ``t``.

        :func:`flexarm.labelled.to_xarray`; needs the ``data`` extra.

        Returns
        -------
        xarray.Dataset
            One variable per column with its ``units`` (SI), ``long_name`` and ``description``; the run's
            status, name and configuration as attributes, named without dots (``arm_EI``).
        """
        from .labelled import to_xarray

        return to_xarray(self)

    def to_dataframe(self):
        """A :class:`pandas.DataFrame` indexed by ``t``, units in ``attrs`` (:func:`flexarm.labelled.to_dataframe`).

        Returns
        -------
        pandas.DataFrame
            One column per result column (SI units), indexed by time ``t`` (s); ``attrs`` holds
            ``units`` and ``descriptions`` (column -> text), the run's ``name`` and ``status``.
        """
        from .labelled import to_dataframe

        return to_dataframe(self)

    # -------------------------------------------------------------- text
    def table(self, columns=None, every: int = 1) -> str:
        """Report-style table: time and coordinates at every ``every``-th output step.

        Parameters
        ----------
        columns : str or sequence of str, optional
            The column or columns to show (default: ``t`` and the coordinates).
        every : int
            Show every ``every``-th sample (an integer >= 1).

        Returns
        -------
        str
            The table, one line per sample shown, a header with each column's unit.

        Raises
        ------
        flexarm.errors.ParameterError
            For a column the result does not have, ``columns`` neither a name, a non-empty list of them nor
            None, or ``every`` not an integer >= 1.
        """
        from .errors import ParameterError, check_real

        if isinstance(columns, str):  # ("theta": its letters were the columns, a KeyError 'h')
            columns = [columns]
        # (3 was "TypeError: 'int' object is not iterable", [] the default columns, shown as if asked for)
        if columns is not None and (not isinstance(columns, (list, tuple)) or not columns):
            from .errors import format_value

            raise ParameterError(f"columns = {format_value(columns)} is invalid: must be a column name, a list of "
                                 "them, or None (t and the coordinates)")
        columns = columns or [c for c in self.columns if c == "t" or c in self.metadata.get("coordinates", [])]
        unknown = [c for c in columns if c not in self.data]
        if unknown:  # (was a KeyError naming the first)
            raise ParameterError(f"columns {', '.join(map(repr, unknown))} are not in the result: must be among "
                                 f"{', '.join(self.columns)}")
        every = int(check_real("every", every, what="show every every-th sample", lo=1, integer=True))
        header = "".join(f"{c + ' [' + self.units.get(c, '') + ']':>18}" for c in columns)
        lines = [header]
        for k in range(0, len(self.t), every):
            lines.append("".join(f"{self.data[c][k]:18.8e}" if c != "t" else f"{self.data[c][k]:18.4f}"
                                 for c in columns))
        return "\n".join(lines)


#: Sample file of each ``--format``: CSV (no extra needed) and NetCDF (the ``data`` extra).
TIMESERIES_FILES = {"csv": "timeseries.csv", "netcdf": "timeseries.nc"}


def checked_formats(formats) -> tuple:
    """:meth:`SimulationResult.save`'s ``formats`` as a tuple of distinct names of :data:`TIMESERIES_FILES`.

    Parameters
    ----------
    formats : str or sequence of str
        ``"csv"``, ``"netcdf"`` or a list of them, as the caller gave them.

    Returns
    -------
    tuple of str
        Each format once, in the order given.

    Raises
    ------
    flexarm.errors.ParameterError
        Naming ``formats``, its value and the formats allowed (None or 3 was a TypeError "not iterable").
    """
    given = formats
    if isinstance(formats, str):
        formats = (formats,)
    allowed = ", ".join(map(repr, TIMESERIES_FILES))
    if not isinstance(formats, (list, tuple)) or not formats or not all(f in TIMESERIES_FILES for f in formats):
        from .errors import ParameterError, format_value

        raise ParameterError(f"formats = {format_value(given)} is invalid: must be {allowed} or a list of them "
                             "(the sample files to write)")
    return tuple(dict.fromkeys(formats))  # (("csv", "csv") wrote the file twice and listed it twice in run.json)


def check_save_folder(directory, names) -> None:
    """Refuse to :meth:`SimulationResult.save` into ``directory`` if that would replace a file flexarm cannot tell
    it wrote.

    Parameters
    ----------
    directory : str or os.PathLike
        The run folder to save into.
    names : sequence of str
        The files the save writes there (``run.json`` and the samples).

    Raises
    ------
    flexarm.errors.ParameterError
        If one of ``names`` is present while the folder's ``run.json`` is not a flexarm run record that lists it
        (a file of the user's, another command's, a symbolic link), or ``directory`` is not a folder.
    """
    from .errors import ParameterError
    from .input_files import read_text

    directory = Path(directory)
    if os.path.lexists(directory) and not directory.is_dir():
        raise ParameterError(f"{str(directory)!r} exists and is not a folder: a result is saved as a run folder")
    present = [n for n in names if os.path.lexists(directory / n)]
    if not present:
        return
    ours: set = set()
    record_path = directory / "run.json"
    if record_path.is_file() and not record_path.is_symlink():
        try:
            record = json.loads(read_text(record_path, "run record", MAX_RECORD_BYTES))
        except (ValueError, RecursionError):  # (a ParameterError too: unreadable, too large)
            record = None
        files = record.get("files") if isinstance(record, dict) and "flexarm_run" in record else None
        if isinstance(files, dict):
            listed = [files.get("timeseries")] + list(files.get("data") or [])
            ours = {"run.json"} | {n for n in listed if isinstance(n, str)}
    foreign = [n for n in present if n not in ours or (directory / n).is_symlink()]
    if foreign:
        raise ParameterError(f"{str(directory)!r}: {', '.join(repr(n) for n in foreign)} there is not a file of an "
                             "earlier flexarm run (a file of yours, of another command, or a link): saving would "
                             "replace it; save into a new or empty folder, or move it away")
#: What ``flexarm run --format`` accepts, as file formats.
FORMAT_CHOICES = {"csv": ("csv",), "netcdf": ("netcdf",), "both": ("csv", "netcdf")}
_RECORD_KEYS = {"flexarm_run", "status", "message", "warnings", "warning_kinds", "events", "solver", "samples", "columns",
                "versions"}
#: Largest run record (run.json) and samples file (timeseries.csv / .nc) that :func:`load_run` reads: a run has
#: at most 10^6 output samples (docs/parameters.md); a record is a few hundred kB.
MAX_RECORD_BYTES = 64 << 20
MAX_SAMPLES_BYTES = 4 << 30


def write_timeseries(result, directory, formats=("csv",)) -> dict:
    """Write the samples of ``result`` into ``directory`` in each of ``formats`` (``"csv"``, ``"netcdf"``).

    Returns ``{"timeseries": first file, "data": [every file]}``.  NetCDF needs the ``data`` extra; its
    absence raises :class:`flexarm.optional.MissingExtraError` before anything is written.
    """
    formats = tuple(formats)
    unknown = [f for f in formats if f not in TIMESERIES_FILES]
    if unknown or not formats:
        from .errors import ParameterError

        raise ParameterError(f"format = {formats!r} is invalid: must be one or more of {', '.join(TIMESERIES_FILES)}")
    if "netcdf" in formats:
        from .labelled import require_netcdf

        require_netcdf()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for fmt in formats:
        path = directory / TIMESERIES_FILES[fmt]
        if fmt == "csv":
            atomic_write_text(path, result.csv_text())
        else:
            from .labelled import write_netcdf

            write_netcdf(result, path)
        written.append(path)
    return {"timeseries": written[0], "data": written}


def load_run(directory) -> SimulationResult:
    """Read any run folder written by ``flexarm run`` (or :meth:`SimulationResult.save`) back into a result.

    The samples come from the file ``run.json`` lists (``timeseries.csv`` or ``timeseries.nc``), else from
    whichever of the two exists (CSV first); units, status, events, solver statistics and the configuration
    from ``run.json``.

    Parameters
    ----------
    directory : str or os.PathLike
        The run folder.

    Returns
    -------
    SimulationResult
        The run as it was saved: the same columns and units (SI), status, events and metadata.

    Raises
    ------
    flexarm.errors.ParameterError
        If ``directory`` is not a run folder (no ``run.json``: ``flexarm run`` writes it last, so such a
        folder holds no finished run), or its files are unreadable.
    flexarm.optional.MissingExtraError
        If the samples are only in NetCDF and xarray/netCDF4 are missing (the ``data`` extra).
    """
    from .errors import ParameterError
    from .input_files import check_file, check_folder, read_bytes, read_text

    if not isinstance(directory, (str, os.PathLike)):
        raise TypeError(f"load_run(directory): directory must be the path of a run folder, not "
                        f"{type(directory).__name__} {directory!r:.60}")
    directory = Path(directory)
    expected = ("expected a folder written by `flexarm run` (run.json is written last, so a folder without it "
                "holds no finished run)")
    if not os.path.lexists(directory):
        raise ParameterError(f"run folder {str(directory)!r} does not exist: {expected}")
    check_folder(directory, "run folder")  # a pipe, device, file or link loop: said what it is
    record_path = directory / "run.json"
    if not os.path.lexists(record_path):
        raise ParameterError(f"run folder {str(directory)!r} has no run.json: {expected}")
    text = read_text(record_path, "run record", MAX_RECORD_BYTES)  # a regular file, bounded
    try:
        record = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise ParameterError(f"{record_path}: unreadable run record (not JSON: {type(exc).__name__})") from None
    if not isinstance(record, dict) or not isinstance(record.get("files", {}), dict):  # (was "(AttributeError)")
        holds = "a files entry that is no table" if isinstance(record, dict) else "a list" if isinstance(record, list) \
            else "a string" if isinstance(record, str) else "a single value"
        raise ParameterError(f"{record_path}: not a run record `flexarm run` writes (a JSON object with 'files' and "
                             f"'columns' tables; this holds {holds})")
    listed = record.get("files", {}).get("timeseries")
    candidates = [listed] if isinstance(listed, str) and listed in TIMESERIES_FILES.values() else []
    candidates += [name for name in TIMESERIES_FILES.values() if name not in candidates]
    source = next((directory / name for name in candidates if os.path.lexists(directory / name)), None)
    if source is None:
        raise ParameterError(f"run folder {str(directory)!r} has run.json but no samples (expected "
                             f"{' or '.join(candidates)})")
    try:
        if source.suffix == ".nc":
            from .labelled import read_netcdf

            check_file(source, "samples", MAX_SAMPLES_BYTES)  # a regular file within the limit
            data, units, _ = read_netcdf(source)
        else:
            if not isinstance(record.get("columns"), dict):  # (was reported as unreadable samples: KeyError)
                raise ParameterError(f"{record_path}: no 'columns' table (each column's unit): not a run record "
                                     "`flexarm run` writes")
            data, units = _read_csv(read_bytes(source, "samples", MAX_SAMPLES_BYTES), source), record["columns"]
        units = dict(units)
    except ParameterError:
        raise
    except (OSError, ValueError, KeyError, IndexError, TypeError) as exc:  # what the file holds is not quoted
        raise ParameterError(f"{source}: unreadable samples (not the columns of numbers `flexarm run` writes: "
                             f"{type(exc).__name__})") from None
    missing = [name for name in ("t", *units) if name not in data]
    if missing:  # (a column cut from the file was a result without it: an AttributeError or KeyError later)
        shown = ", ".join(missing[:8]) + (f" … ({len(missing)} columns)" if len(missing) > 8 else "")
        raise ParameterError(f"{source}: the samples lack the column(s) {shown} that run.json lists: not the file "
                             "`flexarm run` wrote (edited or cut?)")
    t = np.asarray(data["t"], dtype=float)
    bad = ~np.isfinite(t)
    bad[1:] |= t[1:] < t[:-1]
    if bad.any():  # (t = nan in a row: a viewer page and a video of it, without a word)
        k = int(np.argmax(bad))
        line = f" (line {k + 2})" if source.suffix == ".csv" else ""
        raise ParameterError(f"{source}: the time t = {float(t[k])!r} s of row {k + 1} of the samples{line} is not "
                             "finite and non-decreasing: not the file `flexarm run` wrote (edited?)")
    meta = {k: v for k, v in record.items() if k not in _RECORD_KEYS}
    result = SimulationResult(data=data, units=dict(units), status=record.get("status", ""),
                              message=record.get("message", ""), events=record.get("events", []),
                              solver_stats=record.get("solver", {}), metadata=meta)
    texts, kinds = list(record.get("warnings") or []), record.get("warning_kinds")
    if not (isinstance(kinds, list) and len(kinds) == len(texts) and all(isinstance(k, str) for k in kinds)):
        kinds = [UNKINDED] * len(texts)  # a run.json of an earlier version: the sentences only
    result.add_warnings(RunWarning(k, str(w)) for k, w in zip(kinds, texts))
    return result


def _read_csv(data: bytes, source="timeseries.csv") -> dict:
    """The columns of a ``timeseries.csv`` (its bytes): a header of names, then rows of numbers (parsed in C).

    Raises
    ------
    flexarm.errors.ParameterError
        For a file without samples (empty, or a header alone) or a row that is not one number per name (the
        message names the row): ``source`` names the file.
    """
    import re

    from .errors import ParameterError

    end = data.find(b"\n")
    names = next(csv.reader([data[: end if end >= 0 else len(data)].decode("utf-8")]), [])
    body = data[end + 1 :] if end >= 0 else b""
    cut = "not the file `flexarm run` wrote (emptied, edited or cut short?)"
    if not names or not body.strip():  # (NumPy warned "input contained no data" and the run had no samples)
        raise ParameterError(f"{source}: holds no samples (an empty file or a header alone): {cut}")
    try:
        values = np.loadtxt(io.BytesIO(body), delimiter=",", dtype=float, ndmin=2, comments=None)
    except ValueError as exc:
        row = re.search(r"at row (\d+)", str(exc))
        where = f"row {row.group(1)} of the samples (line {int(row.group(1)) + 1})" if row else "a row of the samples"
        raise ParameterError(f"{source}: {where} is not {len(names)} numbers, one per column of the header: "
                             f"{cut}") from None
    if values.shape[1] != len(names):  # (every row cut alike was reshaped into the header's columns, mixed)
        raise ParameterError(f"{source}: the rows hold {values.shape[1]} numbers, the header names {len(names)} "
                             f"columns: {cut}")
    return {n: values[:, k] for k, n in enumerate(names)}
