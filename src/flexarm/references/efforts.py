"""Feed-forward efforts against time (``[feedforward]``): a table of inputs, as exact piecewise polynomials.

The efforts u_ff(t) of a CSV table (header ``t`` and input names; N or N·m against s) are a signal of time
like a reference, so they take the same form, a :class:`~flexarm.references.profiles.PPolyReference` with one
piecewise polynomial per plant input, and the same route to the compiled path (the kernel evaluates its
PPoly pieces beside the reference's).  The controller adds them to its output before the actuator limits
(:func:`flexarm.design.feedforward.with_feedforward`); ``controller.type = "open-loop"`` applies them
alone.  Interpolation between rows: ``previous`` (zero-order hold, default: what a digital controller or the
planner's piecewise-constant efforts hold), ``linear``, ``pchip`` or ``cubic`` (a not-a-knot spline, for
efforts recorded on a fine grid); outside the table the first and last rows hold.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ParameterError, format_value
from .profiles import PPolyReference, read_table, table_ppolys

__all__ = ["effort_signal", "effort_signal_from_config", "state_signal_from_config", "write_effort_table"]


def effort_signal(t, efforts: dict, input_names, interpolation: str = "previous", start: float = 0.0,
                  source: str = "") -> PPolyReference:
    """The efforts ``efforts[name]`` at times ``t`` (s) as one PPoly per input of ``input_names`` (a missing
    input is zero), shifted by ``start`` (s)."""
    t = np.asarray(t, dtype=float) + float(start)
    ppolys = []
    for name in input_names:
        values = np.asarray(efforts.get(name, np.zeros(t.size)), dtype=float)
        ppolys.append(table_ppolys(t, values, interpolation, axis=name, cubic_ends="not-a-knot"))
    description = {"type": "feedforward", "inputs": list(input_names), "interpolation": interpolation,
                   "start": float(start), "rows": int(t.size), "t_range_s": [float(t[0]), float(t[-1])]}
    if source:
        description["table"] = source
    return PPolyReference(ppolys, description)


def effort_signal_from_config(config, input_names, table_dir=None) -> PPolyReference | None:
    """The feed-forward efforts of ``config.feedforward`` for a plant with inputs ``input_names``, or None when
    no table is given.

    Raises
    ------
    ParameterError
        If the table cannot be read, is malformed (:func:`~flexarm.references.profiles.read_table` names the
        row), names no input of the plant or a column that is not one.
    """
    ff = config.feedforward
    if not ff.table:
        return None
    path = Path(ff.table)
    if not path.is_absolute() and table_dir is not None:
        path = Path(table_dir) / path
    names = tuple(input_names)
    key = _table_key(path, ff.interpolation, ff.start, names)
    if key is not None and key in _SIGNALS:
        return _SIGNALS[key]
    columns = read_table(path, name="feedforward.table", columns=None)
    unknown = [c for c in columns if c != "t" and c not in names]
    if unknown:
        raise ParameterError(f"feedforward.table = {format_value(str(ff.table))}: column(s) "
                             f"{', '.join(repr(c) for c in unknown)} name no input of this plant (inputs: "
                             f"{', '.join(names)}; N or N·m)")
    if not any(c in names for c in columns):
        raise ParameterError(f"feedforward.table = {format_value(str(ff.table))} has no effort column: give t "
                             f"and at least one of {', '.join(names)} (N or N·m)")
    signal = effort_signal(columns["t"], columns, names, ff.interpolation, ff.start, source=str(ff.table))
    if key is not None:
        while len(_SIGNALS) >= _CACHED:
            _SIGNALS.pop(next(iter(_SIGNALS)))
        _SIGNALS[key] = signal
    return signal


def state_signal_from_config(config, coordinates, table_dir=None) -> tuple[tuple, PPolyReference | None]:
    """The planned motion of ``config.feedforward.states``: (the names it gives, of ``coordinates``, in that
    order; one PPoly per name, a not-a-knot cubic spline through the rows shifted by ``feedforward.start`` and
    held at the first and last rows outside), or ((), None) when no table is given.  ``coordinates``: the
    result names a controller could take about the table (e.g. the flexible q11, q21, …, m).

    Raises
    ------
    ParameterError
        If the table cannot be read or is malformed, or names something that is not one of ``coordinates``, or
        nothing.
    """
    ff = config.feedforward
    if not ff.states:
        return (), None
    path = Path(ff.states)
    if not path.is_absolute() and table_dir is not None:
        path = Path(table_dir) / path
    columns = read_table(path, name="feedforward.states", columns=None)
    unknown = [c for c in columns if c != "t" and c not in coordinates]
    if unknown or len(columns) < 2:
        raise ParameterError(f"feedforward.states = {format_value(str(ff.states))}: column(s) "
                             f"{', '.join(repr(c) for c in unknown) or '(none)'} name no coordinate the controller "
                             f"feeds back beside the reference (give t and any of {', '.join(coordinates)}; m)")
    t = np.asarray(columns["t"], dtype=float) + float(ff.start)
    names = tuple(c for c in coordinates if c in columns)
    ppolys = [table_ppolys(t, columns[name], "cubic", axis=name, cubic_ends="not-a-knot") for name in names]
    return names, PPolyReference(ppolys, {"type": "planned states", "coordinates": list(names),
                                          "table": str(ff.states), "rows": int(t.size)})


#: Signals of the last tables read, by file (path, inode, size, modification and change times) and settings:
#: the runs of a fit or a sweep replay one table many times, and reading and interpolating its rows costs a
#: third of a short run (750 rows: 5.7 ms against an 18 ms ring-down run; 10 000 rows: 24 ms, measured
#: 2026-12-24), a cache hit 0.07 ms.
_SIGNALS: dict = {}
_CACHED = 4


def _table_key(path: Path, interpolation: str, start: float, names: tuple):
    """What makes a table's signal the same: the file as it is now and the settings; None if it cannot be
    examined (the reading then says why).  The change time is in the key because no one can set it: a file
    rewritten in place with its size and modification time kept (``cp -p``, ``touch -r``, a coarse clock)
    changes it."""
    try:
        st = path.stat()
    except OSError:
        return None
    return (str(path.resolve()), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns, interpolation,
            float(start), names)


def write_effort_table(path, t, efforts: dict, input_names) -> Path:
    """Write the efforts as a feed-forward CSV table (header ``t`` and ``input_names``; full float precision),
    atomically; returns the path."""
    from ..fileio import atomic_write_text

    t = np.asarray(t, dtype=float)
    names = list(input_names)
    lines = [",".join(["t", *names])]
    columns = [np.asarray(efforts.get(n, np.zeros(t.size)), dtype=float) for n in names]
    for k in range(t.size):
        lines.append(",".join(repr(float(v)) for v in (t[k], *(c[k] for c in columns))))
    atomic_write_text(Path(path), "\n".join(lines) + "\n")
    return Path(path)
