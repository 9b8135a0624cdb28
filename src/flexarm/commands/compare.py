"""``flexarm compare``: controllers compared at the tip, on the nonlinear arm, nominal and perturbed.

    flexarm compare fast --out results/compare_fast
    flexarm compare fast --controllers servo,servo+zvd,servo+strain,lqr,lqg \\
        --perturb arm.mp=0,0.07,0.2 --perturb arm.EI=900,1121.9,1300 --out results/compare_fast --json

Runs every (controller, arm) pair in parallel through the sweep engine (re-running resumes), then writes
DIR/compare.csv, DIR/compare.json, DIR/figures/*.png and a self-contained DIR/compare.html that names the
winner of each measure.  Controller labels: servo, servo+strain, lqr, lqg (or a registered plug-in), each
optionally +zv, +zvd, +zvdd or +ei (input shaping).  --perturb KEY=v1,v2: one arm per value, one parameter
at a time; the controllers stay designed on the nominal arm.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from . import add_overrides

NAME = "compare"
HELP = "compare controllers at the tip on the nonlinear arm, nominal and perturbed -> compare.html"


def add_arguments(parser) -> None:
    from ..compare import COMPARE_OUTPUT_STEP, DEFAULT_CONTROLLERS

    parser.add_argument("scenario", help="bundled scenario name or a TOML file")
    parser.add_argument("--controllers", default=DEFAULT_CONTROLLERS,
                        help=f"comma-separated controller labels (default {DEFAULT_CONTROLLERS})")
    parser.add_argument("--perturb", action="append", default=[], metavar="KEY=v1,v2,...",
                        help="arms that differ from the design model, one parameter at a time (repeatable)")
    parser.add_argument("--out", type=Path, default=None, help="results folder (default results/compare_<scenario>)")
    add_overrides(parser, help="override for every run, e.g. --set solver.t_end=5 (repeatable)")
    parser.add_argument("--output-step", type=float, default=COMPARE_OUTPUT_STEP,
                        help=f"sampling of the runs, s (default {COMPARE_OUTPUT_STEP})")
    parser.add_argument("--jobs", "-j", type=int, default=None, help="worker processes (default: all cores)")
    parser.add_argument("--timeout", type=float, default=None, metavar="SECONDS", help="wall-time limit per run, s (> 0)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--plan-residual", type=float, default=None, metavar="M",
                        help="plan+<controller>: the planned move's residual tip vibration bound, m (default: "
                             "exact rest); the move is planned once on the nominal arm (flexarm plan)")


def execute(args) -> int:
    from . import COMPARE_MARKS, ENGINE_OPTIONS, output_folder
    from ..compare import check_comparison, parse_perturbation, run_compare
    from ..errors import check_real
    from ..json_values import jsonable
    from ..sweep import SweepInterrupted

    step = check_real("--output-step", args.output_step, lo=0.0, lo_open=True, what="sampling of the runs, s")
    # said before the "comparing ..." line, not after it: the controllers, the workers, the time limit
    from ..compare import parse_controllers
    from ..sweep import check_engine_options

    choices = parse_controllers(args.controllers, "--controllers")
    check_engine_options(None, args.jobs, names=ENGINE_OPTIONS)
    if args.timeout is not None:
        check_real("--timeout", args.timeout, lo=0.0, lo_open=True, what="wall-time limit of one run, s")
    perturb = [parse_perturbation(p, "--perturb") for p in args.perturb]
    plan_request = _plan_request(args)  # (a value that cannot work is said first)
    if args.plan_residual is not None and not any(c.planned for c in choices):  # (it was ignored without a word)
        from ..errors import ParameterError

        raise ParameterError(f"--plan-residual {args.plan_residual:g} applies only to a planned move: give a "
                             f"plan+<controller> in --controllers (e.g. plan+servo), or leave it out")
    # the scenario, the overrides and every perturbed arm too (they were refused after the "comparing" line)
    check_comparison(args.scenario, args.controllers, perturb, args.overrides, step,
                     names=("--controllers", "--perturb"), overrides_name="--set")
    from ..compare.report import REPORT_FILES, REPORT_RECORD
    from ..fileio import check_set_files

    out = output_folder(args.out or Path("results") / f"compare_{Path(str(args.scenario)).stem}",
                        marks=(*COMPARE_MARKS, REPORT_RECORD), writer="flexarm compare")

    check_set_files(out, REPORT_RECORD, REPORT_FILES, what="--out")  # a file of the user's of an output's name: said first
    print(f"flexarm: comparing {args.controllers} on '{args.scenario}' -> {out}", file=sys.stderr)
    try:
        result = run_compare(args.scenario, args.controllers, perturb, out, jobs=args.jobs, overrides=args.overrides,
                             output_step=step, progress=not args.quiet, timeout=args.timeout,
                             plan_request=plan_request, names=("--controllers", "--perturb"), out_name="--out",
                             overrides_name="--set")
    except SweepInterrupted:
        print(f"flexarm: interrupted; finished runs are recorded in {out}: run the same command again to resume",
              file=sys.stderr)
        return 130
    summary = json.loads((Path(result.paths["json"])).read_text(encoding="utf-8"))
    if args.json:
        print(json.dumps(jsonable(summary), indent=2))
    else:
        for line in summary["summary"]:
            print(line)
        print(f"report: {result.paths['html']}  (table {result.paths['csv']})")
    return 0 if result.failed == 0 else 3


def _plan_request(args):
    """The planned move of the plan+<controller> choices (None: the default request)."""
    if args.plan_residual is None:
        return None
    from ..errors import check_real
    from ..trajectory import PlanRequest

    # checked here, as the planned move's bound (and the planner's messages name the option too: names)
    check_real("--plan-residual", args.plan_residual, lo=0.0, lo_open=True,
               what="the planned move's residual tip vibration bound, m")
    return PlanRequest(residual=args.plan_residual, names={"residual": "--plan-residual"})
