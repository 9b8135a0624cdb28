"""The run's figures are Matplotlib's plain drawing of them, pixel for pixel, however cheaply they are drawn.

``flexarm run`` draws its figures the cheap way: one figure redrawn for every coordinate with the time axis
kept as pixels, the overview's panels drawn by one axes moved from panel to panel, the PNG written by
:func:`flexarm.presentation.figures.encode_png` instead of Pillow.  Each figure here is drawn again the plain
way — a new figure, every axes its own, ``savefig`` through Pillow — and both PNGs are decoded and compared:
every channel of every pixel, the size and the resolution."""

import io

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from flexarm import labels
from flexarm.presentation import figures
from flexarm.results import load_run


def _decoded(data: bytes):
    with Image.open(io.BytesIO(data)) as im:
        im.load()
        return im.mode, im.info.get("dpi"), im.info.get("Software"), np.asarray(im)


def _plain_png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=figures.PNG_DPI)  # Matplotlib's own PNG (Pillow, its default options)
    return buf.getvalue()


def _plain_coordinate_figure(result, name, number, caption):
    fig = Figure(figsize=(6.4, 3.6), dpi=figures.PNG_DPI)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.14, top=0.9)
    ax = fig.add_subplot()
    ax.set_xlabel("$t$ [s]")
    ax.grid(True, alpha=0.3)
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    if not result.ok:
        ax.axvline(result.t[-1], color="red", ls="--", lw=0.8)
    values, prefix = figures._scaled(result[name], result.units[name])
    ax.plot(result.t, values, lw=1.0)
    ax.set_ylabel(labels.axis_label(name, result.units[name], prefix))
    ax.set_title((f"Figure {number}. " if number else "") + labels.tex_symbol(name) + f", {caption}",
                 fontsize=10, y=1.0)
    return _plain_png(fig)


def _plain_overview(result, caption):
    panels = result.metadata["coordinates"] + [c for c in ("F_c", "T_c_theta", "T_c_phi", "energy_total")
                                               if c in result.data]
    nrows = (len(panels) + 1) // 2
    height = 1.9 * nrows + 0.8
    fig = Figure(figsize=(10, height), dpi=figures.PNG_DPI)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.075, right=0.985, top=1 - 0.5 / height, bottom=0.5 / height, hspace=0.18,
                        wspace=0.24)
    grid = fig.add_gridspec(nrows, 2)
    status = "" if result.ok else f"  [{result.status}: {result.message}]"
    fig.suptitle(caption + status, fontsize=10)
    last_in_column = {k % 2: k for k in range(len(panels))}
    for k, name in enumerate(panels):
        row, col = divmod(k, 2)
        ax = fig.add_subplot(grid[row, col])
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
        values, prefix = figures._scaled(result[name], result.units[name])
        ax.plot(result.t, values, lw=0.9)
        if not result.ok:
            ax.axvline(result.t[-1], color="red", ls="--", lw=0.8)
        ax.set_ylabel(labels.axis_label(name, result.units[name], prefix), fontsize=8)
        shows_time = last_in_column[col] == k
        ax.xaxis.set_tick_params(labelbottom=shows_time)
        ax.set_xlabel("$t$ [s]" if shows_time else "", fontsize=10 if row == nrows - 1 else 8)
    return _plain_png(fig)


def _assert_same_image(path, plain: bytes):
    mode, dpi, software, pixels = _decoded(path.read_bytes())
    plain_mode, plain_dpi, plain_software, plain_pixels = _decoded(plain)
    assert (mode, pixels.shape) == (plain_mode, plain_pixels.shape), path.name
    assert dpi == pytest.approx(plain_dpi) and software == plain_software, path.name
    differ = np.argwhere(np.any(pixels != plain_pixels, axis=-1))
    assert differ.size == 0, f"{path.name}: {len(differ)} pixels differ, the first at (row, column) {differ[0]}"


def _draw_and_compare(result, tmp_path, numbering, names):
    paths = figures.coordinate_figures(result, tmp_path, numbering, "rigid run")
    paths.append(figures.overview_figure(result, tmp_path / "overview.png", "rigid: the report's rigid model"))
    assert [p.name for p in paths] == names
    for path, name in zip(paths, result.metadata["coordinates"]):
        _assert_same_image(path, _plain_coordinate_figure(result, name, numbering.get(name), "rigid run"))
    _assert_same_image(paths[-1], _plain_overview(result, "rigid: the report's rigid model"))


def test_run_figures_are_the_plain_drawing_pixel_for_pixel(short_runs, tmp_path):
    result = load_run(short_runs["rigid"])  # 3 coordinates: 3 figures and an overview of 7 panels (odd)
    _draw_and_compare(result, tmp_path, {"theta": 10}, ["r.png", "fig10_theta.png", "phi.png", "overview.png"])


def test_a_stopped_runs_figures_too(short_runs, tmp_path):
    # a run that stopped early: its red dashed line at the last instant, its status in the overview's title
    result = load_run(short_runs["rigid"])
    result.status, result.message = "diverged", "|tip deflection|/r reached 1"
    assert not result.ok
    result.metadata["coordinates"] = ["phi"]  # one figure, and 5 panels
    _draw_and_compare(result, tmp_path, {}, ["phi.png", "overview.png"])


def test_encode_png_gives_back_every_pixel():
    rng = np.random.default_rng(7)
    image = rng.integers(0, 256, size=(37, 53, 4), dtype=np.uint8)  # noise, alpha included: no filter helps
    image[10:20] = image[9]  # and rows equal to the one above (the Up filter's zeros)
    mode, dpi, software, pixels = _decoded(figures.encode_png(image, 110))
    assert mode == "RGBA" and np.array_equal(pixels, image)
    assert dpi == pytest.approx((110, 110), abs=0.01) and software == figures.PNG_SOFTWARE
    with pytest.raises(ValueError, match="RGBA"):
        figures.encode_png(image[..., :3], 110)
