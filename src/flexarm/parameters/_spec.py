"""How one parameter is checked, coerced and documented: the machinery every section module uses."""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Iterable, Mapping
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError, check_real, choice_hint, format_value, range_text
from ..motion import PROFILES, MotionProfile, profile_from_dict

#: Joint names, in the order of the generalised coordinates (r, θ, φ).
AXES: tuple[str, ...] = ("r", "theta", "phi")

_AXIS_WORDS = {"r": "radial (telescoping)", "theta": "elevation θ", "phi": "azimuth φ"}
_AXIS_POS_UNIT = {"r": "m", "theta": "rad", "phi": "rad"}
_AXIS_FORCE_UNIT = {"r": "N", "theta": "N·m", "phi": "N·m"}
_AXIS_KI_UNIT = {"r": "N/(m·s)", "theta": "N·m/(rad·s)", "phi": "N·m/(rad·s)"}


#: Longest short label of a parameter (:meth:`_Spec.short_label`): an axis label, not a paragraph.
LABEL_LENGTH = 40


@dataclass(frozen=True)
class _Spec:
    """How one parameter is checked and documented (internal)."""

    kind: str  # "real", "int", "bool", "choice", "str", "reals", "motion", "interval", "real_or_reals"
    unit: str
    description: str
    lo: float | None = None
    lo_open: bool = False
    hi: float | None = None
    hi_open: bool = False
    allow_inf: bool = False
    choices: tuple[str, ...] = ()
    case_insensitive: bool = False
    auto: bool = False  # None allowed, spelled "auto" in TOML (which has no null)
    auto_word: str = "auto"  # how None is spelled (e.g. "continuous" for a sample time)
    note: str = ""  # cross-field part of the range, checked elsewhere
    max_length: int | None = None  # "str": most characters; "reals": most entries
    pattern: str = ""  # "str": a regular expression the whole value must match
    pattern_text: str = ""  # "str": the pattern in words, for the message
    label: str = ""  # a short name (<= 40 characters, naming the parameter) for axis labels, e.g. a long_name
    frequency: bool = False  # an angular frequency (rad/s) people read in Hz: docs show f = ω/2π beside it

    def short_label(self, name: str) -> str:
        """A short label of the parameter ``name`` for axes and netCDF ``long_name`` (at most
        :data:`LABEL_LENGTH` characters): ``label`` if given, else the description if it is that short, else the
        dotted name itself; the full description stays the ``description``."""
        if self.label:
            return self.label
        return self.description if self.description and len(self.description) <= LABEL_LENGTH else name

    @functools.cached_property  # (made once: every value checked against the spec passes it on)
    def what(self) -> str:
        return f"{self.description}, {self.unit}" if self.unit else self.description

    @property
    def range_text(self) -> str:
        if self.kind == "real":
            text = range_text(self.lo, self.lo_open, self.hi, self.hi_open, self.allow_inf)
            return text + self.note + (f" or '{self.auto_word}'" if self.auto else "")
        if self.kind == "int":
            return range_text(self.lo, self.lo_open, self.hi, self.hi_open, integer=True) + self.note
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            text = "one of " + ", ".join(repr(c) for c in self.choices)
            return text + (" (case-insensitive)" if self.case_insensitive else "")
        if self.kind == "str":
            text = self.pattern_text or "a string"
            return text + (f" of at most {self.max_length} characters" if self.max_length else "")
        if self.kind == "reals":
            most = f" (at most {self.max_length})" if self.max_length else ""
            return "a list of finite numbers" + most + self.note + (f" or '{self.auto_word}'" if self.auto else "")
        if self.kind == "motion":
            return "a table with profile = " + " | ".join(PROFILES)
        if self.kind == "interval":
            bound = range_text(self.lo, self.lo_open, self.hi, self.hi_open)
            return f"[low, high] with low < high, each {bound}" + self.note + (" or 'auto'" if self.auto else "")
        if self.kind == "real_or_reals":
            bound = range_text(self.lo, self.lo_open, self.hi, self.hi_open)
            return f"a number {bound}, or a list of them" + self.note
        raise AssertionError(self.kind)  # pragma: no cover


def _real(unit: str, description: str, **kw: Any) -> _Spec:
    return _Spec("real", unit, description, **kw)


_POS = {"lo": 0.0, "lo_open": True}
_NONNEG = {"lo": 0.0}


def _coerce(name: str, spec: _Spec, value: Any) -> Any:
    """Validate one value against its spec and return it normalised."""
    what = spec.what
    suffix = f" ({what})" if what else ""
    if spec.kind == "real":
        if spec.auto and (value is None or (isinstance(value, str) and value.strip().lower() == spec.auto_word)):
            return None
        return check_real(
            name, value, what=what, lo=spec.lo, lo_open=spec.lo_open, hi=spec.hi, hi_open=spec.hi_open,
            allow_inf=spec.allow_inf, note=spec.note + (f" or '{spec.auto_word}'" if spec.auto else ""),
        )
    if spec.kind == "int":
        return check_real(name, value, what=what, lo=spec.lo, lo_open=spec.lo_open, hi=spec.hi,
                          hi_open=spec.hi_open, integer=True, note=spec.note)
    if spec.kind == "bool":
        # A string "false" is truthy; accepting it would silently invert the
        # user's intent, so only real booleans pass (--set parses TOML first).
        if isinstance(value, bool) or type(value).__name__ == "bool_":
            return bool(value)
        raise ParameterError(f"{name} = {format_value(value)} is invalid: must be true or false{suffix}")
    if spec.kind == "choice":
        if isinstance(value, str):
            if value in spec.choices:
                return value
            if spec.case_insensitive:
                lowered = {c.lower(): c for c in spec.choices}
                if value.strip().lower() in lowered:
                    return lowered[value.strip().lower()]
        raise ParameterError(f"{name} = {format_value(value)} is out of range: must be {spec.range_text}{suffix}"
                             + choice_hint(value, spec.choices))
    if spec.kind == "str":
        if isinstance(value, str) and (spec.max_length is None or len(value) <= spec.max_length) and (
                not spec.pattern or re.fullmatch(spec.pattern, value)):
            return value
        raise ParameterError(f"{name} = {format_value(value)} is invalid: must be {spec.range_text}{suffix}")
    if spec.kind == "reals":
        if spec.auto and (value is None or (isinstance(value, str) and value.strip().lower() == spec.auto_word)):
            return None
        if isinstance(value, (str, bytes, Mapping)) or not (isinstance(value, Iterable) or hasattr(value, "tolist")):
            raise ParameterError(f"{name} = {format_value(value)} is invalid: must be {spec.range_text}{suffix}")
        if spec.max_length is not None and hasattr(value, "__len__") and len(value) > spec.max_length:
            raise ParameterError(f"{name} = {format_value(value)} is invalid: must be {spec.range_text}{suffix}")
        items = value.tolist() if hasattr(value, "tolist") else list(value)
        if spec.max_length is not None and isinstance(items, list) and len(items) > spec.max_length:
            raise ParameterError(f"{name} = {format_value(value)} is invalid: must be {spec.range_text}{suffix}")
        if not isinstance(items, list):  # a 0-d array
            raise ParameterError(f"{name} = {format_value(value)} is invalid: must be {spec.range_text}{suffix}")
        return tuple(check_real(f"{name}[{i}]", v, what=what, lo=spec.lo, lo_open=spec.lo_open)
                     for i, v in enumerate(items))
    if spec.kind == "motion":
        return None if value is None else profile_from_dict(value, name)
    if spec.kind == "interval":
        if spec.auto and (value is None or (isinstance(value, str) and value.strip().lower() == "auto")):
            return None
        items = _as_list(value)
        if items is None or len(items) != 2:
            raise ParameterError(f"{name} = {format_value(value)} is invalid: must be {spec.range_text}{suffix}")
        low, high = (check_real(f"{name}[{i}]", v, what=what, lo=spec.lo, lo_open=spec.lo_open, hi=spec.hi,
                                hi_open=spec.hi_open) for i, v in enumerate(items))
        if not low < high:
            raise ParameterError(f"{name} = {format_value(value)} is out of range: must be {spec.range_text}{suffix}")
        return (low, high)
    if spec.kind == "real_or_reals":
        bounds = dict(what=what, lo=spec.lo, lo_open=spec.lo_open, hi=spec.hi, hi_open=spec.hi_open)
        items = None if isinstance(value, (int, float)) or _is_scalar_number(value) else _as_list(value)
        if items is None:
            return check_real(name, value, **bounds)
        if not items:
            raise ParameterError(f"{name} = {format_value(value)} is invalid: must be {spec.range_text}{suffix}")
        return tuple(check_real(f"{name}[{i}]", v, **bounds) for i, v in enumerate(items))
    raise AssertionError(spec.kind)  # pragma: no cover


def _as_list(value: Any) -> list | None:
    """``value`` as a list if it is a sequence of values (not a string or table), else None."""
    if isinstance(value, (str, bytes, Mapping)) or not (isinstance(value, Iterable) or hasattr(value, "tolist")):
        return None
    items = value.tolist() if hasattr(value, "tolist") else list(value)
    return items if isinstance(items, list) else None


def _is_scalar_number(value: Any) -> bool:
    return hasattr(value, "tolist") and not isinstance(value.tolist(), list)


#: (object, field names) while :func:`_rebuilt` runs the object's ``__post_init__``: the fields whose values are
#: already normalised (taken from a validated object of the same class) and that :func:`_normalise_fields`
#: leaves as they are, since coercing a normalised value gives it back (``_coerce(spec, _plain(v))`` is ``v``).
_NORMALISED: ContextVar[tuple[Any, frozenset[str]] | None] = ContextVar("flexarm_normalised_fields", default=None)


def _normalise_fields(obj: Any, specs: Mapping[str, _Spec], prefix: str, skip_none: Iterable[str] = ()) -> None:
    """Validate every field of a frozen dataclass in place (but the already normalised fields of an object
    :func:`_rebuilt` makes)."""
    skip = skip_none if isinstance(skip_none, (tuple, frozenset, set)) else tuple(skip_none)
    normalised = _NORMALISED.get()
    items: Iterable[tuple[str, _Spec]] = specs.items()
    if normalised is not None and normalised[0] is obj:
        items = _unkept(specs, normalised[1])
    for name, spec in items:
        value = getattr(obj, name)
        if name in skip and value is None:
            continue
        # Frozen dataclass: store the normalised value (int -> float,
        # list -> tuple, 'bdf' -> 'BDF') so equality and to_dict are canonical.
        object.__setattr__(obj, name, _coerce(f"{prefix}.{name}" if prefix else name, spec, value))


_UNKEPT: dict[tuple[int, frozenset[str]], tuple[Mapping[str, _Spec], tuple[tuple[str, _Spec], ...]]] = {}


def _unkept(specs: Mapping[str, _Spec], kept: frozenset[str]) -> tuple[tuple[str, _Spec], ...]:
    """The (name, spec) items of ``specs`` not in ``kept``, in order (kept for the sets a sweep uses again)."""
    key = (id(specs), kept)
    entry = _UNKEPT.get(key)
    if entry is None or entry[0] is not specs:
        if len(_UNKEPT) > 256:
            _UNKEPT.clear()
        entry = _UNKEPT[key] = (specs, tuple((n, s) for n, s in specs.items() if n not in kept))
    return entry[1]


def _rebuilt(cls: type, values: Mapping[str, Any], normalised: Iterable[str]) -> Any:
    """``cls(**values)`` for a frozen dataclass ``cls`` whose ``__post_init__`` validates its fields with
    :func:`_normalise_fields`, where the fields named in ``normalised`` hold values already normalised (those of
    a validated object of the same class): the whole ``__post_init__`` runs (every rule between fields, every
    derived value), only the coercion of those fields is skipped.  ``values`` must name every field.

    What a sweep uses to make thousands of configurations that differ from one base in a few fields: validating
    each unchanged field again was most of the cost, and gave the field back as it was.
    """
    obj = object.__new__(cls)
    obj.__dict__.update(values)  # (what a frozen dataclass's __init__ stores, by object.__setattr__, field by field)
    token = _NORMALISED.set((obj, normalised if isinstance(normalised, frozenset) else frozenset(normalised)))
    try:
        obj.__post_init__()
    finally:
        _NORMALISED.reset(token)
    return obj


def _plain(value: Any) -> Any:
    """TOML/JSON-ready form of a stored value."""
    kind = type(value)  # the plain types first, by identity: most fields hold one
    if kind is float:
        return value if not math.isinf(value) else ("inf" if value > 0 else "-inf")
    if kind is str or kind is int or kind is bool:
        return value
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, MotionProfile):
        return value.to_dict()
    return value


#: What :func:`_table_entry` gives for a value a table omits.
OMITTED = object()


def _table_entry(spec: _Spec, value: Any) -> Any:
    """The entry of a stored ``value`` in its section's table (:func:`_section_dict`), or :data:`OMITTED`."""
    if value is None:
        # motion None: "hold the initial value" is the absence of a table
        return spec.auto_word if spec.auto else OMITTED
    return _plain(value)


def _section_dict(obj: Any, specs: Mapping[str, _Spec]) -> dict[str, Any]:
    out = {}
    for name, spec in specs.items():
        entry = _table_entry(spec, getattr(obj, name))
        if entry is not OMITTED:
            out[name] = entry
    return out

