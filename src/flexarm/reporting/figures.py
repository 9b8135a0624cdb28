"""Figures of a run: every coordinate against time (one PNG each, like the report's), and an overview.

The report's figures did not survive the scan, only their captions; flexarm's figures carry the report's
numbering where a scenario says which report figure a coordinate corresponds to
(e.g. ``fig12_r.png`` for the base run's r).
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display needed

from ..fileio import atomic_write_bytes  # noqa: E402

#: PNG resolution and zlib level (level 3 encodes ~3x faster than the default 6 for a few % larger files).
PNG_DPI = 110
PNG_OPTIONS = {"compress_level": 3}


def __getattr__(name):
    # pyplot (~0.1 s more than the figure classes) only for the modules that draw with it
    if name == "plt":
        import matplotlib.pyplot as plt

        return plt
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def new_figure(**kwargs):
    """A Matplotlib figure on an Agg canvas, outside pyplot (nothing to close, no global state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig

SYMBOLS = {"r": "r", "theta": r"\vartheta", "phi": r"\varphi"}


def axis_label(name: str, unit: str) -> str:
    """TeX label of a result column, e.g. ``q11`` -> ``$q_{11}$ [m]``."""
    if name in SYMBOLS:
        sym = SYMBOLS[name]
    elif name.startswith("q"):
        sym = f"q_{{{name[1:].replace('_', ',')}}}"
    else:
        sym = r"\mathrm{" + name.replace("_", r"\_") + "}"
    return f"${sym}$ [{unit}]"


def save_figure(fig, path) -> Path:
    """Write ``fig`` as a PNG to ``path`` atomically (a crash never leaves a half-written image), close it."""
    path = Path(path)
    atomic_write_bytes(path, png_bytes(fig))
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(fig)  # a pyplot figure is released; any other needs nothing
    return path


def png_bytes(fig) -> bytes:
    """``fig`` drawn as PNG."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=PNG_DPI, pil_kwargs=PNG_OPTIONS)
    return buf.getvalue()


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
    # One figure for every coordinate: the line, labels and limits change, the layout is set once (fixed
    # margins that fit the labels; no layout solving per figure).
    fig = new_figure(figsize=(6.4, 3.6))
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.14, top=0.9)
    ax = fig.add_subplot()
    ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.3)
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))  # short tick labels fit the fixed margin
    _mark_failure(ax, result)
    line = None
    for name in result.metadata.get("coordinates", []):
        if line is None:
            (line,) = ax.plot(t, result[name], lw=1.0)
        else:
            line.set_ydata(result[name])
            ax.relim()
            ax.autoscale_view()
        ax.set_ylabel(axis_label(name, result.units[name]))
        number = numbering.get(name)
        title = (f"Figure {number}. " if number else "") + f"{axis_label(name, result.units[name]).split(' [')[0]}"
        ax.set_title(title + (f", {caption}" if caption else ""), fontsize=10, y=1.0)  # y: no title-position search
        stem = f"fig{number:02d}_{name}" if number else name
        paths.append(save_figure(fig, out_dir / f"{stem}.png"))
    return paths


def overview_figure(result, path, caption: str = "") -> Path:
    """All coordinates, the control efforts and the energy on one page."""
    coords = result.metadata.get("coordinates", [])
    panels = coords + [c for c in ("F_c", "T_c_theta", "T_c_phi", "energy_total") if c in result.data]
    ncols = 2
    nrows = (len(panels) + 1) // 2
    height = 1.9 * nrows + 0.8
    fig = new_figure(figsize=(10, height))
    # fixed margins in inches (title above, time label below), instead of solving the layout
    fig.subplots_adjust(left=0.085, right=0.985, top=1 - 0.5 / height, bottom=0.5 / height, hspace=0.18,
                        wspace=0.26)
    axes = fig.subplots(nrows, ncols, sharex=True, squeeze=False)
    for ax, name in zip(axes.flat, panels):
        ax.plot(result.t, result[name], lw=0.9)
        ax.set_ylabel(axis_label(name, result.units[name]), fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
        ax.yaxis.get_offset_text().set_fontsize(7)
        _mark_failure(ax, result)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    status = "" if result.ok else f"  [{result.status}: {result.message}]"
    fig.suptitle((caption or result.metadata.get("name", "run")) + status, fontsize=10)
    return save_figure(fig, Path(path))


def _mark_failure(ax, result):
    if not result.ok and len(result.t):
        ax.axvline(result.t[-1], color="red", ls="--", lw=0.8)
