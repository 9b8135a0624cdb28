"""Overrides applied to many configurations: :func:`~flexarm.parameters.apply_overrides`, with what is the same
for every configuration done once.

A sweep applies overrides of the same few keys (``arm.EI=…``, ``arm.mp=…``) to one base configuration at every
point.  :func:`apply_overrides` resolves each key, converts the base's sections to tables, merges them and
validates every field of each section it touches again, per point; :class:`PreparedOverrides` resolves a key once,
reads a value text once, keeps the base's section tables, and makes a touched section from the base's own
(validated) object with only the given fields validated (:func:`flexarm.parameters._spec._rebuilt`): each
section's rules between its fields, its derived values and every rule of :class:`RunConfig` between sections
still run for every configuration.  The result, or the error, is the one :func:`apply_overrides` gives: any
override this path does not take (an axis table, a preset, a top-level key, a list or table value's field, an
unknown or repeated key, a malformed item) goes to :func:`apply_overrides` itself.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any

from ..errors import ParameterError
from ._spec import _rebuilt
from .config import _SECTION_CLASSES, _SECTION_SPECS, _SECTIONS, _TOP_SPECS, RunConfig
from .loading import _identical, _parse_override_value, _rederived_arm, _resolve_override_key, apply_overrides

__all__ = ["PreparedOverrides"]

#: Kinds of field whose values this path takes: one scalar each, stored as given or as a new object by
#: ``_coerce`` (a list, a table or a motion goes through apply_overrides).
_SCALAR_KINDS = frozenset({"real", "int", "bool", "choice", "str"})
#: Keys whose value changes what else a configuration holds (a preset sets other sections' fields).
_NOT_PLAIN = frozenset({("model", "preset")})
#: Parsed values kept per text (immutable ones only: each configuration must get a value of its own otherwise).
_IMMUTABLE = (int, float, str, bool)
_MAX_CACHED_VALUES = 4096
_UNRESOLVED = object()
_SECTION_ORDER = {section: k for k, section in enumerate(_SECTIONS)}
_TOP_FIELDS = frozenset(_TOP_SPECS)  # (a point's name, description and plant are its base's, normalised)


def _field_defaults(cls: type) -> dict[str, Any]:
    """Field -> a factory of its default (what ``cls(**table)`` stores for a field the table lacks)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            out[f.name] = (lambda value=f.default: value)
        elif f.default_factory is not dataclasses.MISSING:
            out[f.name] = f.default_factory
        else:  # pragma: no cover - every section field has a default
            out[f.name] = None
    return out


class PreparedOverrides:
    """``apply_overrides(config, overrides)`` for many configurations and overrides of the same keys.

    :meth:`apply` gives what :func:`~flexarm.parameters.apply_overrides` gives (an equal configuration, with
    fields of the same types and values, or a :class:`~flexarm.errors.ParameterError` with the same message).
    An instance keeps what it resolved (each key's dotted path, each value text's value, the table of the last
    section object it read): use one per study.
    """

    def __init__(self) -> None:
        self._paths: dict[str, Any] = {}  # key text -> (section, field), or None when apply_overrides takes it
        self._values: dict[str, Any] = {}  # value text -> its (immutable) value
        self._tables: dict[str, Any] = {}  # section -> (object, its section_dict, ...) of the last object read
        self._normalised: dict[tuple[frozenset[str], tuple[str, ...]], frozenset[str]] = {}
        self._defaults = {cls: _field_defaults(cls) for cls in (*_SECTION_CLASSES.values(), RunConfig)}
        self._fields = {cls: tuple(f.name for f in dataclasses.fields(cls)) for cls in self._defaults}

    def apply(self, config: RunConfig, overrides: Iterable[str]) -> RunConfig:
        """``config`` with ``overrides`` (``"dotted.key=value"`` strings) applied, validated: see
        :func:`~flexarm.parameters.apply_overrides`.

        Raises
        ------
        ParameterError
            As :func:`~flexarm.parameters.apply_overrides`.
        """
        items = overrides if isinstance(overrides, list) else list(overrides)
        given: dict[str, dict[str, Any]] = {}
        for item in items:  # in order, as apply_overrides reads them (the first bad one is the error)
            if not isinstance(item, str) or "=" not in item:
                return apply_overrides(config, items)
            key, _, raw = item.partition("=")
            path = self._path(key.strip())
            if path is None or path[1] in given.get(path[0], ()):
                return apply_overrides(config, items)
            given.setdefault(path[0], {})[path[1]] = self._value(raw.strip())
        if not given:
            return config
        sections: dict[str, Any] = {}
        # in the order config_from_dict makes them (the first invalid one is the error)
        for section in (given if len(given) == 1 else sorted(given, key=_SECTION_ORDER.__getitem__)):
            made = self._section(config, section, given[section])
            if made is not None:
                sections[section] = made
        values = self._field_values(config)
        values.update(sections)
        return _rebuilt(RunConfig, values, _TOP_FIELDS)  # RunConfig's rules between sections, all of them

    # ------------------------------------------------------------------ internals
    def _path(self, key: str) -> Any:
        path = self._paths.get(key, _UNRESOLVED)
        if path is _UNRESOLVED:
            try:
                parts = _resolve_override_key(key)
            except ParameterError:  # (apply_overrides says so, for every configuration)
                parts = []
            path = None
            if len(parts) == 2 and parts[0] in _SECTION_SPECS and tuple(parts) not in _NOT_PLAIN:
                spec = _SECTION_SPECS[parts[0]].get(parts[1])
                if spec is not None and spec.kind in _SCALAR_KINDS:
                    path = (parts[0], parts[1])
            self._paths[key] = path
        return path

    def _value(self, raw: str) -> Any:
        value = self._values.get(raw, _UNRESOLVED)
        if value is _UNRESOLVED:
            value = _parse_override_value(raw)
            if type(value) in _IMMUTABLE and len(self._values) < _MAX_CACHED_VALUES:
                self._values[raw] = value
        return value

    def _field_values(self, obj: Any) -> dict[str, Any]:
        """Field -> value of the dataclass ``obj`` (a new dict)."""
        stored = obj.__dict__
        names = self._fields[type(obj)]
        if len(stored) == len(names):  # only its fields (what a frozen dataclass's __init__ stores): copied at once
            return dict(stored)
        return {name: getattr(obj, name) for name in names}  # pragma: no cover - an attribute besides them

    def _table(self, config: RunConfig, section: str) -> tuple[Any, dict[str, Any], frozenset[str], tuple[str, ...]]:
        """(object, its section_dict, the fields that table holds, the fields it lacks) of ``config``'s
        section ``section`` (kept for the last object read)."""
        obj = getattr(config, section)
        kept = self._tables.get(section)
        if kept is None or kept[0] is not obj:
            table = config.section_dict(section)
            kept = (obj, table, frozenset(table), tuple(f for f in self._fields[type(obj)] if f not in table))
            self._tables[section] = kept
        return kept

    def _section(self, config: RunConfig, section: str, given: dict[str, Any]) -> Any:
        """The section ``section`` of ``config`` with the fields ``given`` (None: it comes out unchanged)."""
        obj, pristine, held, lacking = self._table(config, section)
        same = True
        for k, v in given.items():
            if k not in pristine or not _identical(v, pristine[k]):
                same = False
                break
        changes = given  # (apply's own dict)
        if section == "arm":
            derived = _rederived_arm(given, lambda: not same)
            same = same and not derived
            changes = {**given, **derived}
        if same:
            return None  # config_from_dict keeps the base's object
        cls = type(obj)
        # what cls(**table) gets: the table's values (the base's, normalised: what _coerce makes of a table entry
        # is the value it came from), the changes, and the default of each field the table lacks
        values = self._field_values(obj)
        if lacking:
            defaults = self._defaults[cls]
            values.update((name, defaults[name]()) for name in lacking)
        values.update(changes)
        names = tuple(changes)
        normalised = self._normalised.get((held, names))
        if normalised is None:  # (one set per sweep, mostly: its frozenset and hash made once)
            normalised = self._normalised[(held, names)] = held.difference(changes)
        return _rebuilt(cls, values, normalised)
