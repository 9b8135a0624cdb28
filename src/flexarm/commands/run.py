"""``flexarm run``: simulate a scenario and write its data and figures.

The output folder is written as a whole: a run goes into a temporary folder beside it that then takes its
place, so DIR always holds one complete run (an interrupted or failed write leaves the previous one).
Files in it that flexarm cannot prove the earlier run wrote (yours, the video of flexarm animate) are kept.
The default folder is results/<name>; with --set overrides the name is the scenario's followed by every
override as given (results/base+g=0+EI=17.04; a digest of them when that is too long, and the run says so).
The default folder of another scenario's run is never replaced: give --out to choose.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import add_overrides

NAME = "run"
HELP = "simulate a scenario and write data and figures"


def add_arguments(parser) -> None:
    parser.add_argument("scenario", help="bundled scenario name (see `flexarm list`) or a TOML file")
    parser.add_argument("--out", type=Path, help="output folder (default: results/<run name>)")
    add_overrides(parser)
    parser.add_argument("--table", action="store_true", help="print the report-style table of t and coordinates")
    parser.add_argument("--no-figures", action="store_true", help="write data only")
    parser.add_argument("--format", choices=("csv", "netcdf", "both"), default="csv",
                        help="samples as timeseries.csv (default), timeseries.nc (NetCDF; the 'data' extra) or both")
    parser.add_argument("--view", action="store_true", help="also write viewer.html, the interactive 3D viewer")
    parser.add_argument("--quiet", action="store_true", help="no progress display")


def interrupted(args) -> str:
    out = getattr(args, "_out", None)
    if getattr(args, "_written", False):
        return f"the run was written to {out} before the interrupt; its summary was not printed"
    return (f"no run was written; {out} is as it was" if out else "no run was written")


def _source(record: dict | None):
    """(kind, identity) of the scenario a run record was made from: a bundled name or a TOML file."""
    scenario = record.get("scenario") if isinstance(record, dict) else None
    if not isinstance(scenario, dict) or not isinstance(scenario.get("source"), str):
        return None
    return ("file", scenario["file"]) if isinstance(scenario.get("file"), str) else ("source", scenario["source"])


def _check_default_folder(out: Path, folder, variant) -> None:
    """The default folder results/<name> may hold the run of another scenario of the same name (a TOML file
    copied from ``flexarm config base --toml``): refuse to replace it; ``--out`` chooses a folder."""
    from ..errors import ParameterError

    old = _source(folder.record)
    if old is None:
        return
    new = ("file", variant.file) if variant.file else ("source", variant.scenario)
    if old == new or (old[0] == "source" and new[0] == "file" and old[1] == variant.scenario):
        return  # the same scenario (a record of flexarm before "file": the source as given)
    shown = {"file": "scenario file", "source": "scenario"}
    raise ParameterError(
        f"{out} holds the run of {shown[old[0]]} {old[1]!r}, not of {variant.scenario!r} (both are named "
        f"{variant.config.name!r}): give --out to choose the folder (e.g. --out {out.parent / (out.name + '-2')}), "
        f"or another name (--set name=…{' or name = in the file' if variant.file else ''})")


def execute(args) -> int:
    from . import collector_off_until_exit, collector_paused, load_variant, one_blas_thread, output_folder

    one_blas_thread(args)  # before NumPy loads its BLAS
    with collector_paused(args):  # the imports and the scenario: nothing to collect
        from ..errors import ParameterError
        from ..fileio import folder_lock
        from ..plants import plant_class
        from ..reporting.summary import inspect_run_folder, run_writes, summary_text, write_run_outputs
        from ..results import FORMAT_CHOICES
        from ..runner import run_with_progress

        variant = load_variant(args)
    config = variant.config
    out = output_folder(args.out or Path("results") / config.name, replaced=True)
    formats = FORMAT_CHOICES[args.format]
    if args.view and not plant_class(config).checks_telescoping_geometry:  # the viewer draws the arm
        raise ParameterError(f"--view: the viewer draws the arm; scenario '{config.name}' has plant = "
                             f"'{config.plant}' (its figures show it)")
    if "netcdf" in formats:
        from ..labelled import require_netcdf

        require_netcdf()  # say a missing extra before simulating, not after
    folder = inspect_run_folder(out, run_writes(formats, args.view), out_name="--out")  # refuse before simulating
    if args.out is None:
        _check_default_folder(out, folder, variant)
    args._out = out
    with folder_lock(out, what="--out"):
        note = f" ({variant.name_note})" if variant.name_note else ""
        print(f"flexarm: running '{config.name}' ({config.description}) -> {out}{note}", file=sys.stderr)
        result = run_with_progress(config, enabled=not args.quiet)
        collector_off_until_exit(args)  # what is left is writing this run's folder
        try:
            paths = write_run_outputs(result, config, out, figures=not args.no_figures, extra=variant.record(),
                                      formats=formats, viewer=args.view,
                                      on_swapped=lambda: setattr(args, "_written", True), out_name="--out")
        except OSError as exc:
            if getattr(args, "_written", False):
                raise
            # a full disk, a quota, a file-size limit: what was computed is printed, the folder is as it was
            print(summary_text(result, None, variant.changes))
            where = f" ({exc.filename})" if exc.filename else ""
            print(f"flexarm: error: writing the run into {out} failed: {exc.strerror or exc}{where}; {out} is as "
                  f"it was (the run {result.status}; its summary is above): free space or choose another --out",
                  file=sys.stderr)
            return 3
    if args.table:
        print(result.table())
    print(summary_text(result, paths, variant.changes))
    return 0 if result.ok else 3
