"""Figures of a run: every coordinate against time (one PNG each, like the report's), and an overview.

The report's figures did not survive the scan, only their captions; flexarm's figures carry the report's
numbering where a scenario says which report figure a coordinate corresponds to
(e.g. ``fig12_r.png`` for the base run's r).

Drawing is most of what ``flexarm run`` costs after the simulation, so the run's figures are drawn on one
Agg figure outside pyplot whose line, labels and limits change from coordinate to coordinate, with fixed
margins (no layout solving, no title-position search), and their pixels are written by :func:`encode_png`;
pyplot is imported only by the modules that use it (``from flexarm.presentation.figures import plt``).
"""

from __future__ import annotations

import io
import os
import struct
import sys
import zlib
from pathlib import Path

import matplotlib

# Files only, no display needed: Agg, whatever backend the machine would pick.  Except in a Jupyter kernel,
# which asks for its inline backend through MPLBACKEND: forcing Agg there would stop every figure of the
# user's notebook from showing once flexarm has drawn one (flexarm's own figures are drawn on Agg canvases
# either way, see new_figure).
if "inline" not in os.environ.get("MPLBACKEND", ""):
    matplotlib.use("Agg")

import numpy as np  # noqa: E402

from .. import collector, labels  # noqa: E402
from ..fileio import atomic_write_bytes  # noqa: E402

#: PNG resolution and zlib level (level 1 encodes ~4x faster than the default 6 for ~3 % larger files than
#: level 3 on a run's figures; the pixels are the same at every level).
PNG_DPI = 110
PNG_OPTIONS = {"compress_level": 1}
#: The metadata Matplotlib writes into its PNGs (``savefig``, ``imsave``), written by :func:`encode_png` too.
PNG_SOFTWARE = f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/"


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


def axis_label(name: str, unit: str, prefix: str = "") -> str:
    """Mathtext label of a result column, e.g. ``q11`` -> ``$q_{11}$ [mm]`` (:func:`flexarm.labels.axis_label`)."""
    return labels.axis_label(name, unit, prefix)


def _scaled(values, unit: str):
    """``values`` in the SI prefix that suits their size (mm, µm, mN·m …), and that prefix."""
    values = np.asarray(values, dtype=float)
    finite = np.abs(values[np.isfinite(values)])
    factor, prefix = labels.si_prefixed(float(finite.max()) if finite.size else 0.0, unit)
    return values / factor, prefix


def plot_column(ax, t, name: str, values, unit: str, **style) -> None:
    """Plot one result column against time with its symbol and unit as the y label, scaled to an SI prefix
    (mm, µm, mN·m …) so that the axis needs no separate multiplier or offset text."""
    scaled, prefix = _scaled(values, unit)
    ax.plot(t, scaled, **style)
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    ax.set_ylabel(axis_label(name, unit, prefix))


def save_figure(fig, path, drawn: bool = False) -> Path:
    """Write ``fig`` as a PNG to ``path`` atomically (a crash never leaves a half-written image), close it.

    ``drawn``: the figure's canvas already holds its pixels (:func:`coordinate_figures` draws only what changes
    from one coordinate to the next); they are encoded as they are instead of drawing the figure again."""
    path = Path(path)
    atomic_write_bytes(path, canvas_png_bytes(fig) if drawn else png_bytes(fig))
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(fig)  # a pyplot figure is released; any other needs nothing
    return path


def png_bytes(fig) -> bytes:
    """``fig`` drawn as PNG."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=PNG_DPI, pil_kwargs=PNG_OPTIONS)
    return buf.getvalue()


def canvas_png_bytes(fig) -> bytes:
    """The pixels ``fig``'s Agg canvas holds now, as a PNG (:func:`encode_png`; the figure is drawn at
    :data:`PNG_DPI`): the image :func:`png_bytes` would write, pixel for pixel."""
    return encode_png(np.asarray(fig.canvas.buffer_rgba()), fig.dpi)


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def encode_png(rgba, dpi: float) -> bytes:
    """An 8-bit RGBA image (array of shape (height, width, 4), rows top first) as PNG bytes: every row with the
    PNG "Up" filter (the difference to the row above), deflated by zlib at :data:`PNG_OPTIONS`' level, with
    the resolution (``pHYs``, as Pillow writes ``dpi``) and the ``Software`` text Matplotlib writes.

    Why not Pillow (what ``savefig`` uses): its encoder tries the five PNG filters on every row and keeps the
    smallest, which is ~80 % of its time on a run's figures (~100 ms CPU for the 8 figures of the base run;
    its level 0, no compression, takes 85 ms).  One fixed filter computed by NumPy and zlib take ~35 ms for
    files ~5 % larger.  Any PNG decoder gives back exactly ``rgba``: the PNG is lossless whatever the filter."""
    rgba = np.ascontiguousarray(rgba, dtype=np.uint8)
    height, width, channels = rgba.shape
    if channels != 4:
        raise ValueError(f"encode_png: an RGBA image is needed (shape {rgba.shape})")
    rows = rgba.reshape(height, width * 4)
    filtered = np.empty((height, width * 4 + 1), dtype=np.uint8)
    filtered[:, 0] = 2  # "Up"; the row above the first is zeros, so the first row is itself
    filtered[0, 1:] = rows[0]
    np.subtract(rows[1:], rows[:-1], out=filtered[1:, 1:])  # modulo 256, as the filter is defined
    per_metre = int(dpi / 0.0254 + 0.5)
    return b"".join((
        b"\x89PNG\r\n\x1a\n",
        _png_chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)),  # 8 bits, RGBA
        _png_chunk(b"tEXt", b"Software\0" + PNG_SOFTWARE.encode("latin-1")),
        _png_chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1)),
        _png_chunk(b"IDAT", zlib.compress(filtered.data, PNG_OPTIONS["compress_level"])),
        _png_chunk(b"IEND", b""),
    ))


class _Redrawn:
    """One axes of a figure whose lower layers stay the same from one image to the next: the figure is drawn
    once without the artists that change (:attr:`changing`), its pixels kept, and every image starts from them
    and draws the changing artists on top, in the order Matplotlib's own draw would (the axes' children
    sorted by zorder: every artist from ``first_changing`` on is redrawn, so nothing kept is ever drawn over
    one that changes).  The images are pixel for pixel those of a full draw."""

    def __init__(self, fig, ax, first_changing):
        self.fig, self.ax, self.first_changing = fig, ax, first_changing
        self.changing: list = []
        self.background = None
        self.xlim: tuple | None = None

    def draw(self):
        """Draw the figure into its canvas: the kept layers from their pixels (drawn the first time, and again
        if the x limits moved), then the changing artists."""
        canvas = self.fig.canvas
        xlim = tuple(self.ax.get_xlim())  # (a pending autoscale is applied here, as Axes.draw would)
        if self.background is None or xlim != self.xlim:
            children = [a for a in self.ax.get_children() if a is not self.ax.patch]
            order = sorted(children, key=lambda a: a.get_zorder())  # stable, as Axes.draw sorts
            self.changing = order[order.index(self.first_changing):]
            shown = [a.get_visible() for a in self.changing]
            for a in self.changing:
                a.set_visible(False)
            canvas.draw()
            for a, visible in zip(self.changing, shown):
                a.set_visible(visible)
            self.background, self.xlim = canvas.copy_from_bbox(self.fig.bbox), xlim
        else:
            canvas.restore_region(self.background)
        renderer = canvas.get_renderer()
        for a in self.changing:
            a.draw(renderer)


# the cyclic collector paused while a run's figures are drawn: Matplotlib allocates tens of thousands of small
# objects per figure (ticks, texts, transforms), and the generation-0 collections they trigger are ~5 % of the
# drawing; the figures' cycles are collected when it resumes
@collector.paused()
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
    # One figure for every coordinate: the line, labels and limits change, the margins are set once (the
    # SI-prefixed tick labels are short) instead of solving the layout of each figure.
    # created at the PNG's resolution: savefig then draws at the figure's own dpi, and the text layouts cached
    # in the first draw serve the next ones (drawing at another dpi than the figure's re-lays every text)
    fig = new_figure(figsize=(6.4, 3.6), dpi=PNG_DPI)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.14, top=0.9)
    ax = fig.add_subplot()
    ax.set_xlabel("$t$ [s]")
    ax.grid(True, alpha=0.3)
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    _mark_failure(ax, result)
    # the time axis, its label and the background are the same in every figure: drawn once, the y axis, the
    # line, the frame and the title drawn again for each coordinate
    frame = _Redrawn(fig, ax, ax.yaxis)
    line = None
    for name in result.metadata.get("coordinates", []):
        values, prefix = _scaled(result[name], result.units[name])
        if line is None:
            (line,) = ax.plot(t, values, lw=1.0)
        else:
            line.set_ydata(values)
            ax.relim()
            ax.autoscale_view()
        ax.set_ylabel(axis_label(name, result.units[name], prefix))
        number = numbering.get(name)
        title = (f"Figure {number}. " if number else "") + labels.tex_symbol(name)
        # y given: Matplotlib then skips its search for a title position clear of the axes' decorations
        ax.set_title(title + (f", {caption}" if caption else ""), fontsize=10, y=1.0)
        stem = f"fig{number:02d}_{name}" if number else name
        frame.draw()
        paths.append(save_figure(fig, out_dir / f"{stem}.png", drawn=True))
    return paths


@collector.paused()  # (as coordinate_figures)
def overview_figure(result, path, caption: str = "") -> Path:
    """All coordinates, the control efforts and the energy on one page.

    The panels share one axes, moved from panel to panel and drawn into the page in turn (their order,
    row by row, is a page of one axes per panel's, and so are its pixels): Matplotlib builds an axes' ticks,
    texts and transforms once instead of once per panel."""
    coords = result.metadata.get("coordinates", [])
    panels = coords + [c for c in ("F_c", "T_c_theta", "T_c_phi", "energy_total") if c in result.data]
    ncols = 2
    nrows = (len(panels) + 1) // 2
    height = 1.9 * nrows + 0.8
    fig = new_figure(figsize=(10, height), dpi=PNG_DPI)  # at the PNG's resolution (coordinate_figures)
    # fixed margins in inches (title above, time label below) instead of solving the layout
    fig.subplots_adjust(left=0.075, right=0.985, top=1 - 0.5 / height, bottom=0.5 / height, hspace=0.18,
                        wspace=0.24)
    grid = fig.add_gridspec(nrows, ncols)
    ax = fig.add_subplot(grid[0, 0])
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=7)
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    status = "" if result.ok else f"  [{result.status}: {result.message}]"
    fig.suptitle((caption or result.metadata.get("name", "run")) + status, fontsize=10)
    ax.set_visible(False)  # the page: its background and title
    fig.canvas.draw()
    ax.set_visible(True)
    renderer = fig.canvas.get_renderer()
    last_in_column = {k % ncols: k for k in range(len(panels))}
    line = None
    showing_time = True  # the time axis's tick labels, as an axes starts
    for k, name in enumerate(panels):
        row, col = divmod(k, ncols)
        ax.set_subplotspec(grid[row, col])
        values, prefix = _scaled(result[name], result.units[name])
        if line is None:
            (line,) = ax.plot(result.t, values, lw=0.9)
            _mark_failure(ax, result)  # over the line
        else:
            line.set_ydata(values)
            ax.relim()
            ax.autoscale_view()
        ax.set_ylabel(axis_label(name, result.units[name], prefix), fontsize=8)
        # the time axis is labelled under the last panel of each column (the right one ends a row higher
        # when the panels are odd in number: its label is smaller)
        shows_time = last_in_column[col] == k
        if shows_time != showing_time:  # (setting a tick parameter re-styles every tick: only when it changes)
            ax.xaxis.set_tick_params(labelbottom=shows_time)
            showing_time = shows_time
        ax.set_xlabel("$t$ [s]" if shows_time else "", fontsize=10 if row == nrows - 1 else 8)
        _draw_panel(ax, renderer)
    return save_figure(fig, Path(path), drawn=True)


def _draw_panel(ax, renderer) -> None:
    """Draw ``ax`` as it is now into its figure's canvas (one panel of :func:`overview_figure`)."""
    ax.draw(renderer)


def _mark_failure(ax, result):
    if not result.ok and len(result.t):
        ax.axvline(result.t[-1], color="red", ls="--", lw=0.8)
