"""Measured data: a file's columns read, checked and mapped onto an experiment's channels, in SI on run time.

A data file is a CSV file with one header row (any delimiter of ``,`` ``;`` tab), a NetCDF file (flexarm's own
``timeseries.nc``, CF-1.11, or any file of 1-D variables on one dimension: units from their ``units``
attribute) or a flexarm run folder (:func:`flexarm.load_run`).  :func:`measured` maps it through an
:class:`~flexarm.identification.spec.ExperimentSpec`: time (shifted so that the run's t = 0 is the spec's
``t0``, default the first sample), the channels within the window, the efforts and references over the whole
record, all in SI (:mod:`~flexarm.identification.units`).  Bad data is a :class:`~flexarm.errors.ParameterError`
of one line: a missing column (with those the file has), a unit it does not know, time that does not increase
(with the row), NaN or infinity (with the row), a window outside the record.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..interrupts import deferred
from .channels import CHANNELS, EFFORTS
from .units import QUANTITIES, to_si, unit_factor

__all__ = ["Measured", "read_table", "measured", "seconds_unit", "uniform_step"]

#: Fewest samples of a channel in the window (a fit needs many more than its parameters).
MIN_SAMPLES = 10


@dataclass
class Measured:
    """An experiment's data in SI units on run time (s).

    Attributes
    ----------
    experiment : str
    t : ndarray
        Run time of the samples in the window.
    channels : dict
        Channel -> measured values at ``t`` (SI).
    noise : dict
        Channel -> stated noise standard deviation (SI), or None (to be estimated).
    t_all : ndarray
        Run time of every sample from the run's start (for the replayed efforts and references).
    efforts, references : dict
        Input or axis -> values at ``t_all`` (SI).
    dt : float or None
        The sampling step if the samples are uniform (to 1e-6 of a step), else None.
    source : str
        The file read.
    time_unit : str
        The unit the time column was read in.
    time_unit_from : {"file", "spec", "default"}
        Who said it: the file (a run folder's, a NetCDF variable's ``units``), the spec's ``time.unit``, or
        nobody (a CSV's column without a unit in the spec: read as s).
    """

    experiment: str
    t: np.ndarray
    channels: dict
    noise: dict
    t_all: np.ndarray
    efforts: dict = field(default_factory=dict)
    references: dict = field(default_factory=dict)
    dt: float | None = None
    source: str = ""
    time_unit: str = "s"
    time_unit_from: str = "default"

    @property
    def window(self) -> tuple[float, float]:
        return float(self.t[0]), float(self.t[-1])


def uniform_step(t) -> float | None:
    """The step of uniformly spaced times ``t`` (to 1e-6 of a step), or None."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return None
    d = np.diff(t)
    step = float(np.median(d))
    return step if step > 0 and float(np.max(np.abs(d - step))) <= 1e-6 * step else None


def _read_csv(path: Path) -> tuple[dict, dict]:
    from ..input_files import read_text
    from ..results import MAX_SAMPLES_BYTES

    # a regular file, bounded, UTF-8 (flexarm.input_files): /dev/zero or a FIFO was read for ever
    text = read_text(path, "data file", MAX_SAMPLES_BYTES, kind="a CSV table")
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise ParameterError(f"data file {str(path)!r} is empty: expected a header row of column names, then rows")
    try:
        dialect = csv.Sniffer().sniff(lines[0], delimiters=",;\t")
        delimiter = dialect.delimiter
    except csv.Error:
        delimiter = ","
    rows = list(csv.reader(lines, delimiter=delimiter))
    header = [h.strip() for h in rows[0]]
    if len(set(header)) != len(header):
        twice = sorted({h for h in header if header.count(h) > 1})
        raise ParameterError(f"data file {str(path)!r}: column(s) {', '.join(map(repr, twice))} appear twice in the "
                             "header")
    body = [r for r in rows[1:] if any(c.strip() for c in r)]
    if not body:
        raise ParameterError(f"data file {str(path)!r} has a header but no rows of data")
    values = np.empty((len(body), len(header)))
    for i, row in enumerate(body):
        if len(row) != len(header):
            raise ParameterError(f"data file {str(path)!r}: row {i + 2} has {len(row)} fields, the header "
                                 f"{len(header)}")
        for j, cell in enumerate(row):
            try:
                values[i, j] = float(cell)
            except ValueError:
                raise ParameterError(f"data file {str(path)!r}: row {i + 2}, column {header[j]!r}: {cell.strip()!r} "
                                     "is not a number") from None
    return {h: values[:, j] for j, h in enumerate(header)}, {h: None for h in header}


def _read_netcdf(path: Path) -> tuple[dict, dict]:
    from ..optional import require

    xr = require("xarray", "data", "reading NetCDF data for flexarm identify")
    require("netCDF4", "data", "reading NetCDF data for flexarm identify")
    from ..labelled import NETCDF_ENGINE, RECORD_ATTRIBUTE, read_netcdf

    try:
        # (Ctrl-C held back: flexarm.labelled.NETCDF_LOCKED)
        with deferred(), xr.open_dataset(path, engine=NETCDF_ENGINE, decode_times=False) as ds:
            flexarm_file = RECORD_ATTRIBUTE in ds.attrs
            if not flexarm_file:
                columns, units = {}, {}
                for name in list(ds.coords) + list(ds.data_vars):
                    var = ds[name]
                    if var.ndim != 1:
                        continue
                    columns[str(name)] = np.asarray(var.values, dtype=float)
                    unit = var.attrs.get("units")
                    units[str(name)] = None if unit is None else str(unit)
                return columns, units
    except (OSError, ValueError) as exc:
        raise ParameterError(f"data file {str(path)!r} cannot be read as NetCDF: {exc}") from None
    data, units, _ = read_netcdf(path)  # flexarm's timeseries.nc (CF): t in seconds, units in flexarm's spelling
    return data, {k: ("1" if u == "" else u) for k, u in units.items()}


def read_table(path) -> tuple[dict, dict]:
    """The columns of a data file: (name -> values, name -> unit the file states or None).

    Raises
    ------
    ParameterError
        If the file does not exist or cannot be read, or a CSV cell is not a number (with its row).
    """
    path = Path(path)
    if path.is_dir():
        from ..results import load_run

        result = load_run(path)
        return {k: np.asarray(v, dtype=float) for k, v in result.data.items()}, \
            {k: ("1" if u == "" else u) for k, u in result.units.items()}
    if not path.exists():
        raise ParameterError(f"data file {str(path)!r} does not exist")
    if path.suffix.lower() in (".nc", ".nc4", ".netcdf", ".cdf"):
        from ..input_files import check_file
        from ..results import MAX_SAMPLES_BYTES

        return _read_netcdf(check_file(path, "data file", MAX_SAMPLES_BYTES))
    return _read_csv(path)


def seconds_unit(unit):
    """A time column's unit with CF's ``"seconds since <date>"`` (a NetCDF file's time: seconds from a reference
    date) read as ``"s"``; any other unit (or None) as it is."""
    return "s" if unit is not None and str(unit).startswith("seconds since") else unit


def _same_unit(given, stated, quantity: str, where: str, column: str, path: Path) -> None:
    """Refuse a spec's unit that contradicts the unit the file states for the column (a run folder's, a NetCDF
    variable's ``units``): the values are in the file's unit, so another one would scale them silently (an r in
    m read as mm is 1000 times too short).  A unit flexarm does not know in the file is the spec's to name."""
    if given is None or stated is None:
        return
    try:
        file_factor = unit_factor(stated, quantity, where)
    except ParameterError:
        return
    if unit_factor(given, quantity, where) != file_factor:
        raise ParameterError(f"{where}: {str(given)!r} contradicts the unit {path.name} states for column "
                             f"{column!r}, {str(stated)!r}: its values are in {str(stated)!r}; give that unit or "
                             "leave unit out (the file's is then used)")


def _column(table: dict, units: dict, spec, quantity: str, where: str, path: Path) -> np.ndarray:
    if spec.column not in table:
        have = ", ".join(map(repr, list(table)[:40])) + (" …" if len(table) > 40 else "")
        raise ParameterError(f"{where}: column {spec.column!r} is not in {path.name} (columns: {have})")
    _same_unit(spec.unit, units.get(spec.column), quantity, f"{where}.unit", spec.column, path)
    unit = spec.unit if spec.unit is not None else units.get(spec.column)
    if unit is None:
        example = next(u for u in QUANTITIES[quantity] if u)
        raise ParameterError(f"{where}: column {spec.column!r} of {path.name} has no unit: give one, e.g. "
                             f"{{ column = {spec.column!r}, unit = {example!r} }}")
    return to_si(table[spec.column], unit, quantity, f"{where}.unit")


def _finite(values: np.ndarray, where: str, column: str, rows: np.ndarray) -> None:
    bad = ~np.isfinite(values)
    if bad.any():
        k = int(np.argmax(bad))
        raise ParameterError(f"{where}: column {column!r} has {'NaN' if np.isnan(values[k]) else 'an infinite value'} "
                             f"at row {int(rows[k])} (every sample used must be a finite number; cut the window or "
                             "clean the data)")


def measured(experiment) -> Measured:
    """The data of ``experiment`` (:class:`~flexarm.identification.spec.ExperimentSpec`) in SI on run time.

    Raises
    ------
    ParameterError
        For a missing column, an unknown or missing unit, time that does not strictly increase, NaN or
        infinity in a used sample, a window outside the record, too few samples.
    """
    path = Path(experiment.data)
    where = f"experiment {experiment.name!r}"
    table, units = read_table(path)
    # CSV rows are 1-based with the header as row 1; other files count samples from 1
    rows = np.arange(2, 2 + len(next(iter(table.values())))) if path.suffix.lower() == ".csv" or (
        not path.is_dir() and path.suffix.lower() not in (".nc", ".nc4", ".netcdf", ".cdf")) else \
        np.arange(1, 1 + len(next(iter(table.values()))))
    if experiment.time.column not in table:
        have = ", ".join(map(repr, list(table)[:40]))
        raise ParameterError(f"{where}: time column {experiment.time.column!r} is not in {path.name} (columns: {have})")
    stated = seconds_unit(units.get(experiment.time.column))
    _same_unit(experiment.time.unit, stated, "time", f"{where}: time.unit", experiment.time.column, path)
    time_unit = seconds_unit(experiment.time.unit if experiment.time.unit is not None else stated)
    time_from = "file" if stated is not None else "spec" if experiment.time.unit is not None else "default"
    if time_unit is None:
        time_unit = "s"  # a time column without a unit: seconds (flexarm's own t)
    t_data = to_si(table[experiment.time.column], time_unit, "time", f"{where}: time.unit")
    _finite(t_data, where, experiment.time.column, rows)
    d = np.diff(t_data)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0)) + 1
        raise ParameterError(f"{where}: time column {experiment.time.column!r} does not increase at row {int(rows[k])} "
                             f"(t = {t_data[k]:.9g} s after {t_data[k - 1]:.9g} s): time must strictly increase")
    t0 = float(t_data[0]) if experiment.t0 is None else float(experiment.t0) * unit_factor(time_unit, "time", where)
    t_run = t_data - t0
    start_ok = t_run >= -1e-9 * max(1.0, abs(t0))
    if not start_ok.any():
        raise ParameterError(f"{where}: t0 = {t0:g} s is after the last sample ({t_data[-1]:g} s)")
    t_run, rows, table = t_run[start_ok], rows[start_ok], {k: np.asarray(v)[start_ok] for k, v in table.items()}
    snap = 1e-9 * max(1.0, abs(t0))
    t_read = t_run
    t_run = np.where(np.abs(t_run) < snap, 0.0, t_run)
    if t_run.size > 1 and not t_run[1] > 0:
        # (samples closer than the snap to t = 0: a column 1e-300 s apart read as 100 samples at t = 0, then
        # refused as "solver.t_end = 0.0 is out of range")
        raise ParameterError(f"{where}: time column {experiment.time.column!r} has samples {t_read[1] - t_read[0]:.3g} "
                             f"s apart at row {int(rows[1])} (read in {time_unit!r}): must be >= {snap:.3g} s, the run "
                             "time's resolution (1e-9 of max(1 s, |t0|)); check the time column's unit")
    lo, hi = experiment.window if experiment.window is not None else (0.0, float(t_run[-1]))
    tol = 1e-9 * max(1.0, hi)
    if lo < -tol or hi > t_run[-1] + tol:
        raise ParameterError(f"{where}: window = [{lo:g}, {hi:g}] s is outside the record (run time 0 to "
                             f"{t_run[-1]:g} s, t0 = {t0:g} s of the data's time)")
    inside = (t_run >= lo - tol) & (t_run <= hi + tol)
    if int(inside.sum()) < MIN_SAMPLES:
        raise ParameterError(f"{where}: the window [{lo:g}, {hi:g}] s holds {int(inside.sum())} samples: give at "
                             f"least {MIN_SAMPLES}")
    channels, noise = {}, {}
    for ch in experiment.channels:
        label = f"{where}: channels.{ch.name}"
        values = _column(table, units, ch.column, ch.quantity, label, path)
        _finite(values[inside], label, ch.column.column, rows[inside])
        channels[ch.name] = values[inside]
        if ch.noise is None:
            noise[ch.name] = None
        else:
            unit = ch.column.unit if ch.column.unit is not None else units.get(ch.column.column)
            noise[ch.name] = float(ch.noise) * unit_factor(unit, ch.quantity, f"{label}.unit")
    efforts = {}
    for inp, col in experiment.efforts.items():
        label = f"{where}: efforts.{inp}"
        values = _column(table, units, col, EFFORTS[inp], label, path)
        _finite(values, label, col.column, rows)
        efforts[inp] = values
    references = {}
    for axis, col in experiment.references.items():
        label = f"{where}: references.{axis}"
        values = _column(table, units, col, CHANNELS[axis].quantity, label, path)
        _finite(values, label, col.column, rows)
        references[axis] = values
    t_window = t_run[inside]
    return Measured(experiment=experiment.name, t=t_window, channels=channels, noise=noise, t_all=t_run,
                    efforts=efforts, references=references, dt=uniform_step(t_window), source=str(path),
                    time_unit=str(time_unit), time_unit_from=time_from)

