"""The closed loop: plant + controller as first-order ODEs, solved by an interchangeable SciPy solver.

State vector (the report's 17 states for n = 2)::

    x = [q (dof), q̇ (dof), z (controller states)]

The simulator knows only the plant's ``state_derivative`` and the :class:`~flexarm.controllers.Controller`
interface, so a new controller or arm needs no change here.  It steps the solver itself (as
``scipy.integrate.solve_ivp`` does) so that whatever was computed before a failure is kept, and so that it
can stop at events and at the sample instants of a digital controller.  A plant may name its coordinates,
their units and its inputs (``coordinate_labels``, ``coordinate_units``, ``rate_units``, ``input_names``,
``input_units``); one without the telescoping geometry (``checks_telescoping_geometry = False``, e.g. the
two-mass model) skips the r checks.

Every run ends, with a named reason
-----------------------------------
A run reaches t_end (status "completed") or stops (status "failed", exit 3 from the command line) with an
event of one of these kinds, carrying the time, the state and a message; the samples up to then are kept.
The checks, in the order they are made (the compiled path, :mod:`flexarm.compiled`, makes the same ones in
the same order, so both paths give one diagnosis per failure):

In every evaluation of the right-hand side F(t, x) (also the trial stages of a step):

1. the state x is finite — else ``non_finite_state``;
2. r > 0 (telescoping plants) — else ``r_min`` (the beam model is singular at r ≤ 0; the crossing of
   ``solver.r_min`` is extrapolated from the last accepted step);
3. the controller's inputs u are finite — else ``non_finite_state``;
4. the mass matrix M(q) is finite, 5. the generalized forces f(q, q̇, u) are finite — else
   ``non_finite_state`` (overflow, infinite mass);
6. the free block of M is positive definite (Cholesky; pivot ratio > SINGULAR_PIVOT_RATIO) — else
   ``singular_mass_matrix`` with its condition number;
7. ẋ is finite — else ``non_finite_state``.

A failure in a trial stage of a step is retried from the last accepted state with a quarter of the step
(STAGE_RETRIES = 8 times in a row at most), so that a limit is located on accepted steps (e.g. r reaching
r_min although a long stage went past r = 0); after that the failure ends the run at the last accepted step.  Any other exception of the model or the
controller (ValueError, ZeroDivisionError, LinAlgError) is ``model_failure``; a failure the SciPy solver
reports itself is ``solver_failure``.

At t = 0, before the integration: the right-hand-side checks at x0, then the events' ``initialize`` (r0
above r_min, the condition number within its limit, the plant's and controller's own), then a sampled
controller's first update.

After every accepted step [t_a, t_b]:

1. ``solver_failure`` (the step could not be taken);
2. the new state is finite — else ``non_finite_state``;
3. state events (:mod:`flexarm.events`), crossings located in time, the earliest first; on a tie the
   model-validity events (:mod:`flexarm.validity`) in this order — ``r_min`` (r reaches
   ``solver.r_min``: stop), ``singular_mass_matrix`` (the free block's condition number passes
   ``solver.max_condition``: stop), ``geometry_exit``/``geometry_return`` (r passes L2: a warning, or a stop
   with ``solver.strict_geometry``) — then the plant's events, then the controller's;
4. the output samples up to t_b (or up to the event);
5. ``step_collapse``: STEP_COLLAPSE_STEPS (100) consecutive accepted steps each shorter than
   ``solver.min_step_ratio`` × t_end (default 1e-9: the run would need 1e9 more steps; steps cut short by
   a sample instant or t_end do not count);
6. ``wall_time``: the run has taken ``solver.max_wall_time`` seconds of wall-clock time (default 3600);
7. the progress callback;
8. at a sample instant of a sampled controller, its update (below).

Other stops: ``zeno`` (events accumulating at one instant, see :mod:`flexarm.events`) and any event whose
handler stops the run.  ``solver_stats["stop_reason"]`` is the kind that ended the run ("t_end" if none).

State events
------------
A plant or controller with a method ``events()`` (a sequence of :class:`flexarm.events.StateEvent`) gets
its witnesses checked after every accepted step; a crossing is located on the dense output (Brent's
method), the samples run up to it, the handler may reset the state, switch a discrete mode (kept by the
plant in ``discrete_modes``), record, warn or stop, and the integrator restarts from there.  Simultaneous
events, re-arming, chattering and Zeno rules: :mod:`flexarm.events`.

Sampled controllers
-------------------
A controller with ``sample_time`` = T > 0 (:class:`~flexarm.controllers.Controller`): the integration stops
exactly at every t_k = k·T < t_end (k = 0, 1, …; the solver's end point is set there), the plant's
acceleration q̈(t_k) is computed with the inputs held until then, z is replaced by
``controller.update(t_k, q, q̇, z, q̈)`` and the solver restarts (with the last step size as its first step).
Between instants ż = 0, so the held inputs are piecewise constant with jumps only at t_k.  Output samples
are right-continuous: a sample at t_k shows the updated z.  Events inside a sampling interval are handled as
for a continuous controller.

Results are sampled on a uniform grid by the solver's dense output, and the solver statistics (steps, RHS
and Jacobian evaluations, LU decompositions, restarts, controller updates, wall time) are recorded with every
run.
"""

from __future__ import annotations

import collections
import time as _time
import warnings as _warnings

import numpy as np
from scipy import integrate, optimize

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
from .plant import (
    INPUT_NAMES,
    INPUT_UNITS,
    NonFiniteModelError,
    SingularMassMatrixError,
)
from .results import SimulationResult, result_labels
from .validity import MAX_CONDITION, validity_events

SOLVERS = {
    "LSODA": integrate.LSODA,
    "BDF": integrate.BDF,
    "Radau": integrate.Radau,
    "RK45": integrate.RK45,
    "DOP853": integrate.DOP853,
}

#: Default ``solver.min_step_ratio``: a step shorter than this × t_end counts towards a step-size collapse.
MIN_STEP_RATIO = 1e-9
#: Consecutive accepted steps below ``min_step_ratio``·t_end that stop the run (``step_collapse``).
STEP_COLLAPSE_STEPS = 100
#: Default ``solver.max_wall_time``, s.
MAX_WALL_TIME = 3600.0
#: Relative tolerance within which a grid time counts as reached by a step end (s per s).
_GRID_TOL = 1e-12

#: Consecutive retries of a step whose trial stage failed (from the last accepted state, with 1/4 of the step).
STAGE_RETRIES = 8
#: Keys of an event record the handler's ``data`` may not replace.
_RESERVED = {"kind", "time", "message", "state", "state_after", "modes"}


class _Stop(Exception):
    """Raised inside the right-hand side to end the run cleanly."""


class _NoBeam(_Stop):
    """A solver stage reached r <= 0, where the beam model is singular."""


class _NonFinite(_Stop):
    """The state, the inputs or the state derivative became NaN or infinite."""


#: The exceptions that are failures of the model or the controller (a right-hand-side check, or arithmetic).
_MODEL_FAILURES = (SingularMassMatrixError, _Stop, NonFiniteModelError, FloatingPointError, np.linalg.LinAlgError,
                   ZeroDivisionError, OverflowError, ValueError)


def output_grid(t_end: float, output_step: float) -> np.ndarray:
    """Uniform sample times 0, Δ, 2Δ, … ≤ t_end (s)."""
    count = int(np.floor(t_end / output_step + 1e-9))
    return np.arange(count + 1) * output_step


class ClosedLoop:
    """The diagram: plant and controller wired together as one continuous system ẋ = F(t, x).

    :meth:`derivative` makes the right-hand-side checks 1–7 of the module docstring, in that order.
    """

    def __init__(self, plant, controller):
        self.plant = plant
        self.controller = controller
        self.dof = plant.dof
        self.n_states = 2 * plant.dof + controller.n_states
        self.rhs_evaluations = 0
        # q[0] is the telescoping length r, kept in (0, L2], unless the plant says it has no such geometry
        self.checks_geometry = getattr(plant, "checks_telescoping_geometry", True)

    def split(self, x):
        d = self.dof
        return x[:d], x[d : 2 * d], x[2 * d :]

    def inputs(self, t, x) -> np.ndarray:
        q, qd, z = self.split(x)
        return np.asarray(self.controller.output(t, q, qd, z), dtype=float)

    def derivative(self, t, x) -> np.ndarray:
        self.rhs_evaluations += 1
        if not np.all(np.isfinite(x)):
            raise _NonFinite("the state became NaN or infinite")
        q, qd, z = self.split(x)
        if self.checks_geometry and not q[0] > 0.0:
            raise _NoBeam(f"protruding length r = {q[0]:.6g} m <= 0: the beam model is singular there")
        try:
            u = np.asarray(self.controller.output(t, q, qd, z), dtype=float)
        except OverflowError:
            u = np.array([np.inf])
        if not np.all(np.isfinite(u)):
            raise _NonFinite(f"the controller's inputs u are not finite at t = {t:.6g} s")
        q_rate, qdd = self.plant.state_derivative(t, q, qd, u)
        zd = self.controller.state_derivative(t, q, qd, z)
        out = np.concatenate([q_rate, qdd, zd])
        if not np.all(np.isfinite(out)):
            raise _NonFinite(f"the state derivative became NaN or infinite at t = {t:.6g} s")
        return out


def simulate(plant, controller, q0, qd0, *, t_end: float = 10.0, output_step: float = 0.05,
             method: str = "LSODA", rtol: float = 1e-7, atol: float = 1e-9, max_step: float = np.inf,
             first_step: float | None = None, strict_geometry: bool = False, z0=None,
             coordinate_labels=None, metadata: dict | None = None, progress=None,
             closed_loop=None, r_min: float | None = None, max_condition: float = MAX_CONDITION,
             min_step_ratio: float = MIN_STEP_RATIO, max_wall_time: float = MAX_WALL_TIME,
             events=()) -> SimulationResult:
    """Simulate the closed loop from (q0, q̇0) and return the sampled, labelled result.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
    controller : flexarm.controllers.Controller
    q0, qd0 : array_like, shape (dof,)
        Initial coordinates (m, rad) and rates (m/s, rad/s).
    t_end, output_step : float
        Final time and sampling interval (s).
    method : {"LSODA", "BDF", "Radau", "RK45", "DOP853"}
        SciPy solver.  LSODA switches between Adams and BDF (Gear) methods, like the report's DGEAR.
    rtol, atol : float
        Relative and absolute error tolerances.
    max_step, first_step : float
        Solver step limits (s).
    strict_geometry : bool
        Stop (instead of warning) when r passes L2.
    coordinate_labels : sequence of str, optional
        Result column names of the coordinates (default: the report's r, theta, phi, q11, q12, …).
    progress : callable, optional
        ``progress(t, t_end)`` is called after every accepted step (s); for progress displays.  An exception
        it raises (e.g. a sweep's time limit) propagates.
    closed_loop : ClosedLoop-like, optional
        Replaces ``ClosedLoop(plant, controller)``: an object with the same ``derivative(t, x)`` (raising the
        same exceptions), ``inputs``, ``rhs_evaluations``, ``plant`` and ``controller``, e.g. the compiled
        right-hand side of :class:`flexarm.compiled.CompiledLoop`.
    r_min : float, optional
        Smallest protruding length r, m (default 10·sqrt(arm.A2), :func:`flexarm.validity.default_r_min`).
    max_condition : float
        Largest condition number of the free block of the mass matrix (inf: only the Cholesky test).
    min_step_ratio : float
        Step-size collapse threshold, relative to t_end (0: off).
    max_wall_time : float
        Wall-clock limit of the run, s (inf: none).
    events : sequence of flexarm.events.StateEvent
        Extra state events, handled after the plant's and the controller's.

    Returns
    -------
    SimulationResult
        Always returned, also when the run stopped: ``status`` is then ``"failed"``, ``message`` says when
        and why, ``solver_stats["stop_reason"]`` names it; the samples computed up to then are kept.
    """
    if method not in SOLVERS:
        raise ValueError(f"solver.method = {method!r}: must be one of {', '.join(SOLVERS)}")
    loop = ClosedLoop(plant, controller) if closed_loop is None else closed_loop
    z0 = controller.initial_state() if z0 is None else np.asarray(z0, dtype=float)
    x0 = np.concatenate([np.asarray(q0, float), np.asarray(qd0, float), z0])
    every = (validity_events(loop, x0.size, strict_geometry=strict_geometry, r_min=r_min,
                             max_condition=max_condition)
             + list(_declared_events(loop.plant)) + list(_declared_events(controller)) + list(events))
    run = _Run(loop, x0, t_end=t_end, grid=output_grid(t_end, output_step), method=method,
               options={"rtol": rtol, "atol": atol, "max_step": max_step}, first_step=first_step,
               events=every, progress=progress, min_step=min_step_ratio * t_end, max_wall_time=max_wall_time)
    with _warnings.catch_warnings(), np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        _warnings.simplefilter("ignore", category=UserWarning)  # LSODA's "excess work" chatter -> status
        run.execute()
    stats = {
        "method": method,
        "rtol": rtol,
        "atol": atol,
        "max_step": max_step,
        "first_step": first_step,
        "steps": run.steps,
        "rhs_evaluations": run.nfev,
        "rhs_evaluations_total": loop.rhs_evaluations,
        "jacobian_evaluations": run.njev,
        "lu_decompositions": run.nlu,
        "wall_time_s": run.wall,
        "final_time": float(run.t),
        "stop_reason": run.stop_reason,
        "restarts": run.restarts,
        "controller_updates": run.updates,
        "suppressed_events": run.suppressed,
        "stage_retries": run.stage_retries,
    }
    metadata = dict(metadata or {})
    if run.mode_history:
        metadata["modes"] = run.mode_history
    t = run.grid[: run.filled]
    X = run.samples[: run.filled]
    return _build_result(loop, t, X, run.status, run.message, run.events, run.warns, stats, coordinate_labels,
                         metadata)


def _declared_events(obj):
    method = getattr(obj, "events", None)
    return method() if callable(method) else ()


class _Run:
    """One integration: segments between restarts (events, sample instants), their samples and events."""

    def __init__(self, loop, x0, *, t_end, grid, method, options, first_step, events, progress, min_step,
                 max_wall_time):
        self.loop, self.plant, self.controller = loop, loop.plant, loop.controller
        self.dof = loop.plant.dof
        self.t_end, self.grid, self.method, self.options = float(t_end), grid, method, options
        self.first_step = first_step
        self.event_list = list(events)
        self.progress, self.min_step, self.max_wall_time = progress, float(min_step), float(max_wall_time)
        self._solver = None
        self.context = EventContext(plant=self.plant, controller=self.controller, loop=loop, t_end=self.t_end)
        self.t, self.x = 0.0, np.array(x0, dtype=float)
        self.samples = np.full((grid.size, x0.size), np.nan)
        self.filled = 0
        self.events: list[dict] = []
        self.warns: list[str] = []
        self.status, self.message, self.stop_reason = "completed", "reached t_end", "t_end"
        self.steps = self.nfev = self.njev = self.nlu = 0
        self.restarts = self.updates = self.suppressed = 0
        self.small_steps = 0
        self.retries_left, self.stage_retries = STAGE_RETRIES, 0
        self.h_last = self.h_next = None
        self.wall0 = _time.perf_counter()
        self.wall = 0.0
        T = getattr(self.controller, "sample_time", None)
        self.sample_time = float(T) if T else None
        self.k_next = 0  # index of the next sample instant t_k = k T
        n = len(self.event_list)
        self.signs = [False] * n
        self.rearmed = [False] * n
        self.last_handled = [-np.inf] * n
        self.recent = collections.defaultdict(lambda: collections.deque(maxlen=ZENO_COUNT))
        self.mode_history: list[dict] = []

    # ------------------------------------------------------------------ driver
    def execute(self):
        try:
            self._start()
            while self.status == "completed" and self.t < self.t_end:
                self._segment()
        except _MODEL_FAILURES as exc:
            self._fail_in_rhs(exc)
        if self.filled == 0:  # the initial state is always kept
            self.samples[0] = self.x
            self.filled = 1
        if self.status == "completed":
            self._sample_state(self.t, self.x)  # the last grid point, reached by the last step
        self.wall = _time.perf_counter() - self.wall0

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
        self._sample_state(0.0, self.x)

    def _segment(self):
        """Integrate from (self.t, self.x) to the next restart: a sample instant, t_end, an event or a stop."""
        t_bound = self.t_end
        at_instant = False
        if self.sample_time is not None:
            t_k = self.k_next * self.sample_time
            if t_k < self.t_end * (1 - 1e-15):
                t_bound, at_instant = t_k, True
        first = self.first_step
        if self.h_next is not None:  # a restart: go on with the step size the solver had reached
            first = min(self.h_next, t_bound - self.t)
        if first is not None and not first > 0:
            first = None
        kwargs = dict(self.options)
        if first is not None:
            kwargs["first_step"] = first
        self._solver = None  # a failure in the solver's first evaluation is a failure at (self.t, self.x)
        solver = SOLVERS[self.method](self.loop.derivative, self.t, self.x, t_bound, **kwargs)
        self._solver = solver
        try:
            self._read_signs()
            restarted = self._steps(solver, t_bound, at_instant)
        finally:
            self.nfev += int(solver.nfev)
            self.njev += int(getattr(solver, "njev", 0))
            self.nlu += int(getattr(solver, "nlu", 0))
        if restarted or self.status != "completed":
            return
        # the solver reached t_bound
        self.t, self.x = float(solver.t), solver.y.copy()
        if at_instant:
            # a Runge-Kutta solver's last derivative is F(t_k, x_k) with the inputs held until t_k
            f_end = solver.f if isinstance(solver, (integrate.RK23, integrate.RK45, integrate.DOP853)) else None
            self._update_controller(f_end)
            self._sample_state(self.t, self.x, inclusive=True)

    def _steps(self, solver, t_bound, at_instant) -> bool:
        """Step ``solver`` until it finishes (False) or an event restarts the integration (True)."""
        while solver.status == "running":
            t_old = float(solver.t)
            x_old = solver.y.copy()
            h_try = float(getattr(solver, "h_abs", 0.0) or solver.step_size or (t_bound - t_old))
            try:
                msg = solver.step()
            except _MODEL_FAILURES:
                if self.retries_left <= 0:
                    raise
                # A trial stage failed (e.g. it went past r = 0 or into a singular configuration) before the
                # step was accepted: retry from the last accepted state with a quarter of the step, so that a
                # crossing of the limit is located on accepted steps.
                self.retries_left -= 1
                self.stage_retries += 1
                self.t, self.x, self.h_next = t_old, x_old, 0.25 * min(h_try, t_bound - t_old)
                return True
            if solver.status == "failed":
                self._stop("solver_failure", solver.t, solver.y, f"solver failure at t = {solver.t:.6g} s: {msg}",
                           event_message=msg)
                return False
            self.steps += 1
            self.retries_left = STAGE_RETRIES
            t_new, x_new = float(solver.t), solver.y
            self.h_last = t_new - t_old
            # the step the solver would take next (a step cut short by t_bound says nothing about the dynamics)
            self.h_next = float(getattr(solver, "h_abs", self.h_last))
            if not np.all(np.isfinite(x_new)):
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
            if t_new < t_bound:
                self.small_steps = self.small_steps + 1 if self.h_last < self.min_step else 0
                if self.small_steps >= STEP_COLLAPSE_STEPS:
                    self._stop("step_collapse", t_new, x_new,
                               f"step-size collapse at t = {t_new:.6g} s: {STEP_COLLAPSE_STEPS} consecutive steps "
                               f"shorter than solver.min_step_ratio x t_end = {self.min_step:.3g} s (last "
                               f"{self.h_last:.3g} s); the run would not end",
                               data={"step": self.h_last})
                    return False
            elapsed = _time.perf_counter() - self.wall0
            if elapsed > self.max_wall_time:
                self._stop("wall_time", t_new, x_new,
                           f"wall-clock limit solver.max_wall_time = {self.max_wall_time:g} s reached at t = "
                           f"{t_new:.6g} s of {self.t_end:g} s", data={"wall_time_s": elapsed})
                return False
            if self.progress is not None:
                self.progress(t_new, self.t_end)
        return False

    # ------------------------------------------------------------------ events
    def _read_signs(self):
        for i, ev in enumerate(self.event_list):
            if not self.rearmed[i]:
                self.signs[i] = bool(ev.witness(self.t, self.x) > 0)

    def _events_in_step(self, dense, t_old, t_new, x_new) -> str:
        """Handle the crossings of the accepted step [t_old, t_new]: "stop", "restart" or "continue"."""
        if not self.event_list:
            return "continue"
        crossings = []
        new_signs = []
        for i, ev in enumerate(self.event_list):
            s_new = bool(ev.witness(t_new, x_new) > 0)
            new_signs.append(s_new)
            if s_new == self.signs[i]:
                continue
            direction = 1 if s_new else -1
            if ev.direction not in (0, direction):
                continue
            tc = self._locate(ev, i, dense, t_old, t_new)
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

    def _locate(self, ev, i, dense, t_a, t_b) -> float:
        def g(t):
            return ev.witness(t, dense(t))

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
                    return _crossing(g, tj, t_b)
            return t_a
        return _crossing(g, t_a, t_b)

    def _apply(self, i, t, action: EventAction, x, x_after=None):
        ev = self.event_list[i]
        kind = action.kind or ev.kind
        if action.warning:
            self.warns.append(action.warning)
        if action.record or action.stop:
            record = _event(kind, t, x, action.message or f"{kind} at t = {t:.6g} s")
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
            if getattr(self, "_solver", None) is not None:
                self.t = float(self._solver.t)  # the time the integrator reached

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
        """z ← controller.update(t_k, q, q̇, z, q̈) at the sample instant t_k = k·T (self.x is the state there)."""
        t_k = self.k_next * self.sample_time
        q, qd, z = _split(self.x, self.dof)
        xd = f_end if f_end is not None else self.loop.derivative(t_k, self.x)
        qdd = np.array(xd[self.dof : 2 * self.dof])
        z_new = np.asarray(self.controller.update(t_k, q, qd, z, qdd), dtype=float)
        self.x = np.concatenate([q, qd, z_new])
        self.t = t_k
        self.updates += 1
        self.k_next += 1

    # ------------------------------------------------------------------ samples and stops
    def _sample_dense(self, dense, t_limit, t_new, exclusive=False):
        """Grid samples with t <= t_limit (< t_limit if ``exclusive``) from the dense output of the step."""
        tol = _GRID_TOL * max(1.0, t_limit)
        while self.filled < self.grid.size:
            tg = self.grid[self.filled]
            if tg > t_limit + tol or (exclusive and tg >= t_limit - tol):
                break
            self.samples[self.filled] = dense(min(tg, t_new))
            self.filled += 1

    def _sample_state(self, t, x, inclusive=True):
        """Grid samples at t (within the grid tolerance) from the state x."""
        tol = _GRID_TOL * max(1.0, t)
        while self.filled < self.grid.size and self.grid[self.filled] <= t + tol:
            self.samples[self.filled] = x
            self.filled += 1

    def _stop(self, kind, t, x, message, event_message=None, data=None):
        self.status, self.message, self.stop_reason = "failed", message, kind
        record = _event(kind, t, x, event_message or message)
        record.update(data or {})
        self.events.append(record)
        if getattr(self, "_solver", None) is not None:
            self.t = float(self._solver.t)  # the time the integrator reached

    def _fail_in_rhs(self, exc):
        """A failure raised while evaluating the closed loop: the run ends at the last accepted step."""
        solver = getattr(self, "_solver", None)
        t_fail = float(solver.t) if solver is not None else self.t
        x_fail = solver.y.copy() if solver is not None else self.x
        self.t = t_fail
        if isinstance(exc, _NoBeam):
            # A trial stage went past r = 0 before the step could finish: estimate the crossing of r_min from
            # the last accepted state (r, ṙ) and keep everything up to that step.
            r_min = next((getattr(ev, "r_min", 0.0) for ev in self.event_list if ev.kind == "r_min"), 0.0)
            rate = x_fail[self.dof]
            tc = t_fail + (max(x_fail[0] - r_min, 0.0) / -rate if rate < 0 and x_fail[0] > 0 else 0.0)
            text = (f"protruding length r reached solver.r_min = {r_min:.6g} m at t ~ {tc:.6g} s (extrapolated "
                    f"from the last accepted step at t = {t_fail:.6g} s, r = {x_fail[0]:.6g} m); r -> 0 is outside "
                    "the beam model")
            self._stop("r_min", t_fail, x_fail, text)
            return
        if isinstance(exc, SingularMassMatrixError):
            kind = "singular_mass_matrix"
        elif isinstance(exc, (_NonFinite, NonFiniteModelError, FloatingPointError, OverflowError)):
            kind = "non_finite_state"
        else:
            kind = "model_failure"
        text = str(exc) if kind != "model_failure" else f"{type(exc).__name__}: {exc}"
        data = {}
        if getattr(exc, "condition", None) is not None:
            data["condition"] = float(exc.condition)
        self._stop(kind, t_fail, x_fail, f"{kind.replace('_', ' ')} after t = {t_fail:.6g} s (last accepted "
                                         f"step): {text}", event_message=text, data=data)


def _split(x, dof):
    return x[:dof], x[dof : 2 * dof], x[2 * dof :]


def _crossing(f, a: float, b: float) -> float:
    try:
        return float(optimize.brentq(f, a, b, xtol=CROSSING_XTOL))
    except ValueError:  # no sign change inside the step (the crossing was at an end point)
        return float(b)


def _event(kind: str, t: float, x, text: str) -> dict:
    return {"kind": kind, "time": float(t), "message": text, "state": [float(v) for v in np.asarray(x)]}


def _finite_or_nan(fn, size, *args):
    """``fn(*args)`` as a float array of ``size``; NaN where the model cannot be evaluated (overflow) or is not
    finite, so that result columns of a failed run never raise."""
    try:
        with np.errstate(all="ignore"):
            value = np.asarray(fn(*args), dtype=float).reshape(size)
    except (OverflowError, FloatingPointError, ValueError, ZeroDivisionError, np.linalg.LinAlgError):
        return np.full(size, np.nan)
    return np.where(np.isfinite(value), value, np.nan)


_ENERGY_KEYS = ("kinetic", "gravity", "strain", "total")


def _energies_or_nan(plant, q, qd) -> dict:
    try:
        with np.errstate(all="ignore"):
            e = plant.energies(q, qd)
        return {k: float(e[k]) if np.isfinite(e[k]) else np.nan for k in _ENERGY_KEYS}
    except (OverflowError, FloatingPointError, ValueError, ZeroDivisionError):
        return {k: np.nan for k in _ENERGY_KEYS}


def _build_result(loop, t, X, status, message, events, warns, stats, labels, metadata,
                  derived=None) -> SimulationResult:
    """Label the samples and add inputs, energies and tip deflections.

    ``derived``, if given, holds those columns precomputed (``{"inputs": (m, 3), "energies": {"kinetic": …,
    "gravity": …, "strain": …, "total": …}, "tip": (m, 2)}``, as the compiled path computes them).  Where the
    model cannot be evaluated at a sample (overflow after a failure) the derived columns hold NaN.
    """
    plant, controller = loop.plant, loop.controller
    d = plant.dof
    labels = list(labels or getattr(plant, "coordinate_labels", None) or result_labels(plant.n))
    units = {"t": "s"}
    data = {"t": t}
    coord_units = list(getattr(plant, "coordinate_units", ["m", "rad", "rad"] + ["m"] * (d - 3)))
    rate_units = list(getattr(plant, "rate_units", ["m/s", "rad/s", "rad/s"] + ["m/s"] * (d - 3)))
    input_names = getattr(plant, "input_names", INPUT_NAMES)
    input_units = getattr(plant, "input_units", INPUT_UNITS)
    for k, name in enumerate(labels):
        data[name] = X[:, k]
        units[name] = coord_units[k]
    for k, name in enumerate(labels):
        data[name + "_dot"] = X[:, d + k]
        units[name + "_dot"] = rate_units[k]
    for k, name in enumerate(controller.state_names):
        data[name] = X[:, 2 * d + k]
        units[name] = controller.state_units[k]
    if derived is None:
        nu = len(input_names)
        U = np.array([_finite_or_nan(loop.inputs, nu, ti, xi) for ti, xi in zip(t, X)]).reshape(len(t), nu)
        E = [_energies_or_nan(plant, xi[:d], xi[d : 2 * d]) for xi in X]
        energy = {key: np.array([e[key] for e in E]) for key in _ENERGY_KEYS}
        tip = (np.array([_finite_or_nan(plant.tip_deflection, 2, xi[:d]) for xi in X]).reshape(len(t), 2)
               if hasattr(plant, "tip_deflection") else None)
    else:
        U, energy, tip = derived["inputs"], derived["energies"], derived["tip"]
    for k, name in enumerate(input_names):
        data[name] = U[:, k]
        units[name] = input_units[k]
    for key in _ENERGY_KEYS:
        name = f"energy_{key}"
        data[name] = np.asarray(energy[key])
        units[name] = "J"
    if tip is not None:
        data["tip_V"], data["tip_W"] = tip[:, 0], tip[:, 1]
        units["tip_V"] = units["tip_W"] = "m"
    metadata = dict(metadata)
    metadata.setdefault("controller", controller.describe())
    metadata.setdefault("coordinates", labels)
    return SimulationResult(data=data, units=units, status=status, message=message, events=events,
                            warnings=warns, solver_stats=stats, metadata=metadata)
