"""``flexarm animate``: the arm of a run in 3D as a video, MP4 (a wheel-installed ffmpeg, imageio-ffmpeg)
or GIF (Pillow, no ffmpeg needed).

    from flexarm.viz.animate import animate
    info = animate("results/base", "results/base/arm.mp4", scale="auto", fps=25, speed=1.0)

Each frame shows the pivot, beam 1, the part of beam 2 inside it, the protruding part drawn through
:data:`~flexarm.viz.geometry.DRAW_XI` along its length from the modal coordinates and the shape functions
of the run's model (:class:`~flexarm.viz.geometry.ArmGeometry`; in case 1 beam 1 and the overlap bend too,
and the protruding part leaves beam 1's deflected end with its slope) with the deflection times the scale,
the undeflected protruding part for comparison, the payload, the tip's path so far, the goal (the tip at the
reference's final value), for a moving reference (a profile or a shaped step) its whole tip path (dashed) and
the tip at its current value,
the time, r/θ/φ and the deflection scale.  Frame k
shows simulated time t0 + k·speed/fps (the coordinates linearly interpolated between samples), so the video
lasts (t_end − t0)/speed seconds.

Axes of the plot: x = I, y = −K, z = J (up), so that the plot is right-handed with the vertical up.
"""

from __future__ import annotations

import contextlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ParameterError, as_given
from ..fileio import atomic_path, check_replaceable, file_starts_with_mark, folder_lock
from ..optional import require
from .geometry import ArmGeometry, parse_scale, scale_text

__all__ = ["animate", "check_options", "ArmAnimator", "AnimationInfo", "frame_times", "default_output", "VIDEO_FORMATS"]

VIDEO_FORMATS = (".mp4", ".gif")
#: Frame size in pixels (width, height) per format: GIFs are kept smaller (every frame is held in memory).
FRAME_SIZE = {".mp4": (960, 720), ".gif": (640, 480)}
#: Colours of the drawn parts (the payload colour is what the tests look for in the frames).
COLORS = {"beam1": "#555555", "beam2": "#1f77b4", "inside": "#6baed6", "undeflected": "#999999",
          "payload": "#d62728", "path": "#ff7f0e", "goal": "#2ca02c", "pivot": "#000000"}
MAX_FPS = 120
#: Most frames of one video (an hour at 25 fps, over 13 min at 120): a slower --speed needs more.
MAX_FRAMES = 100_000


@dataclass
class AnimationInfo:
    """What :func:`animate` wrote.

    Attributes
    ----------
    path : Path
    frames : int
    fps : float
        Frames per second of the video.
    speed : float
        Simulated seconds per second of video.
    duration_s : float
        Length of the video, s (frames / fps).
    times : numpy.ndarray
        Simulated time of each frame, s.
    scale : float
        Deflection scale drawn.
    auto_scale : bool
        Whether ``scale`` was chosen automatically.
    size : tuple of int
        Frame width and height, pixels.
    """

    path: Path
    frames: int
    fps: float
    speed: float
    duration_s: float
    times: np.ndarray
    scale: float
    auto_scale: bool
    size: tuple


def frame_times(t0: float, t1: float, fps: float, speed: float) -> np.ndarray:
    """Simulated time of every frame, s: t0 + k·speed/fps for k = 0 … ⌊(t1 − t0)·fps/speed⌋."""
    count = int(math.floor((t1 - t0) * fps / speed + 1e-9)) + 1
    return t0 + np.arange(max(count, 1)) * speed / fps


def _to_plot(points) -> tuple:
    """Inertial (I, J, K) components -> plot axes (x = I, y = −K, z = J)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    return p[:, 0], -p[:, 2], p[:, 1]


class ArmAnimator:
    """Draws the arm of one run, frame by frame, with Matplotlib's 3D axes (no pyplot, no display).

    Parameters
    ----------
    geometry : ArmGeometry
    scale : float, optional
        Deflection scale; None picks :meth:`ArmGeometry.auto_scale`.
    size : (int, int)
        Frame width and height, pixels.
    """

    def __init__(self, geometry: ArmGeometry, scale: float | None = None, size=(960, 720), dpi: int = 100):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.geometry = g = geometry
        self.auto = scale is None
        self.scale = g.auto_scale() if scale is None else float(scale)
        self.size = (int(size[0]), int(size[1]))
        self.fig = Figure(figsize=(self.size[0] / dpi, self.size[1] / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.ax = self.fig.add_axes((0.0, 0.04, 1.0, 0.86), projection="3d")
        ax.computed_zorder = False  # draw in the order below: the payload always on top of the beam
        self.path_all = g.tip_path(self.scale)
        self._set_limits()
        ax.set_xlabel("I [m]", fontsize=8)
        ax.set_ylabel("−K [m]", fontsize=8)
        ax.set_zlabel("J (up) [m]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.view_init(elev=22, azim=-58)
        c = COLORS
        ax.plot([0], [0], [0], "o", color=c["pivot"], ms=6, zorder=5, label="pivot O")
        goal = g.goal_position()
        if goal is not None:
            ax.plot(*_to_plot(goal), "*", color=c["goal"], ms=13, zorder=4, label="goal (reference's final value)")
        self.reference_path = g.reference_tip_path() if g.reference_moves() else None
        self.reference = self.reference_line = None
        if self.reference_path is not None:
            # the whole planned path, faint, under the marker that moves along it
            plan = g.reference_tip_path(g.reference_plan_times())
            self.reference_line, = ax.plot(*_to_plot(plan), "--", color=c["goal"], lw=0.9, alpha=0.6, zorder=2,
                                           label="reference tip path")
            self.reference, = ax.plot([], [], [], "o", mfc="none", mec=c["goal"], mew=1.5, ms=9, zorder=4,
                                      label="reference tip (moving)")
        self.path, = ax.plot([], [], [], "-", color=c["path"], lw=1.0, zorder=3, label="tip path")
        self.undeflected, = ax.plot([], [], [], ":", color=c["undeflected"], lw=1.0, zorder=4,
                                    label="beam 2 undeflected")
        self.beam1, = ax.plot([], [], [], "-", color=c["beam1"], lw=7, solid_capstyle="butt", zorder=6,
                              label="beam 1 (deflected)" if g.case == 1 else "beam 1")
        self.inside, = ax.plot([], [], [], "-", color=c["inside"], lw=3, zorder=7, label="beam 2, inside part")
        self.beam2, = ax.plot([], [], [], "-", color=c["beam2"], lw=3, zorder=8,
                              label="beam 2, protruding (deflected)")
        self.payload, = ax.plot([], [], [], "o", color=c["payload"], ms=10, zorder=9, label="payload")
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
        self.fig.text(0.02, 0.965, f"{g.name}: {g.description}"[:110], fontsize=9, va="top")
        self.clock = self.fig.text(0.02, 0.925, "", fontsize=11, va="top", family="monospace")
        self.readout = self.fig.text(0.02, 0.012, "", fontsize=9, family="monospace")
        self.fig.text(0.98, 0.012, scale_text(self.scale, self.auto), fontsize=10, ha="right", weight="bold")

    def _set_limits(self) -> None:
        """Equal scales on all axes, bounds from every drawn point of the run (with the deflection scale)."""
        lo_i, hi_i = self.geometry.bounds(self.scale)
        corners = np.array([[a, b, c] for a in (lo_i[0], hi_i[0]) for b in (lo_i[1], hi_i[1]) for c in (lo_i[2], hi_i[2])])
        x, y, z = _to_plot(corners)
        lo, hi = np.array([x.min(), y.min(), z.min()]), np.array([x.max(), y.max(), z.max()])
        pad = 0.06 * max(float((hi - lo).max()), 1e-3)
        lo, hi = lo - pad, hi + pad
        self.ax.set_xlim(lo[0], hi[0])
        self.ax.set_ylim(lo[1], hi[1])
        self.ax.set_zlim(lo[2], hi[2])
        self.ax.set_box_aspect(tuple(hi - lo), zoom=1.25)

    def draw(self, t: float) -> None:
        """Put the arm at simulated time ``t`` (s) and render the figure."""
        g = self.geometry
        q = g.at(t)
        parts = g.parts(q, self.scale)
        for line, key in ((self.beam1, "beam1"), (self.inside, "inside"), (self.beam2, "beam2"),
                          (self.undeflected, "undeflected")):
            line.set_data_3d(*_to_plot(parts[key]))
        self.payload.set_data_3d(*_to_plot(parts["tip"]))
        if self.reference is not None:
            self.reference.set_data_3d(*_to_plot(np.stack([np.interp(t, g.t, self.reference_path[:, c])
                                                           for c in range(3)])))
        upto = np.searchsorted(g.t, t, side="right")
        path = np.concatenate([self.path_all[:upto], parts["tip"][None, :]])
        self.path.set_data_3d(*_to_plot(path))
        self.clock.set_text(f"t = {t:7.3f} s")
        self.readout.set_text(f"r = {q[0]:.4f} m   θ = {q[1]:+.4f} rad   φ = {q[2]:+.4f} rad")
        self.canvas.draw()

    def frame(self, t: float) -> np.ndarray:
        """The picture at simulated time ``t``: RGB, shape (height, width, 3), uint8."""
        self.draw(t)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()

    def project(self, points) -> np.ndarray:
        """Pixel positions (column, row; row 0 at the top) in the last drawn frame of inertial points, (N, 2)."""
        from mpl_toolkits.mplot3d import proj3d

        x, y, z = _to_plot(points)
        px, py, _ = proj3d.proj_transform(x, y, z, self.ax.get_proj())
        disp = self.ax.transData.transform(np.column_stack([px, py]))
        height = self.canvas.get_width_height()[1]
        return np.column_stack([disp[:, 0], height - disp[:, 1]])


def default_output(run_dir) -> Path:
    """``RUN_DIR/animation.mp4`` when imageio-ffmpeg is installed, else ``RUN_DIR/animation.gif``."""
    try:
        import imageio_ffmpeg  # noqa: F401

        return Path(run_dir) / "animation.mp4"
    except ImportError:
        return Path(run_dir) / "animation.gif"


#: The arguments of :func:`animate` :func:`check_options` checks, as its keywords name them.
OPTION_NAMES = {"scale": "scale", "fps": "fps", "speed": "speed", "out": "out"}


def check_options(scale="auto", fps=25, speed=1.0, out=None, *, names=None) -> tuple[float | None, float, float]:
    """``scale``, ``fps``, ``speed`` and the video's file name ``out`` (None: not checked) checked without reading
    the run: (the fixed scale or None for "auto", fps, speed).

    ``names``: how the caller gave them, for the messages (argument -> its name; :data:`OPTION_NAMES` by
    default: ``fps = 0 is out of range``); ``flexarm animate`` passes its options (``--fps 0 is out of range``).

    Raises
    ------
    ParameterError
        For a scale that is neither 'auto' nor a number > 0, fps not an integer in 1..:data:`MAX_FPS`, speed not a
        number > 0, a file that is neither .mp4 nor .gif.
    """
    named = {**OPTION_NAMES, **dict(names or {})}
    fixed = parse_scale(scale, named["scale"])
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not (1 <= fps <= MAX_FPS) or fps != int(fps):
        raise ParameterError(f"{as_given(named['fps'], fps)} is out of range: must be an integer from 1 to {MAX_FPS} "
                             "(frames/s)")
    if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not (math.isfinite(speed) and speed > 0):
        raise ParameterError(f"{as_given(named['speed'], speed)} is out of range: must be a number > 0 (simulated s "
                             "per video s)")
    if out is not None and Path(out).suffix.lower() not in VIDEO_FORMATS:
        raise ParameterError(f"{as_given(named['out'], str(out))} is invalid: the file must end in .mp4 (video, needs "
                             "imageio-ffmpeg) or .gif")
    return fixed, float(fps), float(speed)


#: The mark a video :func:`animate` wrote carries (a GIF comment, an MP4 ``comment`` tag): what it may replace.
VIDEO_MARK = b"flexarm animate"
#: Most bytes of an MP4's moov box read to find the mark (a video of a long run at many frames has a large one).
_MOOV_LIMIT = 64 * 2**20


def is_flexarm_video(path) -> bool:
    """Whether the file ``path`` is a video flexarm wrote: a GIF with :data:`VIDEO_MARK` in a comment near its
    start, or an MP4 whose moov box (first, ``+faststart``) holds it in its metadata."""
    with open(path, "rb") as fh:
        if fh.read(6) in (b"GIF87a", b"GIF89a"):
            return file_starts_with_mark(path, VIDEO_MARK)
        fh.seek(0)
        offset = 0
        for _ in range(16):  # the top-level boxes (ISO/IEC 14496-12 §4.2): ftyp, (free), moov, mdat
            header = fh.read(8)
            if len(header) < 8:
                return False
            size, kind, start = int.from_bytes(header[:4], "big"), header[4:], 8
            if size == 1:  # a 64-bit largesize follows the type: the box's content starts 16 bytes in
                large = fh.read(8)
                if len(large) < 8:
                    return False
                size, start = int.from_bytes(large, "big"), 16
            if kind == b"moov":
                return start <= size <= _MOOV_LIMIT and VIDEO_MARK in fh.read(size - start)
            if size < start:  # (0: the box runs to the end of the file; only mdat may, and moov was not first)
                return False
            offset += size
            fh.seek(offset)
    return False


def animate(run_dir, out=None, scale="auto", fps: int = 25, speed: float = 1.0, size=None, stream=None,
            progress: bool = True, *, names=None) -> AnimationInfo:
    """Render the arm of the run in ``run_dir`` to ``out`` (``.mp4`` or ``.gif``), atomically.

    Parameters
    ----------
    run_dir : path-like
        A folder written by ``flexarm run`` (any run of the arm).
    out : path-like, optional
        The video; default :func:`default_output`.
    scale : "auto" or float
        Deflection scale (``"auto"``: :meth:`ArmGeometry.auto_scale`, said on the frame).
    fps : int
        Frames per second, 1–120.
    speed : float
        Simulated seconds per second of video (0.1 is ten times slower than real time).
    size : (int, int), optional
        Frame size in pixels (default :data:`FRAME_SIZE` of the format).
    stream : file-like, optional
        Progress output (default standard error).
    progress : bool
        Show progress while rendering.
    names : dict, optional
        How the caller gave ``scale``, ``fps``, ``speed`` and ``out``, for the messages (:func:`check_options`).

    Raises
    ------
    ParameterError
        For a folder that is not a run, the two-mass model, an unknown file type, bad fps/speed/scale, or a speed
        so slow that the run would need more than :data:`MAX_FRAMES` frames.
    flexarm.optional.MissingExtraError
        For MP4 without imageio-ffmpeg (the ``viz`` extra).
    """
    from ..progress import Progress

    named = {**OPTION_NAMES, **dict(names or {})}
    fixed, fps, speed = check_options(scale, fps, speed, out, names=named)
    out = Path(out) if out is not None else default_output(run_dir)
    check_replaceable(out, named["out"], is_flexarm_video, "a video")  # (never a user's file or link)
    suffix = out.suffix.lower()
    if suffix == ".mp4":
        ffmpeg = require("imageio_ffmpeg", "viz", "MP4 output (flexarm animate --out FILE.mp4)", "imageio-ffmpeg")
    else:
        require("PIL", "viz", "GIF output (flexarm animate --out FILE.gif)", "pillow")
    # A video written into the run's folder holds the folder's lock while it reads the run and renders: a run
    # into that folder meanwhile is refused (and this is refused while a run writes it), so the video is never
    # made from one run and left in the folder of another, nor lost in a replacement.
    try:
        inside = out.absolute().parent.resolve() == Path(run_dir).absolute().resolve()
    except (OSError, RuntimeError):  # a link loop: ArmGeometry.from_run says what is wrong with the folder
        inside = False
    # (the remedy of a locked folder, "choose another out", names the video's file as the caller gave it)
    with folder_lock(Path(run_dir), what=named["out"]) if inside else contextlib.nullcontext():
        geometry = ArmGeometry.from_run(run_dir)
        t0, t1 = float(geometry.t[0]), float(geometry.t[-1])
        if not (t1 - t0) * fps / speed <= MAX_FRAMES - 1:  # (--speed 1e-9: a MemoryError for the frame times)
            raise ParameterError(f"{as_given(named['speed'], speed)} is out of range: with "
                                 f"{as_given(named['fps'], int(fps))} the run's t = {t0:g} … {t1:g} s would need "
                                 f"{(t1 - t0) * fps / speed + 1:.3g} frames, at most {MAX_FRAMES:,} are allowed: "
                                 f"must be >= {(t1 - t0) * fps / (MAX_FRAMES - 1):.3g} (simulated s per video s)")
        animator = ArmAnimator(geometry, fixed, size or FRAME_SIZE[suffix])
        times = frame_times(t0, t1, fps, speed)
        stream = stream if stream is not None else sys.stderr
        with atomic_path(out, suffix) as tmp, Progress(len(times), label=f"animate {geometry.name}", unit="frames",
                                                       stream=stream, enabled=progress) as bar:
            if suffix == ".mp4":
                _write_mp4(ffmpeg, tmp, animator, times, fps, bar)
            else:
                _write_gif(tmp, animator, times, fps, bar)
    return AnimationInfo(path=out, frames=len(times), fps=fps, speed=speed, duration_s=len(times) / fps,
                         times=times, scale=animator.scale, auto_scale=animator.auto, size=animator.size)


def _write_mp4(ffmpeg, path, animator, times, fps, bar) -> None:
    writer = ffmpeg.write_frames(path, animator.size, fps=fps, codec="libx264", pix_fmt_in="rgb24",
                                 pix_fmt_out="yuv420p", quality=8, macro_block_size=8, ffmpeg_log_level="error",
                                 output_params=["-movflags", "+faststart", "-metadata",
                                                f"comment={VIDEO_MARK.decode()}"])
    writer.send(None)
    try:
        for k, t in enumerate(times):
            writer.send(np.ascontiguousarray(animator.frame(t)).tobytes())
            bar.update(k + 1)
    finally:
        writer.close()


def _write_gif(path, animator, times, fps, bar) -> None:
    from PIL import Image

    frames, palette = [], None
    for k, t in enumerate(times):
        image = Image.fromarray(animator.frame(t))
        # one palette for the whole GIF (from the first frame): stable colours and fast quantization
        palette = palette or image.quantize(colors=192, method=Image.Quantize.MEDIANCUT)
        frames.append(image.quantize(palette=palette, dither=Image.Dither.NONE))
        bar.update(k + 1)
    frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], duration=round(1000 / fps),
                   loop=0, optimize=False, disposal=1, comment=VIDEO_MARK)
