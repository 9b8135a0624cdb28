"""``flexarm sweep``: run a scenario over a grid, a list or a sample of parameter values, in parallel, resumably.

    flexarm sweep examples/sweep_ei_servo.toml --out results/sweep_ei
    flexarm sweep base --grid arm.EI=500,1121.9 --grid servo.omega_phi=8,16 --out results/ei_phi
    flexarm sweep base-g0 --range servo.frequency_scale=0.5:5:10 --set solver.t_end=5 --out results/scale
    flexarm sweep examples/sample_robustness.toml --out results/robust          # a sampled study
    flexarm sweep SPEC --scheduler tcp://host:8786                              # on a Dask cluster
    flexarm sweep SPEC --scheduler local:4                                      # a local Dask cluster

Writes DIR/records.jsonl (the record), DIR/metrics.csv (one row per point; units in DIR/metrics.json),
DIR/sweep.nc (the N-dimensional dataset, with the 'data' extra), DIR/sweep.json; a sampled study also
DIR/summary.csv and DIR/distributions.png.  Re-running the same command resumes: finished runs are
reused, only the missing ones are computed.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from . import add_overrides

NAME = "sweep"
HELP = "run a scenario over a grid/list/sample of parameter values (parallel, resumable, local or Dask)"


def add_arguments(parser) -> None:
    parser.add_argument("spec", help="sweep spec TOML file (with a [sweep] table), or a scenario name/file to "
                                     "sweep with --grid/--range/--zip/--sample")
    parser.add_argument("--out", type=Path, help="results folder (default: results/sweep_<name>)")
    parser.add_argument("--grid", action="append", default=[], metavar="KEY=v1,v2,...",
                        help="sweep KEY over these values, in KEY's SI unit (angles in radians; `flexarm config` shows "
                             "each unit); several --grid give their cartesian product")
    parser.add_argument("--range", dest="ranges", action="append", default=[], metavar="KEY=start:stop:num[:log]",
                        help="like --grid with num values from start to stop (inclusive; ':log' geometric), in KEY's SI "
                             "unit")
    parser.add_argument("--zip", dest="zips", action="append", default=[], metavar="KEY=v1,v2,...",
                        help="lists of one length taken together (point k = k-th values), crossed with the grid; in "
                             "KEY's SI unit")
    parser.add_argument("--sample", dest="samples", action="append", default=[], metavar="KEY=DIST:ARGS",
                        help="draw KEY from a distribution: uniform:LOW:HIGH, loguniform:LOW:HIGH, "
                             "normal:MEAN:STD[:LOW:HIGH], choice:v1,v2, in KEY's SI unit (repeatable)")
    parser.add_argument("--samples", "-n", dest="n_samples", type=int, default=None,
                        help="number of samples (with --sample; default 10)")
    parser.add_argument("--sampling", choices=("lhs", "random"), default=None,
                        help="Latin hypercube (default) or independent random draws")
    parser.add_argument("--seed", type=int, default=None, help="seed of the samples (default 0)")
    add_overrides(parser, help="fixed override for every point, e.g. --set solver.t_end=5 (repeatable)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on Dask: tcp://host:8786 (a running scheduler) or local[:N] (a local cluster of "
                             "N worker processes); default: local worker processes without Dask")
    parser.add_argument("--connect-timeout", type=float, default=None, metavar="SECONDS",
                        help="with --scheduler (local[:N] or an address; refused without it): how long to wait "
                             "for the scheduler to answer, and for its first worker (default 10)")
    parser.add_argument("--no-dashboard", dest="dashboard", action="store_false",
                        help="with --scheduler local[:N] (refused without it): start the local Dask cluster "
                             "without its dashboard (~0.8 s less CPU)")
    parser.add_argument("--jobs", "-j", type=int, default=None,
                        help="local worker processes (default: the CPUs this process may use; 1: this process)")
    parser.add_argument("--batch", type=int, default=None, metavar="RUNS",
                        help="runs per task (default: automatic, about 0.25 s of work per task, 1 s on Dask)")
    parser.add_argument("--save-timeseries", action="store_true", help="also keep every run's time series")
    parser.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                        help="wall-time limit per run; a longer run is recorded as failed (timeout)")
    parser.add_argument("--retry-failed", action="store_true", help="recompute runs recorded as failed")
    parser.add_argument("--no-figures", action="store_true", help="no distribution figure for a sampled study")
    parser.add_argument("--dry-run", action="store_true", help="validate and list the points; run nothing")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    parser.add_argument("--json", action="store_true", help="print the outcome as JSON")


def build_sweep(args):
    """The :class:`flexarm.sweep.Sweep` of the command-line arguments."""
    from ..errors import ParameterError, check_real
    from ..sweep.sampling import MAX_SAMPLES

    # (SampleSpec names them as the spec's keys, sweep.sample.n and sweep.sample.seed: the user typed these)
    if args.n_samples is not None:
        check_real("--samples", args.n_samples, lo=1, hi=MAX_SAMPLES, integer=True, what="sampled points")
    if args.seed is not None:
        check_real("--seed", args.seed, lo=0, hi=2**63 - 1, integer=True, what="seed of the samples")
    from ..input_files import read_text
    from ..parameters.loading import MAX_TOML_BYTES
    from ..sweep import (
        SampleSpec,
        Sweep,
        load_spec,
        parse_grid_option,
        parse_range_option,
        parse_sample_option,
    )
    from ..sweep.spec import tomllib

    text = str(args.spec)
    sweep = None
    if text.endswith(".toml") and Path(text).is_file():
        try:  # bounded and regular, as load_spec reads it (flexarm.input_files)
            has_sweep = "sweep" in tomllib.loads(read_text(text, "sweep file", MAX_TOML_BYTES))
        except ValueError:  # a ParameterError or invalid TOML
            has_sweep = True  # let load_spec say what is wrong with it
        if has_sweep:
            sweep = load_spec(text)
    if sweep is None:
        if not (args.grid or args.ranges or args.zips or args.samples):  # (it ran the scenario once, as a sweep)
            from ..scenarios import load_scenario

            load_scenario(text)  # (a scenario that cannot be read says so first: a missing file, a named pipe)
            raise ParameterError(f"flexarm sweep {text}: nothing to sweep: give --grid KEY=v1,v2,..., --range, "
                                 f"--zip or --sample (or a sweep file with a [sweep] table); one run of a scenario "
                                 f"is flexarm run {text}")
        sweep = Sweep(scenario=text)
    given: dict = {}  # variable -> the option that gave it (a second would replace the first silently)
    from_file = {**sweep.grid, **sweep.zipped, **(sweep.sample.parameters if sweep.sample else {})}
    replaced: list = []  # the spec file's variables the command line gives again: it wins, and says so

    def once(key, option):
        if key in from_file and key not in given:
            replaced.append(f"{option} {key}=… replaces the spec's {key}")
        if key in given:
            how = "one distribution each" if option == "--sample" else "several values in one --grid KEY=v1,v2,..."
            raise ParameterError(f"{option} {key}=… is invalid: {key} is already swept by {given[key]}; give each "
                                 f"variable once ({how})")
        given[key] = option
        return key

    for opt in args.grid:
        key, values = parse_grid_option(opt)
        sweep.grid[once(key, "--grid")] = values
    for opt in args.ranges:
        key, values = parse_range_option(opt)
        sweep.grid[once(key, "--range")] = values
    for opt in args.zips:
        key, values = parse_grid_option(opt, "--zip")
        sweep.zipped[once(key, "--zip")] = values
    if args.samples:
        params = dict(sweep.sample.parameters) if sweep.sample else {}
        for opt in args.samples:
            key, distribution = parse_sample_option(opt)
            params[once(key, "--sample")] = distribution
        base = sweep.sample or SampleSpec(parameters=params)
        sweep.sample = SampleSpec(parameters=params, n=base.n if args.n_samples is None else args.n_samples, method=args.sampling or base.method,
                                  seed=base.seed if args.seed is None else args.seed)
    elif sweep.sample is not None and (args.n_samples is not None or args.sampling or args.seed is not None):
        s = sweep.sample
        sweep.sample = SampleSpec(parameters=s.parameters, n=s.n if args.n_samples is None else args.n_samples, method=args.sampling or s.method,
                                  seed=s.seed if args.seed is None else args.seed)
    elif args.n_samples is not None or args.sampling or args.seed is not None:
        raise ParameterError("--samples/--sampling/--seed need sampled parameters (--sample KEY=DIST:ARGS or a "
                             "[sweep.sample] table)")
    from . import _override_entry, _same_value

    in_file = {e[0]: (item, e[1]) for item in sweep.overrides if (e := _override_entry(item)) is not None}
    for item in args.overrides:
        entry = _override_entry(item)
        if entry is not None and entry[0] in in_file and not _same_value(in_file[entry[0]][1], entry[1]):
            replaced.append(f"--set {item} replaces the spec's set {in_file[entry[0]][0]}")
    sweep.overrides = list(sweep.overrides) + list(args.overrides)
    for note in replaced:  # (the command line wins over the file, as for a scenario; not silently)
        print(f"flexarm: note: {note}", file=sys.stderr)
    dead = sweep.overridden_everywhere()
    if dead:  # (every point's swept value would replace the fixed one silently)
        raise ParameterError(f"variable(s) {', '.join(dead)} are swept and also fixed by set/--set: the swept values "
                             "would replace the fixed one at every point; remove one of them")
    return sweep


#: A dry run lists and validates every point of a sweep of at most this many points (~50 µs of CPU each); of a
#: larger one only the first and last :data:`DRY_RUN_SHOWN`, the rest neither made nor checked (all 1,000,000
#: points of the largest sweep took > 60 s and ~3 GB; the sweep itself validates every point before its first run).
DRY_RUN_ALL = 10_000
#: Points a dry run of a larger sweep shows at each end.
DRY_RUN_SHOWN = 5
#: Points a dry run of a larger sweep resolves besides those it shows, to estimate the CPU of validating them all.
_TIMED = 200


def _dry_run(sweep, as_json: bool) -> int:
    """``--dry-run``: the points (index, run id, values) on stdout, their count and distinct runs on stderr; a
    sweep of more than :data:`DRY_RUN_ALL` points shows its first and last :data:`DRY_RUN_SHOWN`, validated,
    and the time its validation of every point will take, estimated from theirs."""
    import time

    total = sweep.count()
    if total <= DRY_RUN_ALL:
        points, gap, estimate = sweep.resolve(), None, ""
    else:
        first = sweep.resolve(range(DRY_RUN_SHOWN))
        # a point's CPU: the last points resolved with _TIMED more before them, less the last alone (each resolve
        # loads the scenario once)
        start = time.process_time()
        last = sweep.resolve(range(total - DRY_RUN_SHOWN, total))
        middle = time.process_time()
        sweep.resolve(range(total - DRY_RUN_SHOWN - _TIMED, total))
        per_point = max(0.0, (time.process_time() - middle) - (middle - start)) / _TIMED
        points, gap = first + last, DRY_RUN_SHOWN
        # (a lower bound: resolving them all holds every configuration, and costs more per point at that size)
        estimate = (f"; the {2 * DRY_RUN_SHOWN} listed validated, the sweep validates all {total:,} before its first "
                    f"run: at least about {_seconds(per_point * total)} of CPU ({per_point * 1e6:.2g} µs per point, "
                    f"measured on {_TIMED} of them)")
    if as_json:  # (--json printed the text listing)
        from ..results import jsonable

        print(json.dumps(jsonable([{"index": p.index, "run_id": p.run_id, "values": dict(p.values)}
                                   for p in points]), indent=2))
    for k, p in enumerate(points if not as_json else ()):
        if k == gap:
            print(f"      ... {total - 2 * DRY_RUN_SHOWN:,} points more ...")
        shown = ", ".join(f"{k}={v!r}" for k, v in p.values.items())
        print(f"{p.index:4d}  {p.run_id}  {shown}")
    if gap is None:
        print(f"{len(points)} points, {len({p.run_id for p in points})} distinct runs", file=sys.stderr)
    else:
        print(f"{total:,} points (distinct runs counted when the sweep resolves them){estimate}", file=sys.stderr)
    return 0


def _seconds(seconds: float) -> str:
    """A duration, s, as a person reads it: ``0.4 s``, ``52 s``, ``3.2 min``."""
    return f"{seconds:.2g} s" if seconds < 100 else f"{seconds / 60:.2g} min"


def execute(args) -> int:
    from ..sweep import SweepInterrupted

    out = args.out or Path("results") / f"sweep_{Path(str(args.spec)).stem}"
    from . import output_folder

    if not args.dry_run:
        output_folder(out, marks=("sweep.json", "records.jsonl"), writer="flexarm sweep")  # before any run: exit 2
    try:
        from ..sweep import Plan, check_batch, check_engine_options

        from . import ENGINE_OPTIONS

        # (--dry-run refuses what the run would)
        kind, _ = check_engine_options(args.scheduler, args.jobs, names=ENGINE_OPTIONS)
        check_batch(args.batch, "--batch")
        from ..errors import check_real
        from . import dask_options

        # (both were checked once the sweep had started, after its first line; --dry-run did not check them)
        if args.timeout is not None:
            check_real("--timeout", args.timeout, lo=0.0, lo_open=True, what="wall-time limit of one run, s")
        connect_timeout = dask_options(kind, args.connect_timeout, args.dashboard)
        sweep = build_sweep(args)
        if args.dry_run:
            return _dry_run(sweep, args.json)
        plan = Plan.from_sweep(sweep)  # every point validated, once
        points = plan.points
        from ..sweep import make_engine, run_sweep

        # the engine made here, so that a Dask engine's messages name the options (run_sweep's, its keywords), and
        # checked before the sweep is announced: a scheduler that does not answer is the one line said
        engine = make_engine(args.scheduler, args.jobs, connect_timeout=connect_timeout, dashboard=args.dashboard,
                             names=(*ENGINE_OPTIONS, "--connect-timeout"))
        engine.check()
        if not args.quiet:
            print(f"flexarm: sweep of {len(points)} points of '{sweep.scenario}' -> {out}", file=sys.stderr)
        outcome = run_sweep(sweep, out, save_timeseries=args.save_timeseries, engine=engine,
                            retry_failed=args.retry_failed, progress=not args.quiet, timeout=args.timeout,
                            batch=args.batch, figures=not args.no_figures, plan=plan,
                            directory_name="--out")
    except SweepInterrupted as exc:
        o = exc.outcome
        print(f"flexarm: interrupted: {len(o.records)} of {o.runs} runs recorded in {out}; run the same command "
              "again to resume", file=sys.stderr)
        if args.json:
            print(json.dumps(o.summary(), indent=2))
        return 130
    except KeyboardInterrupt:  # before any run started (validation, starting the workers)
        print(f"flexarm: interrupted before any run was recorded in {out}", file=sys.stderr)
        return 130
    summary = outcome.summary()
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{outcome.points} points: {outcome.computed} computed, {outcome.reused} reused, {outcome.failed} failed"
              + (f", {outcome.retried} retried after a worker died" if outcome.retried else "")
              + (f", {outcome.lost} not recorded (re-run)" if outcome.lost else ""))
        if outcome.failures:  # (the count alone sent the user to metrics.csv to learn why)
            print(outcome.failures)
        if outcome.warned:
            print(outcome.warned)
        closing = f"table: {Path(out) / 'metrics.csv'} (units: {Path(out) / 'metrics.json'}); dataset: {outcome.dataset}"
        if outcome.written:  # a sampled study's statistics and figure (they went unmentioned)
            w = outcome.written
            closing += f"; summary: {w['csv']} (and {Path(w['json']).name})"
            closing += f"; figure: {w['figure']}" if "figure" in w else ""
        print(closing)
    return 0 if outcome.failed == 0 and outcome.lost == 0 else 3
