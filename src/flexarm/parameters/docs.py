"""The parameter table of docs/parameters.md, generated from the specs."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..labels import hz
from .config import FREQUENCY_PARAMETERS, PARAMETER_DOCS, default_config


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

