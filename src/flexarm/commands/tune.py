"""``flexarm tune``: a controller's parameters tuned to requirements at the tip, nominal or over perturbed arms.

    flexarm tune fast --tune servo.omega_phi=10:50,servo.zeta_phi=0.5:1.5 --objective tip_settling_time_band \\
        --limit peak_T_c_phi=60 --perturb arm.mp=0.12 --check arm.mp=0.2 --robust worst --budget 40 --out DIR

Every candidate is run on every arm by the sweep engine (local workers, or --scheduler for Dask); SciPy's
differential evolution (or Nelder–Mead) minimises the objective's worst case (or mean) over the arms, with the
limits as penalties.  Writes DIR/tuned.toml (the tuned run), DIR/front.csv (the trade-off front: objective
against peak effort) and DIR/tune.json (the best, per arm and on the --check arms outside the set).  Exit 0 when
the best meets every limit on every arm of the set, 3 when no candidate does.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from . import add_overrides

NAME = "tune"
HELP = "tune a controller's parameters for a tip objective under effort limits, nominal or robust over arms"


def add_arguments(parser) -> None:
    from ..optimize.tune import OBJECTIVES

    parser.add_argument("scenario", help="bundled scenario name or a TOML file")
    parser.add_argument("--tune", action="append", default=None, metavar="KEY=LOW:HIGH,...",
                        help="the parameters and their ranges (in the parameter's SI unit, as in --set), e.g. "
                             "servo.omega_phi=10:50,servo.zeta_phi=0.5:1.5")
    parser.add_argument("--objective", choices=OBJECTIVES, default="tip_settling_time_band",
                        help="metric minimised (default tip_settling_time_band: tip settling to 1 mm, s)")
    parser.add_argument("--limit", default=None, metavar="METRIC=VALUE,...",
                        help="the largest values allowed of run metrics (the columns of a sweep's metrics.csv; a "
                             "misspelt one is told the closest), e.g. peak_T_c_phi=60,tip_peak_total=0.05 (N·m, m)")
    parser.add_argument("--perturb", action="append", default=[], metavar="KEY=v1,v2,...",
                        help="arms of the set besides the nominal one, one parameter at a time (repeatable)")
    parser.add_argument("--check", action="append", default=[], metavar="KEY=v1,v2,...",
                        help="arms outside the set the best is evaluated on (repeatable)")
    parser.add_argument("--robust", choices=("worst", "mean"), default="worst", help="over the arms (default worst)")
    parser.add_argument("--method", choices=("differential-evolution", "nelder-mead"), default="differential-evolution")
    parser.add_argument("--budget", type=int, default=60, help="candidates evaluated at most (default 60, at most 1,000,000)")
    parser.add_argument("--seed", type=int, default=None,
                        help="seed of differential evolution's population, 0 to 2**32 - 1 (default 0; Nelder-Mead "
                             "draws nothing: refused with it)")
    parser.add_argument("--jobs", "-j", type=int, default=None, help="worker processes (default: all cores)")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler (local, local:N or tcp://host:port)")
    parser.add_argument("--connect-timeout", type=float, default=None, metavar="SECONDS",
                        help="with --scheduler (local[:N] or an address; refused without it): how long to wait "
                             "for the scheduler to answer, and for its first worker (default 10)")
    add_overrides(parser, help="override for every run, e.g. --set solver.t_end=3 (repeatable)")
    parser.add_argument("--out", type=Path, default=None, help="output folder (default results/tune_<scenario>)")


#: The fields of a :class:`~flexarm.optimize.TuneProblem` as this command's options give them (its ``names``).
TUNE_OPTIONS = {"parameters": "--tune", "objective": "--objective", "constraints": "--limit", "robust": "--robust",
                "overrides": "--set"}


#: How a --tune range is written, for the message of one that is not (parse_bounds' default is the plan's axes).
TUNE_EXAMPLE = "KEY=LOW:HIGH (in the parameter's SI unit), e.g. servo.omega_phi=10:50"


def _arms(count: int) -> str:
    """``1 arm``, ``5 arms``."""
    return f"{count} arm" + ("" if count == 1 else "s")


#: How a --limit is written, for the message of one that is not.
LIMIT_EXAMPLE = "METRIC=VALUE[,METRIC=VALUE...] (the largest value allowed, SI units), e.g. peak_T_c_phi=60"


def _limits(text) -> dict:
    """The ``--limit`` metrics and their largest values; a comparison written in (``peak_F_c<=60``) is refused:
    it read as a metric named ``peak_F_c<``."""
    from ..errors import ParameterError
    from ..trajectory import parse_assignments

    if text is None:
        return {}
    if any(sign in text for sign in "<>!"):
        raise ParameterError(f"--limit {text!r} is invalid: give {LIMIT_EXAMPLE}, without '<' or '>' (a limit is "
                             "always an upper bound)")
    try:
        return parse_assignments(text, "--limit")
    except ParameterError as exc:
        if "give NAME=VALUE" in str(exc) or "is empty" in str(exc):  # (its example is the plan's: r=2,theta=0.5)
            raise ParameterError(f"--limit {text!r} is invalid: give {LIMIT_EXAMPLE}") from None
        raise


def execute(args) -> int:
    from ..compare import arm_variants, parse_perturbation
    from ..optimize import TuneProblem, tune
    from ..scenarios import load_scenario
    from ..trajectory import parse_bounds
    from . import output_folder

    out = output_folder(args.out or Path("results") / f"tune_{Path(str(args.scenario)).stem}",
                        marks=("tune.json", "tuned.toml", "evaluations/batch*/sweep.json"), writer="flexarm tune")
    from ..fileio import check_set_files
    from ..optimize.tune import TUNE_FILES, TUNE_RECORD

    check_set_files(out, TUNE_RECORD, TUNE_FILES, what="--out")  # a file of the user's of an output's name: said before any run
    config = load_scenario(args.scenario, args.overrides)
    # (each named by its option: a --check was refused as "--perturb KEY")
    arms = [a.values for a in arm_variants(config, [parse_perturbation(p, "--perturb") for p in args.perturb],
                                           "--perturb")]
    check = [a.values for a in arm_variants(config, [parse_perturbation(p, "--check") for p in args.check],
                                            "--check")][1:]
    from ..errors import ParameterError

    if not args.tune:
        raise ParameterError("--tune is missing: give the parameters and their ranges, e.g. "
                             "--tune servo.omega_phi=10:50,servo.zeta_phi=0.5:1.5")
    if len(args.tune) > 1:  # (argparse kept the last one, silently)
        raise ParameterError(f"--tune is given {len(args.tune)} times ({' '.join(map(repr, args.tune))}): give it "
                             "once, with every parameter: --tune KEY=LOW:HIGH,KEY=LOW:HIGH")
    problem = TuneProblem(str(args.scenario), parameters=parse_bounds(args.tune[0], "--tune", example=TUNE_EXAMPLE),
                          objective=args.objective, constraints=_limits(args.limit), arms=arms,
                          robust=args.robust, overrides=list(args.overrides), check_arms=check, names=TUNE_OPTIONS)
    from ..optimize.tune import check_limits

    check_limits(problem, config)  # (a misspelt metric was found after the first batch of runs)
    from . import numeric_parameter, refuse_fixed_and_varied

    # an unknown parameter, or a range reaching outside its allowed values, surfaced as scipy's RuntimeError from
    # inside the optimiser (a traceback), after the "tuning" line
    tuned = {numeric_parameter(key, "--tune"): "--tune" for key in problem.parameters}
    refuse_fixed_and_varied(args.overrides, tuned)
    for option, arms_given in (("--perturb", arms), ("--check", check)):  # (an arm's value replaced the candidate's)
        for values in arms_given:
            both = sorted(set(values) & set(tuned))
            if both:
                raise ParameterError(f"{option} {both[0]}=…: {both[0]} is what --tune varies; an arm's value of it "
                                     "would replace every candidate's: perturb another parameter, or tune another")
    for key, (lo, hi) in problem.parameters.items():
        numeric_parameter(key, "--tune")
        for end, value in (("LOW", lo), ("HIGH", hi)):
            try:
                load_scenario(args.scenario, list(args.overrides) + [f"{key}={value!r}"])
            except ParameterError as exc:
                raise ParameterError(f"--tune {key}={lo:g}:{hi:g}: its {end} end is not allowed: {exc}") from None
    from ..optimize.tune import check_method, check_seed

    check_method(args.method, args.budget, names=("--method", "--budget"))  # (tune() words them as its keywords)
    if args.seed is not None and args.method == "nelder-mead":  # (it was ignored without a word)
        raise ParameterError(f"--seed {args.seed} applies only to --method differential-evolution: Nelder-Mead "
                             "starts from the scenario's values and draws nothing; leave it out")
    seed = check_seed(0 if args.seed is None else args.seed, "--seed")
    from ..sweep import check_engine_options, make_engine
    from . import ENGINE_OPTIONS

    kind, _ = check_engine_options(args.scheduler, args.jobs, names=ENGINE_OPTIONS)
    from . import dask_options

    connect_timeout = dask_options(kind, args.connect_timeout)
    # the engine made here, so that its messages name these options, and checked before the "tuning" line (a
    # scheduler that does not answer: one line); tune() runs on it, without contacting the scheduler again
    engine = make_engine(args.scheduler, args.jobs, connect_timeout=connect_timeout,
                         names=(*ENGINE_OPTIONS, "--connect-timeout"))
    engine.check()
    print(f"flexarm: tuning {', '.join(problem.parameters)} on '{args.scenario}' ({_arms(len(arms))}) -> {out}",
          file=sys.stderr)
    result = tune(problem, out, method=args.method, budget=args.budget, seed=seed, engine=engine, out_name="--out")
    from ..parameters import parameter_text

    # each value with its SI unit ('servo.omega_phi = 49.7' said neither rad/s nor Hz)
    best = ", ".join(parameter_text(k, v) for k, v in result.best.items())
    # (the cost of a candidate whose runs never reach the objective is the penalty alone: not a value in s or m)
    reached = any(math.isfinite(row[args.objective]) for row in result.per_arm)
    from ..analysis.metrics import metric_unit

    unit = metric_unit(args.objective).replace("*", "·")  # the objective's SI unit: a bare number reads as anything
    value = f"{result.best_value:.6g}{' ' + unit if unit else ''}" if reached else "inf (never reached)"
    print(f"best: {best}: {args.objective} {args.robust} {value} over {_arms(len(arms))} "
          f"({result.evaluations} candidates, {result.runs} runs)" + ("" if result.feasible else "; " + result.message))
    for row in result.check:
        arm = ", ".join(parameter_text(k, v) for k, v in row["arm"].items())  # ('{"arm.mp": 0.2}': no kg)
        got = row[args.objective]  # ('inf s' read as a time: never reached, as the best's)
        shown = f"{got:.6g}{' ' + unit if unit else ''}" if math.isfinite(got) else "inf (never reached)"
        print(f"  outside the set ({arm}): {args.objective} {shown}, "
              f"{'meets' if row['meets'] else 'does NOT meet'} the limits")
    print(f"tuned: {result.paths['toml']}  front: {result.paths['front']}  report: {result.paths['json']}")
    return 0 if result.feasible else 3
