"""Motion profiles of the rigid axes that are not steps, each an exact piecewise polynomial.

Every profile is a rest-to-rest move of one axis from its initial value x0 (``config.initial``) to its goal
x1 (``config.reference``), starting at ``reference.start`` (s); before the start it rests at x0, after the
end at x1.  Units are those of the axis (m, m/s, m/s², m/s³ for r; rad, rad/s, … for θ and φ).

``step`` (default, the report)
    x1 from the start on (:class:`~flexarm.references.base.StepReference`).
``trapezoid``
    Velocity and acceleration limits v_max, a_max: accelerate at a_max, cruise at v_max, decelerate at a_max
    (a triangle when the move is too short to reach v_max).  Piecewise quadratic; the acceleration jumps.
``scurve``
    Jerk-limited ("double S", seven phases): jerk ±j_max, acceleration ≤ a_max, velocity ≤ v_max; the
    phases that cannot be reached are dropped (Biagiotti & Melchiorri, *Trajectory Planning for Automatic
    Machines and Robots*, 2008, §3.4, rest to rest).  Piecewise cubic; the acceleration is continuous.
``minimum_jerk``
    x0 + (x1 − x0)(10s³ − 15s⁴ + 6s⁵), s = (t − start)/duration (Flash & Hogan 1985; the same quintic as the
    prescribed motion ``smooth_step``): velocity and acceleration zero at both ends.
``table``
    Positions given at times t_k in a CSV file (header ``t`` and the axis names), interpolated linearly
    (default), by PCHIP (monotone, C¹) or by a cubic spline with zero end velocities (C²); held at the first
    and last values outside the table.

A profile is a :class:`PPolyReference`: one :class:`scipy.interpolate.PPoly` per axis, evaluated (position,
velocity, acceleration) by :func:`evaluate_ppoly`, which reproduces SciPy's own evaluation bit for bit
but ~20× faster on scalars, so ``to_ppoly()[k](t) == position(t)[k]`` exactly.
"""

from __future__ import annotations

import bisect
import csv
import io
import math
import os
from array import array
from pathlib import Path

import numpy as np

from ..errors import ParameterError, choice_hint, closest_name, did_you_mean, format_value
from ..input_files import MiB, read_text, shown_path
from .base import ReferenceSignal, StepReference


def scipy_interpolate():
    """The :mod:`scipy.interpolate` module, imported on first use."""
    # scipy.interpolate costs ~0.2 s to import: only when a profile is built, not for the report's steps
    import scipy.interpolate

    return scipy.interpolate


__all__ = ["PPolyReference", "evaluate_ppoly", "trapezoid_ppoly", "scurve_ppoly", "minimum_jerk_ppoly",
           "table_ppolys", "read_table", "reference_from_config", "AXES", "PROFILE_NAMES", "MAX_TABLE_ROWS",
           "MAX_TABLE_BYTES"]

AXES = ("r", "theta", "phi")
PROFILE_NAMES = ("step", "trapezoid", "scurve", "minimum_jerk", "table")


class _FastPPoly:
    """Scalar evaluation of one PPoly, in SciPy's order of operations (lowest power first, z *= s).

    Built in time linear in the pieces, without a Python loop over them: the breakpoints become one list
    (``bisect`` on it is the fastest scalar search), shared between a PPoly and its derivatives (``x``); the
    coefficients, constant term first, are lists per piece up to :data:`LIST_PIECES` pieces (fastest to
    evaluate) and one array beyond (a table's 10^6 pieces as lists would take ~30 times the memory), a row
    turned into floats when it is used.
    """

    __slots__ = ("x", "c", "last")
    #: Pieces up to which the coefficients are kept as Python lists.
    LIST_PIECES = 4096

    def __init__(self, pp: PPoly, x: list | None = None):
        self.x = x if x is not None else pp.x.tolist()
        # per interval (row), the coefficients from the constant term upwards
        c = np.ascontiguousarray(pp.c[::-1].T, dtype=float)
        self.c = c.tolist() if c.shape[0] <= self.LIST_PIECES else c
        self.last = c.shape[0] - 1

    def __call__(self, t: float) -> float:
        i = bisect.bisect_right(self.x, t) - 1
        i = 0 if i < 0 else (self.last if i > self.last else i)
        s = t - self.x[i]
        coeffs = self.c[i]
        if type(coeffs) is not list:
            coeffs = coeffs.tolist()
        res, z = 0.0, 1.0
        top = len(coeffs) - 1
        for k, ck in enumerate(coeffs):
            res = res + ck * z
            if k < top:
                z *= s
        return res


def evaluate_ppoly(pp: PPoly, t: float) -> float:
    """``pp(t)`` for a scalar t, identical to SciPy's result (see :class:`_FastPPoly`)."""
    return _FastPPoly(pp)(float(t))


def _derivative(pp: PPoly, order: int) -> PPoly:
    if pp.c.shape[0] <= order:  # scipy keeps one zero coefficient row
        return scipy_interpolate().PPoly(np.zeros((1, pp.c.shape[1])), pp.x, extrapolate=True)
    return pp.derivative(order)


class PPolyReference(ReferenceSignal):
    """A reference given by one exact piecewise polynomial per axis (position; velocity and acceleration are
    its derivatives).

    Parameters
    ----------
    ppolys : sequence of scipy.interpolate.PPoly
        Position of each axis against time (s), m or rad; extrapolated by the end pieces (which should be
        constant: a reference rests before and after its move).
    description : dict, optional
        What the reference is, for run.json.
    """

    def __init__(self, ppolys, description: dict | None = None):
        self.ppolys = [p if p.extrapolate else scipy_interpolate().PPoly(p.c, p.x, extrapolate=True)
                       for p in ppolys]
        self.n_axes = len(self.ppolys)
        self._description = dict(description or {"type": "ppoly"})
        self._pos = [_FastPPoly(p) for p in self.ppolys]
        self._vel = [_FastPPoly(_derivative(p, 1), f.x) for p, f in zip(self.ppolys, self._pos)]
        self._acc = [_FastPPoly(_derivative(p, 2), f.x) for p, f in zip(self.ppolys, self._pos)]

    def position(self, t):
        t = float(t)
        return np.array([f(t) for f in self._pos])

    def velocity(self, t):
        t = float(t)
        return np.array([f(t) for f in self._vel])

    def acceleration(self, t):
        t = float(t)
        return np.array([f(t) for f in self._acc])

    def to_ppoly(self) -> list:
        return list(self.ppolys)

    @property
    def end_time(self) -> float:
        """Time from which every axis rests at its final value, s (0 for a reference that never moves)."""
        return max([rest_time(p) for p in self.ppolys] + [0.0])

    def constant_from(self) -> float:
        """:attr:`end_time`: from then on every axis rests at its final value."""
        return self.end_time

    def describe(self) -> dict:
        return dict(self._description)


def rest_time(pp: PPoly) -> float:
    """The breakpoint from which ``pp`` is constant at its final value (−inf if it is constant throughout)."""
    c = pp.c
    final = c[-1, -1]
    # pieces before the last that move (a non-constant term) or rest elsewhere; the last is taken as resting
    moving = np.flatnonzero(np.any(c[:-1, :-1] != 0, axis=0) | (c[-1, :-1] != final))
    i = int(moving[-1]) + 1 if moving.size else 0
    return float(pp.x[i]) if i > 0 else -math.inf


# --------------------------------------------------------------------------- building blocks


def _constant(value: float, at: float) -> PPoly:
    return scipy_interpolate().PPoly(np.array([[float(value)]]), np.array([at - 1.0, at]), extrapolate=True)


def _from_segments(x0: float, start: float, segments, x1: float) -> PPoly:
    """The cubic pieces of a move made of segments of constant jerk.

    ``segments``: (duration s, acceleration at the segment's start, jerk) in the direction of the move, so
    p(τ) = p0 + v0 τ + a0 τ²/2 + j τ³/6 with the state (p0, v0) carried from segment to segment.  The move
    ends resting at ``x1`` (the integrated end differs from x1 by rounding only; the last piece is x1).
    """
    breaks = [start - 1.0, start]
    coeffs = [[0.0, 0.0, 0.0, float(x0)]]  # rest before the start
    p, v, t = float(x0), 0.0, float(start)
    for duration, a0, jerk in segments:
        if duration <= 0.0:
            continue
        coeffs.append([jerk / 6.0, a0 / 2.0, v, p])
        p = p + v * duration + a0 * duration**2 / 2.0 + jerk * duration**3 / 6.0
        v = v + a0 * duration + jerk * duration**2 / 2.0
        t = t + duration
        breaks.append(t)
    coeffs.append([0.0, 0.0, 0.0, float(x1)])
    breaks.append(t + 1.0)
    return scipy_interpolate().PPoly(np.array(coeffs).T, np.array(breaks), extrapolate=True)


def _check_limit(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ParameterError(f"{name} = {format_value(value)} is out of range: must be > 0 (a finite limit)")
    return float(value)


def trapezoid_ppoly(x0: float, x1: float, v_max: float, a_max: float, start: float = 0.0,
                    names=("v_max", "a_max")) -> PPoly:
    """Trapezoidal velocity profile from x0 to x1 with |v| ≤ v_max and |a| ≤ a_max (minimum time)."""
    v_max, a_max = _check_limit(names[0], v_max), _check_limit(names[1], a_max)
    d = abs(x1 - x0)
    if d == 0.0:
        return _constant(x0, start)
    s = math.copysign(1.0, x1 - x0)
    if d >= v_max**2 / a_max:  # v_max reached: accelerate, cruise, decelerate
        t_a, v_peak = v_max / a_max, v_max
        t_v = (d - v_max**2 / a_max) / v_max
    else:  # triangle
        t_a = math.sqrt(d / a_max)
        v_peak, t_v = a_max * t_a, 0.0
    del v_peak
    segments = [(t_a, s * a_max, 0.0), (t_v, 0.0, 0.0), (t_a, -s * a_max, 0.0)]
    return _from_segments(x0, start, segments, x1)


def scurve_ppoly(x0: float, x1: float, v_max: float, a_max: float, j_max: float, start: float = 0.0,
                 names=("v_max", "a_max", "j_max")) -> PPoly:
    """Jerk-limited rest-to-rest move (double S): |v| ≤ v_max, |a| ≤ a_max, |jerk| ≤ j_max.

    Durations (Biagiotti & Melchiorri §3.4 with zero end velocities): T_j the jerk phases, T_a the whole
    acceleration phase, T_v the cruise.  If a_max is not reached, T_j = √(v_max/j_max) (velocity-limited)
    or the move is too short and T_j = (d/(2 j_max))^(1/3) with T_v = 0.
    """
    v, a, j = (_check_limit(n, val) for n, val in zip(names, (v_max, a_max, j_max)))
    d = abs(x1 - x0)
    if d == 0.0:
        return _constant(x0, start)
    s = math.copysign(1.0, x1 - x0)
    # acceleration phase reaching v (if the distance allows it)
    if v * j >= a * a:
        t_j = a / j
        t_a = t_j + v / a
    else:
        t_j = math.sqrt(v / j)
        t_a = 2 * t_j
    t_v = d / v - t_a
    if t_v < 0.0:  # v is not reached: the largest speed the distance allows
        t_v = 0.0
        if d >= 2 * a**3 / j**2:  # a still reached
            t_j = a / j
            t_a = (a * a / j + math.sqrt((a * a / j) ** 2 + 4 * d * a)) / (2 * a)
        else:
            t_j = (d / (2 * j)) ** (1.0 / 3.0)
            t_a = 2 * t_j
    a_lim = j * t_j
    flat = t_a - 2 * t_j
    segments = [(t_j, 0.0, s * j), (flat, s * a_lim, 0.0), (t_j, s * a_lim, -s * j), (t_v, 0.0, 0.0),
                (t_j, 0.0, -s * j), (flat, -s * a_lim, 0.0), (t_j, -s * a_lim, s * j)]
    return _from_segments(x0, start, segments, x1)


def minimum_jerk_ppoly(x0: float, x1: float, duration: float, start: float = 0.0, name: str = "duration") -> PPoly:
    """x0 + (x1 − x0)(10s³ − 15s⁴ + 6s⁵), s = (t − start)/duration, at rest outside [start, start + duration]."""
    T = _check_limit(name, duration)
    d = x1 - x0
    move = [6 * d / T**5, -15 * d / T**4, 10 * d / T**3, 0.0, 0.0, float(x0)]
    rest0 = [0.0] * 5 + [float(x0)]
    rest1 = [0.0] * 5 + [float(x1)]
    return scipy_interpolate().PPoly(np.array([rest0, move, rest1]).T,
                                     np.array([start - 1.0, start, start + T, start + T + 1.0]), extrapolate=True)


# --------------------------------------------------------------------------- tables

INTERPOLATIONS = ("linear", "pchip", "cubic")
#: Columns a reference table may have: the time and the axes.
TABLE_COLUMNS = ("t",) + AXES
#: Largest reference table: rows of data, and bytes of the file (10^6 rows of four full-precision numbers fit).
MAX_TABLE_ROWS = 1_000_000
MAX_TABLE_BYTES = 128 * MiB
_TABLE_FORMAT = ("a reference table is CSV: a header of t and axis names (r, theta, phi), then one row of numbers "
                 "per time")
_TABLE_CACHE: dict = {}


def _table_format(columns) -> str:
    return _TABLE_FORMAT if columns == TABLE_COLUMNS else ("a table is CSV: a header of t and column names, then "
                                                           "one row of numbers per time")


def _table_error(name: str, path, text: str) -> ParameterError:
    return ParameterError(f"{name} = {shown_path(path)}: {text}")


def read_table(path, name: str = "reference.table", columns: tuple | None = TABLE_COLUMNS) -> dict:
    """The columns of a reference table (CSV: header row with ``t`` and axis names; numbers below).

    ``columns``: the names a header may use (None: any, the caller checks them; a feed-forward table names
    the plant's inputs); ``t`` is required either way.

    Blank lines and lines starting with ``#`` are skipped.  At most :data:`MAX_TABLE_ROWS` rows and
    :data:`MAX_TABLE_BYTES` bytes; the file must be a regular file (:mod:`flexarm.input_files`).  Messages name
    the line and column of what is wrong and what was expected; they never quote the file (it could be any
    file the user can read).  A file read before (same path, inode, size, modification and change times) is not
    parsed again.

    Returns
    -------
    dict
        Column name -> values (ndarray; ``t`` in s, r in m, θ and φ in rad).

    Raises
    ------
    ParameterError
        If the file cannot be read or is too large, its header is not ``t`` and axis names, a row has the wrong
        number of entries, an entry is not a finite number, there are fewer than two rows or more than the
        limit, or the times do not strictly increase (naming the line).
    """
    path = Path(path)
    text = read_text(path, f"{name} =", MAX_TABLE_BYTES, kind="a reference table")
    try:
        st = os.stat(path)
        key = (os.path.realpath(path), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns, name, columns)
    except OSError:  # pragma: no cover - removed since the read
        key = None
    if key is not None and key in _TABLE_CACHE:
        return {h: v.copy() for h, v in _TABLE_CACHE[key].items()}
    table = _parse_fast(text, name, path, columns)
    if table is None or np.any(np.diff(table["t"]) <= 0):  # the line-by-line parse says what is wrong, and where
        table, lines = _parse_lines(text, name, path, columns)
        t = table["t"]
        bad = np.flatnonzero(np.diff(t) <= 0)
        if bad.size:
            k = int(bad[0])
            raise _table_error(name, path, f"t must strictly increase, but line {lines[k + 1]} has t = "
                               f"{float(t[k + 1])!r} after t = {float(t[k])!r} (s)")
    if key is not None:
        _TABLE_CACHE.clear()  # one table kept: a run reads its table more than once, a sweep the same one
        _TABLE_CACHE[key] = table
        return {h: v.copy() for h, v in table.items()}
    return table


def _header(row, line: int, name: str, path, columns: tuple | None = TABLE_COLUMNS) -> list:
    header = [cell.strip() for cell in row]
    for k, cell in enumerate(header, start=1):
        if columns is not None and cell not in columns:
            hint = did_you_mean(closest_name(cell, columns), " (", ")")
            raise _table_error(name, path, f"line {line} (the header), column {k} of {len(header)} is not one of "
                               f"{', '.join(columns)}{hint}: {_table_format(columns)}")
        if header.index(cell) != k - 1:
            raise _table_error(name, path, f"line {line} (the header): column {k} repeats {cell!r}")
    if "t" not in header:
        raise _table_error(name, path, f"line {line} (the header) has no column t: {_table_format(columns)}")
    return header


def _skipped(row) -> bool:
    return not row or not "".join(row).strip() or row[0].lstrip().startswith("#")


def _parse_fast(text: str, name: str, path, columns: tuple | None = TABLE_COLUMNS) -> dict | None:
    """The table parsed in C (:func:`numpy.loadtxt`) when it is plain (no comments or quotes after the header,
    every row complete, finite, within the limit); None when anything is unusual (the line-by-line parse then
    says what).  ~10x faster than the line-by-line parse on a 10^6-row table."""
    offset, line = 0, 0
    while offset < len(text):
        end = text.find("\n", offset)
        end = len(text) if end < 0 else end + 1
        line += 1
        row = next(csv.reader([text[offset:end]]), [])
        offset = end
        if not _skipped(row):
            header = _header(row, line, name, path, columns)
            break
    else:
        return None
    body = text[offset:]
    if "#" in body or '"' in body or "\r" in body:
        return None
    try:
        # bytes, not a StringIO: that would hold the text as 4 bytes per character
        data = np.loadtxt(io.BytesIO(body.encode("utf-8")), delimiter=",", dtype=float, ndmin=2, comments=None,
                          max_rows=MAX_TABLE_ROWS + 1)
    except ValueError:
        return None
    if data.shape[0] < 2 or data.shape[0] > MAX_TABLE_ROWS or data.shape[1] != len(header) \
            or not np.all(np.isfinite(data)):
        return None
    return {h: np.ascontiguousarray(data[:, k]) for k, h in enumerate(header)}


def _parse_lines(text: str, name: str, path, allowed: tuple | None = TABLE_COLUMNS) -> tuple[dict, array]:
    """The table parsed line by line: (columns, the file's line of each data row); every problem raised."""
    reader = csv.reader(io.StringIO(text))
    header = None
    columns: list = []
    lines = array("q")  # the file's line of each data row, for the messages
    rows = 0
    for row in reader:
        if _skipped(row):
            continue
        line = reader.line_num
        if header is None:
            header = _header(row, line, name, path, allowed)
            columns = [array("d") for _ in header]
            continue
        if len(row) != len(header):
            raise _table_error(name, path, f"line {line} has {len(row)} entries, the header {len(header)} "
                               f"({', '.join(header)})")
        rows += 1
        if rows > MAX_TABLE_ROWS:
            raise _table_error(name, path, f"more than {MAX_TABLE_ROWS:,} rows, the limit of a reference table "
                               "(resample it)")
        for k, (h, cell, col) in enumerate(zip(header, row, columns), start=1):
            try:
                value = float(cell)
            except ValueError:
                raise _table_error(name, path, f"line {line}, column {k} ({h}) is not a number") from None
            if not math.isfinite(value):
                raise _table_error(name, path, f"line {line}, column {k} ({h}) = {value!r} is out of range: must "
                                   "be finite")
            col.append(value)
        lines.append(line)
    if header is None:
        raise _table_error(name, path, f"the table is empty: {_table_format(allowed)}")
    table = {h: np.frombuffer(col, dtype=float).copy() for h, col in zip(header, columns)}
    if table["t"].size < 2:
        raise _table_error(name, path, "needs at least two rows of t and positions")
    return table, lines


def _finite_pieces(pp: PPoly, t, axis: str, interpolation: str) -> None:
    """Refuse a table whose interpolant, velocity or acceleration overflows a float between two rows."""
    for order, what in ((0, "position"), (1, "velocity"), (2, "acceleration")):
        c = _derivative(pp, order).c if order else pp.c
        bad = np.flatnonzero(~np.all(np.isfinite(c), axis=0))
        if bad.size:
            k = min(max(int(bad[0]) - 1, 0), len(t) - 2)  # the pieces are [before, rows…, after]
            raise ParameterError(f"reference.table: the {interpolation} interpolation of {axis} has a {what} that "
                                 f"overflows a float (beyond ±1.8e308) between t = {float(t[k])!r} and "
                                 f"t = {float(t[k + 1])!r} s: the table's values or their rates are too large")


def table_ppolys(t, values, interpolation: str = "linear", axis: str = "the column",
                 cubic_ends: str = "clamped") -> PPoly:
    """Positions ``values`` at the times ``t`` as a PPoly held constant outside [t_0, t_end].

    ``linear``: straight lines between the points; ``pchip``: monotone piecewise cubic (no overshoot between
    points, C¹); ``cubic``: cubic spline (C²) with the end conditions ``cubic_ends`` of
    :class:`scipy.interpolate.CubicSpline` (default "clamped": zero velocity at both ends, a reference at rest);
    ``previous``: each value until the next time (a zero-order hold, for sampled efforts).

    Raises
    ------
    ParameterError
        If a rate between two rows, or the interpolant's position, velocity or acceleration, overflows a float
        (``axis`` names the column in the message).
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(values, dtype=float)
    if interpolation not in INTERPOLATIONS + ("previous",):
        raise ParameterError(f"reference.table_interpolation = {format_value(interpolation)} is out of range: "
                             f"must be one of {', '.join(repr(i) for i in INTERPOLATIONS)}"
                             + choice_hint(interpolation, INTERPOLATIONS))
    with np.errstate(over="ignore", invalid="ignore"):
        slope = np.diff(x) / np.diff(t)
    bad = np.flatnonzero(~np.isfinite(slope))
    if bad.size:
        k = int(bad[0])
        raise ParameterError(f"reference.table: {axis} moves from {float(x[k])!r} to {float(x[k + 1])!r} between "
                             f"t = {float(t[k])!r} and t = {float(t[k + 1])!r} s: a rate that overflows a float "
                             "(beyond ±1.8e308 per s)")
    with np.errstate(over="ignore", invalid="ignore"):
        if interpolation == "previous":
            inner = x[None, :-1]
        elif interpolation == "linear":
            inner = np.vstack([np.zeros_like(slope), slope, x[:-1]])
        elif interpolation == "pchip":
            inner = _cubic_rows(scipy_interpolate().PchipInterpolator(t, x))
        else:
            inner = _cubic_rows(scipy_interpolate().CubicSpline(t, x, bc_type=cubic_ends))
    k = inner.shape[0]
    before = np.zeros((k, 1))
    before[-1, 0] = x[0]
    after = np.zeros((k, 1))
    after[-1, 0] = x[-1]
    c = np.hstack([before, inner, after])
    breaks = np.concatenate([[t[0] - 1.0], t, [t[-1] + 1.0]])
    pp = scipy_interpolate().PPoly(c, breaks, extrapolate=True)
    with np.errstate(over="ignore", invalid="ignore"):
        _finite_pieces(pp, t, axis, interpolation)
    return pp


def _cubic_rows(pp) -> np.ndarray:
    c = np.asarray(pp.c, dtype=float)
    if c.shape[0] < 4:
        c = np.vstack([np.zeros((4 - c.shape[0], c.shape[1])), c])
    return c


# --------------------------------------------------------------------------- from the configuration


def axis_profile(ref, axis: str) -> str:
    """The profile of ``axis`` in a :class:`flexarm.parameters.Reference` (its own, or the common one)."""
    own = getattr(ref, f"profile_{axis}")
    return ref.profile if own == "inherit" else own


def reference_from_config(config, table_dir=None) -> ReferenceSignal:
    """The reference of ``config`` (``[reference]`` and ``[initial]``).

    All axes ``step`` (the default) gives the report's :class:`StepReference` (values = the goals), exactly as
    before; any other profile a :class:`PPolyReference` from the initial values to the goals.

    Parameters
    ----------
    table_dir : path, optional
        Folder a relative ``reference.table`` path is taken from (default: the current directory).
    """
    ref, ini = config.reference, config.initial
    goals = [float(getattr(ref, a)) for a in AXES]
    kinds = [axis_profile(ref, a) for a in AXES]
    if all(k == "step" for k in kinds) and ref.start == 0.0:
        return StepReference(goals)
    starts = [float(getattr(ini, a)) for a in AXES]
    table = None
    if "table" in kinds:
        if not ref.table:
            raise ParameterError("reference.table = '' is invalid: a 'table' profile needs the path of a CSV file "
                                 "with columns t and the axis names")
        path = Path(ref.table)
        if not path.is_absolute() and table_dir is not None:
            path = Path(table_dir) / path
        table = read_table(path)
    ppolys, described = [], {}
    for axis, kind, x0, x1 in zip(AXES, kinds, starts, goals):
        if kind == "step":
            # the report's step, at the start time: x0 before, the goal from then on
            (pp,) = StepReference([x1], initial=[x0], start=ref.start).to_ppoly()
            described[axis] = {"profile": "step", "initial": x0, "goal": x1, "start": ref.start}
        elif kind == "trapezoid":
            names = (f"reference.v_max_{axis}", f"reference.a_max_{axis}")
            pp = trapezoid_ppoly(x0, x1, getattr(ref, f"v_max_{axis}"), getattr(ref, f"a_max_{axis}"), ref.start, names)
            described[axis] = {"profile": kind, "v_max": getattr(ref, f"v_max_{axis}"),
                               "a_max": getattr(ref, f"a_max_{axis}")}
        elif kind == "scurve":
            names = (f"reference.v_max_{axis}", f"reference.a_max_{axis}", f"reference.j_max_{axis}")
            pp = scurve_ppoly(x0, x1, getattr(ref, f"v_max_{axis}"), getattr(ref, f"a_max_{axis}"),
                              getattr(ref, f"j_max_{axis}"), ref.start, names)
            described[axis] = {"profile": kind, "v_max": getattr(ref, f"v_max_{axis}"),
                               "a_max": getattr(ref, f"a_max_{axis}"), "j_max": getattr(ref, f"j_max_{axis}")}
        elif kind == "minimum_jerk":
            pp = minimum_jerk_ppoly(x0, x1, ref.duration, ref.start, "reference.duration")
            described[axis] = {"profile": kind, "duration": ref.duration}
        elif kind == "table":
            if axis not in table:
                raise ParameterError(f"reference.profile_{axis} = 'table' but the table {ref.table} has no "
                                     f"column {axis!r} (columns: {', '.join(table)})")
            if abs(table[axis][-1] - x1) > 1e-9 * max(1.0, abs(x1)):
                raise ParameterError(f"reference.table ends at {axis} = {float(table[axis][-1])!r} but "
                                     f"reference.{axis} = {float(x1)!r}: set reference.{axis} to the table's final "
                                     "value (the goal the metrics measure against)")
            pp = table_ppolys(table["t"] + ref.start, table[axis], ref.table_interpolation, axis=axis)
            described[axis] = {"profile": kind, "table": str(ref.table), "interpolation": ref.table_interpolation}
        else:  # pragma: no cover - the parameter spec admits only PROFILE_NAMES
            raise ParameterError(f"reference profile {kind!r} is unknown")
        if kind != "step":
            described[axis].update(initial=x0, goal=x1, start=ref.start)
        ppolys.append(pp)
    return PPolyReference(ppolys, {"type": "profile", "axes": described})
