"""``flexarm sweep``: run a scenario over a grid or list of parameter values, in parallel, resumably.

    flexarm sweep examples/sweep_ei_servo.toml --out results/sweep_ei
    flexarm sweep base --grid arm.EI=500,1121.9 --grid servo.omega_phi=8,16 --out results/ei_phi
    flexarm sweep base-g0 --range servo.frequency_scale=0.5:5:10 --set solver.t_end=5 --out results/scale

Writes DIR/metrics.csv (one row per point; column units in DIR/metrics.json), DIR/sweep.json and
DIR/runs/<id>/ (each run's record; with --save-timeseries also its time series).  Re-running the same
command resumes: finished runs are reused, only the missing ones are computed.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from . import add_overrides

NAME = "sweep"
HELP = "run a scenario over a grid/list of parameter values (parallel, resumable) -> metrics.csv"


def add_arguments(parser) -> None:
    parser.add_argument("spec", help="sweep spec TOML file (with a [sweep] table), or a scenario name/file to "
                                     "sweep with --grid/--range/--zip")
    parser.add_argument("--out", type=Path, help="results folder (default: results/sweep_<name>)")
    parser.add_argument("--grid", action="append", default=[], metavar="KEY=v1,v2,...",
                        help="sweep KEY over these values; several --grid give their cartesian product")
    parser.add_argument("--range", dest="ranges", action="append", default=[], metavar="KEY=start:stop:num[:log]",
                        help="like --grid with num values from start to stop (inclusive; ':log' geometric)")
    parser.add_argument("--zip", dest="zips", action="append", default=[], metavar="KEY=v1,v2,...",
                        help="lists of one length taken together (point k = k-th values), crossed with the grid")
    add_overrides(parser, help="fixed override for every point, e.g. --set solver.t_end=5 (repeatable)")
    parser.add_argument("--jobs", "-j", type=int, default=None, help="worker processes (default: all cores)")
    parser.add_argument("--save-timeseries", action="store_true", help="also keep every run's time series")
    parser.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                        help="wall-time limit per run; a longer run is recorded as failed (timeout)")
    parser.add_argument("--retry-failed", action="store_true", help="recompute runs recorded as failed")
    parser.add_argument("--dry-run", action="store_true", help="validate and list the points; run nothing")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--json", action="store_true", help="print the outcome as JSON")


def build_sweep(args):
    """The :class:`flexarm.sweep.Sweep` of the command-line arguments."""
    from ..sweep import Sweep, load_sweep, parse_grid_option, parse_range_option

    text = str(args.spec)
    sweep = None
    if text.endswith(".toml") and Path(text).is_file():
        from ..sweep import tomllib

        if "sweep" in tomllib.loads(Path(text).read_text(encoding="utf-8")):
            sweep = load_sweep(text)
    if sweep is None:
        sweep = Sweep(scenario=text)
    for opt in args.grid:
        key, values = parse_grid_option(opt)
        sweep.grid[key] = values
    for opt in args.ranges:
        key, values = parse_range_option(opt)
        sweep.grid[key] = values
    for opt in args.zips:
        key, values = parse_grid_option(opt)
        sweep.zipped[key] = values
    sweep.overrides = list(sweep.overrides) + list(args.overrides)
    return sweep


def execute(args) -> int:
    from ..sweep import SweepInterrupted, run_sweep

    sweep = build_sweep(args)
    points = sweep.resolve()
    if args.dry_run:
        for p in points:
            shown = ", ".join(f"{k}={v!r}" for k, v in p.values.items())
            print(f"{p.index:4d}  {p.run_id}  {shown}")
        print(f"{len(points)} points, {len({p.run_id for p in points})} distinct runs", file=sys.stderr)
        return 0
    out = args.out or Path("results") / f"sweep_{Path(str(args.spec)).stem}"
    from . import output_folder

    output_folder(out)  # before any run: exit 2 with one line
    print(f"flexarm: sweep of {len(points)} points of '{sweep.scenario}' -> {out}", file=sys.stderr)
    try:
        outcome = run_sweep(sweep, out, jobs=args.jobs, save_timeseries=args.save_timeseries,
                            retry_failed=args.retry_failed, progress=not args.quiet, timeout=args.timeout)
    except SweepInterrupted as exc:
        o = exc.outcome
        print(f"flexarm: interrupted: {len(o.records)} of {o.runs} runs recorded in {out}; run the same command "
              "again to resume", file=sys.stderr)
        if args.json:
            print(json.dumps(o.summary(), indent=2))
        return 130
    summary = outcome.summary()
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{outcome.points} points: {outcome.computed} computed, {outcome.reused} reused, "
              f"{outcome.failed} failed" + (f", {outcome.lost} lost (worker died; re-run)" if outcome.lost else ""))
        print(f"table: {Path(out) / 'metrics.csv'} (units: {Path(out) / 'metrics.json'})")
    return 0 if outcome.failed == 0 and outcome.lost == 0 else 3
