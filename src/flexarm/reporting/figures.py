"""Figures of a run: every coordinate against time (one PNG each, like the report's), and an overview.

The report's figures did not survive the scan, only their captions; flexarm's figures carry the report's
numbering where a scenario says which report figure a coordinate corresponds to
(e.g. ``fig12_r.png`` for the base run's r).
"""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402

import numpy as np  # noqa: E402

from .. import labels  # noqa: E402
from ..fileio import atomic_write_bytes  # noqa: E402

def axis_label(name: str, unit: str, prefix: str = "") -> str:
    """Mathtext label of a result column, e.g. ``q11`` -> ``$q_{11}$ [mm]`` (:func:`flexarm.labels.axis_label`)."""
    return labels.axis_label(name, unit, prefix)


def plot_column(ax, t, name: str, values, unit: str, **style) -> None:
    """Plot one result column against time with its symbol and unit as the y label, scaled to an SI prefix
    (mm, µm, mN·m …) so that the axis needs no separate multiplier or offset text."""
    values = np.asarray(values, dtype=float)
    finite = np.abs(values[np.isfinite(values)])
    factor, prefix = labels.si_prefixed(float(finite.max()) if finite.size else 0.0, unit)
    ax.plot(t, values / factor, **style)
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    ax.set_ylabel(axis_label(name, unit, prefix))


def save_figure(fig, path) -> Path:
    """Write ``fig`` as a PNG to ``path`` atomically (a crash never leaves a half-written image), close it."""
    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
    return path


def coordinate_figures(result, out_dir, numbering: dict | None = None, caption: str = "") -> list[Path]:
    """One PNG per coordinate against time; returns the paths written.

    Parameters
    ----------
    result : SimulationResult
    out_dir : path-like
    numbering : dict, optional
        Coordinate name -> report figure number; numbered files are named ``fig{NN}_{name}.png``, the others
        ``{name}.png``.
    caption : str
        Text after the coordinate in each title (e.g. "base run").
    """
    out_dir = Path(out_dir)
    numbering = numbering or {}
    paths = []
    t = result.t
    for name in result.metadata.get("coordinates", []):
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
        plot_column(ax, t, name, result[name], result.units[name], lw=1.0)
        ax.set_xlabel("$t$ [s]")
        ax.grid(True, alpha=0.3)
        number = numbering.get(name)
        title = (f"Figure {number}. " if number else "") + labels.tex_symbol(name)
        ax.set_title(title + (f", {caption}" if caption else ""), fontsize=10)
        _mark_failure(ax, result)
        fig.tight_layout()
        stem = f"fig{number:02d}_{name}" if number else name
        paths.append(save_figure(fig, out_dir / f"{stem}.png"))
    return paths


def overview_figure(result, path, caption: str = "") -> Path:
    """All coordinates, the control efforts and the energy on one page."""
    coords = result.metadata.get("coordinates", [])
    panels = coords + [c for c in ("F_c", "T_c_theta", "T_c_phi", "energy_total") if c in result.data]
    ncols = 2
    nrows = (len(panels) + 1) // 2
    fig, axes = plt.subplots(nrows, ncols, figsize=(10, 1.9 * nrows + 0.8), sharex=True, squeeze=False)
    for ax, name in zip(axes.flat, panels):
        plot_column(ax, result.t, name, result[name], result.units[name], lw=0.9)
        ax.yaxis.label.set_fontsize(8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
        _mark_failure(ax, result)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("$t$ [s]")
    status = "" if result.ok else f"  [{result.status}: {result.message}]"
    fig.suptitle((caption or result.metadata.get("name", "run")) + status, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, Path(path))


def _mark_failure(ax, result):
    if not result.ok and len(result.t):
        ax.axvline(result.t[-1], color="red", ls="--", lw=0.8)
