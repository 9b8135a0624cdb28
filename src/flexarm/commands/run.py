"""``flexarm run``: simulate a scenario and write its data and figures."""

from __future__ import annotations

import sys
from pathlib import Path

from . import add_overrides

NAME = "run"
HELP = "simulate a scenario and write data and figures"


def add_arguments(parser) -> None:
    parser.add_argument("scenario", help="bundled scenario name (see `flexarm list`) or a TOML file")
    parser.add_argument("--out", type=Path, help="output folder (default: results/<scenario name>)")
    add_overrides(parser)
    parser.add_argument("--table", action="store_true", help="print the report-style table of t and coordinates")
    parser.add_argument("--no-figures", action="store_true", help="write data only")
    parser.add_argument("--format", choices=("csv", "netcdf", "both"), default="csv",
                        help="samples as timeseries.csv (default), timeseries.nc (NetCDF; the 'data' extra) or both")
    parser.add_argument("--view", action="store_true", help="also write viewer.html, the interactive 3D viewer")


def execute(args) -> int:
    from ..errors import ParameterError
    from ..reporting.summary import summary_text, write_run_outputs
    from ..results import FORMAT_CHOICES
    from ..runner import run
    from ..scenarios import load_scenario

    config = load_scenario(args.scenario, args.overrides)
    out = args.out or Path("results") / config.name
    formats = FORMAT_CHOICES[args.format]
    if args.view and config.plant != "arm":
        raise ParameterError(f"--view: the viewer draws the arm; scenario '{config.name}' has plant = "
                             f"'{config.plant}' (its figures show it)")
    if "netcdf" in formats:
        from ..labelled import require_netcdf

        require_netcdf()  # say a missing extra before simulating, not after
    print(f"flexarm: running '{config.name}' ({config.description}) -> {out}", file=sys.stderr)
    result = run(config)
    paths = write_run_outputs(result, config, out, figures=not args.no_figures, formats=formats)
    if args.view:
        from ..viz.html_viewer import write_viewer

        print(f"flexarm: wrote {write_viewer([out], out / 'viewer.html')}", file=sys.stderr)
    if args.table:
        print(result.table())
    print(summary_text(result, paths))
    return 0 if result.ok else 3
