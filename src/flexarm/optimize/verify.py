"""A plan checked by simulation: the planned efforts replayed by flexarm's own integrator, not by the
optimiser's discretisation.

:func:`verify_plan` runs the plan's replay configuration (``plan.toml``: the planned reference as a table, the
planned efforts as feed-forward, ``controller.type = "open-loop"``, or a feedback controller on top) through
:func:`flexarm.runner.run` and measures what the plan promised:

residual tip vibration (m)
    The payload's deflection (``tip_V``, ``tip_W``; the vibration the bound is about) after the move, t ≥ T,
    about its mean over the window [T, T + settle]: the largest |d(t)|, d = (V − V̄, W − W̄).  For the
    two-mass model, x2 − x1 (the spring's stretch).
efforts
    The largest |effort| per input over the run, and whether each stays within the plan's limits.
goal
    The joints' errors at the end of the window (m, rad).

:func:`plan_and_verify` plans, writes the plan folder, verifies, and when a residual bound is requested and
the simulation leaves more, plans again on a grid twice as fine (``refinements`` times at most): the
discretisation damps bending modes it does not resolve, and only the simulation shows what they do.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ParameterError, as_given
from ..results import jsonable

__all__ = ["Verification", "verify_plan", "plan_and_verify", "residual_after", "VERIFY_OUTPUT_STEP"]

#: Output grid of the verification runs, s (resolves bending up to ~600 rad/s at 10 samples per period).
VERIFY_OUTPUT_STEP = 0.001


@dataclass
class Verification:
    """What the simulation of a plan showed (SI units); ``passed`` whether it met the plan's promises."""

    controller: str
    T: float
    residual: float
    residual_bound: float | None
    peak_efforts: dict
    limits: dict
    final_errors: dict
    status: str
    backend: str
    window_s: float
    passed: bool
    reasons: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"controller": self.controller, "duration_s": self.T, "residual_m": self.residual,
                "residual_bound_m": self.residual_bound, "peak_efforts": self.peak_efforts,
                "limits": self.limits, "final_errors": self.final_errors, "run_status": self.status,
                "backend": self.backend, "window_s": self.window_s, "passed": self.passed,
                "reasons": list(self.reasons)}

    def line(self) -> str:
        bound = f" (bound {1e3 * self.residual_bound:.4g} mm)" if self.residual_bound is not None else ""
        efforts = ", ".join(f"{k} {v:.4g}/{self.limits.get(k, math.inf):g}" for k, v in self.peak_efforts.items())
        verdict = "met" if self.passed else "NOT met: " + "; ".join(self.reasons)
        return (f"simulated by flexarm ({self.controller}, {self.backend}): residual tip vibration "
                f"{1e3 * self.residual:.4g} mm{bound} over {self.window_s:g} s after T; peak efforts {efforts}; "
                f"{verdict}")


def residual_after(result, T: float, window: float) -> float:
    """The largest |deflection − its mean| over [T, T + window] (m): the payload's (tip_V, tip_W) for the arm,
    x2 − x1 for the two-mass model."""
    t = np.asarray(result.t)
    late = (t >= T - 1e-12) & (t <= T + window + 1e-12)
    if late.sum() < 2:
        return math.nan
    if "tip_V" in result.columns:
        d = np.stack([np.asarray(result["tip_V"])[late], np.asarray(result["tip_W"])[late]])
    else:
        d = (np.asarray(result["x2"]) - np.asarray(result["x1"]))[late][None, :]
    d = d - d.mean(axis=1, keepdims=True)
    return float(np.sqrt((d**2).sum(axis=0)).max())


def settle_window(plan) -> float:
    """How long after the move the residual is watched, s: ten periods of the lowest flexible mode at the goal,
    at least 1 s."""
    w = plan.shaped_frequency
    return max(1.0, 10 * 2 * math.pi / w) if w > 0 else 1.0


def verify_plan(plan, folder, controller: str = "open-loop", overrides=(), output_step: float = VERIFY_OUTPUT_STEP,
                window: float | None = None, *, name: str = "controller") -> Verification:
    """Simulate the plan written in ``folder`` (:meth:`flexarm.trajectory.Plan.write`) with ``controller``
    (``"open-loop"``: the efforts alone; ``"servo"``, ``"lqr"``, …: that feedback on top) and measure it.

    ``name``: how the caller gave ``controller``, for the message refusing a feedback controller on a plan whose
    run replays no reference: the keyword (``controller = 'servo': ...``) by default; :func:`plan_and_verify`
    passes its ``controllers[i]``, ``flexarm plan`` its option (``--verify servo: ...``)."""
    from ..parameters.loading import apply_overrides
    from ..runner import run

    if controller != "open-loop" and not plan.model.feedback_replay:
        raise ParameterError(f"{as_given(name, controller, quoted=False)}: a run of the {plan.model.kind} model has "
                             "no reference table, so a feedback controller would track the step to the goal, not the plan: verify "
                             "it open-loop")
    window = settle_window(plan) if window is None else float(window)
    config = apply_overrides(plan.config, plan.replay_overrides(folder) + [
        f"controller.type={json.dumps(controller)}", f"solver.t_end={plan.T + window!r}",
        f"solver.output_step={output_step!r}", *overrides])
    result = run(config)
    residual = residual_after(result, plan.T, window)
    peaks = {name: float(np.abs(np.asarray(result[name])).max()) for name in plan.limits if name in result.columns}
    errors = {}
    for name, goal in plan.goal.items():
        if name in result.columns:
            errors[name] = float(np.asarray(result[name])[-1] - goal)
    reasons = []
    if result.status != "completed":
        reasons.append(f"the run {result.status}: {result.message}")
    if plan.residual_bound is not None and not residual <= plan.residual_bound:
        reasons.append(f"residual {1e3 * residual:.4g} mm > bound {1e3 * plan.residual_bound:.4g} mm")
    # IPOPT may step over a bound by its relaxation (1e-8 relative); a replay with the limits set clips there
    over = [k for k, v in peaks.items() if v > plan.limits[k] * (1 + 1e-6)]
    if over:
        reasons.append("efforts beyond their limits: " + ", ".join(over))
    return Verification(controller=controller, T=plan.T, residual=residual, residual_bound=plan.residual_bound,
                        peak_efforts=peaks, limits=dict(plan.limits), final_errors=errors, status=result.status,
                        backend=str(result.solver_stats.get("backend", "")), window_s=window,
                        passed=not reasons, reasons=reasons)


def plan_and_verify(config, request, folder, refinements: int = 1, controllers=("open-loop",), verbose=False,
                    progress=None, *, name: str = "controllers"):
    """Plan ``request`` on ``config``, write it to ``folder``, verify it by simulation with each of
    ``controllers``; with a residual bound the simulation does not confirm, plan again with twice the
    intervals (at most ``refinements`` times), from the plan it refines.  Returns (plan, verifications, history); the plan report
    (``plan.json``) gets the verifications and the history of the attempts.

    ``name``: how the caller gave ``controllers``, for the messages: the keyword (a controller refused is
    ``controllers[1] = 'servo'``) by default; ``flexarm plan`` passes its option ``"--verify"`` (``--verify
    servo``).

    Raises
    ------
    ParameterError, PlanningFailed
        As :func:`flexarm.trajectory.plan_motion` (a PlanningFailed's plan is written first, marked failed).
    """
    controllers = tuple(controllers)
    if not controllers:  # (was an IndexError after the plan had been written: checks[0])
        raise ParameterError(f"{name} = () is empty: give at least one controller to verify the plan with (e.g. "
                             "'open-loop'); flexarm.trajectory.plan_motion plans without simulating")
    from ..trajectory import PlanningFailed, plan_motion
    from ..trajectory.plan import DEFAULT_INTERVALS

    folder = Path(folder)
    history = []
    attempt = request
    previous = None
    while True:
        try:
            # a re-plan starts from the plan it refines (its grid twice as fine), not from the S-curve again
            plan = plan_motion(config, attempt, verbose=verbose, warm=previous)
        except PlanningFailed as exc:
            exc.plan.write(folder)
            _annotate(folder, [], history)
            raise
        paths = plan.write(folder)
        checks = [verify_plan(plan, folder, c, name=name if name.startswith("--") else f"{name}[{i}]")
                  for i, c in enumerate(controllers)]
        intervals = attempt.intervals or DEFAULT_INTERVALS[plan.model.kind]
        history.append({"intervals": intervals, "duration_s": plan.T, "cpu_time_s": plan.solution.cpu_time_s,
                        "simulated_residual_m": checks[0].residual, "passed": checks[0].passed})
        if progress is not None:
            progress(plan, checks)
        confirmed = plan.residual_bound is None or checks[0].residual <= plan.residual_bound
        if confirmed or len(history) > refinements:
            break
        attempt = attempt.with_changes(intervals=2 * intervals)
        previous = plan
    _annotate(folder, checks, history)
    return plan, checks, history, paths


def _annotate(folder: Path, checks, history) -> None:
    """Add the verifications and the attempts to the plan report."""
    from ..fileio import atomic_write_text, written_together
    from ..trajectory.plan import PLAN_RECORD

    path = Path(folder) / "plan.json"
    try:
        report = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return
    report["verification"] = [c.to_dict() for c in checks]
    report["attempts"] = history
    # in the plan's set, recorded as its plan.json (outside it, the next plan refused plan.json as changed since
    # flexarm wrote it); the set's other files stay as they are (replaces=False)
    with written_together(folder, record=PLAN_RECORD, replaces=False):
        atomic_write_text(path, json.dumps(jsonable(report), indent=2) + "\n")
