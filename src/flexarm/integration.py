"""The hybrid integration of a closed loop: continuous segments between restarts, events, samples and stops.

:func:`flexarm.simulator.simulate` documents what a run does (the order of checks, the stop criteria, state
events, sampled controllers); this module is how.  :class:`HybridIntegration` holds everything that does not
depend on the integrator: the witnesses' signs and the handling of located crossings, the output samples,
the sample instants of a digital controller, the stop criteria after a step, the classification of a
failure.  A driver integrates one segment at a time: :class:`ScipyIntegration` with a SciPy solver here, the
compiled path (:mod:`flexarm.compiled`) with its machine-code loop, so that both handle events, samples and
stops alike.
"""

from __future__ import annotations

import collections
import time as _time

import numpy as np

from .events import (
    CROSSING_XTOL,
    REARM_PROBES,
    SIMULTANEOUS_TOL,
    ZENO_COUNT,
    ZENO_SPAN_RATIO,
    EventAction,
    EventContext,
    modes_of,
)
from .failures import ModelStop, NoBeamError, NonFiniteModelError, NonFiniteStateError, SingularMassMatrixError
from .labels import frequency_text
from .parameters.solver import AUTO_METHOD, MAX_FORCED_STEPS
from .roots import brentq
from .run_warnings import RunWarning
from .validity import MinimumLength

#: solve_ivp methods; their classes come from scipy.integrate when a SciPy run starts (importing scipy.integrate
#: costs ~0.4 s, which the compiled path, also using this module, does not need)
SOLVER_NAMES = ("LSODA", "BDF", "Radau", "RK45", "DOP853")
#: The Runge-Kutta methods, whose last derivative (FSAL) is F(t_new, y_new).
_RUNGE_KUTTA = ("RK23", "RK45", "DOP853")

#: Default ``solver.min_step_ratio``: a step shorter than this × t_end counts towards a step-size collapse.
MIN_STEP_RATIO = 1e-9
#: Consecutive accepted steps below ``min_step_ratio``·t_end that stop the run (``step_collapse``).
STEP_COLLAPSE_STEPS = 100
#: The default wall-clock limit (``solver.max_wall_time = "auto"``, :meth:`HybridIntegration.auto_wall_limit`):
#: WALL_TIME_MULTIPLE times the run's expected cost, and never below WALL_TIME_FLOOR s. The expected cost is
#: the steps the horizon needs, t_end · (STEPS_PER_RADIAN · ρ + 1/max_step + 1/T) with ρ the fastest eigenvalue
#: of the closed loop (rad/s) and T a sampled controller's sample time, times EVALUATIONS_PER_STEP evaluations
#: at the cost per evaluation this run has shown. DOP853 at the default tolerances takes fewer steps per radian
#: of ρ on the shipped runs (from ~0.25 for fast to ~1.5 for base-case1: tests/test_wall_time.py), 12
#: evaluations a step and a few rejected ones.
WALL_TIME_FLOOR = 20.0
WALL_TIME_MULTIPLE = 10.0
STEPS_PER_RADIAN = 2.0
EVALUATIONS_PER_STEP = 13
#: The explicit methods' stability limit: the largest h·|λ| on the negative real axis at which the method is stable
#: (Hairer's stiffness tests in DOPRI5 and DOP853 use 3.25 and 6.1). A run whose closed loop has a real eigenvalue
#: of size ρ needs at least t_end·ρ/limit steps of them however loose its tolerances; beyond
#: :data:`~flexarm.parameters.solver.MAX_FORCED_STEPS` (the bound of a run's forced steps) the run is stiff and
#: stops at t = 0 with the reason (an implicit method, solver.method = "Radau", is not limited so).
STABILITY_LIMITS = {"RK45": 3.25, "DOP853": 6.1}
#: Consecutive retries of a step whose trial stage failed (from the last accepted state, with 1/4 of the step).
STAGE_RETRIES = 20
#: Relative tolerance within which a grid time counts as reached by a step end (s per s).
GRID_TOL = 1e-12
#: Keys of an event record the handler's ``data`` may not replace.
_RESERVED = {"kind", "time", "message", "state", "state_after", "modes"}


#: The exceptions that are failures of the model or the controller (a right-hand-side check, or arithmetic).
MODEL_FAILURES = (SingularMassMatrixError, ModelStop, NonFiniteModelError, FloatingPointError, np.linalg.LinAlgError,
                  ZeroDivisionError, OverflowError, ValueError)


def failure_kind(exc) -> str:
    """The stop reason of an exception raised by the closed loop's right-hand side."""
    if isinstance(exc, NoBeamError):
        return "r_min"
    if isinstance(exc, SingularMassMatrixError):
        return "singular_mass_matrix"
    if isinstance(exc, (NonFiniteStateError, NonFiniteModelError, FloatingPointError, OverflowError)):
        return "non_finite_state"
    return "model_failure"


class HybridIntegration:
    """One run of a hybrid closed loop: segments of continuous integration between restarts (events, sample
    instants), the output samples, the events and the stop.

    A driver subclass integrates one segment in :meth:`_segment` (from ``self.t``, ``self.x`` to the next
    restart or stop), keeping ``self.t_acc``/``self.x_acc`` (the last accepted state) and ``self.t_reached``
    (the time the integrator reached) current and calling :meth:`_events_in_step`, :meth:`_sample_dense`,
    :meth:`_after_step`, :meth:`_stage_failed` as it goes.

    Parameters
    ----------
    loop : flexarm.simulator.ClosedLoop or alike
        ``plant``, ``controller``, ``derivative(t, x)``, ``inputs(t, x)``.
    x0 : ndarray
        Initial state [q, q̇, z].
    t_end : float
        Final time, s.
    grid : ndarray
        Output sample times, s.
    events : sequence of flexarm.events.StateEvent
        In the order simultaneous events are handled.
    progress : callable, optional
        ``progress(t, t_end)`` after accepted steps.
    min_step : float
        Step-size collapse threshold, s (0: off).
    max_wall_time : float or None
        Wall-clock limit, s (inf: none); None: the limit that follows from the horizon
        (:meth:`auto_wall_limit`), worked out when the run has taken WALL_TIME_FLOOR s.
    first_step : float, optional
        First step of the first segment, s (None: the integrator's choice).
    """

    def __init__(self, loop, x0, *, t_end, grid, events, progress=None, min_step=0.0, max_wall_time=np.inf,
                 first_step=None):
        self.loop, self.plant, self.controller = loop, loop.plant, loop.controller
        self.dof = loop.plant.dof
        self.t_end, self.grid = float(t_end), grid
        self.first_step = first_step
        self.event_list = list(events)
        self.progress, self.min_step = progress, float(min_step)
        # "auto": checked against the floor until the run has taken that long, then against its own limit (worked
        # out again whenever it is reached)
        self.wall_rule = None if max_wall_time is None else {"limit_s": float(max_wall_time), "rule": "given"}
        self.max_wall_time = WALL_TIME_FLOOR if max_wall_time is None else float(max_wall_time)
        self.x0 = np.array(x0, dtype=float)
        self.context = EventContext(plant=self.plant, controller=self.controller, loop=loop, t_end=self.t_end)
        self.t, self.x = 0.0, np.array(x0, dtype=float)
        self.t_acc, self.x_acc, self.t_reached = self.t, self.x, self.t
        self.samples = np.full((grid.size, self.x.size), np.nan)
        self.filled = 0
        self.events: list[dict] = []
        self.warns: list[RunWarning] = []  # what the events warned of, of the event's kind
        self.status, self.message, self.stop_reason = "completed", "reached t_end", "t_end"
        self.steps = self.nfev = self.njev = self.nlu = 0
        self.restarts = self.updates = self.suppressed = 0
        self.small_steps = 0
        self.retries_left, self.stage_retries = STAGE_RETRIES, 0
        self.chain_step = None  # the step the integrator proposed when its trial stages began to fail
        self.free_step = None  # the last step the integrator took on its own (not right after a retry)
        self.accepted_since_retry = 0
        self.h_last = self.h_next = None
        self.wall0 = _time.perf_counter()
        self.wall = 0.0
        T = self.controller.sample_time
        self.sample_time = float(T) if T else None
        self.k_next = 0  # index of the next sample instant t_k = k T
        #: The axes whose drive can stop them where a held input jumps (Drive.can_stop_held), asked once.
        self.stoppable = [k for k, drive in enumerate(self.plant.axis_drives) if drive.can_stop_held]
        #: A continuous controller's held zeros on those axes' inputs (Controller.held_zeros, s, before t_end; 0 for
        #: an input zero from the start): the integration restarts there and checks the lock (:meth:`held_zero`);
        #: ``j_held``: the next one; ``held_axes``: the axes whose input holds zero from each (an input that is
        #: zero there only for an instant, e.g. a ramp from 0 at t = 0, locks nothing at the same instant).
        self.held_zeros: list[float] = []
        self.held_axes: dict[float, tuple[int, ...]] = {}
        if self.sample_time is None and self.stoppable and self.controller.held_zeros(self.stoppable):
            for k in self.stoppable:
                for t in self.controller.held_zeros([k]):
                    if t < self.t_end:
                        self.held_axes[t] = self.held_axes.get(t, ()) + (k,)
            self.held_zeros = sorted(self.held_axes)
        self.j_held = 0
        n = len(self.event_list)
        self.signs = [False] * n
        self.rearmed = [False] * n
        self.last_handled = [-np.inf] * n
        self.recent = collections.defaultdict(lambda: collections.deque(maxlen=ZENO_COUNT))
        self.mode_history: list[dict] = []

    # ------------------------------------------------------------------ driver
    def execute(self):
        """Integrate to t_end or to a stop."""
        try:
            self._start()
            if self.status == "completed":
                self.stop_if_stiff()
            while self.status == "completed" and self.t < self.t_end:
                self._segment()
                if self.held_zeros:
                    self.held_zero()
        except MODEL_FAILURES as exc:
            self._fail_in_rhs(exc)
        if self.filled == 0:  # the initial state is always kept
            self.samples[0] = self.x
            self.filled = 1
        if self.status == "completed":
            self._sample_state(self.t, self.x)  # the last grid point, reached by the last step
        self.wall = _time.perf_counter() - self.wall0

    def _segment(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def stability_limit(self) -> tuple[str, float] | None:
        """(method name, its h·|λ| limit from :data:`STABILITY_LIMITS`) of an explicit driver; None for an implicit
        one (and for LSODA, which switches to BDF when the loop is stiff)."""
        return None

    def stop_if_stiff(self, rho: float | None = None) -> None:
        """Stop a whole run at t = 0 (status "failed", reason ``stiff``) when the explicit method's stability alone
        would need more than MAX_FORCED_STEPS steps over the horizon: ρ (:meth:`fastest_rate`, the closed loop's
        fastest eigenvalue at the initial state, unless the caller knows it: ``rho``, rad/s) times t_end over the
        method's limit.  Such a loop (a servo damping ratio of 1e6 puts a pole at 2ζω) would run for minutes to
        hours at any tolerance."""
        limit = self.stability_limit()
        if limit is None or not np.isfinite(self.t_end):
            return
        method, bound = limit
        if rho is None:
            counted = self.loop.rhs_evaluations
            rho = self.fastest_rate()  # (a few evaluations at t = 0, not the run's: the counter is kept)
            self.loop.rhs_evaluations = counted
        steps = self.t_end * rho / bound
        if not np.isfinite(steps) or steps <= MAX_FORCED_STEPS:
            return
        horizon, remedy = self.stiff_words()
        text = stiff_message(method, rho, bound, steps, horizon, remedy)
        self._stop("stiff", 0.0, self.x, text, data={"fastest_rad_s": rho, "stability_steps": steps})

    def stiff_words(self) -> tuple[str, str]:
        """(the horizon, what to do instead) in the stiffness stop's message of this kind of run."""
        return (f"t_end = {self.t_end:g} s",
                "integrate it with solver.method = 'Radau' (implicit; 'auto' takes it where the compiled kernel can)")

    def _start(self):
        self._record_modes(0.0)
        # The right-hand-side checks come first, at t = 0 as in every step; then the state checks (events).
        self.loop.derivative(0.0, self.x)
        for i, ev in enumerate(self.event_list):
            self.context.crossing = 0
            action = ev.initialize(0.0, self.x.copy(), self.context)
            if action is not None:
                self._apply(i, 0.0, action, self.x)
                if self.status != "completed":
                    self._sample_state(0.0, self.x)
                    return
                if action.state is not None:
                    self.x = np.asarray(action.state, dtype=float).copy()
        if self.sample_time is not None:
            self._update_controller()
        self.held_zero()
        self.t_acc, self.x_acc = self.t, self.x
        self._sample_state(0.0, self.x)

    def segment_bound(self):
        """(t_bound, at_instant): where the next segment ends, a sample instant t_k < t_end (at_instant True), a
        held zero (:attr:`held_zeros`) or t_end."""
        if self.sample_time is not None:
            t_k = self.k_next * self.sample_time
            if t_k < self.t_end * (1 - 1e-15):
                return t_k, True
        if self.j_held < len(self.held_zeros):
            return self.held_zeros[self.j_held], False
        return self.t_end, False

    def held_zero(self) -> None:
        """At a held zero (:attr:`held_zeros`) the integration reached (self.t; a segment ends there): the jump of a
        held input, as at a sampled controller's update (:meth:`_after_jump`): the axes that zero locks stop
        (:meth:`_stop_held`), the events act on the stopped state, and the grid sample at the instant shows the
        state after them (as a sample instant's shows the update).  Nothing to do elsewhere."""
        zeros = self.held_zeros
        if self.j_held >= len(zeros) or self.status != "completed" or self.t < zeros[self.j_held]:
            return
        axes: set[int] = set()
        while self.j_held < len(zeros) and zeros[self.j_held] <= self.t:
            axes.update(self.held_axes[zeros[self.j_held]])
            self.j_held += 1
        before = self.x
        self._after_jump(self.t, held=True, only=axes)
        if self.x is before:  # nothing stopped: the state did not jump
            return
        self._unsample(self.t)
        self._sample_state(self.t, self.x)
        self.t_acc, self.x_acc = self.t, self.x

    def first_step_of_segment(self, t_bound):
        """The first step of a segment, s: after a restart the step size the integrator had reached (capped at
        the segment), else ``first_step``; None for the integrator's own choice."""
        first = self.first_step
        if self.h_next is not None:
            first = min(self.h_next, t_bound - self.t)
        return first if first is not None and first > 0 else None

    def _step_accepted(self, h, count=1):
        """``count`` steps were accepted, the last of length h (s): a new chain of stage-failure retries may
        begin; a step that does not directly follow a retry is the integrator's own choice."""
        self.retries_left, self.chain_step = STAGE_RETRIES, None
        self.accepted_since_retry += count
        if self.accepted_since_retry >= 2 or self.stage_retries == 0:
            self.free_step = h

    def _stage_failed(self, t_old, x_old, h_try, t_bound) -> bool:
        """A trial stage of the step from (t_old, x_old) failed: True to retry from there with a quarter of the
        step (the driver restarts the segment), False when the retries are used up (the failure stands)."""
        if self.retries_left == STAGE_RETRIES:  # the first failure since the last accepted step
            self.chain_step = h_try
        self.accepted_since_retry = 0
        if self.retries_left <= 0:
            return False
        self.retries_left -= 1
        self.stage_retries += 1
        self.t, self.x, self.h_next = t_old, x_old, 0.25 * min(h_try, t_bound - t_old)
        return True

    def _after_step(self, t_new, x_new, h, cut_short) -> bool:
        """The checks after an accepted step's events and samples: step collapse, wall time, progress.
        ``cut_short``: the step was shortened to end at the segment's bound (it does not count as collapsing).
        False if the run stopped."""
        self._step_accepted(h)
        if not cut_short:
            self.small_steps = self.small_steps + 1 if h < self.min_step else 0
            if self.small_steps >= STEP_COLLAPSE_STEPS:
                self._stop_collapse(t_new, x_new, h)
                return False
        if not self._within_wall_time(t_new, x_new):
            return False
        if self.progress is not None:
            self.progress(t_new, self.t_end)
        return True

    def _stop_collapse(self, t, x, h):
        self._stop("step_collapse", t, x,
                   f"step-size collapse at t = {t:.6g} s: {STEP_COLLAPSE_STEPS} consecutive steps shorter than "
                   f"solver.min_step_ratio x t_end = {self.min_step:.3g} s (last {h:.3g} s); the run would not end",
                   data={"step": h})

    def _within_wall_time(self, t, x) -> bool:
        elapsed = _time.perf_counter() - self.wall0
        if elapsed <= self.max_wall_time:
            return True
        if self.wall_rule is None or self.wall_rule["rule"] == "auto":
            # "auto", past the floor or the last limit: the limit this run's horizon allows, from the arm as far as
            # the run has taken it (a retracting arm stiffens: its limit grows with it)
            self.wall_rule = self.auto_wall_limit(elapsed)
            self.max_wall_time = self.wall_rule["limit_s"]
            if elapsed <= self.max_wall_time:
                return True
        rule = self.wall_rule
        if rule["rule"] == "given":
            text = (f"wall-clock limit solver.max_wall_time = {self.max_wall_time:g} s reached at t = {t:.6g} s of "
                    f"{self.t_end:g} s")
        else:
            text = (f"wall-clock limit reached at t = {t:.6g} s of {self.t_end:g} s: the run took {elapsed:.3g} s, past "
                    f"the {rule['limit_s']:.3g} s its horizon allows (solver.max_wall_time = 'auto': "
                    f"{WALL_TIME_MULTIPLE:g} x the {rule['expected_s']:.3g} s that ~{rule['expected_steps']:.3g} steps "
                    f"should cost, with the closed loop's fastest eigenvalue {rule['fastest_rad_s']:.3g} rad/s and "
                    f"{1e6 * rule['evaluation_s']:.3g} us per evaluation, at least {WALL_TIME_FLOOR:g} s); give "
                    "solver.max_wall_time in s (or inf) to let such a run go on")
        self._stop("wall_time", t, x, text, data={"wall_time_s": elapsed, "wall_time_limit_s": self.max_wall_time})
        return False

    # ------------------------------------------------------------------ the default wall-clock limit
    def evaluations(self) -> int:
        """Right-hand-side evaluations of this run so far (all of them, as the cost per evaluation counts)."""
        return int(self.loop.rhs_evaluations)

    def forced_step(self) -> float:
        """The integrator's largest step (solver.max_step), s; inf when unlimited."""
        return np.inf

    def fastest_rate(self) -> float:
        """ρ, rad/s: the largest |eigenvalue| of the closed loop's Jacobian (finite differences of F) at the
        initial state and, for the telescoping arm, at the initial state with r set to the smallest r the run has
        reached so far (the beam's frequencies grow as 1/r²; the state itself may sit on a switching surface of
        the controller or a drive, where a difference quotient means nothing); 0 where F cannot be evaluated."""
        points = [self.x0]
        # the plant's own flag (the compiled loop, which has no checks_geometry of its own, was taken for an arm)
        if self.plant.checks_telescoping_geometry and self.x0.size:
            reached = [float(self.x[0]), float(self.x_acc[0])]
            if self.filled:
                reached.append(float(np.nanmin(self.samples[: self.filled, 0])))
            r = min(reached)
            if 0.0 < r < self.x0[0]:
                x = self.x0.copy()
                x[0] = r
                points.append(x)
        return fastest_rate_of(self.loop.derivative, points)

    def auto_wall_limit(self, elapsed: float) -> dict:
        """The wall-clock limit that follows from the horizon (``solver.max_wall_time = "auto"``), worked out after
        ``elapsed`` s of this run: WALL_TIME_MULTIPLE times the expected cost t_end · (STEPS_PER_RADIAN · ρ +
        1/max_step + 1/T) · EVALUATIONS_PER_STEP · (the cost per evaluation so far), at least WALL_TIME_FLOOR s.
        Returns the numbers (``limit_s``, ``expected_s``, ``expected_steps``, ``fastest_rad_s``, ``evaluation_s``)."""
        evaluation = elapsed / max(self.evaluations(), 1)
        rho = self.fastest_rate()
        per_second = STEPS_PER_RADIAN * rho + 1.0 / self.forced_step()
        if self.sample_time:
            per_second += 1.0 / self.sample_time
        steps = self.t_end * per_second
        expected = steps * EVALUATIONS_PER_STEP * evaluation
        return {"rule": "auto", "limit_s": max(WALL_TIME_FLOOR, WALL_TIME_MULTIPLE * expected), "expected_s": expected,
                "expected_steps": steps, "fastest_rad_s": rho, "evaluation_s": evaluation}

    def statistics(self) -> dict:
        """The run's counters for ``solver_stats``."""
        return {
            "steps": self.steps,
            "rhs_evaluations": self.nfev,
            "rhs_evaluations_total": self.loop.rhs_evaluations,
            "jacobian_evaluations": self.njev,
            "lu_decompositions": self.nlu,
            "wall_time_s": self.wall,
            # the wall-clock limit in force, s: given, or "auto"'s once worked out (None: the run ended first)
            "wall_time_limit_s": self.max_wall_time if self.wall_rule is not None else None,
            "wall_time_rule": "given" if self.wall_rule is not None and self.wall_rule["rule"] == "given" else "auto",
            "final_time": float(self.t_reached),
            "stop_reason": self.stop_reason,
            "restarts": self.restarts,
            "controller_updates": self.updates,
            "suppressed_events": self.suppressed,
            "stage_retries": self.stage_retries,
        }

    # ------------------------------------------------------------------ events
    def _read_signs(self):
        """The witnesses' signs at the start of a segment (except the events re-armed by their reset)."""
        for i, ev in enumerate(self.event_list):
            if not self.rearmed[i]:
                self.signs[i] = bool(ev.witness(self.t, self.x) > 0)

    def _events_in_step(self, dense, t_old, t_new, x_new, signs_new=None) -> str:
        """Handle the crossings of the accepted step [t_old, t_new]: "stop", "restart" or "continue".

        ``dense(t)`` is the step's dense output; ``signs_new``, if given, the witnesses' signs at t_new
        (computed by the driver, e.g. in machine code), else they are evaluated here.
        """
        if not self.event_list:
            return "continue"
        crossings = []
        new_signs = []
        end_bytes = None  # x_new's bits: the witness evaluated at t_new is not evaluated again at the same state
        for i, ev in enumerate(self.event_list):
            if signs_new is None:
                g_new = ev.witness(t_new, x_new)
                s_new = bool(g_new > 0)
            else:
                g_new, s_new = None, bool(signs_new[i])
            new_signs.append(s_new)
            if s_new == self.signs[i]:
                continue
            direction = 1 if s_new else -1
            if ev.direction not in (0, direction):
                continue
            if g_new is not None and end_bytes is None:
                end_bytes = np.asarray(x_new, dtype=float).tobytes()
            tc = self._locate(ev, i, dense, t_old, t_new, None if g_new is None else (end_bytes, g_new))
            crossings.append((tc, i, direction))
        self.rearmed = [False] * len(self.event_list)
        crossings.sort(key=lambda c: (c[0], c[1]))
        while crossings:
            t_star = crossings[0][0]
            group = [c for c in crossings if c[0] <= t_star + SIMULTANEOUS_TOL]
            crossings = crossings[len(group):]
            self._sample_dense(dense, t_star, t_new)
            x = dense(t_star)
            changed, fired = False, []
            for _, i, direction in group:
                ev = self.event_list[i]
                if t_star - self.last_handled[i] < ev.min_interval:
                    self.suppressed += 1
                    continue
                self.last_handled[i] = t_star
                self.context.crossing = direction
                action = ev.handle(t_star, x.copy(), self.context) or EventAction()
                x_before = x
                if action.state is not None:
                    x = np.asarray(action.state, dtype=float).copy()
                self._apply(i, t_star, action, x_before, x_after=x if action.state is not None else None)
                if self.status != "completed" or self._zeno(ev, action, t_star, x):
                    return "stop"
                if action.state is not None or action.restart:
                    changed = True
                    rearm = action.state is not None if action.rearm is None else action.rearm
                    if rearm:
                        fired.append((i, direction))
            if changed:
                self.t, self.x = t_star, x
                self.restarts += 1
                self._record_modes(t_star)
                for i, direction in fired:
                    ev = self.event_list[i]
                    # re-arm on the side the next crossing starts from (the reset left x on g = 0)
                    self.signs[i] = ev.direction < 0 if ev.direction else direction < 0
                    self.rearmed[i] = True
                return "restart"
        self.signs = new_signs
        return "continue"

    def _locate(self, ev, i, dense, t_a, t_b, end=None) -> float:
        """The crossing of event i's witness in the step [t_a, t_b] on its dense output; ``end``: (the bytes of the
        state at t_b, the witness there) if evaluated already: a dense output at t_b with those bits is not
        evaluated again (the same value; a condition-number witness costs a mass matrix and its factors)."""
        def g(t):
            x = dense(t)
            if end is not None and t == t_b and x.tobytes() == end[0]:
                return end[1]
            return ev.witness(t, x)

        if self.rearmed[i] and (g(t_a) > 0) != self.signs[i]:
            # The witness starts on its surface (just reset): the crossing is the one out of the first probe on
            # the re-armed side, probing at t_a + h/2^j (a short excursion right after the reset, e.g. a ball's
            # flight in a long step) and at t_a + h·j/REARM_PROBES; none means it never left the surface (an
            # event at t_a, counted towards the Zeno rule).
            h = t_b - t_a
            probes = sorted({t_a + h * 0.5**j for j in range(1, 41)} | {t_a + h * j / REARM_PROBES
                                                                        for j in range(1, REARM_PROBES)})
            for tj in probes:
                if tj > t_a and (g(tj) > 0) == self.signs[i]:
                    return crossing(g, tj, t_b)
            return t_a
        return crossing(g, t_a, t_b)

    def _apply(self, i, t, action: EventAction, x, x_after=None):
        ev = self.event_list[i]
        kind = action.kind or ev.kind
        if action.warning:
            self.warns.append(RunWarning(kind, action.warning))
        if action.record or action.stop:
            record = event_record(kind, t, x, action.message or f"{kind} at t = {t:.6g} s")
            if x_after is not None:
                record["state_after"] = [float(v) for v in x_after]
            for key, value in action.data.items():
                if key in _RESERVED:
                    raise ValueError(f"event data may not set {key!r} (reserved)")
                record[key] = value
            modes = self._modes()
            if modes:
                record["modes"] = modes
            self.events.append(record)
        if action.stop:
            self.status, self.message, self.stop_reason = "failed", action.message or f"{kind} at t = {t:.6g} s", kind

    def _zeno(self, ev, action, t, x) -> bool:
        kind = action.kind or ev.kind
        recent = self.recent[kind]
        recent.append(t)
        span = ZENO_SPAN_RATIO * self.t_end
        if len(recent) == ZENO_COUNT and t - recent[0] < span:
            self._stop("zeno", t, x, f"Zeno behaviour at t = {t:.6g} s: {ZENO_COUNT} '{kind}' events within "
                                     f"{t - recent[0]:.3g} s (< {span:.3g} s); the events accumulate at one instant")
            return True
        return False

    def _modes(self) -> dict:
        out = {}
        for name, obj in (("plant", self.plant), ("controller", self.controller)):
            modes = modes_of(obj)
            if modes:
                out[name] = modes
        return out

    def _record_modes(self, t):
        modes = self._modes()
        if modes:
            self.mode_history.append({"time": float(t), **modes})

    # ------------------------------------------------------------------ sampled controllers
    def _update_controller(self, f_end=None):
        """z ← controller.update(t_k, q, q̇, z, q̈) at the sample instant t_k = k·T (self.x is the state there);
        ``f_end``, if given, is F(t_k, x) with the inputs held until t_k (e.g. a Runge-Kutta solver's last
        derivative), else it is evaluated."""
        t_k = self.k_next * self.sample_time
        q, qd, z = split(self.x, self.dof)
        xd = f_end if f_end is not None else self.loop.derivative(t_k, self.x)
        qdd = np.array(xd[self.dof : 2 * self.dof])
        z_new = np.asarray(self.controller.update(t_k, q, qd, z, qdd), dtype=float)
        self.x = np.concatenate([q, qd, z_new])
        self.t = t_k
        self.updates += 1
        self.k_next += 1
        self._after_jump(t_k, held=True)

    def _after_jump(self, t, held=False, only=None) -> bool:
        """The jump of the state or of a held input at t: the axes a held input stops first (``held``:
        :meth:`_stop_held`), then every event's :meth:`~flexarm.events.StateEvent.after_jump` on the state after
        it (self.x), where the jump may have made its mode invalid (e.g. a held input, or a rate feedback, past a
        screw's breakaway force); a restart where anything changed.  The one path of every jump that holds an
        input: a sampled controller's update, a caller's held efforts (:mod:`flexarm.stepping`) and a continuous
        controller's held zero (:meth:`held_zero`).

        Parameters
        ----------
        t : float
            The jump's instant, s.
        held : bool
            Whether inputs are held from t on (their held zeros stop the moving screw axes).
        only : collection of int, optional
            ``held`` on these axes' inputs alone (a continuous controller's held zeros), whose stop is then the
            only jump: if none stops, the state did not jump and the events are not asked.  None: the state
            jumped at t (a sampled controller's update, the caller's held values) and, if ``held``, every input
            is held.

        Returns
        -------
        bool
            Whether the state or a mode changed (the integration restarts at t).
        """
        changed = held and self._stop_held(t, only)
        if only is not None and not changed:
            return False
        for i, ev in enumerate(self.event_list):
            action = ev.after_jump(t, self.x.copy(), self.context)
            if action is None:
                continue
            x_before = self.x
            if action.state is not None:
                self.x = np.asarray(action.state, dtype=float).copy()
            self._apply(i, t, action, x_before, x_after=self.x if action.state is not None else None)
            changed = True
            if self.status != "completed":
                return True
        if changed:
            self.restarts += 1
            self._record_modes(t)
        return changed

    def _stop_held(self, t, only=None) -> bool:
        """Stop the axes whose drive locks with the input held from t on (the plant's ``held_stops``: a moving
        axis whose leadscrew's held input jumped to u = 0): their rates drop to zero, an impulsive stop recorded
        as ``screw_locks``. True if a rate changed.

        Parameters
        ----------
        t : float
            The jump's instant, s (self.x: the state after the jump).
        only : collection of int, optional
            The axes whose input is held from t on (a continuous controller's held zeros); None: every input is
            (a sampled controller's update, a stepped arm's held efforts).

        Returns
        -------
        bool
            Whether the state changed.
        """
        d = self.dof
        x = self.x
        if not np.any(x[d : 2 * d]):
            return False
        u = np.asarray(self.loop.inputs(t, x), dtype=float)
        axes = self.plant.held_stops(x[d : 2 * d], u)
        if only is not None:
            axes = tuple(k for k in axes if k in only)
        if not axes:
            return False
        x_after = np.array(x, dtype=float)
        for k in axes:
            x_after[d + k] = 0.0
        labels = self.plant.coordinate_labels
        for k in axes:
            record = event_record("screw_locks", t, x,
                                  f"the {labels[k]} screw locks at t = {t:.6g} s (held input u = 0): the axis stops "
                                  f"from {float(x[d + k]):.6g} {self.plant.rate_units[k]}")
            record["state_after"] = [float(v) for v in x_after]
            record.update({"axis": labels[k], "input_force": float(u[k]), "rate_before": float(x[d + k])})
            self.events.append(record)
        self.x = x_after
        return True

    # ------------------------------------------------------------------ samples and stops
    def _sample_dense(self, dense, t_limit, t_new, exclusive=False):
        """Grid samples with t <= t_limit (< t_limit if ``exclusive``) from the dense output of the step."""
        tol = GRID_TOL * max(1.0, t_limit)
        while self.filled < self.grid.size:
            tg = self.grid[self.filled]
            if tg > t_limit + tol or (exclusive and tg >= t_limit - tol):
                break
            self.samples[self.filled] = dense(min(tg, t_new))
            self.filled += 1

    def _unsample(self, t_k):
        """Forget the grid samples taken at t_k (within the grid tolerance) before a jump of the state there."""
        tol = GRID_TOL * max(1.0, t_k)
        while self.filled > 1 and self.grid[self.filled - 1] >= t_k - tol:
            self.filled -= 1
            self.samples[self.filled] = np.nan

    def _sample_state(self, t, x):
        """Grid samples at t (within the grid tolerance) from the state x."""
        tol = GRID_TOL * max(1.0, t)
        while self.filled < self.grid.size and self.grid[self.filled] <= t + tol:
            self.samples[self.filled] = x
            self.filled += 1

    def _stop(self, kind, t, x, message, event_message=None, data=None):
        self.status, self.message, self.stop_reason = "failed", message, kind
        record = event_record(kind, t, x, event_message or message)
        record.update(data or {})
        self.events.append(record)

    def _fail_in_rhs(self, exc):
        """A failure raised while evaluating the closed loop: the run ends at the last accepted step.

        If the steps had already collapsed before the trial stages began to fail (the last step the integrator
        took on its own, or before any step the first it proposed, was below the collapse threshold), the
        failure is a symptom and the run's reason is ``step_collapse``: so the two paths, whose integrators
        fail differently at such steps, agree.  Steps shortened by the retries themselves (a model that fails
        beyond some instant) do not count: the failure then keeps its own kind.
        """
        kind = failure_kind(exc)
        text = str(exc) if kind != "model_failure" else f"{type(exc).__name__}: {exc}"
        own = self.free_step if self.free_step is not None else self.chain_step
        if own is not None and own < self.min_step:
            t = self.t_acc
            self._stop("step_collapse", t, np.array(self.x_acc),
                       f"step-size collapse at t = {t:.6g} s: the steps had fallen to {own:.3g} s (< "
                       f"solver.min_step_ratio x t_end = {self.min_step:.3g} s) when the trial stages failed "
                       f"({kind.replace('_', ' ')}: {text}); the run would not end",
                       data={"step": own, "stage_failure": kind})
            return
        self._fail(kind, text, getattr(exc, "condition", None))  # (an exception's optional detail, no plug-in)

    def _fail(self, kind, text, condition=None):
        """End the run at the last accepted step with a right-hand-side failure of ``kind``."""
        t_fail, x_fail = self.t_acc, np.array(self.x_acc)
        self.t = t_fail
        if kind == "r_min":
            # A trial stage went past r = 0 before the step could finish: estimate the crossing of r_min from
            # the last accepted state (r, ṙ) and keep everything up to that step.
            r_min = next((ev.r_min for ev in self.event_list if isinstance(ev, MinimumLength)), 0.0)
            rate = x_fail[self.dof]
            tc = t_fail + (max(x_fail[0] - r_min, 0.0) / -rate if rate < 0 and x_fail[0] > 0 else 0.0)
            text = (f"protruding length r reached solver.r_min = {r_min:.6g} m at t ~ {tc:.6g} s (extrapolated "
                    f"from the last accepted step at t = {t_fail:.6g} s, r = {x_fail[0]:.6g} m); r -> 0 is outside "
                    "the beam model")
            self._stop("r_min", t_fail, x_fail, text)
            return
        data = {} if condition is None else {"condition": float(condition)}
        self._stop(kind, t_fail, x_fail, f"{kind.replace('_', ' ')} after t = {t_fail:.6g} s (last accepted "
                                         f"step): {text}", event_message=text, data=data)


class ScipyIntegration(HybridIntegration):
    """The hybrid integration with a SciPy solver (:data:`SOLVER_NAMES`), restarted at every event and sample
    instant.

    ``method`` is the solver's name, ``options`` its keyword arguments (rtol, atol, max_step); ``"auto"``
    (``solver.method``, whose rule chooses on the compiled kernel only: flexarm.compiled.method_choice) is DOP853.
    """

    def __init__(self, loop, x0, *, method, options, **kwargs):
        from scipy import integrate

        super().__init__(loop, x0, **kwargs)
        self.method, self.options = ("DOP853" if method == AUTO_METHOD else method), options
        self.solver_class = getattr(integrate, self.method)

    def forced_step(self) -> float:
        return float(self.options.get("max_step", np.inf))

    def stability_limit(self):
        bound = STABILITY_LIMITS.get(self.method)
        return None if bound is None else (self.method, bound)

    def _segment(self):
        """Integrate from (self.t, self.x) to the next restart: a sample instant, t_end, an event or a stop."""
        t_bound, at_instant = self.segment_bound()
        kwargs = dict(self.options)
        first = self.first_step_of_segment(t_bound)
        if first is not None:
            kwargs["first_step"] = first
        self.t_acc, self.x_acc = self.t, self.x  # a failure in the solver's first evaluation fails here
        solver = self.solver_class(self.loop.derivative, self.t, self.x, t_bound, **kwargs)
        try:
            self._read_signs()
            restarted = self._steps(solver, t_bound, at_instant)
        finally:
            self.nfev += int(solver.nfev)
            # SciPy's OdeSolver (a third-party object, not a flexarm interface): only the implicit methods count
            # Jacobians and LU decompositions
            self.njev += int(getattr(solver, "njev", 0))
            self.nlu += int(getattr(solver, "nlu", 0))
        if restarted or self.status != "completed":
            return
        # the solver reached t_bound
        self.t, self.x = float(solver.t), solver.y.copy()
        if at_instant:
            # a Runge-Kutta solver's last derivative is F(t_k, x_k) with the inputs held until t_k
            f_end = solver.f if self.method in _RUNGE_KUTTA else None
            self._update_controller(f_end)
            self._sample_state(self.t, self.x)

    def _steps(self, solver, t_bound, at_instant) -> bool:
        """Step ``solver`` until it finishes (False) or an event or a retry restarts the integration (True)."""
        while solver.status == "running":
            t_old = float(solver.t)
            x_old = solver.y.copy()
            # h_abs: the step SciPy's solver (third-party) will try next; LSODA's wrapper has none
            h_try = float(getattr(solver, "h_abs", 0.0) or solver.step_size or (t_bound - t_old))
            try:
                msg = solver.step()
            except MODEL_FAILURES:
                # A trial stage failed (e.g. it went past r = 0 or into a singular configuration) before the
                # step was accepted: retry from the last accepted state with a quarter of the step, so that a
                # crossing of the limit is located on accepted steps.
                if self._stage_failed(t_old, x_old, h_try, t_bound):
                    return True
                raise
            if solver.status == "failed":
                self._stop("solver_failure", solver.t, solver.y, f"solver failure at t = {solver.t:.6g} s: {msg}",
                           event_message=msg)
                return False
            self.steps += 1
            t_new, x_new = float(solver.t), solver.y
            self.t_acc, self.x_acc, self.t_reached = t_new, x_new, t_new
            self.h_last = t_new - t_old
            # the step the solver would take next (a step cut short by t_bound says nothing about the dynamics)
            self.h_next = float(getattr(solver, "h_abs", self.h_last))  # (SciPy's; LSODA's wrapper has none)
            if not np.isfinite(x_new).all():
                self._stop("non_finite_state", t_new, x_old, f"non-finite state at t = {t_new:.6g} s",
                           event_message="state became NaN/inf after this time")
                return False
            dense = solver.dense_output()
            outcome = self._events_in_step(dense, t_old, t_new, x_new)
            if outcome == "stop":
                return False
            if outcome == "restart":
                return True
            self.t, self.x = t_new, x_new.copy()
            # samples up to t_new; at a sample instant the sample at t_k is taken after the update
            end_of_interval = at_instant and solver.status == "finished"
            self._sample_dense(dense, t_new, t_new, exclusive=end_of_interval)
            if not self._after_step(t_new, x_new, self.h_last, cut_short=t_new >= t_bound):
                return False
        return False


def stiff_message(method: str, rho: float, limit: float, steps: float, horizon: str, remedy: str) -> str:
    """The stiffness stop's message: the closed loop's fastest eigenvalue ``rho`` (rad/s) keeps the explicit
    ``method``'s step below ``limit``/ρ, ``steps`` steps over ``horizon`` (its text, e.g. "t_end = 10 s"); then
    ``remedy`` (what to do instead) and the usual cause."""
    return (f"stiff at t = 0 s: the closed loop's fastest eigenvalue ρ = {frequency_text(rho, 3)} "
            f"keeps {method}'s step below {limit:g}/ρ = {limit / rho:.3g} s, at least {steps:.3g} steps over "
            f"{horizon} (more than {MAX_FORCED_STEPS:,}); {remedy}, or make the loop's fastest pole slower (a servo "
            "damping ratio ζ puts one at about 2ζω)")


def fastest_rate_of(derivative, points) -> float:
    """ρ, rad/s: the largest |eigenvalue| of the Jacobian of ``derivative(t, x)`` at t = 0 (forward differences,
    increments 1.5e-8·max(1, |x_j|)) over the states ``points``; a point where it cannot be evaluated gives no
    estimate (0 if none can)."""
    rho = 0.0
    for x0 in points:
        try:
            with np.errstate(all="ignore"):
                f0 = np.asarray(derivative(0.0, x0), dtype=float)
                J = np.empty((x0.size, x0.size))
                for j in range(x0.size):
                    h = 1.5e-8 * max(1.0, abs(x0[j]))
                    x = x0.copy()
                    x[j] += h
                    J[:, j] = (np.asarray(derivative(0.0, x), dtype=float) - f0) / h
                value = float(np.max(np.abs(np.linalg.eigvals(J)))) if np.isfinite(J).all() else 0.0
        except Exception:  # noqa: BLE001 - a point the model cannot evaluate gives no estimate
            continue
        rho = max(rho, value)
    return rho


def split(x, dof):
    """(q, q̇, z) views of a state x."""
    return x[:dof], x[dof : 2 * dof], x[2 * dof :]


def crossing(f, a: float, b: float) -> float:
    """The zero of f in [a, b] by Brent's method (to CROSSING_XTOL), or b if f does not change sign there."""
    try:
        return float(brentq(f, a, b, xtol=CROSSING_XTOL))
    except ValueError:  # no sign change inside the step (the crossing was at an end point)
        return float(b)


def event_record(kind: str, t: float, x, text: str) -> dict:
    """An entry of ``result.events``: kind, time (s), message and the state x."""
    return {"kind": kind, "time": float(t), "message": text, "state": [float(v) for v in np.asarray(x)]}
