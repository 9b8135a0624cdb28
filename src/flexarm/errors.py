"""The one error type for bad user input, and the number check that raises it (the failures of a run, which
need NumPy, are :mod:`flexarm.failures`: this module stays cheap to import for the command line).

This module sits below both :mod:`flexarm.parameters` and :mod:`flexarm.motion`
so that ``parameters`` can import ``motion`` (axis drives hold motion profiles)
while ``motion`` still raises the same :class:`ParameterError`, without an
import cycle.

Every message has the form::

    <dotted.name> = <value repr> is out of range: must be <range> (<what>, <unit>)

so that a user who mistyped one value in a TOML file or a ``--set`` override
sees which value, what was given and what would have been accepted.  A value
given by a command-line option is named as the user typed it (:func:`as_given`)::

    --timeout -5.0 is out of range: must be > 0 (wall-time limit of one run, s)
    --to r=9.0 is invalid: ...
"""

from __future__ import annotations

import math
import numbers
from typing import Any, Iterable, Sequence

__all__ = ["ParameterError", "DesignError", "OverflowedNumber", "as_given", "check_array", "check_real", "closeness",
           "closest_dotted", "closest_name", "did_you_mean", "entry_name", "format_value", "range_text",
           "choice_hint", "override_given", "read_float", "unknown_names"]


class ParameterError(ValueError):
    """A configuration value or key is invalid.

    Subclasses :class:`ValueError` so that callers that already catch
    ``ValueError`` keep working; the CLI catches this type to print the
    message without a traceback.
    """


class DesignError(ParameterError):
    """A controller design has no solution for the given configuration (e.g. an LQR whose Riccati equation has
    no stabilising solution because a mode that does not decay cannot be moved by any input).

    A bad-input error (exit status 2): the message names the design, the mode or weights at fault and why.
    """


#: Longest value shown in a message (characters); a longer one is cut, with its size said.
SHOWN_LENGTH = 80


def format_value(value: Any) -> str:
    """Return the ``repr`` of a user-given value, as shown in error messages.

    Parameters
    ----------
    value : object
        The value as the user gave it (any type).

    Returns
    -------
    str
        ``repr(value)``, with NumPy scalars and arrays shown as plain Python
        numbers and lists, because ``np.float64(-1.0)`` would only confuse a
        user who wrote ``-1.0``.  At most about :data:`SHOWN_LENGTH` characters:
        a longer value is cut and its length said (``[0.0, 0.0, … (10000000
        items)]``), so a huge input never makes a huge message.
    """
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 4 * SHOWN_LENGTH:
        # repr() of an integer of more than 4300 digits raises ValueError (Python's conversion limit)
        digits = int(math.log10(abs(value))) + 1
        sign = "-" if value < 0 else ""
        return f"{'a negative' if value < 0 else 'an'} integer of {digits} digits (about {sign}1e{digits - 1})"
    size = len(value) if isinstance(value, (str, bytes, list, tuple, dict)) else None
    if size is not None and size > 4 * SHOWN_LENGTH:  # do not build the repr of a huge value
        value = value[: SHOWN_LENGTH] if not isinstance(value, dict) else dict(list(value.items())[:8])
    elif hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        try:
            size = getattr(value, "size", None)
            if size is not None and size > 4 * SHOWN_LENGTH:
                value = value.ravel()[:SHOWN_LENGTH]
            value = value.tolist()
        except (TypeError, ValueError, AttributeError):  # pragma: no cover - exotic array-likes
            pass
    text = repr(value)
    if len(text) <= SHOWN_LENGTH and (size is None or size <= 4 * SHOWN_LENGTH):
        return text
    unit = "characters" if isinstance(value, str) else "items"
    return text[: SHOWN_LENGTH - 10].rstrip(", ") + f" … ({size} {unit})" if size is not None else \
        text[: SHOWN_LENGTH - 1] + "…"


def as_given(name: str, value: Any, *, quoted: bool = True, shown: str | None = None) -> str:
    """``value`` as the caller gave it under ``name``, the head of a message naming what the caller typed.

    * a parameter or a Python keyword: ``name = value`` (``arm.EI = -1.0``, ``jobs = 0``, ``goal['r'] = 9``);
    * a command-line option (``name`` starts with ``--``): ``--name VALUE`` (``--timeout -5.0``, ``--jobs 0``);
    * an entry of an option's ``NAME=VALUE`` list (``name`` is ``"--option NAME"``): ``--to r=9.0``.

    The value is :func:`format_value`'s; ``quoted=False`` shows an option's value as ``str`` (``--scheduler
    local:2``, not ``'local:2'``; a keyword's stays a repr), ``shown`` as that text (``--bound theta=0.6:-0.1``).
    """
    if name.startswith("--"):
        text = shown if shown is not None else (format_value(value) if quoted else str(value))
        return f"{name}={text}" if " " in name else f"{name} {text}"
    return f"{name} = {shown if shown is not None else format_value(value)}"


def override_given(name: str, setting: str) -> str:
    """The override ``setting`` (``"solver.t_end=..."``) as the caller would give it under ``name``, for a remedy.

    Parameters
    ----------
    name : str
        How the caller gives overrides: a command's option (``"--set"``) or a Python keyword (``"overrides"``).
    setting : str
        The override, ``KEY=VALUE``.

    Returns
    -------
    str
        ``--set solver.t_end=...`` for an option; ``'solver.t_end=...' in overrides`` for a keyword.
    """
    return f"{name} {setting}" if name.startswith("--") else f"{setting!r} in {name}"


def closest_name(word: str, names: Iterable[str]) -> str | None:
    """The one of ``names`` closest to a misspelt ``word``, or None when none is close.

    Closeness is :func:`difflib.get_close_matches`' (a similarity ratio of at least 0.6; the first of equally close
    names), the one rule of every "did you mean" of flexarm's messages.
    """
    import difflib  # (only when a name is unknown: this module stays cheap to import)

    close = difflib.get_close_matches(word, list(names), n=1)
    return close[0] if close else None


def closeness(word: str, name: str) -> float:
    """How close a misspelt ``word`` is to ``name``: :func:`difflib.get_close_matches`' similarity ratio (0 to 1;
    :func:`closest_name` takes a name at 0.6 or more), for choosing between two readings of one word."""
    import difflib  # (only when a name is unknown: this module stays cheap to import)

    return difflib.SequenceMatcher(None, name, word).ratio()


def entry_name(name: str, item: str) -> str:
    """The entry ``item`` of a mapping the caller gave under ``name``, for a message: ``--to r`` for a
    command-line option's ``NAME=VALUE`` list (:func:`as_given` then says ``--to r=9``), ``goal['r']`` for a Python
    keyword's dict (``goal['r'] = 9``)."""
    return f"{name} {item}" if name.startswith("--") else f"{name}[{str(item)!r}]"


def closest_dotted(dotted: str, names: Iterable[str]) -> str | None:
    """The one of the dotted ``names`` closest to a misspelt dotted name, or None when none is close.

    Matched on the last component among the names of ``dotted``'s own section (``axes.phi.motion.rat`` ->
    ``axes.phi.motion.rate``; a name without a dot among the top-level names): on the whole name, the prefix they
    share would make any word close to some name (``motion.qqqqq`` was "did you mean 'motion.rate'?",
    ``solver.qqqqq`` 'solver.rtol').  A last component close to none of the section's is the name of another
    section's when exactly one has it (``arm.t_end`` -> ``solver.t_end``); a section that no name has is
    misspelt itself: the whole name is matched (``sovler.t_end`` -> ``solver.t_end``).  Closeness is
    :func:`closest_name`'s.
    """
    section, _, leaf = dotted.rpartition(".")
    names = [str(n) for n in names]
    own = {n.rpartition(".")[2]: n for n in names if n.rpartition(".")[0] == section}
    if own:
        best = closest_name(leaf, own)
        if best is not None:
            return own[best]
        elsewhere = [n for n in names if n.rpartition(".")[2] == leaf]
        return elsewhere[0] if len(elsewhere) == 1 else None
    return closest_name(dotted, [n for n in names if not dotted.startswith(n + ".")])


def choice_hint(value: Any, choices: Iterable[str], before: str = "; ") -> str:
    """The hint of a message about a value that is none of ``choices`` (an enumerated option: ``controller.type``,
    a drive, a method): ``"; did you mean 'lqr'?"`` for ``'lqrr'``, or ``""`` when none is close
    (:func:`closest_name`, matched ignoring case: ``'radua'`` -> ``'Radau'``) or the value is no string.

    Parameters
    ----------
    value : object
        The value given.
    choices : iterable of str
        The values allowed.
    before : str
        What comes before the hint (:func:`did_you_mean`'s).

    Returns
    -------
    str
        The hint, or ``""``.
    """
    if not isinstance(value, str) or not value.strip():
        return ""
    lowered = {str(c).lower(): str(c) for c in choices}
    best = closest_name(value.strip().lower(), lowered)
    return did_you_mean(lowered[best] if best is not None and lowered[best] != value else None, before)


def did_you_mean(best: str | Sequence[str] | None, before: str = "; ", after: str = "") -> str:
    """The hint of a message about an unknown name: ``before + "did you mean 'best'?" + after``, or ``""`` when
    there is no ``best`` (:func:`closest_name` found none).

    E.g. ``f"unknown scenario 'bse'{did_you_mean('base')}"`` -> ``unknown scenario 'bse'; did you mean 'base'?``,
    and ``did_you_mean('t', " (", ")")`` -> `` (did you mean 't'?)``.  Several equally close names (a list) are
    all offered: ``did you mean 'axes.r.drive', 'axes.theta.drive' or 'axes.phi.drive'?``.
    """
    names = [best] if isinstance(best, str) else list(best or ())
    if not names:
        return ""
    shown = ", ".join(map(repr, names[:-1])) + f" or {names[-1]!r}" if len(names) > 1 else repr(names[0])
    return f"{before}did you mean {shown}?{after}"


def unknown_names(unknown: Iterable, allowed: Iterable) -> str:
    """The unknown keys of a table for a message, sorted, each with its closest allowed one when there is one:
    ``'scenaro' (did you mean 'scenario'?), 'xyz'`` (a key that differs only in case from an allowed one, e.g.
    ``'EI'`` for ``'ei'``, is matched too)."""
    names = [str(a) for a in allowed]
    parts = []
    for key in sorted(map(str, unknown)):
        best = closest_name(key, names) or next((a for a in names if a.lower() == key.lower()), None)
        parts.append(repr(key) + did_you_mean(best, " (", ")"))
    return ", ".join(parts)


def _num(x: float) -> str:
    """Format a bound compactly (``0`` rather than ``0.0``; π/2 by its name, not as 1.5707963267948966)."""
    if isinstance(x, float) and x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    if x == math.pi / 2:
        return "π/2"
    text = repr(x)
    return text[:-2] if text.endswith(".0") else text  # (2**52 = 1/eps: 4503599627370496, not ...496.0)


def range_text(
    lo: float | None = None,
    lo_open: bool = False,
    hi: float | None = None,
    hi_open: bool = False,
    allow_inf: bool = False,
    integer: bool = False,
) -> str:
    """Describe an allowed numeric range in words, e.g. ``"> 0 and < 1"``.

    Parameters
    ----------
    lo : float or None
        Lower bound (in the parameter's own SI unit); ``None`` for unbounded.
    lo_open : bool
        ``True`` if ``lo`` itself is excluded (``>``), ``False`` for ``>=``.
    hi : float or None
        Upper bound (in the parameter's own SI unit); ``None`` for unbounded.
    hi_open : bool
        ``True`` if ``hi`` itself is excluded (``<``), ``False`` for ``<=``.
    allow_inf : bool
        Whether ``+inf`` is accepted (e.g. an unlimited solver step).
    integer : bool
        Whether the value must be an integer.

    Returns
    -------
    str
        The range text, e.g. ``"> 0"``, ``"an integer >= 2"``,
        ``"a finite number"``.
    """
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {_num(lo)}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {_num(hi)}")
    text = " and ".join(parts)
    if integer:
        text = f"an integer {text}".rstrip()
    elif not text:
        text = "a number" if allow_inf else "a finite number"
    if allow_inf:
        text += " (inf allowed)"
    return text


class OverflowedNumber(float):
    """A number literal too large for a float (``1e309``, ``-2e400``), which Python and TOML read as ±inf: the
    infinity, keeping the literal as it was typed (:attr:`text`; its ``repr``, ``str`` and format), so that
    :func:`check_real`, the one check of every number a user gives, refuses it naming the value as typed (it read
    as ``inf``, and a parameter that allows inf, ``limits.F_c``, took it for unlimited without a word).  Made only
    by :func:`read_float`."""

    text: str

    def __new__(cls, text: str) -> OverflowedNumber:
        self = super().__new__(cls, text)
        self.text = text.strip()
        return self

    def __reduce__(self):  # (copied and pickled with its text: float's own would call it with the float)
        return OverflowedNumber, (self.text,)

    def __repr__(self) -> str:
        return self.text

    __str__ = __repr__

    def __format__(self, spec: str) -> str:
        return self.text


def read_float(text: str) -> float:
    """``float(text)`` of a number literal, or, when it overflows (a literal that does not spell inf: ``1e309``),
    an :class:`OverflowedNumber`: the parse_float of every TOML document and override value flexarm reads (the
    same float otherwise, bit for bit: tomllib's own is ``float``).

    Parameters
    ----------
    text : str
        The literal (``"1e-3"``, ``"inf"``, ``"1e309"``).

    Returns
    -------
    float
        The number; an OverflowedNumber (inf) for an overflowing literal.
    """
    value = float(text)
    if value in (math.inf, -math.inf) and "inf" not in text.lower():
        return OverflowedNumber(text)
    return value


def _is_real(value: Any) -> bool:
    # bool is an Integral subclass, but True for a mass is almost certainly a
    # mistake in the input file, so it is rejected explicitly.
    kind = type(value)
    if kind is float or kind is int:  # (what nearly every value is: no ABC check)
        return True
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and type(value).__name__ != "bool_"


def check_real(
    name: str,
    value: Any,
    *,
    what: str = "",
    lo: float | None = None,
    lo_open: bool = False,
    hi: float | None = None,
    hi_open: bool = False,
    allow_inf: bool = False,
    integer: bool = False,
    note: str = "",
) -> float | int:
    """Validate one number and return it as ``float`` (or ``int``).

    Parameters
    ----------
    name : str
        The name for the message, as the caller gave the value: a dotted parameter name, e.g. ``"arm.EI"``, a
        keyword (``"t_end"``), or a command-line option (``"--timeout"``: the message then says ``--timeout
        -5.0``, :func:`as_given`).
    value : object
        The user-given value. Ints are accepted for floats; bools, strings,
        NaN and (unless ``allow_inf``) infinities are rejected.
    what : str
        Description and unit for the message, e.g.
        ``"flexural rigidity, N·m²"``.
    lo, hi : float or None
        Bounds, in the parameter's SI unit; ``None`` for unbounded.
    lo_open, hi_open : bool
        Whether the bounds are strict.
    allow_inf : bool
        Accept ``+inf`` (also given as the string ``"inf"``, since JSON has no
        infinity literal).
    integer : bool
        Require an integer (an ``int``, not ``2.0``: a mode count given as a
        float is a sign of a confused input).
    note : str
        Extra range text appended in the message (e.g. a cross-field rule).

    Returns
    -------
    float or int
        The validated value; ``int`` if ``integer`` else ``float``.

    Raises
    ------
    ParameterError
        If the value has the wrong type, is not finite, or is out of range.
    """
    # The message parts are built only when the value is refused: this runs for every number of every
    # configuration (a sweep resolves thousands), and formatting them costs more than the checks.
    def refused(reason: str, expected_kind: bool) -> ParameterError:
        rng = range_text(lo, lo_open, hi, hi_open, allow_inf, integer) + note
        suffix = f" ({what})" if what else ""
        # "must be > 0" alone would not tell a user who wrote "abc" or nan what is
        # wrong, so type/finiteness failures name the kind of value expected.
        kind = "a number" if allow_inf else "a finite number"
        full = rng if rng.startswith(("a ", "an ")) or not expected_kind else f"{kind} {rng}"
        return ParameterError(f"{as_given(name, given)} is {reason}: must be {full}{suffix}")

    given = value
    if allow_inf and isinstance(value, str) and value.strip().lower() in ("inf", "+inf", "infinity"):
        value = math.inf
    if integer:
        if not (isinstance(value, numbers.Integral) and _is_real(value)):
            raise refused("invalid", False)
        out: float | int = int(value)
    else:
        if not _is_real(value):
            raise refused("invalid", True)
        if type(value) is OverflowedNumber:  # (1e309 typed: read as inf, refused even where inf is allowed)
            raise refused("out of range (beyond the largest float, ±1.8e308)", True)
        try:
            out = float(value)
        except OverflowError:  # an integer beyond the largest float (~1.8e308): no SI quantity is that large
            raise refused("out of range (beyond the largest float, ±1.8e308)", True) from None
        if math.isnan(out) or (math.isinf(out) and not (allow_inf and out > 0)):
            raise refused("invalid", True)
    ok = True
    if lo is not None:
        ok &= out > lo if lo_open else out >= lo
    if hi is not None:
        ok &= out < hi if hi_open else out <= hi
    if not ok:
        raise refused("out of range", False)
    return out


def check_array(name: str, value: Any, size: int, *, what: str = "") -> Any:
    """Validate a vector of ``size`` finite numbers (a state, an operating point) and return it as a float array.

    Parameters
    ----------
    name : str
        The argument's name for the message, e.g. ``"q0"``.
    value : array_like
        The user-given value: a list, a tuple or a 1-D array of real numbers.
    size : int
        The number of entries required.
    what : str
        What the entries are, with their units, for the message, e.g. ``"r, θ, φ and the modal coordinates, m, rad"``.

    Returns
    -------
    numpy.ndarray
        The value as a new float64 array of shape ``(size,)``.

    Raises
    ------
    ParameterError
        If the value is not numbers (strings, None, a nested sequence of unequal rows, a bool array), is not
        of shape ``(size,)`` (a 2-D array with one row included) or holds NaN or an infinity.
    """
    import numpy as np  # (here: this module stays cheap to import for the command line)

    suffix = f" ({what})" if what else ""
    shape = None
    try:
        raw = np.asarray(value)
        # real numbers, also of other types held as objects (Fraction, SymPy's Float; Decimal, a Number but not
        # registered as Real); not strings, bools or complex numbers
        real = raw.dtype.kind in "iuf" or (raw.dtype.kind == "O" and all(
            _is_real(x) or (isinstance(x, numbers.Number) and not isinstance(x, numbers.Complex)) for x in raw.ravel()))
        array = np.array(raw, dtype=float) if real else None
        shape = raw.shape
    except (TypeError, ValueError, OverflowError):
        array = None
    if array is None:
        raise ParameterError(f"{name} = {format_value(value)} is invalid: must be {size} finite numbers{suffix}")
    if array.shape != (size,):
        raise ParameterError(f"{name} of shape {shape} is invalid: must be shape ({size},), {size} finite "
                             f"numbers{suffix}")
    if not np.isfinite(array).all():
        raise ParameterError(f"{name} = {format_value(array)} is invalid: must be {size} finite numbers{suffix}")
    return array
