"""A configuration as a complete, commented TOML file that :func:`flexarm.parameters.load_config` reads back.

``flexarm config SCENARIO --toml`` and ``flexarm init NAME`` write it: every parameter of every section,
each with its unit, allowed range and meaning as a comment, so the file is the user's own arm to edit.
Reading it back gives the same :class:`~flexarm.parameters.RunConfig` (tested), so ``flexarm run FILE``
reproduces the run the file was printed from.

A parameter the others determine (:data:`DERIVED`: the mass of beam 2, ``m2 = rho·A2·L2``) is written as a
comment with its value, not as a setting: a file that gave both would refuse the edit of one length or
density as "inconsistent", while without it the mass follows the edit.
"""

from __future__ import annotations

import math
from typing import Any

from ._spec import AXES
from .axes import _axis_specs
from .config import _SECTION_SPECS, _SECTIONS, _TOP_SPECS, RunConfig

#: (section, key) -> the formula of a parameter written as a comment, derived from the others when read back.
DERIVED = {("arm", "m2"): "rho·A2·L2"}

_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def toml_string(text: str) -> str:
    """``text`` as a TOML basic string (control characters escaped)."""
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_value(value: Any) -> str:
    """A value of :meth:`RunConfig.to_dict` as TOML (floats keep every digit: ``repr``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        text = repr(value)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, str):
        return "inf" if value == "inf" else toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"no TOML form for {value!r}")  # pragma: no cover


def _comment(spec) -> str:
    unit = f"[{spec.unit}] " if spec.unit else ""
    return f"# {unit}{spec.description}; {spec.range_text}"


def derived_value(value: float) -> str:
    """A derived value as people read it: 15 significant digits, so the rounding of its computation does
    not show (rho·A2·L2 = 0.936622, not 0.9366220000000001)."""
    return toml_value(float(f"{value:.15g}"))


def _lines(table: dict, specs: dict, notes: dict, section: str = "") -> list[str]:
    rows = []
    for key, value in table.items():
        if key == "motion":
            continue
        formula = DERIVED.get((section, key))
        if formula is not None:  # not a setting: the comment shows its value and how to set it instead
            spec, unit = specs[key], f"[{specs[key].unit}] " if specs[key].unit else ""
            rows.append((f"# {key} = {derived_value(value)}",
                         f"# {unit}{spec.description}; derived: {formula} (to give {key} instead, uncomment "
                         f"this line and delete {formula.split('·')[0]})"))
            continue
        rows.append((f"{key} = {toml_value(value)}", _comment(specs[key]) + notes.get(key, "")))
    width = min(max((len(a) for a, _ in rows), default=0), 34)
    return [f"{a:<{width}}  {c}" for a, c in rows]


def config_toml(config: RunConfig, notes: dict | None = None, header: str = "") -> str:
    """The whole of ``config`` as a commented TOML text.

    Parameters
    ----------
    config : RunConfig
    notes : dict, optional
        Dotted parameter -> extra comment text (e.g. the breakaway gain that replaces a given ``ki``).
    header : str, optional
        Comment lines for the top of the file (without ``#``).

    Returns
    -------
    str
        TOML that :func:`flexarm.parameters.load_config` reads back into ``config``.
    """
    notes = notes or {}
    data = config.to_dict()
    out = [f"# {line}".rstrip() for line in header.splitlines()] if header else []
    out += ["# flexarm configuration: every parameter, SI units (kg, m, s, rad, N, N·m).",
            "# Run it: flexarm run THIS_FILE.toml   (a parameter left out takes its default: the report's standard value,",
            "# except what model.preset sets (how gravity and the loads enter, end stops of r, validity monitor); a file",
            "# naming no preset gets 'physical', docs/model.md)", ""]
    out += _lines({k: data[k] for k in _TOP_SPECS}, _TOP_SPECS, notes)
    for section in _SECTIONS:
        if section == "axes":
            for axis in AXES:
                table = data["axes"][axis]
                specs = _axis_specs(axis)
                out += ["", f"[axes.{axis}]"]
                out += _lines(table, specs, {k[len(f"axes.{axis}."):]: v for k, v in notes.items()
                                             if k.startswith(f"axes.{axis}.")})
                motion = table.get("motion")
                if motion is not None:
                    out += ["", f"[axes.{axis}.motion]  {_comment(specs['motion'])}"]
                    out += [f"{k} = {toml_value(v)}" for k, v in motion.items()]
            continue
        specs = _SECTION_SPECS[section]
        out += ["", f"[{section}]"]
        out += _lines(data[section], specs, {k[len(section) + 1:]: v for k, v in notes.items()
                                              if k.startswith(section + ".")}, section)
    return "\n".join(out) + "\n"
