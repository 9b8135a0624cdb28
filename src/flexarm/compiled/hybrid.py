"""The compiled path's run: the hybrid integration of :mod:`flexarm.integration` driven by the machine-code loop.

:class:`CompiledIntegration` is the compiled driver of :class:`flexarm.integration.HybridIntegration`, as
:class:`~flexarm.integration.ScipyIntegration` is the SciPy one: the same events, sample instants, stop criteria
and failure classification (one diagnosis per failure on both paths: docs/model.md, "Every run ends: stop
criteria"), with the steps taken by the kernel (``_kernel_template.py``).  The kernel integrates a segment (to
t_end or to the next sample instant of a sampled controller) in machine code and returns to Python only

- every ~:data:`~flexarm.compiled.loop.CALL_SECONDS` of wall time (Ctrl-C, ``solver.max_wall_time``, progress),
- when a witness of its event table changed sign in an accepted step (``r_min``, ``singular_mass_matrix``,
  the geometry events, a plant's or controller's :class:`~flexarm.events.LinearEvent`): Python locates and
  handles the crossings on the kernel's dense output, as on the reference path,
- at the end of a segment (a sampled controller's update runs here, in Python: ``controller.update`` with its
  quantization and seeded noise), and at a stop or failure of the kernel (a step-size collapse, a step too
  small for the floating-point spacing, a non-finite step, a right-hand-side check that failed: a failed trial
  stage is retried from the last accepted state with a quarter of the step, as on the reference path).

A run with nothing of this (the report's runs) is one segment: the kernel takes the same steps, evaluations and
samples as before these stops existed (tests/test_kernel_fingerprint.py).
"""

from __future__ import annotations

import time as _time

import numpy as np

from ..integration import (
    MIN_STEP_RATIO,
    STABILITY_LIMITS,
    STEP_COLLAPSE_STEPS,
    HybridIntegration,
    fastest_rate_of,
)
from ..validity import (
    DIVERGED_RELATIVE_DEFLECTION,
    MAX_CONDITION,
    MAX_RELATIVE_DEFLECTION,
    Divergence,
    GeometryPeak,
    SmallDeflection,
)
from ..validity.record import mark_diverged
from . import _layout
from .loop import (
    _TOO_SMALL_STEP,
    CALL_SECONDS,
    FIRST_BUDGET,
    INTEGRATOR,
    PROGRESS_REPORTS,
    PROGRESS_SECONDS,
    SCIPY_STEP_CONTROL,
    AUTO_PAIR,
    STEP_CONTROL,
    VERNER76,
    SAMPLED_STEP_CONTROL,
    CompiledLoop,
)
from ._radau import INTEGRATOR_TEXT as _RADAU_TEXT
from ._radau import RADAU, RadauIntegration, radau_events_reason, radau_unsupported_reason
from .method_choice import AUTO_METHOD, MethodChoice, choose_method
from .packing import kernel_event

#: A sampled run's pair (AUTO_PAIR) is chosen at every PAIR_WINDOW-th sample instant from the evaluations per
#: interval of the window before; Verner's is kept while it takes at most DOP853_PER_INTERVAL.
PAIR_WINDOW = 500
DOP853_PER_INTERVAL = 12
#: solver_stats["integrator"] of each explicit pair.
_PAIR_TEXT = {INTEGRATOR: "DOP853 with dense output, numba-compiled loop (flexarm.compiled)",
              VERNER76: "Verner's efficient 7(6) pair with its order-7 interpolant (a sampled controller's), "
                        "numba-compiled loop (flexarm.compiled)"}

if _layout.STEP_COLLAPSE_STEPS != STEP_COLLAPSE_STEPS:  # the kernel's copy of the engine's constant
    raise ImportError("flexarm.compiled._layout.STEP_COLLAPSE_STEPS differs from flexarm.integration's")

#: Validity events the compiled path leaves to flexarm.validity.record.finalize: the peak of r is found from the
#: output samples after the run.
AFTER_THE_RUN = (GeometryPeak,)
#: The tip-deflection checks: events of the kernel (EVENT_TIP_RATIO) where the plant's tip is linear in q; else
#: (no kernel witness: :func:`flexarm.compiled.packing.kernel_event` gives None) checked by
#: flexarm.validity.record.finalize on the output samples, up to one output step late (:func:`evaluated_checks`).
TIP_RATIO_EVENTS = (SmallDeflection, Divergence)
def evaluated_checks(plant) -> frozenset[str]:
    """The tip-deflection checks the compiled path evaluates as events of the run for ``plant``.

    Parameters
    ----------
    plant : flexarm.plant_protocol.Plant
        The run's plant.

    Returns
    -------
    frozenset of str
        The kinds ``"small_deflection"`` and ``"diverged"`` (:data:`TIP_RATIO_EVENTS`: the kernel's witness, the
        crossings located as on the reference path) for an arm whose tip is linear in q; else empty (no kernel
        witness: :func:`flexarm.validity.record.finalize` applies these limits to the output samples).
    """
    if not plant.checks_telescoping_geometry or not plant.model.tip_is_linear:
        return frozenset()
    return frozenset(cls.kind for cls in TIP_RATIO_EVENTS)


#: The kernel's "what failed" codes (IW_FAIL_TASK): a trial stage of a step is retried like the reference's.
_TASK_STAGE = 2


class CompiledIntegration(HybridIntegration):
    """The hybrid integration with the compiled DOP853 loop of ``loop`` (:class:`CompiledLoop`, whose event
    table holds ``events``' witnesses, in that order).

    ``call_budget``: evaluations per return to Python (None: adapted to ``CALL_SECONDS`` of wall time); the
    results do not depend on it.  ``event_forms``: the kernel forms of ``events``
    (:func:`flexarm.compiled.packing.kernel_event` of each, as the loop's event table holds them), if the caller
    worked them out already (None: worked out here).  Other parameters: :class:`flexarm.integration.HybridIntegration`.
    """

    def __init__(self, loop: CompiledLoop, x0, *, call_budget=None, event_forms=None, **kwargs):
        super().__init__(loop, x0, **kwargs)
        k = self.k = loop.kernel
        loop.attach(self.samples, self.grid)
        self.y, self.f = loop._view(k.CI_W_Y), loop._view(k.CI_W_F)
        o = int(loop.CI[k.CI_W_SIGNS])
        self.kernel_signs = loop.W[o : o + len(self.event_list)]
        loop.IW[:] = 0
        loop.CF[k.CF_MIN_STEP] = self.min_step
        loop.CF[k.CF_T_FINAL] = self.t_end
        #: Whether the sampled controller's updates run in the kernel (CI_UPDATES), else here at each instant.
        self.kernel_updates = bool(loop.CI[k.CI_UPDATES]) and self.sample_time is not None
        if self.kernel_updates:
            loop.CF[k.CF_SAMPLE_TIME] = self.sample_time
        self.kernel_updates_seen = 0
        #: Returns from the kernel to Python (budget, progress, events to locate, sample instants it leaves here).
        self.kernel_returns = 0
        self.call_budget = call_budget
        self.budget = FIRST_BUDGET if call_budget is None else int(call_budget)
        self.chunk = self.t_end / PROGRESS_REPORTS if self.progress is not None else np.inf
        self.t_stop = min(self.chunk, self.t_end)
        self.last_progress = _time.perf_counter()
        self.steps_seen = 0
        # the witnesses that depend on neither z nor t (linear ones without z weights, the condition number):
        # at a sample instant only z jumps, so they keep the sign the kernel saw at the segment's end
        d2 = 2 * self.dof
        # (event_forms: the events' kernel forms, kernel_event's, if the caller has them: a stepped arm's reset)
        forms = map(kernel_event, self.event_list) if event_forms is None else event_forms
        # (the tip-deflection ratio reads q only; its first int is a count, not a state index)
        self.z_free = [code == k.EVENT_TIP_RATIO
                       or (code in (k.EVENT_LINEAR, k.EVENT_CONDITION) and all(i < d2 for i in indices))
                       for code, indices, _ in forms]
        self.end_state = None  # (q, q̇) at the end of the last segment, if it ended at a sample instant
        # a sampled run's pair (loop.pair AUTO_PAIR: DOP853 first, then the cheaper one by the measured
        # evaluations per interval over windows of PAIR_WINDOW instants; deterministic: the decisions are taken
        # at those instants, whatever the evaluation budget of a call)
        self.pair = loop.method
        self.pair_evaluations = {self.pair: 0}
        self.pair_switches = 0
        self.auto_pair = loop.pair == AUTO_PAIR and self.kernel_updates and len(loop._pair_tables) == 2
        self.t_decide = np.inf
        if self.auto_pair:
            self.k_decide = PAIR_WINDOW
            self.t_decide = self.k_decide * self.sample_time
            self.retry_windows, self.windows_since_switch = 1, 0
            self.pair_mark = (0, 0, 0)  # evaluations, updates, steps at the window's start

    # ------------------------------------------------------------------ the pair of a sampled run
    def _choose_pair(self):
        """At the end of a window of PAIR_WINDOW sample instants: DOP853 hands over to Verner's pair after a
        window in which every interval was one DOP853 step (its step capped by the interval: there Verner's 7(6)
        may pass at h = T with 10 evaluations); Verner's pair is kept while it takes at most DOP853_PER_INTERVAL
        evaluations per interval (the fewest DOP853 takes: 11 stages and the derivative after the update), else
        DOP853 integrates on, and the next try waits twice as many windows as the last (1, 2, 4, ...)."""
        k, IW, loop = self.k, self.loop.IW, self.loop
        nfev, updates, steps = int(IW[k.IW_NFEV]), int(IW[k.IW_UPDATES]), int(IW[k.IW_STEPS])
        dn, du, ds = (now - mark for now, mark in zip((nfev, updates, steps), self.pair_mark))
        self.pair_evaluations[self.pair] = self.pair_evaluations.get(self.pair, 0) + dn
        self.pair_mark = (nfev, updates, steps)
        self.k_decide += PAIR_WINDOW
        self.t_decide = self.k_decide * self.sample_time
        self.windows_since_switch += 1
        if du <= 0:
            return
        new = self.pair
        if self.pair == VERNER76 and dn > DOP853_PER_INTERVAL * du:
            new = INTEGRATOR
            self.retry_windows *= 2  # a try that did not pay: wait twice as long before the next
        elif self.pair == INTEGRATOR and ds <= du and self.windows_since_switch >= self.retry_windows:
            new = VERNER76
        if new != self.pair:
            self.pair, self.windows_since_switch = new, 0
            self.pair_switches += 1
            loop.use_pair(new)

    def pair_statistics(self) -> dict:
        """An auto pair's run: the evaluations each pair took and the switches ({} otherwise)."""
        if not self.auto_pair:
            return {}
        evaluations = dict(self.pair_evaluations)
        nfev = int(self.loop.IW[self.k.IW_NFEV])
        evaluations[self.pair] = evaluations.get(self.pair, 0) + nfev - sum(self.pair_evaluations.values())
        return {"pair_evaluations": evaluations, "pair_switches": self.pair_switches}

    # ------------------------------------------------------------------ one segment
    def _read_signs(self):
        """The witnesses' signs at the segment's start, as on the reference path; after a sample instant those
        that do not depend on z keep their sign at the (same) state the kernel ended at: a Python evaluation of
        the condition number at every instant would double a sampled run's cost."""
        same = self.end_state is not None and np.array_equal(self.x[: 2 * self.dof], self.end_state)
        self.end_state = None
        for i, ev in enumerate(self.event_list):
            if not self.rearmed[i] and not (same and self.z_free[i]):
                self.signs[i] = bool(ev.witness(self.t, self.x) > 0)

    def _segment(self):
        """Integrate from (self.t, self.x) to the next restart: a sample instant, t_end, an event or a stop."""
        k, loop = self.k, self.loop
        W, IW, CF = loop.W, loop.IW, loop.CF
        t_bound, at_instant = self.segment_bound()
        first = self.first_step_of_segment(t_bound)
        self.t_acc, self.x_acc = self.t, self.x
        self._read_signs()
        loop.sync_modes()  # the modes the events left (a screw's lock) for the kernel's equations and witnesses
        loop.refresh_events()
        self.kernel_signs[:] = self.signs
        self.y[:] = self.x
        W[k.W_T] = self.t
        W[k.W_H] = 0.0 if first is None else first  # 0: SciPy's initial-step rule
        W[k.W_ERR_PREV] = 1e-4
        CF[k.CF_T_END] = t_bound
        IW[k.IW_PHASE] = k.PH_START
        IW[k.IW_SMALL] = self.small_steps
        IW[k.IW_FILLED] = self.filled
        IW[k.IW_K_NEXT] = self.k_next
        while True:
            nfev, c0 = int(IW[k.IW_NFEV]), _time.perf_counter()
            code = loop.advance(min(self.t_stop, self.t_decide), self.budget)
            self.kernel_returns += 1
            now = _time.perf_counter()
            self.filled = int(IW[k.IW_FILLED])
            t_now = float(W[k.W_T])
            self._count_steps(last_pending=code == k.ADV_ATTENTION)
            if self.kernel_updates:  # the instants the kernel passed: its updates, the next instant, the signs
                updates = int(IW[k.IW_UPDATES])
                self.updates += updates - self.kernel_updates_seen
                self.kernel_updates_seen = updates
                self.k_next = int(IW[k.IW_K_NEXT])
                t_bound = float(CF[k.CF_T_END])
                at_instant = t_bound < self.t_end
                self.signs = [bool(v) for v in self.kernel_signs]
                if code == k.ADV_JUMP:  # an event acts on the update just made (a screw's breakaway), or the
                    # held inputs may stop an axis (CI_HELD_STOPS): here
                    self.t, self.x = t_now, self.y.copy()
                    self.h_next = float(W[k.W_H])
                    self.t_acc, self.x_acc = self.t, self.x
                    updated = self.x
                    self._after_jump(self.t, held=True)
                    if self.x is not updated:  # a state the jump changed (a stopped axis): the samples at t show it
                        self._unsample(self.t)
                        self._sample_state(self.t, self.x)
                    self._within_wall_time(self.t, self.x)
                    return
            if code in (k.ADV_BUDGET, k.ADV_CHUNK):
                if code == k.ADV_BUDGET and self.call_budget is None:  # evaluations of ~CALL_SECONDS wall time
                    done, spent = int(IW[k.IW_NFEV]) - nfev, now - c0
                    self.budget = int(min(max(done * CALL_SECONDS / spent if spent > 0 else 10 * self.budget, 100),
                                          1e9))
                if not self._within_wall_time(t_now, self.y.copy()):
                    return
                if t_now >= self.t_decide:
                    self._choose_pair()
                    if code == k.ADV_CHUNK and t_now < self.t_stop:
                        continue  # (a decision instant only)
                if code == k.ADV_CHUNK:
                    self.t_stop = min(self.t_stop + self.chunk, self.t_end)
                if self.progress is not None and (code == k.ADV_CHUNK or now - self.last_progress >= PROGRESS_SECONDS):
                    self.last_progress = now
                    self.progress(t_now, self.t_end)
                continue
            if code == k.ADV_FINISHED:
                self.t, self.x = t_now, self.y.copy()
                self.h_next = float(W[k.W_H])
                if at_instant:
                    self.end_state = self.x[: 2 * self.dof].copy()
                    self._unsample(t_now)  # the sample at t_k shows the updated z
                    self._update_controller(self.f.copy())
                    self._sample_state(self.t, self.x)
                    self._within_wall_time(self.t, self.x)
                elif self.progress is not None:
                    self.progress(t_now, self.t_end)
                return
            if code == k.ADV_ATTENTION:
                if not self._attention(t_now, t_bound, at_instant):
                    return
                continue
            self._kernel_stop(code, t_now, t_bound)
            return

    def _count_steps(self, last_pending=False):
        """The retry bookkeeping of the steps the kernel accepted since the last return (the last one later if
        its events are still to be handled)."""
        k, W, IW = self.k, self.loop.W, self.loop.IW
        steps = int(IW[k.IW_STEPS])
        new = steps - self.steps_seen - (1 if last_pending else 0)
        if steps > self.steps_seen:  # the last accepted state (where a failure raised in Python would end the run)
            self.t_acc, self.x_acc = float(W[k.W_T]), self.y.copy()
            self.t_reached, self.h_last = self.t_acc, float(W[k.W_H_STEP])
        if new > 0:
            self._step_accepted(self.h_last, new)
            # steps without a sign change: as after such a step on the reference path, no event is re-armed now
            self.rearmed = [False] * len(self.event_list)
        self.steps_seen = steps - (1 if last_pending else 0)
        self.small_steps = int(IW[k.IW_SMALL])

    def _attention(self, t_new, t_bound, at_instant) -> bool:
        """The events of the accepted step that ended at t_new, then its samples and the step-collapse count
        (the reference's order); False if the segment ended (a stop or a restart)."""
        k, loop = self.k, self.loop
        W, IW = loop.W, loop.IW
        x_new = self.y.copy()
        h = float(W[k.W_H_STEP])
        self.x_acc = x_new
        self.steps_seen += 1
        outcome = self._events_in_step(loop.dense, float(W[k.W_T_OLD]), t_new, x_new)
        if outcome != "continue":
            return False
        self.t, self.x = t_new, x_new
        self._sample_dense(loop.dense, t_new, t_new, exclusive=at_instant and t_new >= t_bound)
        IW[k.IW_FILLED] = self.filled
        self._step_accepted(h)
        if t_new < t_bound:  # a step cut short by the segment's end does not count
            self.small_steps = self.small_steps + 1 if h < self.min_step else 0
            if self.small_steps >= STEP_COLLAPSE_STEPS:
                self._stop_collapse(t_new, x_new, h)
                return False
        IW[k.IW_SMALL] = self.small_steps
        self.kernel_signs[:] = self.signs
        return self._within_wall_time(t_new, x_new)

    def _kernel_stop(self, code, t_now, t_bound):
        """A stop or failure the kernel returned (ADV_* or RHS_* code)."""
        k, loop = self.k, self.loop
        W, IW = loop.W, loop.IW
        if code == k.ADV_COLLAPSE:
            self._stop_collapse(t_now, self.y.copy(), float(W[k.W_H_STEP]))
        elif code == k.ADV_TOO_SMALL_STEP:
            self._stop("solver_failure", t_now, self.y.copy(), f"solver failure at t = {t_now:.6g} s: {_TOO_SMALL_STEP}",
                       event_message=_TOO_SMALL_STEP)
        elif code == k.ADV_NONFINITE_STEP:
            self._stop("non_finite_state", t_now, loop._view(k.CI_W_YOLD).copy(),
                       f"non-finite state at t = {t_now:.6g} s", event_message="state became NaN/inf after this time")
        else:  # a right-hand-side check failed (RHS_*): in a trial stage, retried as on the reference path
            x_old = self.y.copy()
            self.t_acc, self.x_acc = t_now, x_old
            if int(IW[k.IW_FAIL_TASK]) == _TASK_STAGE and self._stage_failed(t_now, x_old, float(W[k.W_H]), t_bound):
                return
            raise loop.failure(code, float(W[k.W_FAIL_T]), loop._view(k.CI_W_FAILX).copy())

    def evaluations(self) -> int:
        return int(self.loop.IW[self.k.IW_NFEV]) + int(self.loop.rhs_evaluations)

    def forced_step(self) -> float:
        return float(self.loop.CF[self.k.CF_MAX_STEP])

    def stability_limit(self):
        return "DOP853", STABILITY_LIMITS["DOP853"]

    def statistics(self) -> dict:
        k, IW = self.k, self.loop.IW
        stats = super().statistics()
        stats.update(steps=int(IW[k.IW_STEPS]), rhs_evaluations=int(IW[k.IW_NFEV]),
                     rhs_evaluations_total=int(IW[k.IW_NFEV]), rejected_steps=int(IW[k.IW_REJECTED]),
                     kernel_returns=self.kernel_returns)
        return stats


#: Evaluations per return to Python of a DOP853 trial of the method choice (fixed: where the trial stops must not
#: depend on timing).
TRIAL_BUDGET = 600


class TrialIntegration(CompiledIntegration):
    """A DOP853 trial of ``solver.method = "auto"`` (:mod:`flexarm.compiled.method_choice`): the run, stopped with
    reason ``trial_steps`` at its first return to Python (every :data:`TRIAL_BUDGET` evaluations) after more than
    ``max_steps`` accepted steps, when the choice is made already."""

    def __init__(self, loop, x0, *, max_steps: float, **kwargs):
        super().__init__(loop, x0, call_budget=TRIAL_BUDGET, **kwargs)
        self.max_steps = max_steps

    def _within_wall_time(self, t, x) -> bool:
        if int(self.loop.IW[self.k.IW_STEPS]) > self.max_steps:
            self._stop("trial_steps", t, x, f"trial ended after more than {self.max_steps:.0f} steps")
            return False
        return super()._within_wall_time(t, x)


def simulate(plant, controller, q0, qd0, *, t_end: float = 10.0, output_step: float = 0.05,
             method: str = INTEGRATOR, rtol: float = 1e-7, atol: float = 1e-9, max_step: float = np.inf,
             first_step: float | None = None, strict_geometry: bool = False, z0=None, coordinate_labels=None,
             metadata: dict | None = None, progress=None, step_control=None, call_budget: int | None = None,
             r_min: float | None = None, max_condition: float = MAX_CONDITION,
             min_step_ratio: float = MIN_STEP_RATIO, max_wall_time: float | None = None,
             max_relative_deflection: float = MAX_RELATIVE_DEFLECTION,
             diverged_relative_deflection: float = DIVERGED_RELATIVE_DEFLECTION, strict_deflection: bool = False,
             events=(), sample_updates: str = "kernel", reason: str | None = "", pair: str = AUTO_PAIR):
    """Simulate the closed loop with the compiled DOP853 loop; same contract as :func:`flexarm.simulator.simulate`
    (the same stop criteria ``r_min``, ``max_condition``, ``min_step_ratio``, ``max_wall_time``, events and
    sampled controllers).  The deflection checks (``max_relative_deflection``, ``diverged_relative_deflection``,
    ``strict_deflection``: :data:`TIP_RATIO_EVENTS`) are events of the run, located as on the reference path,
    where the plant's tip is linear in q; otherwise (and the peaks of r, :data:`AFTER_THE_RUN`)
    flexarm.validity.record.finalize makes them on the output samples (:func:`evaluated_checks`).

    ``method`` is the SciPy method the caller asked for, or ``"auto"`` (the rule of
    :mod:`flexarm.compiled.method_choice` picks Radau or DOP853 from trial runs of the start; the choice and its
    numbers are ``solver_stats["method_choice"]``): ``"Radau"`` integrates with the compiled Radau IIA
    (:mod:`flexarm.compiled._radau`) when it can watch the run's events and the controller is continuous; every
    other request, and a Radau run it cannot take, integrates with DOP853 (see docs/performance.md) and records
    the request as ``solver_stats["requested_method"]``.
    ``progress(t, t_end)`` is called at t_end/:data:`PROGRESS_REPORTS` intervals of simulated time and whenever
    :data:`PROGRESS_SECONDS` of wall time passed since its last call; an exception it raises ends the run
    (e.g. a sweep's time limit).  ``step_control``: None (:data:`STEP_CONTROL`; a sampled controller's run:
    :data:`SAMPLED_STEP_CONTROL`), ``"scipy"`` (SciPy's DOP853 rule, also for a sampled
    controller: the same steps as the reference path's DOP853 up to rounding) or a tuple (safety, min factor, max
    factor, beta; a sampled controller's run with Verner's pair).  ``call_budget``: evaluations per return to Python (default: adapted to
    :data:`CALL_SECONDS` of wall time); the results do not depend on it.  ``sample_updates``: where a sampled
    controller's updates run: ``"kernel"`` (default; in the integration loop, without a return to Python, when
    :meth:`CompiledLoop.updates_in_kernel` allows) or ``"python"`` (the kernel stops at every sample instant with
    the inputs held and Python updates the controller: the mechanism of a stepping API).  ``reason``: the
    kernel's :func:`unsupported_reason` if the caller has it already (None: supported).  ``pair``: a sampled
    controller's explicit pair, ``"auto"`` (default: Verner's 7(6) where it takes fewer evaluations per sample
    interval than DOP853 can, measured over windows of :data:`PAIR_WINDOW` instants; see docs/performance.md
    "Sampled controllers"), ``"Verner76"`` or ``"DOP853"``; ``step_control="scipy"`` implies DOP853.

    Raises
    ------
    ValueError
        if the closed loop or one of its events cannot be compiled (see :func:`unsupported_reason`).
    """
    from ..simulator import _build_result, output_grid, run_events

    if sample_updates not in ("kernel", "python"):
        raise ValueError(f"sample_updates = {sample_updates!r}: must be 'kernel' or 'python'")
    loop = CompiledLoop(plant, controller, kernel_updates=sample_updates == "kernel", reason=reason)
    z0 = controller.initial_state() if z0 is None else np.asarray(z0, dtype=float)
    x0 = np.concatenate([np.asarray(q0, float), np.asarray(qd0, float), z0])
    # the peaks of r, and the deflection limits of a tip the kernel cannot evaluate, are checked on the samples
    # after the run (flexarm.validity.record.finalize, evaluated_checks)
    every = [e for e in run_events(loop, x0.size, strict_geometry=strict_geometry, r_min=r_min,
                                   max_condition=max_condition, max_relative_deflection=max_relative_deflection,
                                   diverged_relative_deflection=diverged_relative_deflection,
                                   strict_deflection=strict_deflection, extra=events)
             if type(e) not in AFTER_THE_RUN and not (type(e) in TIP_RATIO_EVENTS and kernel_event(e) is None)]
    # a sampled controller: Verner's 7(6) pair where it is cheaper, unless the run asks for SciPy's DOP853 steps
    loop.set_pair(INTEGRATOR if step_control == "scipy" else pair)
    loop.set_events(every)
    if step_control is not None:
        loop.set_step_control(SCIPY_STEP_CONTROL if step_control == "scipy" else step_control)
    elif controller.sample_time:
        loop.set_step_control(SAMPLED_STEP_CONTROL)
    k = loop.kernel
    loop.CF[k.CF_RTOL], loop.CF[k.CF_ATOL], loop.CF[k.CF_MAX_STEP] = rtol, atol, max_step
    common = dict(t_end=t_end, grid=output_grid(t_end, output_step), events=every, progress=progress,
                  min_step=min_step_ratio * t_end, max_wall_time=max_wall_time, first_step=first_step)
    radau_reason = radau_unsupported_reason(controller) or radau_events_reason(every)

    def driver(radau: bool, **kwargs) -> HybridIntegration:
        if radau:
            return RadauIntegration(loop, x0, rtol=rtol, atol=atol, max_step=max_step, **kwargs)
        return CompiledIntegration(loop, x0, call_budget=call_budget, **kwargs)

    choice: MethodChoice | None = None
    if method == AUTO_METHOD:  # the rule of flexarm.compiled.method_choice: trials on this loop, then the run
        def trial(trial_method: str, tau: float, max_steps: float | None = None) -> dict:
            counted = loop.rhs_evaluations
            # no wall-clock limit: the choice must not depend on timing (a trial is a few hundred steps)
            window = dict(common, t_end=tau, grid=output_grid(tau, tau), progress=None, min_step=min_step_ratio * tau,
                          max_wall_time=np.inf)
            part = (TrialIntegration(loop, x0, max_steps=max_steps, **window) if max_steps is not None
                    else driver(trial_method == RADAU, **window))
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                part.execute()
            loop.rhs_evaluations = counted  # (the run's counters are its own)
            return part.statistics()

        def rate() -> float:
            counted = loop.rhs_evaluations
            rho = fastest_rate_of(loop.derivative, [x0])
            loop.rhs_evaluations = counted
            return rho

        choice = choose_method(t_end=t_end, rho=rate() if radau_reason is None else 0.0, radau_reason=radau_reason,
                               trial=trial)
        method = choice.method
    # the compiled implicit method when the run asks for Radau and the part can watch its events (_radau)
    radau = method == RADAU and radau_reason is None
    run = driver(radau, **common)
    explicit = run if isinstance(run, CompiledIntegration) else None
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        run.execute()
    pairs = explicit.pair_statistics() if explicit is not None else {}
    # the pair that took most evaluations (an auto pair's run: both counted in the statistics)
    pair = max(pairs["pair_evaluations"], key=pairs["pair_evaluations"].get) if pairs else loop.method
    stats = {"method": RADAU if radau else pair, "rtol": rtol, "atol": atol, "max_step": max_step,
             "first_step": first_step, **run.statistics(), "backend": "compiled",
             "integrator": _RADAU_TEXT if radau else _PAIR_TEXT[pair],
             "compile_or_load_s": loop.load_time_s}
    stats.update(pairs)
    if choice is not None:
        stats["method_choice"] = choice.record()
    if method not in (INTEGRATOR, RADAU) or (method == RADAU and not radau) or (not radau and pair != method):
        stats["requested_method"] = method
    metadata = dict(metadata or {})
    if run.mode_history:
        metadata["modes"] = run.mode_history
    t, X = run.grid[: run.filled], run.samples[: run.filled]
    U, E, tip = loop.derived(t, X)
    derived = {"inputs": U, "energies": loop.energy_columns(E, X), "tip": tip}
    result = _build_result(loop, t, X, run.status, run.message, run.events, run.warns, stats, coordinate_labels,
                           metadata, derived=derived)
    mark_diverged(result, max_relative_deflection, loop.plant)  # (the status "diverged", as the reference path's)
    return result
