"""Response optimisation: a controller's parameters tuned for a tip objective under effort and deflection limits,
nominal or robust over perturbed arms (``flexarm tune``).

    from flexarm.optimize import TuneProblem, tune
    problem = TuneProblem("fast", parameters={"servo.zeta_theta": (0.4, 1.5), "servo.zeta_phi": (0.4, 1.5)},
                          objective="tip_settling_time_band", constraints={"peak_T_c_phi": 15.0},
                          arms=[{}, {"arm.mp": 0.2, "design.arm_mp": 0.07}], robust="worst")
    result = tune(problem, "results/tune", budget=40)
    result.best, result.best_value, result.front            # parameters, s, the trade-off front

Every candidate is evaluated on every arm of the set by runs of the sweep engine (:func:`flexarm.sweep.run_sweep`:
local workers or a Dask scheduler), one sweep per generation (resumable: a re-run reuses the finished runs);
the metrics are those of :mod:`flexarm.analysis.metrics` (``tip_settling_time_band``, ``residual_peak_tip``,
``tip_peak_total``, ``peak_F_c``, …, SI units).  The cost of a candidate is its objective aggregated over the arms
(``worst``: the largest, ``mean``), plus a penalty for every violated limit (the relative excess, times
``PENALTY``) and for a failed or never-settling run; the optimiser is SciPy's differential evolution (global,
population evaluated as one sweep; ``polish`` off: a run's metrics are not smooth in the gains) or Nelder–Mead
(local, from the scenario's values).  The result: the best parameters, the tuned configuration as TOML, the
trade-off front (objective against the peak effort of every candidate that meets the limits: its non-dominated
points), and how the best does on each arm of the set and on check arms outside it.
"""

from __future__ import annotations

import csv
import io
import json
import math
import numbers
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError, as_given, check_real, entry_name, override_given
from ..results import jsonable

if TYPE_CHECKING:
    from ..sweep.engine import Engine

__all__ = ["TuneProblem", "TuneResult", "tune", "check_method", "check_limits", "PENALTY", "OBJECTIVES", "METHODS"]

#: Metrics a tuning may minimise (SI units: s, m).
OBJECTIVES = ("tip_settling_time_band", "tip_settling_time", "residual_peak_tip", "tip_late_peak", "tip_peak_total",
              "move_end_time")
#: The optimisers :func:`tune` runs.
METHODS = ("differential-evolution", "nelder-mead")
#: Cost of a violated limit per unit of relative excess, and of a failed run or a metric that is not finite.
PENALTY = 1e3


@dataclass
class TuneProblem:
    """What is tuned: ``parameters`` {key: (low, high)} (any ``--set`` key, SI units), the ``objective`` metric,
    ``constraints`` {metric: largest value}, the ``arms`` (override dicts; ``{}`` is the scenario's own) and how
    they are combined (``robust``: "worst" or "mean"); ``check_arms`` are evaluated for the best only.
    ``overrides`` apply to every run.

    ``names``: how the caller gave the fields, for the messages (field -> its name): None, the keywords
    (``parameters['servo.omega_phi'] = (50.0, 10.0) is out of range``); ``flexarm tune`` passes its options
    (``--tune servo.omega_phi=50:10``).  Not part of the problem: not compared, not in tune.json."""

    scenario: str
    parameters: dict
    objective: str = "tip_settling_time_band"
    constraints: dict = field(default_factory=dict)
    arms: list = field(default_factory=lambda: [{}])
    robust: str = "worst"
    overrides: list = field(default_factory=list)
    check_arms: list = field(default_factory=list)
    names: dict | None = field(default=None, compare=False, repr=False)

    def named(self, key: str, item: str | None = None) -> str:
        """Field ``key`` (its entry ``item``) as the caller gave it: the keyword (``parameters``,
        ``constraints['peak_F_c']``) or the name :attr:`names` gives it (``--tune``, ``--limit peak_F_c``)."""
        name = dict(self.names or {}).get(key, key)
        return name if item is None else entry_name(name, item)

    def __post_init__(self) -> None:
        named = self.named
        if self.objective not in OBJECTIVES:
            raise ParameterError(f"{as_given(named('objective'), self.objective)} is out of range: must be one of "
                                 f"{', '.join(OBJECTIVES)}")
        if self.robust not in ("worst", "mean"):
            raise ParameterError(f"{as_given(named('robust'), self.robust)} is out of range: must be 'worst' or "
                                 "'mean'")
        option = named("parameters").startswith("--")
        if not self.parameters:
            form = "KEY=LOW:HIGH" if option else "{key: (low, high)}"
            raise ParameterError(f"{named('parameters')} is empty: give at least one {form}")
        if not isinstance(self.parameters, dict):  # (a list of pairs: AttributeError 'list' object has no 'items')
            raise ParameterError(f"{as_given(named('parameters'), self.parameters)} is invalid: must be a dict "
                                 "{key: (low, high)}")
        for key, bounds in self.parameters.items():
            # ("10:50" or a 3-tuple: ValueError "too many values to unpack"; ("a", 1): a TypeError of math.isfinite)
            # (numbers.Real admits Python's bool, not NumPy's)
            if not (isinstance(bounds, (tuple, list)) and len(bounds) == 2 and all(
                    isinstance(v, numbers.Real) and not isinstance(v, bool) for v in bounds)):
                raise ParameterError(f"{as_given(named('parameters', key), bounds)} is invalid: must be (low, high), "
                                     "two finite numbers, low < high")
            lo, hi = bounds
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                shown, rule = (f"{lo:g}:{hi:g}", "LOW:HIGH, finite, LOW < HIGH") if option else \
                    (None, "(low, high), finite, low < high")
                raise ParameterError(f"{as_given(named('parameters', key), (lo, hi), shown=shown)} is out of range: "
                                     f"must be {rule}")
        for key, value in self.constraints.items():
            if not (_is_number(value) and 0 < value < math.inf):  # (NaN is no number out of range: it is invalid)
                how = "out of range: must be > 0 and finite" if _is_number(value) and not math.isnan(value) \
                    else "invalid: must be a number > 0"
                raise ParameterError(f"{as_given(named('constraints', key), value)} is {how} (the largest value "
                                     "allowed, in the metric's SI unit)")
        if not self.arms:
            self.arms = [{}]


@dataclass
class TuneResult:
    """What :func:`tune` found (SI units)."""

    best: dict
    best_value: float
    feasible: bool
    per_arm: list
    check: list
    front: list
    evaluations: int
    runs: int
    paths: dict = field(default_factory=dict)
    message: str = ""

    def to_dict(self) -> dict:
        return {"best": self.best, "best_value": self.best_value, "feasible": self.feasible,
                "per_arm": self.per_arm, "check_arms": self.check, "front": self.front,
                "evaluations": self.evaluations, "runs": self.runs, "message": self.message}


class _UnknownLimit(Exception):
    """A ``--limit`` that names no metric of the runs, found at the first completed run: not a ValueError, which
    SciPy's differential_evolution would wrap in its own RuntimeError; :func:`tune` raises it as a ParameterError."""


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _metric(record: dict, name: str) -> float:
    value = (record.get("metrics") or {}).get(name, math.nan)
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _peak_effort(record: dict) -> float:
    """The largest peak effort of a run relative to nothing: the sum of the inputs' peaks is not meaningful, so
    the front uses the peak of the first input that has one (F_c on the arm, F1 on the two-mass model)."""
    for name in ("peak_F_c", "peak_T_c_theta", "peak_T_c_phi", "peak_F1"):
        v = _metric(record, name)
        if math.isfinite(v):
            return v
    return math.nan


class _Evaluator:
    """Runs candidates through the sweep engine, one sweep per batch, and keeps every evaluation."""

    def __init__(self, problem: TuneProblem, folder: Path, engine: Engine, output_step, out_name: str = "out"):
        self.problem = problem
        self.folder = folder
        self.out_name = out_name  # how the caller gave the folder above ``folder`` (the sweeps' refusals name it)
        # one engine for every batch, made and checked once (checked_engine): each sweep starts and closes it
        self.engine = engine
        self.fixed = [f"solver.output_step={output_step!r}", *problem.overrides]
        self.keys = list(problem.parameters)
        self.history: list = []  # (params dict, cost, per-arm records)
        self.batches = 0
        self.runs = 0

    def values(self, x) -> dict:
        return {k: float(v) for k, v in zip(self.keys, x)}

    def records(self, candidates, arms) -> list:
        """For each candidate (parameter dict), the sweep records on each arm."""
        from ..sweep import Sweep, run_sweep

        points = [{**arm, **c} for c in candidates for arm in arms]
        sweep = Sweep(scenario=str(self.problem.scenario), points=points, overrides=list(self.fixed))
        resolved = sweep.resolve()
        self.batches += 1
        outcome = run_sweep(sweep, self.folder / f"batch{self.batches:04d}", engine=self.engine, progress=False,
                            figures=False, directory_name=self.out_name)
        self.runs += len(points)
        recs = [outcome.records.get(p.run_id, {"status": "missing"}) for p in resolved]
        return [recs[i * len(arms):(i + 1) * len(arms)] for i in range(len(candidates))]

    def cost(self, per_arm: list) -> tuple[float, bool]:
        """(cost, meets every limit on every arm)."""
        p = self.problem
        values, penalty, feasible = [], 0.0, True
        for rec in per_arm:
            if rec.get("status") != "completed":
                penalty += PENALTY
                feasible = False
                continue
            v = _metric(rec, p.objective)
            if not math.isfinite(v):
                penalty += PENALTY  # never settles within the run
                feasible = False
                v = _metric(rec, "move_end_time") if math.isfinite(_metric(rec, "move_end_time")) else 0.0
            values.append(v)
            for name, limit in p.constraints.items():
                metrics = rec.get("metrics") or {}
                if name not in metrics:  # a misspelt limit would make every candidate infeasible (exit 3)
                    given = as_given(p.named("constraints", name), limit, shown=f"{limit:g}")
                    raise _UnknownLimit(f"{given}: {name!r} is not a metric of these runs: "
                                        f"must be one of {', '.join(sorted(k for k, v in metrics.items() if _is_number(v)))}")
                excess = _metric(rec, name) / limit - 1.0
                if not excess <= 0:
                    penalty += PENALTY * (excess if math.isfinite(excess) else 1.0)
                    feasible = False
        if not values:
            return PENALTY * (1 + penalty), False
        agg = max(values) if p.robust == "worst" else float(np.mean(values))
        return agg + penalty, feasible

    def __call__(self, X) -> np.ndarray:
        """Vectorised cost: X (n_parameters, S) -> (S,), as differential_evolution(vectorized=True) calls it."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[0] != len(self.keys):
            X = X.T
        candidates = [self.values(X[:, s]) for s in range(X.shape[1])]
        out = []
        for c, per_arm in zip(candidates, self.records(candidates, self.problem.arms)):
            cost, feasible = self.cost(per_arm)
            self.history.append((c, cost, feasible, per_arm))
            out.append(cost)
        return np.array(out)


def _front(history, effort_metric=None) -> list:
    """Non-dominated (objective, peak effort) pairs of the feasible candidates (the worst arm's peak effort:
    ``effort_metric``, default the first input's)."""
    points = []
    for c, cost, feasible, per_arm in history:
        if not feasible:
            continue
        effort = max((_metric(r, effort_metric) if effort_metric else _peak_effort(r)) for r in per_arm)
        points.append((cost, effort, c))
    points.sort(key=lambda p: (p[1], p[0]))
    front, best = [], math.inf
    for cost, effort, c in points:
        if cost < best:
            front.append({"objective": cost, "peak_effort": effort, **c})
            best = cost
    return front


def _optimise(evaluator, bounds, base, method: str, budget: int, seed: int) -> None:
    """Run the optimiser ``method`` over ``bounds`` with ``evaluator`` (its history keeps every candidate)."""
    from scipy.optimize import differential_evolution, minimize

    if method == "differential-evolution":
        dim = len(bounds)
        # SciPy's population is max(5, popsize·dim) members, evaluated once and then once per generation: the
        # budget is an upper bound on the candidates (it allowed 10 for --budget 4)
        popsize = min(max(4, min(15, budget // (3 * dim) or 1)), budget // dim)
        members = max(5, popsize * dim)
        generations = budget // members - 1
        differential_evolution(evaluator, bounds, popsize=popsize, maxiter=generations, seed=seed, polish=False,
                               vectorized=True, updating="deferred", init="latinhypercube",
                               tol=0.0)
    else:
        x0 = []
        for key, (lo, hi) in zip(evaluator.keys, bounds):
            value = _current(base, key)
            x0.append(min(max(value, lo), hi) if value is not None else 0.5 * (lo + hi))
        minimize(lambda x: float(evaluator(np.clip(x, [b[0] for b in bounds], [b[1] for b in bounds])[:, None])[0]),
                 x0, method="Nelder-Mead", options={"maxfev": budget, "xatol": 1e-3, "fatol": 1e-4})


def check_limits(problem: TuneProblem, config) -> None:
    """The limits of ``problem`` checked against the metrics its runs will have, before any run: a limit on a
    metric the runs do not have could never be met (every candidate infeasible, exit 3 after the whole budget);
    it was found only at the first completed run, after a batch of runs.

    Parameters
    ----------
    problem : TuneProblem
        Its ``constraints`` {metric: largest value} (their values are checked by the problem itself).
    config : flexarm.parameters.RunConfig
        The scenario with the problem's overrides: its plant's coordinates and inputs name the metrics
        (:func:`flexarm.analysis.metrics.metric_names`).

    Raises
    ------
    flexarm.errors.ParameterError
        A limit naming no metric of the runs: the limit as given, the closest metric
        (:func:`flexarm.parameters.unknown_key_message`) and the metrics there are.
    """
    from ..analysis.metrics import metric_names
    from ..parameters import unknown_key_message
    from ..plants import build_plant

    if all(name in OBJECTIVES for name in problem.constraints):
        return  # (every objective is a metric of every plant's runs: no plant built)
    plant = build_plant(config)
    names = metric_names(plant.coordinate_labels, plant.input_names)
    for name, limit in problem.constraints.items():
        if name not in names:
            named = problem.named("constraints", str(name))
            given = as_given(named, limit, shown=f"{limit:g}" if named.startswith("--") else None)
            raise ParameterError(f"{given}: {unknown_key_message(str(name), names, noun='metric', top_level=False)}"
                                 f" (the metrics of these runs: {', '.join(names)})")


def check_method(method: str, budget: int, *, names: tuple[str, str] = ("method", "budget")) -> int:
    """``method`` (one of :data:`METHODS`) and ``budget`` (candidates evaluated at most) checked together, without
    running anything: the budget, an int.

    ``names``: how the caller gave the two, for the messages: the keywords (``budget = 4 is out of range``) by
    default; ``flexarm tune`` passes its options ``("--method", "--budget")`` (``--budget 4``).

    Raises
    ------
    flexarm.errors.ParameterError
        An unknown method, a budget above a sweep's most points (1,000,000) or below 4 (Nelder-Mead), 5 (SciPy's
        smallest population) for differential evolution.
    """
    method_name, budget_name = names
    if method not in METHODS:
        raise ParameterError(f"{as_given(method_name, method)} is out of range: must be 'differential-evolution' or "
                             "'nelder-mead'")
    from ..sweep.values import MAX_POINTS

    # (at most a sweep's points: --budget 99999999999999999999 ran generation after generation, without end) and at
    # least one population of differential evolution (--budget 0 said ">= 4", then --budget 4 ">= 5")
    de = method == "differential-evolution"
    other = f"{method_name} nelder-mead" if method_name.startswith("--") else f"{method_name}='nelder-mead'"
    return int(check_real(budget_name, budget, lo=5 if de else 4, hi=MAX_POINTS, integer=True,
                          what="candidates evaluated at most" + (
                              f"; differential evolution's: 5 at least, SciPy's smallest population, or use {other}"
                              if de else "")))


#: The largest seed SciPy's optimisers take (they seed NumPy's legacy Mersenne Twister: 0 ... 2**32 - 1).
SEED_MAX = 2**32 - 1


def check_seed(seed: int, name: str = "seed") -> int:
    """The optimiser's seed checked before any run: an int in [0, :data:`SEED_MAX`].

    Parameters
    ----------
    seed : int
        The seed of differential evolution's population (Nelder–Mead draws nothing).
    name : str
        How the caller gave it, for the message: the keyword by default, ``"--seed"`` for ``flexarm tune``.

    Returns
    -------
    int
        The seed.

    Raises
    ------
    flexarm.errors.ParameterError
        Not an integer in [0, 2**32 - 1] (NumPy's ValueError from inside SciPy was a traceback).
    """
    return int(check_real(name, seed, lo=0, hi=SEED_MAX, integer=True, what="seed of the optimiser"))


#: The record of the files :func:`tune` writes into its folder as one set (:func:`flexarm.fileio.written_together`).
TUNE_RECORD = ".flexarm-tune.json"
#: The files of that set (the runs of each batch, evaluations/batchNNNN, are the sweeps' own).
TUNE_FILES = ("tuned.toml", "front.csv", "tune.json")


def tune(problem: TuneProblem, out, method: str = "differential-evolution", budget: int = 60, jobs=None,
         scheduler=None, seed: int = 0, output_step: float = 0.002, connect_timeout: float = 10.0, *,
         engine: Engine | None = None,
         engine_names: tuple[str, str, str] = ("scheduler", "jobs", "connect_timeout"),
         out_name: str = "out") -> TuneResult:
    """Tune ``problem`` (module docstring); writes ``out/tuned.toml``, ``out/front.csv``, ``out/tune.json``.

    The three land as one set at the end (:func:`flexarm.fileio.written_together`, record :data:`TUNE_RECORD`):
    a file of the user's of one of their names in ``out`` (or one edited since flexarm wrote it) is refused,
    ParameterError, before any run.

    ``budget``: candidates evaluated at most (each on every arm); ``method``: "differential-evolution" or
    "nelder-mead"; ``jobs``/``scheduler``: the sweep engine's workers (local processes, or Dask);
    ``connect_timeout``: seconds to wait for a Dask scheduler (its connection, its handshake, its first worker),
    > 0, default 10: a scheduler's address that does not answer within it is refused before any run
    (:class:`~flexarm.sweep.SweepError`).  ``engine``: instead of ``jobs``/``scheduler``, an engine the caller
    made (:func:`flexarm.sweep.make_engine`, with its own connect timeout) and perhaps checked already
    (``flexarm tune`` does, before it announces the tuning: its scheduler is contacted once); every generation's
    sweep starts and closes it.
    ``engine_names``: how the caller gave the scheduler, the jobs and ``connect_timeout``, for the engine's
    messages (:func:`flexarm.sweep.make_engine`'s ``names``; the keywords by default).  ``out_name``: how the
    caller gave ``out``, for the refusals of its files and its sweeps' folders (``… or choose another out``): the
    keyword by default; ``flexarm tune`` passes ``"--out"``.
    """
    from ..fileio import atomic_write_text, check_set_files, written_together
    from ..parameters import parameter_text, parameter_unit
    from ..parameters.config import NAME_LENGTH
    from ..parameters.toml_file import config_toml
    from ..scenarios import load_scenario
    from ..sweep import checked_engine

    budget = check_method(method, budget)
    seed = check_seed(seed)
    connect_timeout = check_real(engine_names[2], connect_timeout, lo=0.0, lo_open=True,
                                 what="seconds to wait for the Dask scheduler and its first worker")
    out = Path(out)
    check_set_files(out, TUNE_RECORD, TUNE_FILES, what=out_name)  # a file of the user's of an output's name
    base = load_scenario(problem.scenario, problem.overrides)  # bad keys fail here, before any run
    check_limits(problem, base)
    # a scheduler's address that does not answer is refused here, before any run: inside SciPy's optimiser the
    # engine's SweepError (a ValueError) became its RuntimeError about the map-like callable
    engine = checked_engine(engine, scheduler, jobs, connect_timeout, names=engine_names)
    evaluator = _Evaluator(problem, out / "evaluations", engine, output_step, out_name=out_name)
    bounds = [tuple(map(float, problem.parameters[k])) for k in evaluator.keys]
    try:
        _optimise(evaluator, bounds, base, method, budget, seed)
    except _UnknownLimit as exc:
        raise ParameterError(str(exc)) from None
    best = min(evaluator.history, key=lambda h: h[1])
    params, value, feasible, per_arm = best
    check = []
    if problem.check_arms:
        for arm, rec in zip(problem.check_arms, evaluator.records([params], problem.check_arms)[0]):
            check.append(_arm_row(arm, rec, problem))
    rows = [_arm_row(arm, rec, problem) for arm, rec in zip(problem.arms, per_arm)]
    effort_metric = next((k for k in problem.constraints if k.startswith("peak_")), None)
    front = _front(evaluator.history, effort_metric)
    tuned = load_scenario(problem.scenario, [*problem.overrides, *(f"{k}={v!r}" for k, v in params.items())])
    if len(f"{tuned.name}-tuned") <= NAME_LENGTH:  # its own default folder, not the scenario's results/<name>
        tuned = replace(tuned, name=f"{tuned.name}-tuned")
    # its own description: the scenario's would state the untuned gains (fast's 'omega = 20, 20, 40 rad/s')
    chosen = ", ".join(parameter_text(k, v) for k, v in params.items())  # (each with its unit)
    tuned = replace(tuned, description=f"'{problem.scenario}' with the values flexarm tune chose for "
                                       f"{problem.objective}: {chosen}"[:1000])
    completed = [rec for h in evaluator.history for rec in h[3] if rec.get("status") == "completed"]
    reached = not completed or any(math.isfinite(_metric(rec, problem.objective)) for rec in completed)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"toml": out / "tuned.toml", "front": out / "front.csv", "json": out / "tune.json"}
    toml_text = config_toml(tuned, header=f"flexarm tune of '{problem.scenario}': "
                                          f"{problem.objective} ({problem.robust} over {len(problem.arms)} "
                                          f"arm{'' if len(problem.arms) == 1 else 's'}) "
                                          + (f"= {value:.6g}" if reached else "never reached (inf)")
                                          + ("" if feasible else " (limits NOT met)"))
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([f"{problem.objective}", effort_metric or "peak_effort", *evaluator.keys])
    for row in front:
        writer.writerow([repr(row["objective"]), repr(row["peak_effort"]), *(repr(row[k]) for k in evaluator.keys)])
    message = "" if feasible else ("no candidate met every limit on every arm: the best is the least violating "
                                   "(raise the budget, widen the ranges or relax the limits)")
    if not reached:
        # (the cost is then the penalty alone, 1000, which read as a settling time; and no limit was to blame)
        message = (f"{problem.objective} is never reached within the runs' horizon solver.t_end = "
                   f"{base.solver.t_end:g} s, on any candidate or arm: lengthen it "
                   f"({override_given(problem.named('overrides'), 'solver.t_end=...')}) or "
                   "widen the ranges")
    result = TuneResult(best=params, best_value=float(value), feasible=bool(feasible), per_arm=rows, check=check,
                        front=front, evaluations=len(evaluator.history), runs=evaluator.runs,
                        paths={k: str(v) for k, v in paths.items()}, message=message)
    report = {"scenario": str(problem.scenario), "objective": problem.objective, "robust": problem.robust,
              "parameters": {k: list(v) for k, v in problem.parameters.items()}, "constraints": problem.constraints,
              "arms": problem.arms, "method": method, "budget": budget, **result.to_dict(),
              # (and the tuned parameters': best's "servo.omega_phi": 49.7 said neither rad/s nor Hz)
              "units": {"tip_settling_time_band": "s", "residual_peak_tip": "m", "peak_effort": "N or N·m",
                        **{k: parameter_unit(k) for k in problem.parameters}}}
    # the three files as one set: a Ctrl-C between them left the new tuned.toml beside an earlier tune's tune.json
    # and front.csv in a folder tuned before, each saying another best; the record lets the next tune replace
    # only the files it wrote (a tuned.toml of the user's, or one edited since, is refused)
    with written_together(out, record=TUNE_RECORD):
        atomic_write_text(paths["toml"], toml_text)
        atomic_write_text(paths["front"], buf.getvalue())
        atomic_write_text(paths["json"], json.dumps(jsonable(report), indent=2) + "\n")
    return result


def _arm_row(arm: dict, rec: dict, problem: TuneProblem) -> dict:
    row = {"arm": dict(arm), "status": rec.get("status", "missing"),
           problem.objective: _metric(rec, problem.objective)}
    for name, limit in problem.constraints.items():
        row[name] = _metric(rec, name)
    row["meets"] = bool(row["status"] == "completed" and math.isfinite(row[problem.objective]) and all(
        row[name] <= limit for name, limit in problem.constraints.items()))
    return row


def _current(config, key: str):
    """The configuration's value of a dotted key (None if it has none that is a number)."""
    obj = config
    for part in key.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            return None
    try:
        return float(obj)
    except (TypeError, ValueError):
        return None
