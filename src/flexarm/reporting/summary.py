"""Writing a run's outputs (data, figures, run record) and its short text summary."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..results import write_timeseries
from .figures import coordinate_figures, overview_figure


def write_run_outputs(result, config, out_dir, figures: bool = True, formats=("csv",)) -> dict:
    """Write the samples (``timeseries.csv`` and/or ``timeseries.nc``: ``formats``, see
    :func:`flexarm.results.write_timeseries`), the figures, then ``run.json`` (last: its presence marks a
    finished write).

    Returns a dict of the written paths (``timeseries``: the first sample file, ``data``: every sample file,
    ``run``, ``figures``: list).
    """
    out_dir = Path(out_dir)
    paths = write_timeseries(result, out_dir, formats)
    paths.update({"run": out_dir / "run.json", "figures": []})
    if figures:
        caption = config.report.caption or config.name
        paths["figures"] = coordinate_figures(result, out_dir, config.report.figures, caption)
        paths["figures"].append(overview_figure(result, out_dir / "overview.png", f"{config.name}: {config.description}"))
    files = {"timeseries": paths["timeseries"].name, "data": [p.name for p in paths["data"]],
             "figures": [p.name for p in paths["figures"]]}
    result.write_record(paths["run"], {"files": files})
    return paths


def summary_text(result, paths: dict | None = None) -> str:
    """A few lines: status, final rigid coordinates, peak flexible coordinates, warnings, solver statistics."""
    lines = [f"status: {result.status} ({result.message})"]
    coords = result.metadata.get("coordinates", [])
    if len(result.t):
        fin = result.final()
        lines.append(f"final values at t = {fin['t']:.4g} s:")
        lines.append("  " + "  ".join(f"{c} = {fin[c]:.6g} {result.units[c]}" for c in coords[:3]))
        flex = coords[3:]
        if flex:
            lines.append("peak |deflection| (modal coordinates):")
            lines.append("  " + "  ".join(f"{c} = {np.max(np.abs(result[c])):.3e} m" for c in flex))
            lines.append(f"  tip: |V| <= {np.max(np.abs(result['tip_V'])):.3e} m, |W| <= "
                         f"{np.max(np.abs(result['tip_W'])):.3e} m")
    for w in result.warnings:
        lines.append(f"warning: {w}")
    s = result.solver_stats
    lines.append(
        f"solver {s.get('method')}: {s.get('steps')} steps, {s.get('rhs_evaluations')} RHS evaluations, "
        f"{s.get('jacobian_evaluations')} Jacobian evaluations, {s.get('wall_time_s', 0):.3f} s wall time"
        + (f", {s['backend']} path" if s.get("backend") else "")
        + (f" ({s['fallback_reason']})" if s.get("fallback_reason") else "")
    )
    if paths:
        data = ", ".join(str(p) for p in paths.get("data", [paths["timeseries"]]))
        lines.append(f"wrote {data}, {paths['run']} and {len(paths['figures'])} figures")
    return "\n".join(lines)
