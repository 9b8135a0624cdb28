"""``solver.method = "auto"``: the rule that picks the compiled Radau IIA or DOP853 for a run.

An explicit method's steps over a horizon are about max(the steps its accuracy needs, the steps its stability
needs), the latter t_end·ρ/c with ρ the closed loop's fastest eigenvalue magnitude and c the method's stability
limit on the negative real axis (:data:`flexarm.integration.STABILITY_LIMITS`: 6.1 for DOP853).  Radau IIA is
A-stable: its steps are its accuracy's only, but at order 5 against DOP853's 8 it needs ~12 times the steps to
resolve a mode the motion excites (the base run: 45 416 steps against 3774), and each step costs a Newton
iteration's evaluations, sometimes a Jacobian (nx evaluations) and LU factors.  So Radau pays only where
DOP853's step is held by its stability, far below what its accuracy would allow: a stiff pole the motion does not
excite (a huge servo damping ratio puts one at 2ζω) or the fastest beam mode under a smooth motion (the
Kane-Ryan-Banerjee spin-up at n >= 4).

The rule (:func:`choose_method`), in this order; it depends only on the problem (the closed loop, its initial
state, the horizon and the tolerances), never on the cache or on timing, so the same input always takes the
same method, and the result of an "auto" run is bit for bit the result of the method it chose:

1. A loop the compiled Radau cannot run (a sampled controller, an event it has no witness for; runs off the
   compiled kernel: :func:`flexarm.runner.run`) takes DOP853, and keeps the stiffness stop.
2. ``stability_steps`` = t_end·ρ/6.1 (ρ at the initial state, as the stiffness stop computes it).  Above
   :data:`~flexarm.parameters.solver.MAX_FORCED_STEPS` DOP853 would be stopped as ``stiff``: Radau.
3. Below :data:`MIN_STABILITY_STEPS` DOP853's stability costs too few steps for Radau to win: DOP853.
4. A DOP853 trial over the window [0, τ], τ = min(t_end, :data:`TRIAL_STABILITY_STEPS`·6.1/ρ) (the time in
   which stability alone needs TRIAL_STABILITY_STEPS steps).  If it takes more than :data:`STABILITY_HELD`
   times those steps, its step is its accuracy's, which Radau cannot undercut: DOP853 (the trial stops there).
5. Otherwise Radau trials over the same window and over its first half.  The estimated costs over the horizon,
   in right-hand-side evaluations: DOP853's, its trial's evaluations times t_end/τ (a step held by stability is
   as long all along); Radau's, its trial's cost (evaluations, its Jacobians' columns included, +
   :data:`RADAU_STEP_COST` per step + :data:`RADAU_LU_COST` per pair of LU factorizations) plus the second half
   of the window's cost per second over the rest of the horizon (its steps lengthen after the start).  Radau
   when its estimate is lower.

The trials are runs of their own (their evaluations are counted in ``solver_stats["method_choice"]``, not in the
run's); the window is the start of the motion, where a servo's step or a stiff transient is, so a motion that
only later excites the modes (a step long after t = 0) is judged by its quiet start.  The calibration
(benchmarks/method_choice.py, docs/performance.md "solver.method = 'auto'") measures both methods on the cases
listed in its docstring (the report's runs, case 1, the spin-up, stiff servos).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..integration import STABILITY_LIMITS
from ..parameters.solver import AUTO_METHOD, MAX_FORCED_STEPS

__all__ = ["AUTO_METHOD", "MIN_STABILITY_STEPS", "RADAU_LU_COST", "RADAU_STEP_COST", "STABILITY_HELD",
           "TRIAL_STABILITY_STEPS", "MethodChoice", "choose_method", "radau_cost"]

#: Below this many stability-bound DOP853 steps over the horizon the rule keeps DOP853 without a trial: the
#: spin-up's smooth motion alone costs Radau ~160 steps (n = 2..6, rtol 1e-4), so Radau cannot be cheaper there.
MIN_STABILITY_STEPS = 200
#: The trial window holds this many stability-bound DOP853 steps (τ = TRIAL_STABILITY_STEPS · 6.1/ρ).
TRIAL_STABILITY_STEPS = 100
#: A DOP853 trial taking more than STABILITY_HELD · TRIAL_STABILITY_STEPS steps is held by its accuracy, not its
#: stability (base: 490 steps in its window, case 1 and n = 4 more; the spin-up 111 at rtol 1e-4, 194 at 1e-8).
STABILITY_HELD = 2.0
#: A Radau step's work beyond its evaluations, in evaluations: the Newton iterations' solves and the step's
#: bookkeeping (~4.2 µs a step at nx = 17 against ~1 µs an evaluation, fitted on base and fast with ζ = 1e4).
RADAU_STEP_COST = 4.0
#: One pair of LU factorizations (the real nx system and the complex one as a real 2nx system), in evaluations
#: (~13 µs at nx = 17, the same fit; at nx = 25 ~41 µs against ~5 µs an evaluation: the weight errs towards DOP853).
RADAU_LU_COST = 13.0


@dataclass
class MethodChoice:
    """What ``solver.method = "auto"`` chose and why (``solver_stats["method_choice"]`` as a dict).

    ``method``: "DOP853" or "Radau"; ``rule``: the step of the rule that decided (``not_compiled``,
    ``radau_unsupported``, ``stiff``, ``stability_small``, ``accuracy_bound``, ``cost``); ``why``: one sentence;
    ``numbers``: ρ (rad/s), the stability-bound steps, the trial window (s) and the trials' counts and costs.
    """

    method: str
    rule: str
    why: str
    numbers: dict = field(default_factory=dict)

    def record(self) -> dict:
        """The choice as JSON values (for ``solver_stats``)."""
        return {"requested": AUTO_METHOD, "method": self.method, "rule": self.rule, "why": self.why,
                **{k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in self.numbers.items()}}


def radau_cost(stats: dict) -> float:
    """A Radau run's cost in right-hand-side evaluations: evaluations (Jacobian columns included) +
    RADAU_STEP_COST per step + RADAU_LU_COST per LU pair."""
    return (float(stats["rhs_evaluations"]) + RADAU_STEP_COST * float(stats["steps"])
            + RADAU_LU_COST * float(stats.get("lu_decompositions", 0)))


def choose_method(*, t_end: float, rho: float, radau_reason: str | None, trial) -> MethodChoice:
    """The method of an "auto" run (the module's rule).

    Parameters
    ----------
    t_end : float
        Horizon, s.
    rho : float
        The closed loop's fastest eigenvalue magnitude at the initial state, rad/s
        (:func:`flexarm.integration.fastest_rate_of`).
    radau_reason : str or None
        Why the compiled Radau cannot run this loop (None: it can).
    trial : callable
        ``trial(method, tau, max_steps=None)`` -> the ``solver_stats`` of a run of this problem with ``method``
        ("DOP853" or "Radau") over [0, tau]; with ``max_steps`` it may stop (``stop_reason`` "trial_steps") once
        past that many steps.

    Returns
    -------
    MethodChoice
    """
    limit = STABILITY_LIMITS["DOP853"]
    if radau_reason is not None:
        return MethodChoice("DOP853", "radau_unsupported", f"the compiled Radau cannot run this loop ({radau_reason})")
    steps = t_end * rho / limit if np.isfinite(rho) else np.inf
    numbers: dict = {"fastest_rad_s": rho, "stability_steps": steps}
    if not steps <= MAX_FORCED_STEPS:
        return MethodChoice("Radau", "stiff", f"DOP853's stability alone needs {steps:.3g} steps (t_end·ρ/{limit:g}, "
                            f"ρ = {rho:.3g} rad/s), more than {MAX_FORCED_STEPS:,}: the stiffness stop", numbers)
    if steps < MIN_STABILITY_STEPS:
        return MethodChoice("DOP853", "stability_small", f"DOP853's stability needs only {steps:.3g} steps "
                            f"(t_end·ρ/{limit:g}, ρ = {rho:.3g} rad/s; < {MIN_STABILITY_STEPS})", numbers)
    tau = min(t_end, TRIAL_STABILITY_STEPS * limit / rho)
    bound = steps * tau / t_end  # the stability-bound steps in the window
    held = STABILITY_HELD * bound
    dop = trial("DOP853", tau, held)  # (it may stop once past ``held`` steps: the answer is known then)
    numbers.update(trial_window_s=tau, trial_stability_steps=bound, dop853_trial_steps=int(dop["steps"]),
                   dop853_trial_cost=int(dop["rhs_evaluations"]))
    if dop.get("stop_reason") != "t_end" or dop["steps"] > held:
        if dop.get("stop_reason") == "trial_steps":
            text = f"took more than {held:.3g} steps by t = {dop['final_time']:.3g} s"
        else:
            ended = "" if dop.get("stop_reason") == "t_end" else f", ended by {dop.get('stop_reason')}"
            text = f"took {dop['steps']} steps{ended}"
        return MethodChoice("DOP853", "accuracy_bound", f"a DOP853 trial over [0, {tau:.3g}] s {text} where its "
                            f"stability needs {bound:.3g}: its step is its accuracy's", numbers)
    # Radau over the window and over its first half: its steps lengthen after the start (a servo's transient, a
    # Jacobian and LU factors at the first step), so its cost beyond the window is the second half's rate
    rad, half = trial("Radau", tau), trial("Radau", 0.5 * tau)
    cost_window, cost_half = radau_cost(rad), radau_cost(half)
    dop_cost = float(dop["rhs_evaluations"]) * t_end / tau
    rad_cost = cost_window + max(cost_window - cost_half, 0.0) * (t_end - tau) / (0.5 * tau)
    numbers.update(radau_trial_steps=int(rad["steps"]), radau_trial_evaluations=int(rad["rhs_evaluations"]),
                   radau_trial_lu=int(rad.get("lu_decompositions", 0)), radau_trial_cost=cost_window,
                   radau_half_window_cost=cost_half, dop853_cost=dop_cost, radau_cost=rad_cost)
    finished = rad.get("stop_reason") == "t_end" and half.get("stop_reason") == "t_end"
    method = "Radau" if finished and rad_cost < dop_cost else "DOP853"
    return MethodChoice(method, "cost", f"over [0, {tau:.3g}] s DOP853 took {dop['steps']} steps, "
                        f"{dop['rhs_evaluations']} evaluations (its stability needs {bound:.3g} steps), Radau "
                        f"{rad['steps']} steps costing {cost_window:.0f} evaluations; over t_end = {t_end:g} s "
                        f"DOP853 ~{dop_cost:.3g}, Radau ~{rad_cost:.3g} evaluations", numbers)
