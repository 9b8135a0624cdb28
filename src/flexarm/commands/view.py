"""``flexarm view``: one self-contained HTML page to watch, scrub and compare runs of the arm in 3D."""

from __future__ import annotations

import sys
from pathlib import Path

NAME = "view"
HELP = "write one offline HTML page with the arm of one or more runs in 3D and linked signal plots"


def add_arguments(parser) -> None:
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR", help="folders written by `flexarm run`")
    parser.add_argument("--out", type=Path,
                        help="the HTML file (default: RUN_DIR/viewer.html for one run, viewer.html for several)")
    parser.add_argument("--signal", dest="signals", action="append", default=[], metavar="COLUMN",
                        help="also offer this result column as a plot, e.g. q11_dot (repeatable)")
    parser.add_argument("--title", help="page title (default: the run names)")


def execute(args) -> int:
    from ..viz.html_viewer import is_flexarm_viewer, write_viewer

    from ..input_files import check_folder
    from . import output_file

    if len(args.runs) == 1 and args.out is None and args.runs[0].exists():
        check_folder(args.runs[0], "run folder")  # (a file: said as such, not as an --out under a file)
    out = output_file(args.out or (args.runs[0] / "viewer.html" if len(args.runs) == 1 else Path("viewer.html")),
                      ours=is_flexarm_viewer, kind="a viewer page")
    path = write_viewer(args.runs, out, title=args.title, signals=args.signals,
                        names={"out": "--out", "signals": "--signal"})
    size = path.stat().st_size
    print(f"flexarm: wrote {path} ({size / 1024:.0f} kB, self-contained: open it in any browser, offline)",
          file=sys.stderr)
    print(path)
    return 0
