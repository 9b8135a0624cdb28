"""The closed loop: plant + controller as first-order ODEs, solved by an interchangeable SciPy solver.

State vector (the report's 17 states for n = 2)::

    x = [q (dof), q̇ (dof), z (controller states)]

The simulator knows only the plant's ``state_derivative`` and the :class:`~flexarm.controllers.Controller`
interface, so a new controller or arm needs no change here.  It steps the solver itself (as
``scipy.integrate.solve_ivp`` does; the machinery is :mod:`flexarm.integration`) so that whatever was
computed before a failure is kept, and so that it can stop at events and at the sample instants of a
digital controller.  A plant may name its coordinates,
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
(STAGE_RETRIES = 20 times in a row at most, a factor 1e-12), so that a limit is located on accepted steps
(e.g. r reaching r_min although a long stage went past r = 0); after that the failure ends the run at the
last accepted step, with its own kind, unless the step the integrator proposed when its stages began to fail
was already below the step-collapse threshold: the failure is then a symptom and the reason is
``step_collapse`` (the reference and compiled integrators, whose step-size rules differ, fail differently at
such steps).  Any other exception of the model or the controller (ValueError,
ZeroDivisionError, LinAlgError) is ``model_failure``; a failure the SciPy solver reports itself is
``solver_failure``.

At t = 0, before the integration: the right-hand-side checks at x0, then the events' ``initialize`` (r0
above r_min, the condition number within its limit, the plant's and controller's own), then a sampled
controller's first update; then, for an explicit method, ``stiff`` if its stability alone would need more than
a million steps (t_end · ρ / c, ρ the closed loop's fastest eigenvalue at x0, c the method's limit,
:data:`~flexarm.integration.STABILITY_LIMITS`; :meth:`~flexarm.integration.HybridIntegration.stop_if_stiff`).

After every accepted step [t_a, t_b]:

1. ``solver_failure`` (the step could not be taken);
2. the new state is finite — else ``non_finite_state``;
3. state events (:mod:`flexarm.events`), crossings located in time, the earliest first; on a tie the
   model-validity events (:mod:`flexarm.validity`) in this order — ``r_min`` (r reaches
   ``solver.r_min``: stop), ``singular_mass_matrix`` (the free block's condition number passes
   ``solver.max_condition``: stop), ``geometry_exit``/``geometry_return`` (r passes L2: a warning, or a stop
   with ``solver.strict_geometry``), ``small_deflection`` (``|tip deflection|/r`` passes
   ``solver.max_relative_deflection``: a warning, or a stop with ``solver.validity = "strict"``),
   ``diverged`` (``|tip deflection|/r`` reaches ``solver.diverged_relative_deflection``: stop, status
   ``"diverged"``), ``geometry_peak`` (a peak of r beyond L2: recorded) — then the plant's events (its
   drives', e.g. a friction screw's stick and slip, then its force elements' and event sources', e.g. the
   end stops' contacts and impacts), then the controller's;
4. the output samples up to t_b (or up to the event);
5. ``step_collapse``: STEP_COLLAPSE_STEPS (100) consecutive accepted steps each shorter than
   ``solver.min_step_ratio`` × t_end (default 1e-9: the run would need 1e9 more steps; steps cut short by
   a sample instant or t_end do not count);
6. ``wall_time``: the run has taken ``solver.max_wall_time`` seconds of wall-clock time (default "auto": ten
   times what its horizon should cost, at least 20 s; :meth:`~flexarm.integration.HybridIntegration.auto_wall_limit`);
7. the progress callback;
8. at a sample instant of a sampled controller, its update (below).

Other stops: ``zeno`` (events accumulating at one instant, see :mod:`flexarm.events`) and any event whose
handler stops the run.  A run that stopped on ``diverged``, or whose model broke down after t = 0 (a
non-finite state, a singular mass matrix, a collapsed step size or solver) with ``|tip deflection|/r`` already
beyond ``solver.max_relative_deflection``, has the status ``"diverged"`` (:func:`flexarm.validity.record.mark_diverged`),
not ``"failed"``.  ``solver_stats["stop_reason"]`` is the kind that
ended the run ("t_end" if none).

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

import warnings as _warnings

import numpy as np

from .integration import (  # noqa: F401 - the compiled path and tests use these names from here
    MIN_STEP_RATIO,
    SOLVER_NAMES,
    STAGE_RETRIES,
    STEP_COLLAPSE_STEPS,
    ScipyIntegration,
)
from .errors import ParameterError, check_array, check_real, choice_hint, format_value
from .failures import NoBeamError, NonFiniteStateError, failure_messages
from .integration import crossing as _crossing  # noqa: F401
from .integration import event_record as _event  # noqa: F401
from .validity.record import mark_diverged
from .results import SimulationResult
from .validity import DIVERGED_RELATIVE_DEFLECTION, MAX_CONDITION, MAX_RELATIVE_DEFLECTION, validity_events
from .parameters.solver import MAX_OUTPUT_SAMPLES


def __getattr__(name):
    if name == "SOLVERS":  # name -> scipy.integrate solver class (imported when asked for: ~0.4 s)
        from scipy import integrate

        return {m: getattr(integrate, m) for m in SOLVER_NAMES}
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
        self.checks_geometry = plant.checks_telescoping_geometry

    def split(self, x):
        d = self.dof
        return x[:d], x[d : 2 * d], x[2 * d :]

    def inputs(self, t, x) -> np.ndarray:
        q, qd, z = self.split(x)
        return np.asarray(self.controller.output(t, q, qd, z), dtype=float)

    def derivative(self, t, x) -> np.ndarray:
        self.rhs_evaluations += 1
        if not np.isfinite(x).all():
            raise NonFiniteStateError(failure_messages.non_finite_state)
        q, qd, z = self.split(x)
        if self.checks_geometry and not q[0] > 0.0:
            raise NoBeamError(failure_messages.no_beam(q[0]))
        try:
            u = np.asarray(self.controller.output(t, q, qd, z), dtype=float)
        except OverflowError:
            u = np.array([np.inf])
        if not np.isfinite(u).all():
            raise NonFiniteStateError(failure_messages.non_finite_inputs(t))
        q_rate, qdd = self.plant.state_derivative(t, q, qd, u)
        zd = self.controller.state_derivative(t, q, qd, z)
        out = np.concatenate([q_rate, qdd, zd])
        if not np.isfinite(out).all():
            raise NonFiniteStateError(failure_messages.non_finite_derivative(t))
        return out


def simulate(plant, controller, q0, qd0, *, t_end: float = 10.0, output_step: float = 0.05,
             method: str = "LSODA", rtol: float = 1e-7, atol: float = 1e-9, max_step: float = np.inf,
             first_step: float | None = None, strict_geometry: bool = False, z0=None,
             coordinate_labels=None, metadata: dict | None = None, progress=None,
             closed_loop=None, r_min: float | None = None, max_condition: float = MAX_CONDITION,
             min_step_ratio: float = MIN_STEP_RATIO, max_wall_time: float | None = None,
             max_relative_deflection: float = MAX_RELATIVE_DEFLECTION,
             diverged_relative_deflection: float = DIVERGED_RELATIVE_DEFLECTION, strict_deflection: bool = False,
             events=()) -> SimulationResult:
    """Simulate the closed loop from (q0, q̇0) and return the sampled, labelled result.

    Parameters
    ----------
    plant : flexarm.plant_protocol.Plant
        The plant (any object with the plant interface: the arm, the two-mass model).
    controller : flexarm.controllers.Controller
        The controller closing the loop (its outputs are the plant's inputs, N and N·m).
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
    z0 : array_like, shape (controller.n_states,), optional
        Initial controller states (default: the controller's own, e.g. zero integrators).
    coordinate_labels : sequence of str, optional
        Result column names of the coordinates (default: the report's r, theta, phi, q11, q12, …).
    metadata : dict, optional
        Stored in the result's ``metadata`` (the runner puts the configuration there).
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
    max_wall_time : float or None
        Wall-clock limit of the run, s (inf: none); None (default): the limit that follows from the horizon,
        :data:`~flexarm.integration.WALL_TIME_MULTIPLE` times the run's expected cost and at least
        :data:`~flexarm.integration.WALL_TIME_FLOOR` s (:meth:`flexarm.integration.HybridIntegration.auto_wall_limit`).
    max_relative_deflection, diverged_relative_deflection : float
        ``|tip deflection|/r`` beyond which the small-deflection model is flagged (a warning; a stop with
        ``strict_deflection``) and at which the run stops with status ``"diverged"`` (inf: no such check).
    strict_deflection : bool
        Stop (instead of warning) when ``|tip deflection|/r`` passes ``max_relative_deflection``.
    events : sequence of flexarm.events.StateEvent
        Extra state events, handled after the plant's and the controller's.

    Returns
    -------
    SimulationResult
        Always returned, also when the run stopped: ``status`` is then ``"failed"`` (``"diverged"`` for a
        tip deflection that ran away, :func:`flexarm.validity.record.mark_diverged`), ``message`` says when
        and why, ``solver_stats["stop_reason"]`` names it; the samples computed up to then are kept.
    """
    if not isinstance(method, str) or method not in SOLVER_NAMES:  # (was a plain ValueError naming solver.method)
        raise ParameterError(f"method = {format_value(method)} is out of range: must be one of "
                             f"{', '.join(map(repr, SOLVER_NAMES))} (a SciPy solve_ivp method)"
                             + choice_hint(method, SOLVER_NAMES))
    t_end, output_step = _checked_horizon(t_end, output_step)
    _check_steps(t_end, rtol, atol, max_step, first_step)
    if progress is not None and not callable(progress):
        raise TypeError(f"simulate(..., progress): progress must be None or a callable progress(t, t_end) (s), not "
                        f"{type(progress).__name__} {progress!r:.60}")
    loop = _closed_loop(plant, controller) if closed_loop is None else closed_loop
    q0, qd0, z0 = _checked_start(loop.dof, controller, q0, qd0, z0)
    x0 = np.concatenate([q0, qd0, z0])
    every = run_events(loop, x0.size, strict_geometry=strict_geometry, r_min=r_min, max_condition=max_condition,
                       max_relative_deflection=max_relative_deflection,
                       diverged_relative_deflection=diverged_relative_deflection,
                       strict_deflection=strict_deflection, extra=events)
    run = ScipyIntegration(loop, x0, method=method, options={"rtol": rtol, "atol": atol, "max_step": max_step},
                           t_end=t_end, grid=output_grid(t_end, output_step), events=every, progress=progress,
                           min_step=min_step_ratio * t_end, max_wall_time=max_wall_time, first_step=first_step)
    with _warnings.catch_warnings(), np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        _warnings.simplefilter("ignore", category=UserWarning)  # LSODA's "excess work" chatter -> status
        run.execute()
    stats = {"method": method, "rtol": rtol, "atol": atol, "max_step": max_step, "first_step": first_step,
             **run.statistics()}
    metadata = dict(metadata or {})
    if run.mode_history:
        metadata["modes"] = run.mode_history
    t = run.grid[: run.filled]
    X = run.samples[: run.filled]
    result = _build_result(loop, t, X, run.status, run.message, run.events, run.warns, stats, coordinate_labels,
                           metadata)
    mark_diverged(result, max_relative_deflection, loop.plant)
    return result


def _checked_horizon(t_end, output_step) -> tuple[float, float]:
    """``t_end`` and ``output_step`` (s) as floats, or a ParameterError naming the one out of range (the rules of
    ``solver.t_end`` and ``solver.output_step``: a negative horizon gave an IndexError from the integrator, a
    zero step a ZeroDivisionError, an infinite horizon an OverflowError)."""
    t_end = check_real("t_end", t_end, what="end time of the simulation, s", lo=0.0, lo_open=True)
    output_step = check_real("output_step", output_step, what="output sampling interval, s", lo=0.0,
                             lo_open=True, hi=t_end, note=f" = t_end, at most {MAX_OUTPUT_SAMPLES:,} samples "
                             "(t_end/output_step + 1)")
    if not t_end / output_step < MAX_OUTPUT_SAMPLES:
        raise ParameterError(f"output_step = {format_value(output_step)} is out of range: t_end = {t_end:g} s would "
                             f"need {t_end / output_step + 1:.3g} output samples, at most {MAX_OUTPUT_SAMPLES:,} "
                             f"are allowed: must be >= {t_end / (MAX_OUTPUT_SAMPLES - 1):.3g} s (output sampling "
                             "interval, s)")
    return t_end, output_step


def _closed_loop(plant, controller) -> ClosedLoop:
    """``ClosedLoop(plant, controller)``, or a TypeError saying what to pass when they are not a plant and a
    controller (a RunConfig given as the plant raised AttributeError: 'RunConfig' object has no attribute 'dof')."""
    try:
        return ClosedLoop(plant, controller)
    except AttributeError:
        raise TypeError(f"simulate(plant, controller, q0, qd0): plant must be a Plant (flexarm.build_plant(config)) "
                        f"and controller a Controller (flexarm.build_controller(config, plant)), not "
                        f"{type(plant).__name__} and {type(controller).__name__}") from None


def _check_steps(t_end: float, rtol, atol, max_step, first_step) -> None:
    """A ParameterError naming a tolerance or step limit out of range (rtol = -1 was raised by SciPy to its floor
    of 100 machine epsilons silently, its warning being filtered; rtol = "1e-6" a UFuncTypeError from SciPy;
    max_step = 0 a result of one sample).  Arrays of tolerances (per state) are left to SciPy."""
    if np.ndim(rtol) == 0:
        check_real("rtol", rtol, what="relative tolerance of the integrator", lo=0.0, lo_open=True, hi=1.0,
                   hi_open=True)
    if np.ndim(atol) == 0:
        check_real("atol", atol, what="absolute tolerance of the integrator, state units", lo=0.0)
    check_real("max_step", max_step, what="largest integrator step, s", lo=0.0, lo_open=True, allow_inf=True)
    if first_step is not None:
        check_real("first_step", first_step, what="first integrator step, s", lo=0.0, lo_open=True, hi=t_end)


def _checked_start(dof: int, controller, q0, qd0, z0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The initial coordinates, rates and controller states as float arrays of the plant's and the controller's
    sizes, or a ParameterError naming the one of the wrong shape or not finite (a short q0 gave an IndexError
    when the result was built, a NaN one a result of NaN samples with status "completed")."""
    q0 = check_array("q0", q0, dof, what=f"the plant's {dof} coordinates, m and rad")
    qd0 = check_array("qd0", qd0, dof, what=f"the plant's {dof} rates, m/s and rad/s")
    n_z = controller.n_states
    z0 = controller.initial_state() if z0 is None else check_array(
        "z0", z0, n_z, what=f"the controller's {n_z} states")
    return q0, qd0, np.asarray(z0, dtype=float)


def run_events(loop, n_states: int, *, strict_geometry=False, r_min=None, max_condition=MAX_CONDITION,
               max_relative_deflection=MAX_RELATIVE_DEFLECTION,
               diverged_relative_deflection=DIVERGED_RELATIVE_DEFLECTION, strict_deflection=False,
               extra=()) -> list:
    """The state events of a run, in the order simultaneous ones are handled: the model-validity events
    (:func:`flexarm.validity.validity_events`), the plant's ``events()``, the controller's
    (:meth:`flexarm.controllers.Controller.events`), then ``extra``."""
    return (validity_events(loop, n_states, strict_geometry=strict_geometry, r_min=r_min,
                            max_condition=max_condition, max_relative_deflection=max_relative_deflection,
                            diverged_relative_deflection=diverged_relative_deflection,
                            strict_deflection=strict_deflection)
            + list(loop.plant.events()) + list(loop.controller.events()) + list(extra))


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
    labels = list(labels or plant.coordinate_labels)
    units = {"t": "s"}
    data = {"t": t}
    coord_units, rate_units = list(plant.coordinate_units), list(plant.rate_units)
    input_names, input_units = plant.input_names, plant.input_units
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
        # an arm (checks_telescoping_geometry, flexarm.plant_protocol.ArmPlant) has a tip; the two masses have not
        tip = (np.array([_finite_or_nan(plant.tip_deflection, 2, xi[:d]) for xi in X]).reshape(len(t), 2)
               if plant.checks_telescoping_geometry else None)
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
    result = SimulationResult(data=data, units=units, status=status, message=message, events=events,
                              solver_stats=stats, metadata=metadata)
    result.add_warnings(warns)  # flexarm.run_warnings.RunWarning each (the integration's, of its events' kinds)
    return result
