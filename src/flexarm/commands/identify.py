"""``flexarm identify``: the parameters of a real arm from its measured data, with how sure they are.

    flexarm identify my_arm_identify.toml --out results/identify     # fit.json, identified.toml, identify.html
    flexarm identify --modal ringdown.csv --scenario my_arm.toml      # frequencies, damping beside flexarm's

The spec names the experiments (data file, scenario, column mapping with units and noise), the parameters to
fit (bounds, start) and the options of the fit (docs/identification.md).  The fit is weighted least squares
of simulated minus measured signals over all experiments, with its runs on the sweep engine (--jobs,
--scheduler); it writes DIR/fit.json (values, standard errors, 95 % intervals, correlations, residual
checks), DIR/identified.toml (flexarm run reads it: the first experiment at the identified values), figures
and a self-contained DIR/identify.html.  --modal: the matrix pencil on a ring-down, with flexarm's predicted
frequencies at that r.  Exit 2: bad spec or data (one line); 3: the fit could not go on.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from . import add_overrides

NAME = "identify"
HELP = "fit the model to measured data (fit.json, identified.toml, identify.html); --modal: a ring-down's modes"


def add_arguments(parser) -> None:
    parser.add_argument("spec", nargs="?", default=None, help="identification spec (TOML)")
    parser.add_argument("--out", type=Path, default=None, help="output folder (default results/identify_<spec>)")
    parser.add_argument("--jobs", "-j", type=int, default=None,
                        help="worker processes of the runs (default: all cores)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="Dask: local, local:N or a scheduler address (tcp://host:8786)")
    parser.add_argument("--connect-timeout", type=float, default=None, metavar="SECONDS",
                        help="with --scheduler or the spec's [fit] scheduler (refused without one): how long to "
                             "wait for the scheduler to answer, and for its first worker (default: the spec's [fit] "
                             "connect_timeout, else 10)")
    parser.add_argument("--jacobian", choices=("auto", "serial", "parallel"), default=None,
                        help="where the Jacobian's runs go (default: the spec's, else auto)")
    parser.add_argument("--initial", choices=("data", "scenario"), default="data",
                        help="rigid coordinates start at the first encoder samples (default) or the scenario's")
    parser.add_argument("--no-figures", action="store_true", help="no figures and no identify.html")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    parser.add_argument("--json", action="store_true", help="print fit.json (or the modal result) as JSON")
    modal = parser.add_argument_group("ring-down (--modal)")
    modal.add_argument("--modal", type=Path, default=None, metavar="DATA",
                       help="modes of a measured ring-down (CSV, NetCDF or run folder) beside flexarm's")
    modal.add_argument("--column", action="append", default=[], metavar="NAME",
                       help="column to analyse (repeatable; default: strain_*, accel_*, tip_V/W in the file)")
    modal.add_argument("--time", default="t", metavar="NAME", help="time column (default t)")
    modal.add_argument("--time-unit", default=None, metavar="UNIT", help="its unit (default: the file's, else s)")
    modal.add_argument("--window", default=None, metavar="T0,T1",
                       help="run-time window of the free vibration, s (t = 0 is the first sample); it must lie "
                            "within the record: one outside it is refused, naming the record's span")
    modal.add_argument("--scenario", default="base", help="the arm flexarm predicts for (default base)")
    add_overrides(modal)
    modal.add_argument("--r", type=float, default=None, help="extension r of the prediction, m (default: the data's)")
    modal.add_argument("--modes", type=int, default=None, help="number of modes to fit (default: from the data)")


#: flexarm identify --modal's options: option -> (its argparse dest, its default, the ringdown_study keyword it
#: gives).  The one table of them: MODAL_OPTIONS and MODAL_NAMES are derived from it.
MODAL_TABLE = {"--column": ("column", [], "columns"), "--time": ("time", "t", "time"),
               "--time-unit": ("time_unit", None, "time_unit"), "--window": ("window", None, "window"),
               "--scenario": ("scenario", "base", "scenario"), "--set": ("overrides", [], "overrides"),
               "--r": ("r", None, "r"), "--modes": ("modes", None, "modes")}
#: ringdown_study's keywords as flexarm identify --modal's options, for its messages (``--window 0,5``).
MODAL_NAMES = {keyword: option for option, (_, _, keyword) in MODAL_TABLE.items()}


def _modal(args) -> int:
    from ..errors import ParameterError
    from ..identification.modal import ringdown_study
    from ..results import jsonable

    window = None
    if args.window is not None:
        from . import number_list

        window = number_list(args.window, "--window", most=2, least=2)  # (T0,T1)
        if len(window) != 2 or not window[0] < window[1]:
            raise ParameterError(f"--window {args.window!r} is invalid: give T0,T1 with T0 < T1 (s)")
    if args.modes is not None and args.modes < 1:
        raise ParameterError(f"--modes {args.modes} is out of range: must be an integer >= 1")
    out = ringdown_study(args.modal, columns=args.column or None, time=args.time, time_unit=args.time_unit,
                         window=window, scenario=args.scenario, overrides=args.overrides, r=args.r, modes=args.modes,
                         names=MODAL_NAMES)
    for warning in out["warnings"]:
        print(f"flexarm: warning: {warning}", file=sys.stderr)
    if args.json:
        print(json.dumps(jsonable(out), indent=2))
        return 0
    rd = out["ringdown"]
    pose = out["pose"]
    print(f"ring-down of {', '.join(out['channels'])} in {Path(out['data']).name}: t {out['window_s'][0]:.4g}-"
          f"{out['window_s'][1]:.4g} s, {out['samples']} samples (step {rd['step_s'] * 1e3:.4g} ms after decimation "
          f"by {rd['decimation']})")
    if not out["comparison"]:
        print("no mode of free vibration found (noise only, or no oscillation in the window)")
    for row in out["comparison"]:
        m = row["measured"]
        text = (f"  measured {m['frequency_hz']:9.4f} Hz ({m['frequency_rad_s']:9.3f} rad/s), "
                f"ζ = {m['damping_ratio']:.4f}")
        if "predicted" in row:
            p = row["predicted"]
            text += (f"   flexarm {p['direction']}{p['index']} {p['frequency_hz']:9.4f} Hz "
                     f"({100 * row['relative_difference']:+.2f} %): EI = {row['EI_matching']:.5g} N·m² would match")
        print(text)
    listed = ", ".join(f"{p['direction']}{p['index']} {p['frequency_hz']:.4g} Hz" for p in out["predicted"])
    print(f"flexarm ({out['scenario']}, EI = {out['EI']:g} N·m²) at r = {pose['r']:.4g} m, θ = {pose['theta']:.4g}, "
          f"φ = {pose['phi']:.4g} rad ({'; '.join(pose['from'])}): {listed}")
    return 0


#: The options of a spec's fit, with their defaults: given with --modal (which prints its result and writes no
#: file), each was ignored without a word.
FIT_OPTIONS = {"--out": ("out", None), "--jobs": ("jobs", None), "--scheduler": ("scheduler", None),
               "--connect-timeout": ("connect_timeout", None), "--jacobian": ("jacobian", None),
               "--initial": ("initial", "data"), "--no-figures": ("no_figures", False)}
#: ... and the ring-down's, ignored by a spec's fit (its experiments name their data, scenario and overrides).
MODAL_OPTIONS = {option: (dest, default) for option, (dest, default, _) in MODAL_TABLE.items()}


def _refuse_other_mode(args, options: dict, why: str) -> None:
    """A ParameterError naming the first of ``options`` given (not at its default): it does not apply."""
    from ..errors import ParameterError

    for option, (dest, default) in options.items():
        if getattr(args, dest) != default:
            raise ParameterError(f"{option} {why}")


def execute(args) -> int:
    from ..errors import ParameterError

    if args.modal is not None:
        if args.spec is not None:
            raise ParameterError("give a spec (flexarm identify SPEC.toml) or --modal DATA, not both")
        _refuse_other_mode(args, FIT_OPTIONS, "is an option of a spec's fit: --modal prints its result (--json: as "
                                              "JSON) and writes no file; leave it out, or redirect the output")
        return _modal(args)
    if args.spec is not None:
        _refuse_other_mode(args, MODAL_OPTIONS, "is an option of --modal DATA (a ring-down's modes): a spec's fit "
                                                "takes its data, scenario and overrides from the spec's experiments")
    if args.spec is None:
        raise ParameterError("give the identification spec (flexarm identify SPEC.toml --out DIR), or --modal DATA "
                             "for a ring-down's modes")
    if args.jobs is not None and args.jobs < 1:
        raise ParameterError(f"--jobs {args.jobs} is out of range: must be an integer >= 1")
    from ..sweep import check_engine_options
    from . import ENGINE_OPTIONS

    check_engine_options(args.scheduler, None, names=ENGINE_OPTIONS)  # (the engine words it as identify()'s keyword)
    from ..errors import check_real

    if args.connect_timeout is not None:
        check_real("--connect-timeout", args.connect_timeout, lo=0.0, lo_open=True,
                   what="how long to wait for the Dask scheduler, s")
    # the engine's messages name what the user gave: these options, or the spec's [fit] entries
    engine_names = ("--scheduler" if args.scheduler is not None else "fit.scheduler",
                    "--jobs" if args.jobs is not None else "fit.jobs",
                    "--connect-timeout" if args.connect_timeout is not None else "fit.connect_timeout")
    from . import output_folder
    from ..identification.solver import FitFailed
    from ..identification.study import identify
    from ..results import jsonable

    out = output_folder(args.out or Path("results") / f"identify_{Path(str(args.spec)).stem}", replaced=True)

    def say(text):
        if not args.quiet:
            print(f"flexarm: {text}", file=sys.stderr, flush=True)

    try:
        result = identify(args.spec, out=out, jobs=args.jobs, scheduler=args.scheduler, jacobian=args.jacobian,
                          progress=say, figures=not args.no_figures, initial=args.initial,
                          connect_timeout=args.connect_timeout, engine_names=engine_names, out_name="--out",
                          initial_name="--initial")
    except FitFailed as exc:
        print(f"flexarm: error: the fit stopped: {exc}; nothing was written", file=sys.stderr)
        return 3
    if args.json:
        print(json.dumps(jsonable(result.record), indent=2))
    else:
        for line in result.summary_lines():
            print(line)
        shown = "identify.html" if "identify.html" in {p.name for p in result.paths.values()} else "fit.json"
        print(f"outputs: {out / shown} (fit.json, identified.toml: flexarm run {out / 'identified.toml'})")
    return 0


def interrupted(args) -> str:
    out = args.out or "the output folder"
    return f"nothing was written to {out} (it is written whole at the end, or not at all)"
