"""``flexarm plan``: the fastest (or smoothest) rest-to-rest move of the flexible arm within its limits.

    flexarm plan fast --set limits.F_c=20 --set limits.T_c_theta=15 --set limits.T_c_phi=15 --residual 1e-4 \\
        --out results/plan_fast
    flexarm plan fast --to r=1.8,theta=0.4 --limit F_c=20,T_c_theta=15,T_c_phi=15 --objective effort --duration 1
    flexarm plan two-mass --set two_mass.x2=0 --to x1=0.05 --limit F1=1 --out results/plan_two_mass
    flexarm run results/plan_fast/plan.toml --set controller.type=servo      # replay it with the servo on top

Direct collocation (Radau IIA) on the same equations of motion as the simulator, solved by IPOPT (CasADi:
pip install 'flexarm[plan]'), from a ZVD-shaped S-curve warm start.  Limits: the scenario's [limits] or
--limit; rest at the goal (every flexible coordinate at equilibrium) or, with --residual, a bound on the tip's
residual vibration.  Writes DIR/reference.csv (the planned joints), DIR/efforts.csv (feed-forward efforts),
DIR/states.csv (the planned bending), DIR/plan.json (the report, with the simulation's verdict) and DIR/plan.toml (a run that replays the plan).
The plan is then simulated by flexarm itself; with --residual, a plan the simulation does not confirm is
planned again on a finer grid.  Exit 2: a request the arm cannot meet (goal outside the stroke or the
bounds, a duration the limits cannot make); 3: the solver found no plan, or the simulation does not confirm it.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from . import add_overrides

NAME = "plan"
#: The most re-plans on a finer grid --refinements may ask for.
MAX_REFINEMENTS = 4
HELP = "plan a rest-to-rest move on the nonlinear arm (time-optimal, within limits) -> tables flexarm run replays"


def add_arguments(parser) -> None:
    from ..trajectory import OBJECTIVES
    from ..trajectory.request import DEGREE_RANGE, EFFORT_FORMS, INTERVALS_RANGE

    parser.add_argument("scenario", help="bundled scenario name or a TOML file")
    parser.add_argument("--to", default=None, metavar="AXIS=VALUE,...",
                        help="goal, e.g. r=2,theta=0.5,phi=0.5 (m, rad; default: the scenario's reference)")
    parser.add_argument("--objective", choices=OBJECTIVES, default="time",
                        help="time (default): the shortest move; effort or jerk: the smoothest in --duration")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="duration of an effort/jerk move, s (for time: an upper bound)")
    parser.add_argument("--residual", type=float, default=None, metavar="M",
                        help="bound on the residual tip vibration after the move, m (default: exact rest)")
    parser.add_argument("--limit", default=None, metavar="INPUT=VALUE,...",
                        help="effort limits, e.g. F_c=20,T_c_theta=15 (N, N·m; default: the scenario's [limits])")
    parser.add_argument("--rate-limit", default=None, metavar="INPUT=VALUE,...",
                        help="effort rate limits, N/s or N·m/s (the efforts become continuous)")
    parser.add_argument("--velocity-limit", default=None, metavar="AXIS=VALUE,...", help="joint rate limits, m/s, rad/s")
    parser.add_argument("--bound", default=None, metavar="AXIS=LOW:HIGH,...",
                        help="keep-out bounds: the joint stays within [LOW, HIGH] (m, rad), e.g. theta=-0.1:0.6")
    parser.add_argument("--intervals", type=int, default=None,
                        help=f"collocation intervals, {INTERVALS_RANGE[0]} to {INTERVALS_RANGE[1]} (default 40)")
    parser.add_argument("--degree", type=int, default=None,
                        help=f"collocation points per interval, {DEGREE_RANGE[0]} to {DEGREE_RANGE[1]} (Radau IIA; "
                             "default 5 for a flexible arm, else 3)")
    parser.add_argument("--efforts", choices=EFFORT_FORMS, default="auto",
                        help="the efforts over an interval: steps (constant), ramps (continuous, linear between the "
                             "grid points) or auto (default: ramps when the grid does not resolve the fastest "
                             "flexible mode)")
    parser.add_argument("--max-iterations", type=int, default=3000, help="IPOPT iterations (default 3000)")
    parser.add_argument("--refinements", type=int, default=1,
                        help=f"re-plans on a twice finer grid when the simulation exceeds --residual, 0 to "
                             f"{MAX_REFINEMENTS} (default 1)")
    parser.add_argument("--verify", default="open-loop", metavar="CONTROLLERS",
                        help="controllers the plan is simulated with (comma list; default open-loop; 'none': no "
                             "simulation, so no refinement either)")
    add_overrides(parser)
    parser.add_argument("--out", type=Path, default=None, help="output folder (default results/plan_<scenario>)")
    parser.add_argument("--verbose", action="store_true", help="show IPOPT's iterations")
    parser.add_argument("--json", action="store_true", help="print the plan report as JSON")


#: The fields of a :class:`~flexarm.trajectory.PlanRequest` as this command's options give them (its ``names``:
#: the messages then say ``--to r``, ``--duration``, not the keywords' ``goal['r']``, ``duration``).
PLAN_OPTIONS = {"goal": "--to", "objective": "--objective", "duration": "--duration", "residual": "--residual",
                "limits": "--limit", "rate_limits": "--rate-limit", "velocity_limits": "--velocity-limit",
                "bounds": "--bound", "intervals": "--intervals", "degree": "--degree", "efforts": "--efforts",
                "max_iterations": "--max-iterations"}


def request_from_args(args):
    """The :class:`~flexarm.trajectory.PlanRequest` of the command-line options.  An option given empty
    (``--to ""``, ``--limit ","``) is refused: taken as not given, it planned to the scenario's reference or
    within its limits without a word."""
    from ..errors import ParameterError
    from ..trajectory import PlanRequest, parse_assignments, parse_bounds

    def assignments(text, option):
        return {} if text is None else parse_assignments(text, option)  # (it refuses a text without an item)

    bounds = {}
    if args.bound is not None:
        bounds = parse_bounds(args.bound)
        if not bounds:
            raise ParameterError(f"--bound {args.bound!r} is empty: give AXIS=LOW:HIGH[,AXIS=LOW:HIGH...] (m or rad), "
                                 "e.g. theta=-0.1:0.6")
    return PlanRequest(
        goal=assignments(args.to, "--to"), objective=args.objective,
        duration=args.duration, residual=args.residual,
        limits=assignments(args.limit, "--limit"),
        rate_limits=assignments(args.rate_limit, "--rate-limit"),
        velocity_limits=assignments(args.velocity_limit, "--velocity-limit"),
        bounds=bounds, intervals=args.intervals, degree=args.degree,
        efforts=args.efforts, max_iterations=args.max_iterations, names=PLAN_OPTIONS)


def execute(args) -> int:
    from ..errors import check_real
    from ..optimize import plan_and_verify
    from ..scenarios import load_scenario
    from ..trajectory import PlanningFailed
    from . import output_folder

    request = request_from_args(args)
    refinements = int(check_real("--refinements", args.refinements, lo=0, hi=MAX_REFINEMENTS, integer=True,
                                 what="re-plans on a finer grid"))
    out = output_folder(args.out or Path("results") / f"plan_{Path(str(args.scenario)).stem}",
                        marks=("plan.json", "plan.toml"), writer="flexarm plan")
    from ..fileio import check_set_files
    from ..trajectory.plan import PLAN_FILES, PLAN_RECORD

    check_set_files(out, PLAN_RECORD, PLAN_FILES, what="--out")  # a file of the user's of an output's name: said before planning
    config = load_scenario(args.scenario, args.overrides)
    from ..labels import turns_warning
    from ..trajectory.plan import check_goal

    check_goal(config, request)  # (a misspelt axis: refused before the planner imports CasADi, with it or without)
    for axis, goal in request.goal.items():
        # (--to theta=30, degrees typed for radians, is a valid goal: IPOPT then searched for minutes, silent)
        warning = turns_warning(f"--to {axis}=", goal) if axis in ("theta", "phi") else ""
        if warning:
            print(warning, file=sys.stderr)
    from ..errors import ParameterError

    controllers = [] if args.verify.strip() == "none" else [c.strip() for c in args.verify.split(",") if c.strip()]
    if not controllers and args.verify.strip() != "none":  # (--verify "" or "," skipped the simulation silently)
        raise ParameterError(f"--verify {args.verify!r} is empty: give controllers (comma list) or 'none'")
    if controllers:
        from ..design.registry import get, names

        for c in controllers:  # (an unknown one was the registry's "controller.type = 'pid' is out of range")
            try:
                get(c)
            except ParameterError:
                raise ParameterError(f"--verify: {c!r} names no controller; registered: "
                                     f"{', '.join(names())}") from None
    print(f"flexarm: planning '{config.name}' ({request.objective}) -> {out}", file=sys.stderr)

    def progress(plan, checks):
        for line in plan.summary_lines():
            print(line, file=sys.stderr)
        for check in checks:
            print("  " + check.line(), file=sys.stderr)

    try:
        if controllers:
            plan, checks, history, paths = plan_and_verify(config, request, out, refinements=refinements,
                                                           controllers=controllers, verbose=args.verbose,
                                                           progress=None if args.json else progress, name="--verify")
        else:  # --verify none: the plan alone (plan_and_verify reads its first verification: an IndexError)
            from ..trajectory import plan_motion

            try:
                plan = plan_motion(config, request, verbose=args.verbose)
            except PlanningFailed as exc:
                exc.plan.write(out)
                raise
            paths, checks = plan.write(out), []
            if not args.json:
                progress(plan, checks)
    except PlanningFailed as exc:
        print(f"flexarm: no plan: {exc}", file=sys.stderr)
        print(f"the solver's report: {out / 'plan.json'}", file=sys.stderr)
        return 3
    report = json.loads((out / "plan.json").read_text(encoding="utf-8"))
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        tables = ", ".join(paths[k] for k in ("reference", "efforts", "states") if k in paths)
        print(f"plan: {paths['json']}  replay: flexarm run {paths.get('toml', '')}  (tables {tables})")
    return 0 if all(c.passed for c in checks) else 3
