"""What a sweep is: the spec (grid, zip, points, ranges, samples), its validation, and the run ids.

A sweep is a :class:`Sweep` (from a TOML file, a dict or command-line options)::

    [sweep]
    scenario = "base"                    # bundled scenario or a scenario TOML file
    set = ["solver.t_end=5"]             # fixed overrides applied to every point
    [sweep.grid]                         # cartesian product of these lists
    "arm.EI" = [500.0, 1121.9]
    "servo.omega_phi" = [8.0, 16.0]
    [sweep.zip]                          # lists of equal length, taken together (point k = k-th entries)
    "servo.zeta_r" = [0.9, 1.0]
    "servo.zeta_theta" = [0.9, 1.0]
    [[sweep.points]]                     # explicit points
    "arm.mp" = 0.5
    [sweep.sample]                       # drawn points (flexarm.sweep.sampling)
    method = "lhs"
    n = 50
    seed = 1
    [sweep.sample.parameters]
    "arm.mp" = { distribution = "normal", mean = 0.2, std = 0.02, low = 0.15, high = 0.25 }

The explicit points, the zipped lists and the samples are concatenated into a list of points (none
given: one empty point); the grid is then crossed with that list.  Every point is validated (all of
them, before any run; :class:`SweepError` lists every invalid one), resolved to a
:class:`flexarm.parameters.RunConfig`, and named by a stable run id: the first 12 hex digits of the
SHA-256 of the resolved configuration (:func:`run_id`, the configuration's fingerprint).  Points that
resolve to the same configuration are run once.

Besides the parameters of :data:`flexarm.parameters.PARAMETER_DOCS`, a sweep accepts the derived variables
of :data:`DERIVED_VARIABLES` (``servo.frequency_scale``).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import operator
import sys
import os
from collections.abc import Callable, Mapping, Sequence, Sized
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any


from .. import collector
from ..analysis.metrics import MetricSettings
from ..errors import ParameterError, check_real, format_value, read_float, unknown_names
from ..input_files import read_text
from ..parameters import (AXES, PARAMETER_DOCS, PARAMETER_LABELS, RunConfig, check_axis_key, flatten_dotted,
                          unknown_key_message)
from ..parameters.prepared import PreparedOverrides
from ..parameters._spec import OMITTED, _table_entry
from ..parameters.config import _SECTION_SPECS, _SECTIONS, _TOP_SPECS
from ..parameters.loading import MAX_TOML_BYTES, TOO_MANY_DIGITS
from ..json_values import jsonable
from .sampling import SampleSpec
from .values import MAX_POINTS, toml_literal

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "DERIVED_VARIABLES",
    "Sweep",
    "SweepError",
    "SweepPoint",
    "load_spec",
    "run_id",
    "tomllib",
    "variable_doc",
]



class SweepError(ParameterError):
    """A sweep cannot run as given: its specification or points are invalid, its folder or cluster cannot take it;
    ``problems`` lists every one (each a sentence that says what and why)."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        # (not "invalid sweep": a cluster that does not answer or a folder another sweep writes is no fault of the
        # specification)
        if len(self.problems) == 1:
            super().__init__(f"sweep: {self.problems[0]}")
        else:
            super().__init__(f"the sweep has {len(self.problems)} problems:\n  " + "\n  ".join(self.problems))


# --------------------------------------------------------------------------- derived variables


def _frequency_scale_overrides(config: RunConfig, value: Any) -> list[str]:
    """Overrides that multiply the servo frequencies by ``value`` and keep the integral design rule.

    ω_k → s·ω_k for r, θ, φ.  With ``servo.ki_rule = "given"`` the integral gains become s³·K^I_k: the
    closed-loop polynomial m λ³ + 2ζω m λ² + ω² m λ + K^I of each axis then has its roots scaled by s
    exactly (same pole pattern, s times faster).  That is the report's design rule too: its gains are near
    the root-locus breakaway gain 4mω³/27 (ζ = 1), also ∝ ω³.  With ``"breakaway"`` the servo recomputes K^I
    from ω and ζ itself, so only ω is scaled.
    """
    s = check_real("servo.frequency_scale", value, lo=0.0, lo_open=True,
                   what="factor on servo.omega_r, omega_theta, omega_phi (K^I scaled by its cube)")
    sv = config.servo
    out = [f"servo.omega_{a}={s * getattr(sv, 'omega_' + a)!r}" for a in ("r", "theta", "phi")]
    if sv.ki_rule == "given":
        try:
            gains = {a: s ** 3 * getattr(sv, "ki_" + a) for a in ("r", "theta", "phi")}
        except OverflowError:  # (s ** 3 of s > 5.6e102: it was a traceback)
            gains = {"r": math.inf}
        if not all(map(math.isfinite, gains.values())):
            raise ParameterError(f"servo.frequency_scale = {format_value(value)} is out of range: the integral gains "
                                 "s³·K^I it makes overflow (factor on servo.omega_r, omega_theta, omega_phi, K^I "
                                 "scaled by its cube)")
        out += [f"servo.ki_{a}={gains[a]!r}" for a in ("r", "theta", "phi")]
    return out


#: Variables a sweep may vary besides the configuration parameters: name -> (unit, description, the
#: function giving the overrides of a value, applied after the point's other parameters).
DERIVED_VARIABLES: dict[str, tuple[str, str, Callable[[RunConfig, Any], list[str]]]] = {
    "servo.frequency_scale": (
        "", "factor s on the servo natural frequencies omega_r, omega_theta, omega_phi; with ki_rule = 'given' "
        "the integral gains are scaled by s³ (same closed-loop pole pattern, s times faster); > 0",
        _frequency_scale_overrides),
}


# --------------------------------------------------------------------------- spec


class SweepPoint:
    """One point of a sweep, resolved.

    A point of :meth:`Sweep.resolve` keeps its values, overrides and run id, not its configuration: ``config``
    rebuilds it from the sweep's base configuration and the point's values, the way it was validated (the same
    run id), so that a sweep of 10^6 points does not hold 10^6 configurations.  A point made from a caller's
    configuration (:func:`flexarm.sweep.run_configs`) keeps it.  Immutable.

    Parameters
    ----------
    index : int
        Position in the sweep (0-based), the ``point`` column.
    values : dict
        Swept variable -> value, as given.
    overrides : tuple of str
        Every override applied to the scenario (fixed ones first), derived variables expanded.
    config : RunConfig or None
        The resolved, validated configuration, kept; None with ``builder`` (rebuilt when asked) or for a point
        read back from a results folder (none known).
    run_id : str
        :func:`run_id` of the configuration.
    builder : _PointBuilder, optional
        What rebuilds the configuration of a point of :meth:`Sweep.resolve` from its values.

    Attributes
    ----------
    index, values, overrides, run_id
        As given.
    config : RunConfig or None
        The resolved, validated configuration (rebuilt on each access when the point does not keep it: keep the
        object if you read it often).
    """

    __slots__ = ("index", "values", "overrides", "run_id", "_config", "_builder")
    index: int
    values: dict
    overrides: tuple
    run_id: str
    _config: RunConfig | None
    _builder: _PointBuilder | None
    __hash__ = None  # type: ignore[assignment]  # (values is a dict: as unhashable as the dataclass it was)

    def __init__(self, index: int, values: dict, overrides: tuple, config: RunConfig | None, run_id: str,
                 builder: _PointBuilder | None = None):
        for name, value in (("index", index), ("values", values), ("overrides", overrides), ("run_id", run_id),
                            ("_config", config), ("_builder", builder)):
            object.__setattr__(self, name, value)

    @property
    def config(self) -> RunConfig | None:
        """The resolved, validated configuration (see the class docstring).

        Returns
        -------
        RunConfig or None
            The kept configuration, or the one rebuilt from the sweep's base and this point's values.
        """
        if self._config is None and self._builder is not None:
            return self._builder.build(self.values)[0]
        return self._config

    def __setattr__(self, name, value):
        raise AttributeError(f"a SweepPoint is immutable (cannot set {name!r})")

    def __delattr__(self, name):
        raise AttributeError(f"a SweepPoint is immutable (cannot delete {name!r})")

    def __eq__(self, other):
        if other.__class__ is not self.__class__:
            return NotImplemented
        # the run id is the fingerprint of the configuration: equal ids, equal configurations (none rebuilt)
        return (self.index, self.values, self.overrides, self.run_id) == \
            (other.index, other.values, other.overrides, other.run_id)

    def __repr__(self) -> str:
        return (f"SweepPoint(index={self.index!r}, values={self.values!r}, overrides={self.overrides!r}, "
                f"run_id={self.run_id!r})")

    def __reduce__(self):
        return (SweepPoint, (self.index, self.values, self.overrides, self.config, self.run_id))


class PointConfigs(Sequence):
    """The configurations of ``points`` (:class:`SweepPoint`), each read (rebuilt) when asked: what an engine's
    ``start`` and :func:`flexarm.sweep.worker.warm_up` go through, without all of them in memory at once.

    Parameters
    ----------
    points : list of SweepPoint
        The points, in order.
    """

    __slots__ = ("_points",)

    def __init__(self, points: list):
        self._points = points

    def __len__(self) -> int:
        return len(self._points)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return PointConfigs(self._points[index])
        return self._points[index].config


class _PointBuilder:
    """The configuration of a point of one sweep from its values: ``base`` with the values applied (those of the
    derived variables after the others), the sweep's :class:`~flexarm.parameters.prepared.PreparedOverrides`
    reading each key and value text once.  Resolution validates each point with it; a point's ``config``
    rebuilds with it, the same way, so the same configuration (and run id)."""

    __slots__ = ("base", "prepared")

    def __init__(self, base: RunConfig):
        self.base = base
        self.prepared = PreparedOverrides()

    def build(self, values: dict) -> tuple[RunConfig, list, list]:
        """(configuration, plain overrides, derived overrides) of a point's values (canonical names).

        Raises
        ------
        ParameterError
            If a value is invalid for the configuration.
        """
        plain = [f"{k}={toml_literal(v)}" for k, v in values.items() if k not in DERIVED_VARIABLES]
        config = self.prepared.apply(self.base, plain)
        derived: list = []
        for k, v in values.items():
            if k in DERIVED_VARIABLES:
                extra = DERIVED_VARIABLES[k][2](config, v)
                config = self.prepared.apply(config, extra)
                derived += extra
        return config, plain, derived


def run_id(config: RunConfig, memo: dict | None = None) -> str:
    """Stable id of a resolved configuration: 12 hex digits of the SHA-256 of its canonical JSON
    (``json.dumps(config.to_dict(), sort_keys=True, separators=(",", ":"))``).

    ``memo`` (a dict kept while the configurations it has seen are alive, e.g. for one sweep's points): the
    canonical text of each section object (and of the name, description and plant) is computed once; the points
    of a sweep share most of their sections with their base configuration, and the text is the same, piece by
    piece.
    """
    memo = {} if memo is None else memo
    objects = _RUN_ID_OBJECTS(config)
    # memo: id(object) -> (object, its "key":text); the entry keeps the object alive, so its id stays its own
    fragments: list = list(map(memo.get, map(id, objects)))
    if None in fragments:
        for k, fragment in enumerate(fragments):
            if fragment is None:
                key, obj = _RUN_ID_KEYS[k], objects[k]
                if key in _SECTION_SPECS:
                    text = _section_text(key, obj, memo)
                else:
                    text = _canonical(config.section_dict(key) if key in _SECTIONS else obj)
                fragments[k] = memo[id(obj)] = (obj, _KEY_HEADS[key] + text)
    text = "{" + ",".join([fragment[1] for fragment in fragments]) + "}"
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]


def _section_text(key: str, obj, memo: dict) -> str:
    """``_canonical(config.section_dict(key))`` of the section object ``obj``, made entry by entry: the text of an
    entry whose value is the very object of the first section of that name the memo saw (a sweep's base: a
    point's sections hold its unchanged values, made from it) is that entry's text."""
    names, getter = _SORTED_FIELDS[key]
    reference = memo.get(key)  # (values, entry texts) of that first section (a str key: objects are under ids)
    if reference is None:
        values = getter(obj)
        reference = memo[key] = (values, [_entry_text(name, _SECTION_SPECS[key][name], value)
                                          for name, value in zip(names, values)])
    values = getter(obj)
    pieces = reference[1]
    same = list(map(operator.is_, values, reference[0]))
    if not all(same):
        pieces = list(pieces)
        for k, kept in enumerate(same):
            if not kept:
                pieces[k] = _entry_text(names[k], _SECTION_SPECS[key][names[k]], values[k])
    return "{" + ",".join(filter(None, pieces)) + "}"


def _entry_text(name: str, spec, value) -> str | None:
    """``"name":value`` of one entry of a section's canonical JSON (None: the table omits it)."""
    entry = _table_entry(spec, value)
    if entry is OMITTED:
        return None
    head = _NAME_TEXTS.get(name) or _NAME_TEXTS.setdefault(name, _canonical(name) + ":")
    if type(entry) is float and math.isfinite(entry):
        return head + float.__repr__(entry)  # (what json writes of a float)
    return head + _canonical(entry)


#: json.dumps(..., sort_keys=True, separators=(",", ":"), allow_nan=False), made once.
_CANONICAL_JSON = json.JSONEncoder(sort_keys=True, separators=(",", ":"), allow_nan=False)


def _canonical(value) -> str:
    return _CANONICAL_JSON.encode(jsonable(value))


#: The keys of a configuration's canonical JSON, in its order (sorted), and a getter of their values.
_RUN_ID_KEYS: tuple[str, ...] = tuple(sorted((*_TOP_SPECS, *_SECTIONS)))
_RUN_ID_OBJECTS = operator.attrgetter(*_RUN_ID_KEYS)
_KEY_HEADS: dict[str, str] = {key: _canonical(key) + ":" for key in _RUN_ID_KEYS}
_NAME_TEXTS: dict[str, str] = {}  # field name -> its JSON text and ":"
#: The fields of each section (but axes) in the order of the canonical JSON (sorted), and a getter of their values
#: (a tuple, also for one field).
_SORTED_FIELDS: dict[str, tuple[tuple[str, ...], Callable]] = {
    key: (names, operator.attrgetter(*names) if len(names) > 1
          else (lambda obj, name=names[0]: (getattr(obj, name),)))
    for key, names in ((key, tuple(sorted(specs))) for key, specs in _SECTION_SPECS.items())}


@dataclass
class Sweep:
    """What to sweep (see the module docstring for the TOML form).

    Parameters
    ----------
    scenario : str
        Bundled scenario name or scenario TOML file.
    grid : dict
        Variable -> list of values; the cartesian product is taken (in the order given, last varying
        fastest).
    zipped : dict
        Variable -> list of values, all of one length; entry k of every list makes point k.
    points : list of dict
        Explicit points, variable -> value (appended after the zipped ones).
    overrides : list of str
        ``key=value`` overrides applied to every point before its own values.
    metrics : MetricSettings
        The settling-band definition used for the metrics.
    sample : SampleSpec, optional
        Drawn points (appended after the explicit and zipped ones; :mod:`flexarm.sweep.sampling`).
    """

    scenario: str = "base"
    grid: dict = field(default_factory=dict)
    zipped: dict = field(default_factory=dict)
    points: list = field(default_factory=list)
    overrides: list = field(default_factory=list)
    metrics: MetricSettings = field(default_factory=MetricSettings)
    sample: SampleSpec | None = None

    # ----------------------------------------------------------- construction
    @classmethod
    def from_dict(cls, data: dict, base_dir: Path | None = None) -> Sweep:
        """From the ``[sweep]`` table (or a whole file's dict containing it)."""
        table = data.get("sweep", data) if isinstance(data, dict) else data
        if not isinstance(table, dict):
            raise SweepError([f"[sweep] = {format_value(table)} is invalid: must be a table"])
        known = {"scenario", "set", "grid", "zip", "points", "metrics", "sample"}
        unknown = sorted(set(table) - known)
        if unknown:
            raise SweepError([f"unknown key(s) in [sweep]: {unknown_names(unknown, sorted(known))} (known: "
                              f"{', '.join(sorted(known))})"])
        scenario = table.get("scenario", "base")
        if not isinstance(scenario, str):
            raise SweepError([f"sweep.scenario = {format_value(scenario)} is invalid: must be a scenario name or file"])
        if base_dir is not None and (scenario.endswith(".toml") or "/" in scenario) and not Path(scenario).is_absolute():
            scenario = str(base_dir / scenario)
        fixed = table.get("set", [])
        if isinstance(fixed, str) or not isinstance(fixed, list) or not all(isinstance(s, str) for s in fixed):
            raise SweepError([f"sweep.set = {format_value(fixed)} is invalid: must be a list of \"key=value\" strings"])
        grid, zipped = table.get("grid", {}), table.get("zip", {})
        for name, tab in (("sweep.grid", grid), ("sweep.zip", zipped)):
            if not isinstance(tab, dict) or not all(isinstance(v, list) for v in _flatten(tab).values()):
                raise SweepError([f"{name} is invalid: must be a table of lists of values"])
            empty = [k for k, v in _flatten(tab).items() if not v]
            if empty:
                raise SweepError([f"{name}: {', '.join(repr(k) for k in empty)} has no values (an empty list): "
                                  "give at least one value"])
        points = table.get("points", [])
        if not isinstance(points, list) or not all(isinstance(p, dict) for p in points):
            raise SweepError(["sweep.points is invalid: must be an array of tables ([[sweep.points]])"])
        metrics = table.get("metrics", {})
        try:
            settings = MetricSettings(**metrics)
        except TypeError:
            keys = tuple(f.name for f in fields(MetricSettings))  # (every definition a sweep may set)
            unknown_metrics = sorted(set(metrics) - set(keys)) if isinstance(metrics, dict) else []
            hint = f" (unknown: {unknown_names(unknown_metrics, keys)})" if unknown_metrics else ""
            raise SweepError([f"sweep.metrics = {format_value(metrics)} is invalid: keys are "
                              f"{', '.join(keys)}{hint}"]) from None
        sample = None
        if "sample" in table:
            try:
                sample = SampleSpec.from_dict(table["sample"], flatten=_flatten)
            except SweepError:  # (_flatten's: already a sweep's problem)
                raise
            except ParameterError as exc:
                raise SweepError([str(exc)]) from None
        return cls(scenario=scenario, grid=_flatten(grid), zipped=_flatten(zipped),
                   points=[_flatten(p) for p in points], overrides=list(fixed), metrics=settings, sample=sample)

    def to_dict(self) -> dict:
        """The spec as a ``[sweep]`` table (JSON/TOML-ready)."""
        out = {"scenario": self.scenario, "set": list(self.overrides), "grid": self.grid, "zip": self.zipped,
               "points": self.points, "metrics": self.metrics.to_dict()}
        if self.sample is not None:
            out["sample"] = self.sample.to_dict()
        return jsonable(out)

    # ----------------------------------------------------------- expansion
    def variables(self) -> list[str]:
        """Swept variable names, in column order (points/zip first, then grid)."""
        names: list[str] = []
        sampled = self.sample.parameters if self.sample is not None else {}
        for source in (*self.points, self.zipped, sampled, self.grid):
            for k in source:
                if k not in names:
                    names.append(k)
        return names

    def _shape_problems(self) -> list[str]:
        """What is not of the form the fields need, for a Sweep made in Python (from_dict checks a file's): a list
        of names as the grid was a TypeError "'list' object is not a mapping", a number as a grid's values
        "object of type 'float' has no len()", a dict as the points a problem per letter of its keys."""
        problems = []
        if not isinstance(self.scenario, (str, os.PathLike)):
            problems.append(f"sweep.scenario = {format_value(self.scenario)} ({type(self.scenario).__name__}) is "
                            "invalid: must be a scenario name or the path of a TOML file (its overrides go in "
                            "overrides=['key=value', ...])")
        for name, table in (("grid", self.grid), ("zipped", self.zipped)):
            if not isinstance(table, Mapping):
                problems.append(f"sweep.{name} = {format_value(table)} is invalid: must be a dict of variable -> "
                                "list of values, e.g. {'arm.EI': [500.0, 1121.9]}")
                continue
            bad = [k for k, v in table.items() if not isinstance(v, Sized) or isinstance(v, (str, bytes, Mapping))]
            if bad:
                problems.append(f"sweep.{name}: {', '.join(f'{k!r} = {format_value(table[k])}' for k in bad)} is "
                                f"invalid: each variable takes a list of values, e.g. {{{bad[0]!r}: [...]}}")
        if not isinstance(self.points, (list, tuple)) or not all(isinstance(p, Mapping) for p in self.points):
            problems.append(f"sweep.points = {format_value(self.points)} is invalid: must be a list of dicts of "
                            "variable -> value, e.g. [{'arm.EI': 500.0}, {'arm.EI': 1121.9}]")
        return problems

    def expand(self) -> list[dict]:
        """The points as variable -> value dicts, in sweep order."""
        self.count()
        base = self.cases()
        keys = list(self.grid)
        combos = list(itertools.product(*(self.grid[k] for k in keys))) if keys else [()]
        return [{**b, **dict(zip(keys, combo))} for b in base for combo in combos]

    def count(self) -> int:
        """How many points the sweep has, without making them (its form checked as :meth:`expand` checks it:
        :class:`SweepError` otherwise)."""
        problems = self._shape_problems()
        if problems:
            raise SweepError(problems)
        lengths = {k: len(v) for k, v in self.zipped.items()}
        if len(set(lengths.values())) > 1:
            problems.append("sweep.zip lists must have one length; got " +
                            ", ".join(f"{k}: {n}" for k, n in lengths.items()))
        sampled = set(self.sample.parameters) if self.sample is not None else set()
        overlap = sorted(set(self.grid) & ({k for p in self.points for k in p} | set(self.zipped) | sampled))
        if overlap:
            problems.append(f"variable(s) {', '.join(overlap)} appear both in the grid and in points/zip/sample")
        empty = [k for k, v in {**self.grid, **self.zipped}.items() if len(v) == 0]
        if empty:
            problems.append(f"empty grid: {', '.join(repr(k) for k in empty)} has no values; give at least one")
        size = math.prod(len(v) for v in self.grid.values())
        list_size = len(self.points) + (len(next(iter(self.zipped.values()))) if self.zipped else 0) + (
            self.sample.n if self.sample is not None else 0)
        if size * max(1, list_size) > MAX_POINTS:
            problems.append(f"the sweep has {size * max(1, list_size):,} points: at most {MAX_POINTS:,} are allowed "
                            "(split it into several sweeps)")
        if problems:
            raise SweepError(problems)
        return size * max(1, list_size)

    def values_at(self, indices) -> list[dict]:
        """The points at ``indices`` (each in 0 … :meth:`count` − 1) as :meth:`expand` gives them, without making
        the others: point k is the list part's entry k // G crossed with the grid's combination k % G (G the grid
        size, the last variable varying fastest)."""
        total = self.count()
        keys = list(self.grid)
        size = math.prod(len(self.grid[k]) for k in keys)
        cases = _ListPart(self)
        out = []
        for k in indices:
            if not 0 <= k < total:
                raise IndexError(f"point {k} of a sweep of {total} points")
            case, combo = divmod(k, size)
            values = {}
            for key in reversed(keys):  # (the last varies fastest)
                combo, i = divmod(combo, len(self.grid[key]))
                values[key] = self.grid[key][i]
            out.append({**cases[case], **{key: values[key] for key in keys}})
        return out

    def overridden_everywhere(self) -> list[str]:
        """The swept variables that every point gives and that ``overrides`` (``set``) also fixes, each as
        ``"name (set key=…)"``: at every point the swept value replaces the fixed one, which is then dead (what
        ``flexarm sweep`` refuses; a study that sweeps a variable around a fixed nominal value on purpose, as
        ``flexarm compare --perturb`` does, uses the fixed value elsewhere)."""
        fixed = {}
        for text in self.overrides:
            key = str(text).partition("=")[0].strip()
            try:
                fixed[_dotted_name(key)] = key
            except ParameterError:  # (an unknown key: resolve() names it)
                pass
        both = []
        # a variable every point gives (a grid's, or one in every case of the list part) replaces a fixed value
        # of it at every point: the fixed one is dead
        sources = [set(p) for p in self.points] + ([set(self.zipped)] if self.zipped else []) + (
            [set(self.sample.parameters)] if self.sample is not None else [])
        always = set(self.grid) | (set.intersection(*sources) if sources else set())
        for name in [v for v in self.variables() if v in always]:
            try:
                dotted = _dotted_name(name)
            except ParameterError:
                continue
            if dotted in fixed:
                both.append(f"{name} (set {fixed[dotted]}=…)")
        return both

    def cases(self) -> list[dict]:
        """The list part of the sweep (explicit points, zipped entries, samples; none: one empty point),
        before it is crossed with the grid."""
        base: list[dict] = [dict(p) for p in self.points]
        if self.zipped:
            n = len(next(iter(self.zipped.values())))
            base += [{k: v[i] for k, v in self.zipped.items()} for i in range(n)]
        if self.sample is not None:
            base += self.sample.draw()
        return base or [{}]

    def shape(self) -> dict:
        """How the points fill an N-dimensional array (what :mod:`flexarm.sweep.dataset` needs).

        Returns a dict: ``list_dim`` (``"sample"`` when the list part is drawn samples only, ``"case"`` for
        explicit or zipped points, None when there is no list part), ``list_size``, and ``grid`` (variable ->
        values, in order, last varying fastest); point k is at (k // G, unravel(k % G)) with G the grid size.
        """
        has_list = bool(self.points or self.zipped or self.sample is not None)
        dim = None
        if has_list:
            dim = "sample" if self.sample is not None and not (self.points or self.zipped) else "case"
        # (the size of cases() without drawing the samples again: Plan.from_sweep asks after resolve() drew them)
        size = len(self.points) + (len(next(iter(self.zipped.values()))) if self.zipped else 0) + (
            int(self.sample.n) if self.sample is not None else 0)
        return {"list_dim": dim, "list_size": max(1, size) if has_list else 1,
                "grid": {k: list(v) for k, v in self.grid.items()}}

    def resolve(self, indices=None) -> list[SweepPoint]:
        """Validate every point and resolve it; raise :class:`SweepError` listing all invalid points.

        Parameters
        ----------
        indices : sequence of int, optional
            Only the points at these indices (in 0 … :meth:`count` − 1), the others neither made nor validated
            (what ``flexarm sweep --dry-run`` shows of a large sweep); default every point.

        Returns
        -------
        list of SweepPoint
            The valid points, in order.
        """
        from ..scenarios import load_scenario

        problems: list[str] = self._shape_problems()
        if problems:
            raise SweepError(problems)
        canonical = {}  # a bare unique name ("g") becomes its dotted parameter ("arm.g") in the table
        for name in self.variables():
            if name in DERIVED_VARIABLES or name in PARAMETER_DOCS:
                canonical[name] = name
            elif "." not in name:
                try:
                    canonical[name] = _dotted_name(name)
                except ParameterError as exc:
                    # an ambiguous bare name (loading's message lists its parameters); an unknown one is matched
                    # against the sweep's variables, the derived ones included (loading knows only parameters)
                    ambiguous = sum(n.rpartition(".")[2] == name for n in PARAMETER_DOCS) > 1
                    problems.append(str(exc) if ambiguous else _unknown_variable(name))
            elif name.startswith("axes."):
                try:
                    check_axis_key(name)  # a misspelt axis or field: once, not once per point
                    canonical[name] = name  # nested axis keys (axes.phi.motion.duration) are checked per point
                except ParameterError as exc:
                    problems.append(str(exc))
            else:
                problems.append(_unknown_variable(name))
        if len(set(canonical.values())) < len(canonical):
            problems.append("the same parameter is swept under two names: " + ", ".join(sorted(canonical)))
        if problems:
            raise SweepError(problems)
        try:
            base = load_scenario(self.scenario, self.overrides)
        except ParameterError as exc:
            raise SweepError([f"scenario {self.scenario!r} with set = {self.overrides}: {exc}"]) from exc
        with collector.paused():  # many small objects, no cycles: the collections were a quarter of the time
            if indices is None:
                expanded = self.expand()
                indices = range(len(expanded))
            else:
                indices = list(indices)
                expanded = self.values_at(indices)
            if not expanded:
                raise SweepError(["the sweep has no points"])
            out = self._resolved(expanded, canonical, base, problems, indices)
        if problems:
            raise SweepError(problems)
        return out

    def _resolved(self, expanded: list[dict], canonical: dict, base: RunConfig, problems: list[str],
                  indices) -> list:
        """The points of ``expanded`` (at ``indices``) resolved over ``base`` (each invalid one's problem added to
        ``problems``)."""
        from ..runner import check_inputs, check_inputs_reads

        out = []
        memo: dict = {}  # run_id's canonical text of the section objects the points share
        # apply_overrides, with each key resolved and each value text read once, and a point's sections made from
        # the base's with only its own values validated (every rule between fields and sections still runs)
        # (the points keep the builder, not their configurations: SweepPoint.config rebuilds one when asked)
        builder = _PointBuilder(base)
        checked: dict = {}  # ids of the parts check_inputs reads -> those parts (kept, so the ids stay theirs)
        fixed = tuple(self.overrides)
        for index, given in zip(indices, expanded):
            values = {canonical[k]: v for k, v in given.items()}
            try:
                config, plain, derived = builder.build(values)
                reads = check_inputs_reads(config)
                ids = tuple(map(id, reads))
                if ids not in checked:  # points that share these parts pass or fail check_inputs alike
                    check_inputs(config)  # e.g. a reference table: refused with the point, before any run
                    checked[ids] = reads
            except ParameterError as exc:
                shown = ", ".join(f"{k}={format_value(v)}" for k, v in values.items())
                problems.append(f"point {index} ({shown}): {exc}")
                continue
            out.append(SweepPoint(index, values, fixed + tuple(plain) + tuple(derived), None, run_id(config, memo),
                                  builder))
        return out


class _ListPart:
    """The list part of a sweep as :meth:`Sweep.cases` gives it, entry i made when asked (the samples drawn once,
    as columns)."""

    def __init__(self, sweep: Sweep):
        self.points, self.zipped, self.sample = sweep.points, sweep.zipped, sweep.sample
        self.n_zip = len(next(iter(self.zipped.values()))) if self.zipped else 0
        self.columns: dict | None = None

    def __getitem__(self, i: int) -> dict:
        if i < len(self.points):
            return dict(self.points[i])
        i -= len(self.points)
        if i < self.n_zip:
            return {k: v[i] for k, v in self.zipped.items()}
        i -= self.n_zip
        if self.sample is None:
            if i == 0:
                return {}  # (no list part: one empty point)
            raise IndexError(i)
        if self.columns is None:
            self.columns = self.sample.columns()
        return {name: column[i] for name, column in self.columns.items()}


def _flatten(table: dict, prefix: str = "", leaf=None) -> dict:
    """Flatten nested tables to dotted names (:func:`flexarm.parameters.flatten_dotted`): TOML reads a bare
    ``arm.EI = [...]`` as ``{"arm": {"EI": [...]}}`` (a quoted ``"arm.EI"`` stays one key); a table that is itself a
    parameter's value (a motion), or for which ``leaf(table)`` is true (a distribution), is kept.  One name given
    both ways (``"arm.EI" = [...]`` and ``[sweep.grid.arm] EI = [...]``) is refused: one of the two was dropped
    without a word."""
    return flatten_dotted(
        table, prefix,
        lambda name, v: name in PARAMETER_DOCS or name in DERIVED_VARIABLES or (leaf is not None and leaf(v)),
        twice=lambda dotted, at: SweepError([f"{dotted} is given twice: by a quoted key (\"{dotted[len(at):]}\") "
                                             "and in its table; give it once"]))


def _dotted_name(name: str) -> str:
    """The dotted parameter of a unique bare name (``g`` -> ``arm.g``), as ``--set`` resolves it."""
    from ..parameters import (
        _resolve_override_key,  # the override syntax's own resolution, not a copy
    )

    return ".".join(_resolve_override_key(name))


#: Short labels (axis labels, netCDF ``long_name``) of the derived variables.
DERIVED_LABELS: dict[str, str] = {"servo.frequency_scale": "servo frequency scale s"}


def variable_label(name: str) -> str:
    """The short label of a swept variable (at most 40 characters, naming it): the parameter's label
    (:data:`flexarm.parameters.PARAMETER_LABELS`), a derived variable's, else the name itself."""
    return DERIVED_LABELS.get(name) or PARAMETER_LABELS.get(name) or name


def variable_doc(name: str) -> tuple[str, str]:
    """(unit, description) of a swept variable: a parameter of ``PARAMETER_DOCS`` or a derived variable."""
    if name in DERIVED_VARIABLES:
        return DERIVED_VARIABLES[name][0], DERIVED_VARIABLES[name][1]
    unit, desc, _ = PARAMETER_DOCS.get(name, ("", "", ""))
    return unit, desc


def _unknown_variable(name: str) -> str:
    """The message for a name that is no sweep variable, with the closest of every name a sweep takes: the
    parameters, the axis tables (``axes.r``: a drive) and the derived variables (:data:`DERIVED_VARIABLES`,
    which the parameter loading does not know); matched as an unknown ``--set`` key is
    (:func:`flexarm.parameters.unknown_key_message`: ``servo_frequency_scal`` -> ``servo.frequency_scale``,
    ``axes_r`` -> ``axes.r``), the variables of the name's section listed without a close one."""
    return unknown_key_message(name, _SWEEP_NAMES, noun="sweep variable", keys_of="the variables of",
                               top_level=False)


#: Every name a sweep takes as a variable (a grid's, a point's, a sample's): the parameters, the axis tables
#: (``axes.r = "free"``, a drive) and the derived variables.  (A parameter's unique bare name, ``EI``, too.)
_SWEEP_NAMES: tuple[str, ...] = (*PARAMETER_DOCS, *(f"axes.{axis}" for axis in AXES), *DERIVED_VARIABLES)


def load_spec(path) -> Sweep:
    """Read a sweep spec TOML file (with a ``[sweep]`` table)."""
    path = Path(path)
    try:  # a regular file within a configuration's size (flexarm.input_files)
        data = tomllib.loads(read_text(path, "sweep file", MAX_TOML_BYTES, kind="a TOML file"), parse_float=read_float)
    except ParameterError as exc:
        raise SweepError([str(exc)]) from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError([f"{path}: invalid TOML: {exc}"]) from exc
    except ValueError:  # tomllib's int() of a literal beyond Python's int/str conversion limit
        raise SweepError([f"{path}: invalid TOML: {TOO_MANY_DIGITS}"]) from None
    if "sweep" not in data:
        raise SweepError([f"{path}: no [sweep] table (a scenario file? use `flexarm sweep {path} --grid ...`)"])
    return Sweep.from_dict(data, base_dir=path.parent)
