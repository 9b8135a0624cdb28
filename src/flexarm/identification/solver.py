"""The fit: weighted nonlinear least squares of simulated minus measured, all experiments jointly.

The residual vector stacks, experiment after experiment and channel after channel, √w (simulated −
measured)/σ at every sample in the window (:class:`~flexarm.identification.experiment.Experiment`); its
half sum of squares is the cost, χ²/2 when σ is the noise.  :func:`scipy.optimize.least_squares` minimises it
(trust-region reflective, inside the bounds; ``loss`` other than ``linear`` makes it robust to outliers beyond
``f_scale`` noise standard deviations).

The Jacobian is by forward differences: one run per parameter and experiment at x + h_j e_j, h_j = step ·
typical_j (step 1e-4: the runs are accurate to ~1e-8 relative, so the difference keeps four digits), all of
them in one batch through the sweep engine (:mod:`.runs`), in parallel where workers are available.  (Forward
sensitivities would need the derivative of the generated equations with respect to each parameter, which
flexarm does not derive; a batch of perturbed runs is what the engine runs fastest.)

A least-squares fit of an oscillating response can settle in a wrong valley (a frequency off by a whole
cycle over the record).  The fit therefore starts from the data where it can (:mod:`.start`) and then judges
its own result: if the residual stays above ``landscape_threshold`` times the noise, known or estimated from
the data alone, the landscape is not trusted and a global stage runs: a Latin hypercube of points over the
bounds (log-spaced for positive bounds a decade apart), their costs in one parallel batch, local fits from the
best few; the best of all fits wins.  ``starts = N`` always does this with N fits, ``starts = 1`` never.
What was done, and why, is :attr:`FitOutcome.strategy`.

Channels whose noise is to be estimated start with the noise estimated from the data alone and, after the
fit, take the rms of their residual; the fit then continues from its optimum with these weights.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from .runs import RunFailed

__all__ = ["FitFailed", "FitOutcome", "Problem", "fit"]


class FitFailed(Exception):
    """The fit could not go on (a run failed where no other point could replace it); the message says why."""


@dataclass
class _Point:
    """An evaluated point: per experiment its configuration, result and residuals (SI)."""

    x: np.ndarray
    configs: list
    results: list
    residuals: list


@dataclass
class LocalFit:
    """One local fit: its start, end, cost, evaluations and SciPy's status."""

    start: np.ndarray
    x: np.ndarray
    cost: float
    evaluations: int
    iterations: int
    status: int
    message: str

    def to_dict(self, names) -> dict:
        return {"start": dict(zip(names, map(float, self.start))), "end": dict(zip(names, map(float, self.x))),
                "cost": float(self.cost), "evaluations": int(self.evaluations), "iterations": int(self.iterations),
                "status": int(self.status), "message": self.message}


class Problem:
    """The least-squares problem of a set of experiments: residual vector and Jacobian at parameter values.

    Parameters
    ----------
    experiments : list of Experiment
    parameters : sequence of ParameterSpec
    runs : flexarm.identification.runs.RunBatches
    options : flexarm.identification.spec.FitOptions
    parallel_jacobian : bool
        Send each Jacobian's runs to the engine's workers.
    """

    def __init__(self, experiments, parameters, runs, options, parallel_jacobian: bool):
        self.experiments = list(experiments)
        self.parameters = tuple(parameters)
        self.names = [p.name for p in self.parameters]
        self.lower = np.array([p.lower for p in self.parameters])
        self.upper = np.array([p.upper for p in self.parameters])
        self.runs = runs
        self.options = options
        self.parallel_jacobian = parallel_jacobian
        self.size = sum(e.size for e in self.experiments)
        self._points: dict = {}
        self._order: list = []
        self._jacobians: dict = {}
        self.weights_version = 0
        self.history: list = []  # one entry per iteration (Jacobian evaluation): cost and values
        self.failures: list = []
        self.evaluations = 0
        self.jacobian_evaluations = 0
        self.best = None  # the lowest-cost point so far
        self.scale = None
        self.progress = None  # called with a line of text at every iteration

    # ------------------------------------------------------------------ points
    @staticmethod
    def _key(x) -> bytes:
        return np.asarray(x, dtype=float).tobytes()

    def _configs(self, x) -> list:
        return [e.config(x) for e in self.experiments]

    def _remember(self, point: _Point) -> None:
        key = self._key(point.x)
        self._points[key] = point
        self._order.append(key)
        while len(self._order) > 8:
            self._points.pop(self._order.pop(0), None)

    def point(self, x, parallel: bool = False) -> _Point:
        """The runs of every experiment at ``x`` (cached), residuals in SI.

        Raises
        ------
        RunFailed, ParameterError
            If a run fails, or ``x`` makes a configuration invalid.
        """
        x = np.asarray(x, dtype=float)
        hit = self._points.get(self._key(x))
        if hit is not None:
            return hit
        configs = self._configs(x)
        labels = [f"experiment {e.name!r} at {self.describe(x)}" for e in self.experiments]
        results = self.runs.run(configs, parallel=parallel and len(configs) > 1, labels=labels)
        self.evaluations += 1
        point = _Point(x.copy(), configs, results,
                       [e.residuals(r, c) for e, r, c in zip(self.experiments, results, configs)])
        self._remember(point)
        return point

    def vector(self, point: _Point) -> np.ndarray:
        """The weighted residual vector of ``point`` under the current noise weights."""
        return np.concatenate([e.weighted(res) for e, res in zip(self.experiments, point.residuals)])

    def cost(self, point: _Point) -> float:
        v = self.vector(point)
        return 0.5 * float(v @ v)

    def describe(self, x) -> str:
        return ", ".join(f"{n} = {float(v):.6g}" for n, v in zip(self.names, x))

    # ------------------------------------------------------------------ what least_squares calls
    def fun(self, x) -> np.ndarray:
        try:
            point = self.point(x)
        except (RunFailed, ParameterError) as exc:
            self.failures.append(str(exc))
            if self.best is None:
                raise FitFailed(f"the first run of the fit failed: {exc}") from None
            # a failed trial point: a finite residual far above the best, so the trust region shrinks
            v = self.vector(self.best)
            return 10.0 * (np.abs(v) + 1.0)
        if self.best is None or self.cost(point) < self.cost(self.best):
            self.best = point
        return self.vector(point)

    def steps(self, x) -> np.ndarray:
        """Forward-difference steps h_j = step · typical_j, towards the inside of the bounds."""
        h = self.options.step * self.scale
        x = np.asarray(x, dtype=float)
        return np.where(x + h > self.upper, -h, h)

    def jacobian(self, x, record: bool = True) -> np.ndarray:
        """d(residual vector)/dx at ``x`` (N × p), by forward differences in one batch of runs."""
        x = np.asarray(x, dtype=float)
        key = (self._key(x), self.weights_version)
        if key in self._jacobians:
            return self._jacobians[key]
        base = self.point(x)
        f0 = self.vector(base)
        h = self.steps(x)
        trials = []
        for j in range(x.size):
            xj = x.copy()
            xj[j] += h[j]
            trials.append(xj)
        configs, labels = [], []
        for j, xj in enumerate(trials):
            for e in self.experiments:
                configs.append(e.config(xj))
                labels.append(f"experiment {e.name!r}, {self.names[j]} perturbed by {h[j]:.3g}")
        results = self.runs.run(configs, parallel=self.parallel_jacobian, labels=labels, strict=False)
        J = np.empty((f0.size, x.size))
        ne = len(self.experiments)
        for j, xj in enumerate(trials):
            chunk = results[j * ne:(j + 1) * ne]
            cfgs = configs[j * ne:(j + 1) * ne]
            if any(r is None for r in chunk):  # the other side, once
                xj = x.copy()
                xj[j] -= h[j]
                h[j] = -h[j]
                cfgs = [e.config(xj) for e in self.experiments]
                chunk = self.runs.run(cfgs, parallel=False, labels=[f"experiment {e.name!r}, {self.names[j]} "
                                                                      f"perturbed by {h[j]:.3g}"
                                                                      for e in self.experiments])
            point = _Point(xj, cfgs, chunk, [e.residuals(r, c) for e, r, c in zip(self.experiments, chunk, cfgs)])
            J[:, j] = (self.vector(point) - f0) / h[j]
        self.jacobian_evaluations += 1
        self._jacobians = {key: J}
        if record:
            self.history.append({"iteration": len(self.history), "cost": 0.5 * float(f0 @ f0),
                                 "values": dict(zip(self.names, map(float, x))), "runs": self.runs.runs})
            if self.progress is not None:
                self.progress(f"iteration {len(self.history)}: cost {0.5 * float(f0 @ f0):.6g} at {self.describe(x)} "
                              f"({self.runs.runs} runs)")
        return J

    def set_noise_changed(self) -> None:
        """The noise weights changed: cached Jacobians are stale."""
        self.weights_version += 1
        self._jacobians = {}


# --------------------------------------------------------------------------------------------- the stages


def _interior(x, lower, upper) -> np.ndarray:
    """``x`` moved just inside the bounds (least_squares starts strictly feasible)."""
    span = upper - lower
    return np.clip(x, lower + 1e-10 * span, upper - 1e-10 * span)


def local_fit(problem: Problem, x0) -> LocalFit:
    """One trust-region-reflective least-squares fit from ``x0``."""
    from scipy.optimize import least_squares

    x0 = _interior(np.asarray(x0, dtype=float), problem.lower, problem.upper)
    evaluations, iterations = problem.evaluations, problem.jacobian_evaluations
    o = problem.options
    # in the parameters' own scales (u = x / typical): SciPy's step tolerance compares |Δx| with |x| as a whole,
    # which in SI units would stop a damping ratio of 0.02 beside an EI of 1000 long before it converged
    scale = problem.scale
    res = least_squares(lambda u: problem.fun(u * scale), x0 / scale, jac=lambda u: problem.jacobian(u * scale) * scale,
                        bounds=(problem.lower / scale, problem.upper / scale), method="trf", loss=o.loss,
                        f_scale=o.f_scale, max_nfev=o.max_evaluations)
    x = np.clip(np.asarray(res.x, dtype=float) * scale, problem.lower, problem.upper)
    point = problem.point(x)
    return LocalFit(start=x0, x=x, cost=problem.cost(point),
                    evaluations=problem.evaluations - evaluations, iterations=problem.jacobian_evaluations - iterations,
                    status=int(res.status), message=str(res.message))


def _sample(problem: Problem, count: int, seed: int) -> np.ndarray:
    """``count`` Latin-hypercube points in the bounds (log-spaced for positive bounds a decade or more apart)."""
    from scipy.stats import qmc

    u = qmc.LatinHypercube(d=len(problem.names), seed=seed).random(count)
    lo, hi = problem.lower, problem.upper
    log = (lo > 0) & (hi / np.where(lo > 0, lo, 1.0) >= 10)
    out = lo + u * (hi - lo)
    if np.any(log):
        out[:, log] = np.exp(np.log(lo[log]) + u[:, log] * (np.log(hi[log]) - np.log(lo[log])))
    return out


def global_stage(problem: Problem, count: int, seed: int) -> list:
    """The costs of ``count`` sampled points, computed in one parallel batch: [(cost, x)], lowest first
    (points whose run failed are left out)."""
    points = _sample(problem, count, seed)
    configs, owners = [], []
    for k, x in enumerate(points):
        try:
            cfgs = [e.config(x) for e in problem.experiments]
        except ParameterError:
            continue
        configs += cfgs
        owners += [k] * len(cfgs)
    results = problem.runs.run(configs, parallel=True, strict=False,
                               labels=[f"global stage point {k + 1}" for k in owners])
    costs: dict = {}
    ne = len(problem.experiments)
    for start in range(0, len(results), ne):
        k = owners[start]
        chunk = results[start:start + ne]
        if any(r is None for r in chunk):
            continue
        point = _Point(points[k], configs[start:start + ne], chunk,
                       [e.residuals(r, c) for e, r, c in zip(problem.experiments, chunk, configs[start:start + ne])])
        costs[k] = problem.cost(point)
    return sorted(((c, points[k]) for k, c in costs.items()), key=lambda item: item[0])


def noise_ratio(problem: Problem, point: _Point) -> float:
    """The largest rms residual of a channel in units of its noise known without the fit: the stated noise, or
    the noise estimated from the data alone (never the fit's own residual)."""
    worst = 0.0
    for e, res in zip(problem.experiments, point.residuals):
        for name in e.channel_names:
            stated = e.data.noise[name]
            sigma = stated if stated is not None else e.noise_estimate[name]
            sigma = sigma if sigma > 0 else e.sigma[name]
            worst = max(worst, math.sqrt(float(np.mean((res[name] / sigma) ** 2))))
    return worst


#: Rounds of noise re-estimation and refit at most.
NOISE_ROUNDS = 4


@dataclass
class FitOutcome:
    """What :func:`fit` found: the values, the cost, every local fit, the strategy, the history."""

    x: np.ndarray
    point: object
    cost: float
    start: np.ndarray
    start_origin: dict
    fits: list
    strategy: dict
    noise_changes: dict = field(default_factory=dict)
    seconds: float = 0.0


def fit(problem: Problem, x0, start_origin: dict, progress=None) -> FitOutcome:
    """Fit from ``x0`` with the strategy of the module docstring."""
    t0 = time.perf_counter()
    say = progress or (lambda text: None)
    problem.progress = progress
    o = problem.options
    problem.scale = np.array([p.typical(v) for p, v in zip(problem.parameters, x0)])
    say(f"local fit from {problem.describe(x0)}")
    fits = [local_fit(problem, x0)]
    best = fits[0]
    ratio = noise_ratio(problem, problem.point(best.x))
    strategy = {"starts_option": o.starts, "first_fit_noise_ratio": ratio, "threshold": o.landscape_threshold}
    wanted = o.starts if isinstance(o.starts, int) else (3 if ratio > o.landscape_threshold else 1)
    if o.starts == "auto" and wanted == 1:
        strategy.update(kind="single start",
                        reason=f"the fit from the start leaves no channel's residual above {ratio:.3g} × its noise "
                               f"(≤ {o.landscape_threshold:g}): nothing suggests a wrong valley, no global stage")
    elif wanted == 1:
        strategy.update(kind="single start", reason="starts = 1: a single local fit, by request")
    else:
        count = o.global_samples or max(16, 8 * len(problem.names))
        why = (f"the fit from the start left a channel's residual at {ratio:.3g} × its noise (> "
               f"{o.landscape_threshold:g})" if o.starts == "auto" else f"starts = {o.starts}")
        say(f"global stage: {count} sampled points ({why})")
        sampled = global_stage(problem, count, o.seed)
        chosen = []
        for cost, x in sampled:
            scaled = (x - problem.lower) / (problem.upper - problem.lower)
            if all(np.max(np.abs(scaled - (c - problem.lower) / (problem.upper - problem.lower))) > 0.05
                   for c in chosen + [best.x]):
                chosen.append(x)
            if len(chosen) >= wanted - 1:
                break
        for x in chosen:
            say(f"local fit from {problem.describe(x)}")
            try:
                fits.append(local_fit(problem, x))
            except FitFailed as exc:
                problem.failures.append(str(exc))
        best = min(fits, key=lambda f: f.cost)
        final_ratio = noise_ratio(problem, problem.point(best.x))
        strategy.update(kind="multi-start", reason=why, global_samples=count, sampled_costs=[c for c, _ in sampled],
                        local_fits=len(fits), best_fit=next(k for k, f in enumerate(fits) if f is best),
                        best_noise_ratio=final_ratio,
                        note=("the best fit is at the noise level" if final_ratio <= o.landscape_threshold else
                              f"the best fit still leaves a channel at {final_ratio:.3g} × its noise: the model "
                              "misses part of the data (or the noise is understated); see the residuals"))
    x = best.x
    changes = {}
    # an estimated noise is the rms residual at the optimum its own weights give: re-estimated and refitted
    # until it holds to 5 % (a fit whose weights move changes the residual it is estimated from)
    for _ in range(NOISE_ROUNDS):
        moved = False
        for e, res in zip(problem.experiments, problem.point(x).residuals):
            for name, (before, after) in e.reestimate_noise(res).items():
                key = f"{e.name}/{name}"
                changes[key] = (changes.get(key, (before, after))[0], after)
                moved |= not math.isclose(before, after, rel_tol=0.05)
        if not moved:
            break
        problem.set_noise_changed()
        say("noise re-estimated from the residual; continuing from the optimum")
        refit = local_fit(problem, x)
        fits.append(refit)
        best = refit
        x = refit.x
    point = problem.point(x)
    return FitOutcome(x=np.asarray(x, dtype=float), point=point, cost=problem.cost(point), start=np.asarray(x0),
                      start_origin=start_origin, fits=fits, strategy=strategy, noise_changes=changes,
                      seconds=time.perf_counter() - t0)
