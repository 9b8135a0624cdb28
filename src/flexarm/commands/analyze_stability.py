"""``flexarm analyze stability``: closed-loop stability map over two parameters, boundary, soft and fast marked."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from . import add_overrides

GROUP = "analyze"
NAME = "stability"
HELP = "closed-loop stability map over two parameters (default servo scale x EI and x payload)"


#: Most grid values per map axis (each point is a linearization at every operating point of the path).
MAX_GRID = 200
MAX_POINTS = 50


def grid(text):
    """'log:lo:hi:count' or 'lin:lo:hi:count' (an argparse type: a bad value is a usage error)."""
    import argparse
    import math

    parts = text.split(":")
    try:
        kind, lo, hi, count = parts[0], float(parts[1]), float(parts[2]), int(parts[3])
        if len(parts) != 4:
            raise ValueError
    except (IndexError, ValueError):
        raise argparse.ArgumentTypeError(f"{text!r}: expected KIND:LOW:HIGH:COUNT, e.g. log:0.25:20:19") from None
    if (kind not in ("log", "lin") or not 2 <= count <= MAX_GRID or not (math.isfinite(lo) and math.isfinite(hi))
            or not hi > lo or (kind == "log" and lo <= 0)):
        raise argparse.ArgumentTypeError(f"{text!r}: KIND log or lin, finite HIGH > LOW (> 0 for log), "
                                         f"2 <= COUNT <= {MAX_GRID}")
    if kind == "lin" and not math.isfinite(hi - lo):  # (linspace's step was inf: NaN values, named as the map's)
        raise argparse.ArgumentTypeError(f"{text!r}: HIGH - LOW overflows a double (beyond 1.8e308): give a grid of "
                                         "finite width")
    return kind, lo, hi, count


def add_arguments(parser) -> None:
    parser.add_argument("scenario", nargs="?", default="base-g0",
                        help="scenario whose path and servo are mapped (default base-g0: soft and fast differ from it "
                             "only in EI and the servo)")
    add_overrides(parser)
    parser.add_argument("--x", default="servo_scale", help="x parameter (default servo_scale; or a dotted key)")
    parser.add_argument("--y", action="append", help="y parameter (repeatable; default arm.EI and arm.mp)")
    parser.add_argument("--x-grid", type=grid, metavar="GRID",
                        help="KIND:LOW:HIGH:COUNT, e.g. log:0.25:20:19: values of the x parameter in its SI unit "
                             "(servo_scale: a factor; KIND log or lin, 2 <= COUNT <= 200)")
    parser.add_argument("--y-grid", type=grid, metavar="GRID",
                        help="KIND:LOW:HIGH:COUNT for every y parameter, values in its SI unit (servo_scale: a "
                             "factor)")
    parser.add_argument("--points", type=int, default=5, help="operating points on the path (default 5)")
    parser.add_argument("--check", action="store_true",
                        help="also simulate the marked runs' worst operating point with the nonlinear model (slower)")
    parser.add_argument("--out", type=Path, help="output folder (default results/analysis/<scenario>)")
    parser.add_argument("--json", action="store_true", help="print the map grid, growth rates and verdicts as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress on standard error")


def execute(args) -> int:
    from ..errors import ParameterError
    from ..plants import require_arm
    from ..reporting.analysis_figures import stability_study
    from . import ANALYSIS_MARKS, load_variant, numeric_parameter, output_folder, refuse_fixed_and_varied

    config = load_variant(args).config
    require_arm(config, "flexarm analyze stability (the arm's closed loop at rest)")
    args.x = numeric_parameter(args.x, "--x", extra=("servo_scale",))
    ys = [numeric_parameter(y, "--y", extra=("servo_scale",)) for y in (args.y or ["arm.EI", "arm.mp"])]
    if not args.y:
        ys = [y for y in ys if y != args.x]  # (--x arm.EI made an arm.EI x arm.EI map of the defaults)
    twice = sorted({y for y in ys if ys.count(y) > 1} | ({args.x} & set(ys)))
    if twice:  # a map over one parameter twice, or the same map made twice
        raise ParameterError(f"{', '.join(twice)} is given twice (--x and --y, or --y twice): each map is over two "
                             "different parameters, each --y once")
    refuse_fixed_and_varied(args.overrides, {name: option for option, names in (("--x", [args.x]), ("--y", ys))
                                             for name in names})
    if not 1 <= args.points <= MAX_POINTS:
        raise ParameterError(f"--points {args.points} is out of range: must be an integer >= 1 and <= {MAX_POINTS}")
    grids = {}
    if args.x_grid:
        grids[args.x] = args.x_grid
    if args.y_grid:
        grids.update({y: args.y_grid for y in ys})
    from ..fileio import check_set_files
    from ..reporting.analysis_figures import FREQUENCIES_RECORD, STABILITY_RECORD, stability_stem

    out = output_folder(args.out or Path("results") / "analysis" / config.name,
                        marks=(*ANALYSIS_MARKS, FREQUENCIES_RECORD, STABILITY_RECORD), writer="flexarm analyze")

    # a file of the user's of a map's name: said first
    check_set_files(out, STABILITY_RECORD, [stability_stem(args.x, y) + ext for y in ys for ext in (".png", ".nc")],
                    what="--out")
    log = None if args.quiet else (lambda s: print(f"flexarm: {s}", file=sys.stderr, flush=True))
    data = stability_study(config, out, maps=[(args.x, y) for y in ys], points=args.points, grids=grids,
                           check=args.check, log=log)
    if args.json:
        print(json.dumps(data, indent=1))
    else:
        from ..reporting.analysis_figures import analysis_parameter_text as value_text

        for m in data["maps"]:
            print(f"flexarm: {config.name}: stability over {m['x']['name']} x {m['y']['name']} -> {m['figure']}")
            for name, mark in m["marks"].items():  # (each value with its unit: '(1, 17.04)' said no N·m²)
                print(f"  {name:10s} at ({value_text(m['x']['name'], mark['x'])}, "
                      f"{value_text(m['y']['name'], mark['y'])}): {mark['verdict']}, "
                      f"largest Re λ = {mark['growth_rate_per_s']:.3g} 1/s")
            for chk in m.get("nonlinear_checks", []):
                print(f"  nonlinear check {chk['mark']}: linear σ = {chk['linear_growth_rate']:.3g} 1/s, "
                      f"simulated {chk['nonlinear_growth_rate']:.3g} 1/s", file=sys.stderr)
    return 0
