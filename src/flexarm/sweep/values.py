"""The values of a sweep's command-line options and TOML: literals parsed (``--grid servo.omega_phi=10,20,40``,
``--range EI=10:20:5``), lists split at their top level, values written back as TOML."""

from __future__ import annotations

import json
import math
import sys
from typing import Any

import numpy as np

from ..errors import OverflowedNumber, ParameterError, format_value, read_float

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: Most points a sweep may have, and so the most values of one --range and the most samples of one spec
#: (flexarm.sweep.spec and flexarm.sweep.sampling.MAX_SAMPLES use it): what a sweep can list, check and record
#: in a bounded time and memory (a larger study is several sweeps).
MAX_POINTS = 1_000_000

__all__ = ["MAX_POINTS", "parse_grid_option", "parse_range_option", "toml_literal", "parse_value", "split_top_level"]


def toml_literal(value: Any) -> str:
    """``value`` as a TOML literal, for an override string."""
    if type(value) is float and math.isfinite(value):  # (the common case first: a sweep writes one per point)
        return repr(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, OverflowedNumber):  # (1e309 as typed: refused by the parameter's check, naming it)
        return value.text
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else ("-inf" if v == -math.inf else repr(v)))
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_literal(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_literal(v)}" for k, v in value.items()) + "}"
    raise ParameterError(f"sweep value {format_value(value)} is invalid: must be a number, boolean, string, "
                         "list or table")


def parse_value(text: str) -> Any:
    """A command-line value: a TOML value (1e3, true, "x", [1, 2]) or else the bare string."""
    text = text.strip()
    try:
        return tomllib.loads(f"v = {text}", parse_float=read_float)["v"]  # (1e309 kept as typed)
    except ValueError:  # not TOML (TOMLDecodeError), or an integer of too many digits: the bare string
        return text


def split_top_level(text: str, empty: bool = False) -> list[str]:
    """Split on commas outside brackets, braces and quotes ("[1,2],[3,4]" -> two items); ``empty``: keep the
    empty items ("1,,2" -> "1", "", "2"), else dropped."""
    items, depth, quote, cur = [], 0, "", []
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    items.append("".join(cur))
    return [i.strip() for i in items if empty or i.strip()]


def parse_grid_option(text: str, option: str = "--grid") -> tuple[str, list]:
    """``"arm.EI=500,1121.9"`` -> ``("arm.EI", [500.0, 1121.9])`` (the ``--grid`` and ``--zip`` options: ``option``
    names the one given, in the messages)."""
    key, sep, values = text.partition("=")
    if not sep or not key.strip():
        raise ParameterError(f"{option} {text!r} is invalid: must be KEY=v1,v2,... (e.g. arm.EI=500,1121.9)")
    items = split_top_level(values)
    if not items:
        raise ParameterError(f"{option} {text!r} has no values: must be KEY=v1,v2,...")
    if "" in split_top_level(values, empty=True)[:-1]:  # (1,,2 dropped the value between the commas silently)
        raise ParameterError(f"{option} {text!r} is invalid: a value between two commas is empty: must be "
                             "KEY=v1,v2,... (e.g. arm.EI=500,1121.9)")
    return key.strip(), [parse_value(v) for v in items]


def parse_range_option(text: str) -> tuple[str, list[float]]:
    """``"servo.omega_phi=8:40:5"`` -> 5 values from 8 to 40 inclusive (``:log`` appended: geometric)."""
    key, sep, spec = text.partition("=")
    parts = spec.split(":")
    bad = ParameterError(f"--range {text!r} is invalid: must be KEY=start:stop:num or KEY=start:stop:num:log "
                         "(num an integer >= 1; log needs start, stop > 0)")
    if not sep or not key.strip() or len(parts) not in (3, 4) or (len(parts) == 4 and parts[3].strip() != "log"):
        raise bad
    try:
        start, stop, num = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise bad from None
    if not (math.isfinite(start) and math.isfinite(stop)):  # (1e309 overflows to inf)
        raise ParameterError(f"--range {text!r} is invalid: start = {parts[0].strip()} and stop = {parts[1].strip()} "
                             "must be finite numbers (at most ±1.8e308)")
    if num < 1:
        raise bad
    if num > MAX_POINTS:  # (a typo's 100000000 values would take minutes and gigabytes before any check)
        raise ParameterError(f"--range {text!r} is invalid: num = {num:,} is out of range: must be an integer >= 1 "
                             f"and <= {MAX_POINTS:,} (the most points a sweep may have)")
    if len(parts) == 4:
        if start <= 0 or stop <= 0:
            raise bad
        values = np.geomspace(start, stop, num)
    else:
        values = np.linspace(start, stop, num)
    return key.strip(), [float(v) for v in values]
