"""``flexarm analyze tradeoff``: servo speed against residual tip vibration, from simulations.

    flexarm analyze tradeoff --out results/tradeoff                  # base-g0, scales 0.75 ... 5
    flexarm analyze tradeoff base --scales 1,2,3,5 --json            # with gravity; numbers as JSON

Sweeps the servo frequency scale s (ω × s, given K^I × s³), writes OUT/tradeoff.png, OUT/tradeoff.json and
the sweep (OUT/sweep/metrics.csv); re-running reuses finished runs.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from . import add_overrides

GROUP = "analyze"
NAME = "tradeoff"
HELP = "settling time against residual tip vibration over the servo frequency scale"


def add_arguments(parser) -> None:
    from ..analysis.tradeoff import DEFAULT_SCALES, DEFAULT_SCENARIO

    parser.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO,
                        help=f"scenario (default {DEFAULT_SCENARIO}: no gravity, so the tip motion after the move is "
                             "vibration, and scale 5 has the report's fast servo frequencies; the report's fast run "
                             "itself, with its own integral gains, is the row 'fast')")
    parser.add_argument("--scales", default=",".join(f"{s:g}" for s in DEFAULT_SCALES),
                        help="servo frequency scales, comma-separated (default %(default)s)")
    parser.add_argument("--t-end", type=float, default=None, help="horizon, s (default: the scenario's)")
    add_overrides(parser, help="extra override for every run (repeatable)")
    parser.add_argument("--out", type=Path, default=Path("results/tradeoff"), help="output folder (default %(default)s)")
    parser.add_argument("--jobs", "-j", type=int, default=None, help="worker processes (default: all cores)")
    parser.add_argument("--no-fast", action="store_true", help="do not add the report's fast run as a marked point")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")


def execute(args) -> int:
    from ..analysis.tradeoff import TradeoffFailed, run_tradeoff
    from ..errors import ParameterError
    from ..json_values import jsonable
    from ..sweep import SweepInterrupted
    from ..errors import check_real
    from ..sweep import check_engine_options
    from . import ENGINE_OPTIONS, output_folder

    check_engine_options(None, args.jobs, names=ENGINE_OPTIONS)  # (run_tradeoff words it as its keyword)
    if args.t_end is not None:  # (was solver.t_end, in a line about the sweep's first point)
        from ..analysis.tradeoff import DEFAULT_OVERRIDES
        from . import _override_entry

        # at least the runs' output step (0.001 was refused as the sweep's solver.output_step, which nobody gave)
        step: object = float(DEFAULT_OVERRIDES[0].partition("=")[2])
        for item in args.overrides:
            entry = _override_entry(item)
            step = entry[1] if entry is not None and entry[0] == "solver.output_step" else step
        shortest = float(step) if isinstance(step, (int, float)) and not isinstance(step, bool) else 0.0
        # and fewer than MAX_OUTPUT_SAMPLES of them (1e300 was refused as "solver.output_step = 0.005 is out of
        # range: must be >= 1e+294 s", an option nobody gave)
        from ..parameters.solver import MAX_OUTPUT_SAMPLES

        longest = shortest * MAX_OUTPUT_SAMPLES if shortest > 0 else None
        check_real("--t-end", args.t_end, lo=shortest, lo_open=not shortest > 0, hi=longest, hi_open=True,
                   what=f"horizon of every run, s: at least the runs' output step, {shortest:g} s"
                        + (f", and fewer than {MAX_OUTPUT_SAMPLES:,} of them" if longest else ""))
    if any(not s.strip() for s in args.scales.split(",")[:-1]) and args.scales.strip(", "):  # (1,,2: 1 and 2)
        raise ParameterError(f"--scales {args.scales!r} is invalid: a value between two commas is empty: must be "
                             "comma-separated numbers > 0")
    try:
        texts = [s.strip() for s in args.scales.split(",") if s.strip()]
        scales = [float(s) for s in texts]
    except ValueError:
        raise ParameterError(f"--scales {args.scales!r} is invalid: must be comma-separated numbers > 0") from None
    if not scales:
        raise ParameterError("--scales is empty: give at least one scale > 0")
    for text, scale in zip(texts, scales):  # (was refused by the sweep, as its point 0's servo.frequency_scale)
        if not (math.isfinite(scale) and scale > 0):
            finite = math.isfinite(scale)
            raise ParameterError(f"--scales {text} is {'out of range' if finite else 'invalid'}: must be "
                                 f"{'' if finite else 'a finite number '}> 0 (servo.frequency_scale: factor on "
                                 "servo.omega_r, omega_theta, omega_phi)")
    from . import _override_entry

    for item in args.overrides:
        entry = _override_entry(item)
        dotted = entry[0] if entry else item.partition("=")[0].strip()
        # (the sweep refused this one as "unknown parameter 'servo.frequency_scale'": a sweep variable, no parameter)
        if dotted in ("servo.frequency_scale", "frequency_scale"):
            raise ParameterError(f"--set {item} is invalid here: the servo frequency scale is what --scales sweeps; "
                                 "give its values in --scales")
        if dotted == "solver.t_end" and args.t_end is not None:  # (--t-end won, silently)
            raise ParameterError(f"--set {item} and --t-end {args.t_end:g} both give the horizon of every run (s): "
                                 "give one")
    from ..analysis.tradeoff import TRADEOFF_FILES, TRADEOFF_RECORD
    from ..fileio import check_set_files

    output_folder(args.out, marks=("tradeoff.json", "sweep/sweep.json", TRADEOFF_RECORD),
                  writer="flexarm analyze tradeoff")

    check_set_files(args.out, TRADEOFF_RECORD, TRADEOFF_FILES, what="--out")  # a file of the user's of an output's name: said first
    try:
        data = run_tradeoff(args.out, scenario=args.scenario, scales=scales, overrides=args.overrides,
                            t_end=args.t_end, jobs=args.jobs, include_fast=False if args.no_fast else None,
                            progress=not args.quiet, out_name="--out")
    except SweepInterrupted:
        print(f"flexarm: interrupted; run the same command again to resume ({args.out / 'sweep'})", file=sys.stderr)
        return 130
    except TradeoffFailed as exc:  # (--scales 1e30: every run stiff; a RuntimeError traceback, exit 1)
        print(f"flexarm: error: {exc}", file=sys.stderr)
        return 3
    if args.json:
        print(json.dumps(jsonable(data), indent=2, allow_nan=False))
    else:
        # settling: 2 % band of each axis's move; peak and RMS: residual tip vibration after the slowest axis settled
        print(f"{'scale [–]':>9} {'settle r [s]':>12} {'settle θ [s]':>12} {'settle φ [s]':>12} "
              f"{'peak tip [m]':>12} {'RMS tip [m]':>12}  status")
        for r in data["points"] + ([data["report_fast"]] if data["report_fast"] else []):
            label = f"{r['scale']:g}" if r["scale"] is not None else "fast"
            st = r["settling_time"]
            print(f"{label:>9} {st['r']:12.3f} {st['theta']:12.3f} {st['phi']:12.3f} "
                  f"{r['residual_peak_tip']:12.3e} {r['residual_rms_tip']:12.3e}  {r['status']}")
        print("settle: 2 % of each axis's move; peak, RMS tip: the residual tip vibration |(V, W)| about its mean "
              "once the slowest axis has settled"
              + ("; fast: the report's fast run, with its own gains" if data["report_fast"] else ""))
        print(f"figure: {data['figure']}")
    failed = [r for r in data["points"] if r["status"] != "completed"]
    return 3 if failed else 0
