"""The parameter table of docs/parameters.md, generated from the specs, and a parameter's unit from the same specs."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..errors import ParameterError
from ..labels import frequency_text, hz
from .config import FREQUENCY_PARAMETERS, PARAMETER_DOCS, default_config
from .loading import _resolve_override_key, unknown_key_message


def _format_default(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value if value == "inf" else f'"{value}"'
    if isinstance(value, float):
        return format(value, ".6g")
    if isinstance(value, list):
        return "[" + ", ".join(_format_default(v) for v in value) + "]"
    return str(value)


def parameter_table_markdown() -> str:
    """Markdown table of every parameter: name, default, unit, allowed range, description.

    Returns
    -------
    str
        The table, one row per dotted parameter name, in TOML order; ends
        with a newline.
    """
    defaults = default_config().to_dict()

    def lookup(name: str) -> Any:
        node: Any = defaults
        for part in name.split("."):
            if not isinstance(node, Mapping) or part not in node:
                return None
            node = node[part]
        return node

    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    lines = [
        "| Parameter | Default | Unit | Allowed range | Description |",
        "|---|---|---|---|---|",
    ]
    for name, (unit, description, allowed) in PARAMETER_DOCS.items():
        default = lookup(name)
        shown = "hold initial value" if name.endswith(".motion") and default is None else _format_default(default)
        if name in FREQUENCY_PARAMETERS and isinstance(default, (int, float)):
            shown += f" ({hz(default):.4g} Hz)"  # Hz beside the rad/s of a frequency people read
        lines.append(
            f"| `{name}` | {cell(shown)} | {cell(unit) or '—'} | {cell(allowed)} | {cell(description)} |"
        )
    return "\n".join(lines) + "\n"



def parameter_unit(name: str) -> str:
    """The SI unit of a parameter, as the parameter table of docs/parameters.md states it.

    Parameters
    ----------
    name : str
        The parameter's dotted name (``"arm.mp"``), or a unique bare name (``"mp"``) as ``--set`` takes it; an
        entry of a list parameter (``"arm.damping_ratio[0]"``) has the list's unit.

    Returns
    -------
    str
        The unit (``"kg"``, ``"rad/s"``, ``"N·m²"``); ``""`` for a dimensionless quantity, a flag or a choice
        (the table's "—").

    Raises
    ------
    ParameterError
        ``name`` is no parameter (with the closest names), or a bare name that several sections share.
    """
    return PARAMETER_DOCS[_dotted(name)][0]


def _dotted(name: str) -> str:
    """The dotted parameter of ``name`` (a bare name completed, a list entry's index dropped)."""
    dotted = ".".join(_resolve_override_key(name.split("[", 1)[0].strip()))
    if dotted not in PARAMETER_DOCS:
        raise ParameterError(unknown_key_message(dotted))
    return dotted


def parameter_text(name: str, value: float, digits: int = 6) -> str:
    """``servo.omega_phi = 49.7 rad/s (7.91 Hz)``: a parameter's value with its unit (:func:`parameter_unit`).

    Parameters
    ----------
    name : str
        The parameter's dotted name, or a unique bare name; shown as given.
    value : float
        Its value, SI units.
    digits : int
        Significant digits of the value (and of the frequency in Hz).

    Returns
    -------
    str
        ``name = value unit``; an angular frequency (the parameter table's) with f = ω/2π in Hz beside it, a
        dimensionless value without a unit.
    """
    dotted = _dotted(name)  # (resolved once: parameter_unit would resolve it again)
    unit = PARAMETER_DOCS[dotted][0]
    if unit == "rad/s" and dotted in FREQUENCY_PARAMETERS:
        return f"{name} = {frequency_text(value, digits)}"
    return f"{name} = {value:.{digits}g}" + (f" {unit}" if unit else "")
