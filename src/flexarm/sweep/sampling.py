"""Sampled studies: parameters drawn at random or by Latin-hypercube sampling from given distributions.

For robustness and uncertainty studies (a servo against a spread of arms, a tolerance on each part) a
sweep may draw its points instead of listing them::

    [sweep.sample]
    method = "lhs"            # "lhs": Latin hypercube (scipy.stats.qmc.LatinHypercube); "random": independent draws
    n = 200                   # number of samples
    seed = 7                  # the same spec and seed give the same samples
    [sweep.sample.parameters]
    "arm.EI" = { distribution = "uniform", low = 1000.0, high = 1250.0 }                      # N m²
    "arm.mp" = { distribution = "normal", mean = 0.2, std = 0.02, low = 0.14, high = 0.26 }   # kg, truncated
    "servo.omega_phi" = { distribution = "loguniform", low = 6.0, high = 12.0 }               # rad/s
    "modes.n" = { distribution = "choice", values = [0, 2] }

**How a sample is drawn.**  A sample of the unit hypercube [0, 1)^d is taken first, one column per
parameter (in the order given): with ``"random"`` every entry is an independent uniform draw
(:func:`numpy.random.default_rng` with the seed); with ``"lhs"`` each column has exactly one entry in
each of the n equal strata [k/n, (k+1)/n) (Latin hypercube, :class:`scipy.stats.qmc.LatinHypercube` with
the seed), so every marginal is covered evenly with far fewer samples than random draws need.  Each
entry u is then mapped through the quantile function (inverse CDF) of its parameter's distribution,
which keeps the stratification in every marginal:

==============  ==================================  ===================================================
distribution    keys                                value at u
==============  ==================================  ===================================================
``uniform``     ``low``, ``high``                   low + u (high − low)
``loguniform``  ``low``, ``high`` (> 0)             low (high / low)^u: uniform in log, for scales
``normal``      ``mean``, ``std`` (> 0), optional   mean + std Φ⁻¹(u); with bounds the normal truncated
                ``low``, ``high``                   to [low, high] (:data:`scipy.stats.truncnorm`)
``choice``      ``values`` (a list)                 values[⌊u · len(values)⌋]: each equally likely
==============  ==================================  ===================================================

The drawn values are the points of the sweep (a ``sample`` dimension in the dataset, a row each in
``metrics.csv``), stored in ``sweep.json``; the same spec and seed give the same values with the same NumPy
and SciPy versions (a newer SciPy may draw another Latin hypercube; the stored values say what ran).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ParameterError, check_real, choice_hint, format_value, read_float, unknown_names
from .values import MAX_POINTS, parse_value, split_top_level

__all__ = [
    "MAX_SAMPLES",
    "METHODS",
    "Choice",
    "Distribution",
    "LogUniform",
    "Normal",
    "SampleSpec",
    "Uniform",
    "parse_sample_option",
]

METHODS = ("lhs", "random")
#: Largest number of samples of one spec (each is a run: the most points a sweep may have).
MAX_SAMPLES = MAX_POINTS


class Distribution:
    """A one-parameter distribution given by its quantile function (inverse CDF)."""

    kind = ""

    def ppf(self, u: np.ndarray) -> list:
        """Values at the probabilities ``u`` (entries in [0, 1))."""
        raise NotImplementedError

    def to_dict(self) -> dict:
        raise NotImplementedError

    def describe(self) -> str:
        """One line, e.g. ``uniform on [1000, 1250]``."""
        raise NotImplementedError


def _real(lead: str, base: str, table: dict, key: str, **bounds) -> float:
    """Entry ``key`` of ``table``, a real number within ``bounds``, named ``lead + base + key`` in the messages
    (``lead``: what the user typed, ``--sample arm.EI=normal:3:-1: ``; ``base``: a table's path, with its dot)."""
    if key not in table:
        raise ParameterError(f"{lead}{base}{key} is missing (needed by distribution {table.get('distribution')!r})")
    try:
        return check_real(base + key, table[key], **bounds)
    except ParameterError as exc:
        if not lead:
            raise
        raise ParameterError(f"{lead}{exc}") from None


@dataclass(frozen=True)
class Uniform(Distribution):
    """Uniform on [low, high]."""

    low: float
    high: float
    kind = "uniform"

    def ppf(self, u):
        return [float(v) for v in self.low + np.asarray(u) * (self.high - self.low)]

    def to_dict(self):
        return {"distribution": self.kind, "low": self.low, "high": self.high}

    def describe(self):
        return f"uniform on [{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class LogUniform(Distribution):
    """Uniform in log on [low, high], 0 < low < high (for scales and stiffnesses spanning decades)."""

    low: float
    high: float
    kind = "loguniform"

    def ppf(self, u):
        return [float(v) for v in self.low * (self.high / self.low) ** np.asarray(u)]

    def to_dict(self):
        return {"distribution": self.kind, "low": self.low, "high": self.high}

    def describe(self):
        return f"log-uniform on [{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class Normal(Distribution):
    """Normal with ``mean`` and ``std``; truncated to [low, high] when bounds are given (a missing one is ±inf)."""

    mean: float
    std: float
    low: float = -math.inf
    high: float = math.inf
    kind = "normal"

    def ppf(self, u):
        from scipy import stats

        u = np.asarray(u)
        if math.isinf(self.low) and math.isinf(self.high):
            values = stats.norm.ppf(u, loc=self.mean, scale=self.std)
        else:
            a, b = (self.low - self.mean) / self.std, (self.high - self.mean) / self.std
            values = np.clip(stats.truncnorm.ppf(u, a, b, loc=self.mean, scale=self.std), self.low, self.high)
        return [float(v) for v in values]

    def to_dict(self):
        out = {"distribution": self.kind, "mean": self.mean, "std": self.std}
        if not math.isinf(self.low):
            out["low"] = self.low
        if not math.isinf(self.high):
            out["high"] = self.high
        return out

    def describe(self):
        bounds = "" if math.isinf(self.low) and math.isinf(self.high) else f" truncated to [{self.low:g}, {self.high:g}]"
        return f"normal, mean {self.mean:g}, std {self.std:g}{bounds}"


@dataclass(frozen=True)
class Choice(Distribution):
    """One of ``values``, each equally likely (e.g. a mode count or a model option)."""

    values: tuple
    kind = "choice"

    def ppf(self, u):
        idx = np.minimum((np.asarray(u) * len(self.values)).astype(int), len(self.values) - 1)
        return [self.values[i] for i in idx]

    def to_dict(self):
        return {"distribution": self.kind, "values": list(self.values)}

    def describe(self):
        return "one of " + ", ".join(map(str, self.values))


_KINDS = ("uniform", "loguniform", "normal", "choice")


def _refuse_integer(name: str, kind: str, where: str, option: str | None = None) -> None:
    """Refuse a continuous distribution of an integer parameter (``modes.n``): every sample was then refused, one line
    per point, as "modes.n = 2.2641505286265806 is invalid: must be an integer" (a value nobody gave).  The remedy
    is written as the caller gives a distribution: a table (``{ distribution = "choice", values = [...] }``), or
    the command-line ``option`` (``--sample KEY=choice:v1,v2,...``)."""
    from ..parameters.config import _SPECS
    from ..parameters.loading import _resolve_override_key

    try:
        spec = _SPECS.get(".".join(_resolve_override_key(name)))
    except ParameterError:  # (an unknown name: the sweep's resolution names it)
        return
    if spec is not None and spec.kind == "int":
        raise ParameterError(f"{where}: {name} is an integer ({spec.range_text}): a {kind} distribution draws real "
                             "numbers; sample its values with choice ("
                             + (f"{option} KEY=choice:v1,v2,..." if option else
                                "{ distribution = \"choice\", values = [v1, v2, ...] }") + ")")


def distribution_from_dict(name: str, table: Any, *, option: str | None = None, text: str | None = None) -> Distribution:
    """The distribution of parameter ``name`` from its spec table (see the module docstring).

    Parameters
    ----------
    name : str
        The parameter (a ``--set`` key).
    table : dict
        ``distribution`` and its entries (``low``, ``high``; ``mean``, ``std``; ``values``).
    option : str, optional
        The command-line option the table was read from (``"--sample"``), for the remedies the messages give;
        None (a spec's table, a dict): they are written as tables.
    text : str, optional
        With ``option``: the option's value as the user typed it (``"arm.EI=uniform:3:1"``); the messages then
        name it and the entry as the user wrote them (``--sample arm.EI=uniform:3:1: high = 1.0 is out of range``),
        not the spec file's table (``sweep.sample.parameters.arm.EI.high``), which that user never typed.

    Returns
    -------
    Distribution
        The distribution, checked.

    Raises
    ------
    flexarm.errors.ParameterError
        For an unknown distribution or entry, an entry out of range, or a continuous distribution of an integer
        parameter.
    """
    if option is not None and text is not None:  # what the user typed, then the entry it gives (as --perturb's)
        where = f"{option} {text}"
        lead, base = f"{where}: ", ""
    else:  # the spec file's table (a dict from Python is read as one)
        where = f"sweep.sample.parameters.{name}"
        lead, base = "", f"{where}."

    def entry(key: str) -> str:
        return f"{lead}{base}{key}"
    if not isinstance(table, dict):
        raise ParameterError(f"{where} = {format_value(table)} is invalid: must be a table such as "
                             "{ distribution = \"uniform\", low = 1.0, high = 2.0 }")
    kind = table.get("distribution")
    if kind not in _KINDS:
        raise ParameterError(f"{entry('distribution')} = {format_value(kind)} is invalid: must be one of "
                             + ", ".join(_KINDS) + choice_hint(kind, _KINDS))
    allowed = {"uniform": {"low", "high"}, "loguniform": {"low", "high"}, "normal": {"mean", "std", "low", "high"},
               "choice": {"values"}}[kind] | {"distribution"}
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ParameterError(f"{where}: unknown key(s) {unknown_names(unknown, sorted(allowed))} for distribution "
                             f"{kind!r} "
                             f"(allowed: {', '.join(sorted(allowed - {'distribution'}))})")
    if kind == "choice":
        values = table.get("values")
        if not isinstance(values, list) or not values:
            raise ParameterError(f"{entry('values')} = {format_value(values)} is invalid: must be a non-empty list")
        return Choice(tuple(values))
    if kind == "normal":
        _refuse_integer(name, kind, where, option)
        mean = _real(lead, base, table, "mean")
        std = _real(lead, base, table, "std", lo=0.0, lo_open=True)
        low = _real(lead, base, table, "low") if "low" in table else -math.inf
        high = _real(lead, base, table, "high") if "high" in table else math.inf
        if not low < high:
            raise ParameterError(f"{entry('high')} = {high!r} is out of range: must be > low = {low!r}")
        if (low - mean) / std > 8 or (high - mean) / std < -8:
            raise ParameterError(f"{where}: the bounds [{low!r}, {high!r}] lie more than 8 std from the mean "
                                 f"{mean!r}: the truncated normal is degenerate")
        return Normal(mean, std, low, high)
    _refuse_integer(name, kind, where, option)
    low = _real(lead, base, table, "low", lo=0.0 if kind == "loguniform" else None, lo_open=kind == "loguniform")
    high = _real(lead, base, table, "high")
    if not high > low:
        raise ParameterError(f"{entry('high')} = {high!r} is out of range: must be > low = {low!r}")
    if kind == "uniform" and not math.isfinite(high - low):  # (low + u (high - low) drew inf for every sample)
        raise ParameterError(f"{where}: [low, high] = [{low!r}, {high!r}] is out of range: its width high - low "
                             "overflows a double (beyond 1.8e308): must be a finite width")
    return LogUniform(low, high) if kind == "loguniform" else Uniform(low, high)


@dataclass
class SampleSpec:
    """A sampled set of points (the ``[sweep.sample]`` table).

    Parameters
    ----------
    parameters : dict
        Variable name -> :class:`Distribution` (column order of the samples).
    n : int
        Number of samples (1 ... :data:`MAX_SAMPLES`).
    method : {"lhs", "random"}
        Latin hypercube or independent draws.
    seed : int
        Seed of the generator (>= 0).
    """

    parameters: dict = field(default_factory=dict)
    n: int = 10
    method: str = "lhs"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ParameterError(f"sweep.sample.method = {format_value(self.method)} is invalid: must be one of "
                                 + ", ".join(METHODS) + choice_hint(self.method, METHODS))
        for key, lo, hi in (("n", 1, MAX_SAMPLES), ("seed", 0, 2**63 - 1)):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
                raise ParameterError(f"sweep.sample.{key} = {format_value(value)} is out of range: must be an "
                                     f"integer in [{lo}, {hi}]")
        if not self.parameters:
            raise ParameterError("sweep.sample has no parameters: add [sweep.sample.parameters] with at least one "
                                 "distribution")

    @classmethod
    def from_dict(cls, table: Any, flatten=None) -> SampleSpec:
        """From the ``[sweep.sample]`` table; ``flatten`` turns nested TOML tables into dotted names."""
        if not isinstance(table, dict):
            raise ParameterError(f"sweep.sample = {format_value(table)} is invalid: must be a table")
        unknown = sorted(set(table) - {"method", "n", "seed", "parameters"})
        if unknown:
            raise ParameterError(f"unknown key(s) in [sweep.sample]: "
                                 f"{unknown_names(unknown, ('method', 'n', 'seed', 'parameters'))} (known: method, n, "
                                 "seed, parameters)")
        params = table.get("parameters", {})
        if not isinstance(params, dict):
            raise ParameterError("sweep.sample.parameters is invalid: must be a table of distributions")
        if flatten is not None:
            params = flatten(params, leaf=lambda v: isinstance(v, dict) and "distribution" in v)
        dists = {name: distribution_from_dict(name, t) for name, t in params.items()}
        return cls(parameters=dists, n=table.get("n", 10), method=table.get("method", "lhs"),
                   seed=table.get("seed", 0))

    def to_dict(self) -> dict:
        return {"method": self.method, "n": int(self.n), "seed": int(self.seed),
                "parameters": {k: d.to_dict() for k, d in self.parameters.items()}}

    def unit_sample(self) -> np.ndarray:
        """The (n, d) sample of the unit hypercube (see the module docstring)."""
        d = len(self.parameters)
        if self.method == "random":
            return np.random.default_rng(int(self.seed)).random((int(self.n), d))
        from scipy.stats import qmc

        try:  # SciPy >= 1.15 takes a Generator as ``rng``; older versions a ``seed``
            engine = qmc.LatinHypercube(d=d, rng=np.random.default_rng(int(self.seed)))
        except TypeError:  # pragma: no cover - SciPy < 1.15
            engine = qmc.LatinHypercube(d=d, seed=np.random.default_rng(int(self.seed)))
        return engine.random(int(self.n))

    def draw(self) -> list[dict]:
        """The samples as variable -> value dicts, in sample order."""
        columns = self.columns()
        return [{name: columns[name][i] for name in columns} for i in range(int(self.n))]

    def columns(self) -> dict:
        """The samples as variable -> array of its n values, in sample order (:meth:`draw`'s values)."""
        u = self.unit_sample()
        return {name: dist.ppf(u[:, k]) for k, (name, dist) in enumerate(self.parameters.items())}


def parse_sample_option(text: str) -> tuple[str, Distribution]:
    """``--sample KEY=KIND:ARGS``: ``arm.EI=uniform:1000:1250``, ``arm.mp=normal:0.2:0.02[:LOW:HIGH]``,
    ``servo.omega_phi=loguniform:6:12``, ``modes.n=choice:0,2``."""
    key, sep, spec = text.partition("=")
    kind, _, rest = spec.partition(":")
    bad = ParameterError(f"--sample {text!r} is invalid: must be KEY=uniform:LOW:HIGH, KEY=loguniform:LOW:HIGH, "
                         "KEY=normal:MEAN:STD[:LOW:HIGH] or KEY=choice:v1,v2,...")
    if not sep or not key.strip() or kind not in _KINDS or not rest:
        raise bad
    if kind == "choice":
        return key.strip(), distribution_from_dict(key.strip(), {"distribution": "choice", "values": [
            parse_value(v) for v in split_top_level(rest)]}, option="--sample", text=text)
    parts = rest.split(":")
    try:
        numbers = [read_float(p) for p in parts]  # (1e309 kept as typed: refused naming it)
    except ValueError:
        raise bad from None
    names = {"uniform": ("low", "high"), "loguniform": ("low", "high"),
             "normal": ("mean", "std", "low", "high")}[kind]
    if len(numbers) not in ((2, 4) if kind == "normal" else (2,)):
        raise bad
    return key.strip(), distribution_from_dict(key.strip(), {"distribution": kind, **dict(zip(names, numbers))},
                                               option="--sample", text=text)
