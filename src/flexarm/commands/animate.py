"""``flexarm animate``: the arm of a run in 3D as an MP4 or GIF video."""

from __future__ import annotations

import sys
from pathlib import Path

NAME = "animate"
HELP = "render the arm of a run in 3D to a video (MP4 with imageio-ffmpeg, or GIF)"


def add_arguments(parser) -> None:
    parser.add_argument("run", type=Path, metavar="RUN_DIR", help="a folder written by `flexarm run`")
    parser.add_argument("--out", type=Path, help="FILE.mp4 or FILE.gif (default: RUN_DIR/animation.mp4, or "
                                                 ".gif when imageio-ffmpeg is not installed)")
    parser.add_argument("--scale", default="auto",
                        help="deflection scale: 'auto' (makes the bending visible, shown on the frame) or a factor")
    parser.add_argument("--fps", type=int, default=25, help="frames per second of the video (default 25)")
    parser.add_argument("--speed", type=float, default=1.0,
                        help="simulated seconds per second of video (default 1; 0.1 = ten times slower)")
    parser.add_argument("--quiet", action="store_true", help="no progress display")


def execute(args) -> int:
    from ..viz.animate import animate, check_options, is_flexarm_video
    from . import output_file

    if args.out is not None:
        output_file(args.out, ours=is_flexarm_video, kind="a video")
    # (animate() words them as its keywords)
    names = {"scale": "--scale", "fps": "--fps", "speed": "--speed", "out": "--out"}
    check_options(args.scale, args.fps, args.speed, args.out, names=names)
    info = animate(args.run, args.out, scale=args.scale, fps=args.fps, speed=args.speed, progress=not args.quiet,
                   names=names)
    how = "chosen automatically" if info.auto_scale else "as given"
    print(f"flexarm: wrote {info.path}: {info.frames} frames at {info.fps:g} fps ({info.duration_s:.2f} s of video, "
          f"t = {info.times[0]:g} … {info.times[-1]:g} s at {info.speed:g}× speed), deflection × {info.scale:g} "
          f"({how})", file=sys.stderr)
    print(info.path)
    return 0
