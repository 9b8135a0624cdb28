"""The closed loop: plant + controller as first-order ODEs, solved by an interchangeable SciPy solver.

State vector (the report's 17 states for n = 2)::

    x = [q (dof), q̇ (dof), z (controller states)]

The simulator knows only the plant's ``state_derivative`` and the :class:`~flexarm.controllers.Controller`
interface, so a new controller or arm needs no change here.  It steps the solver itself (as
``scipy.integrate.solve_ivp`` does) so that whatever was computed before a failure is kept:

- solver failure (step size too small, ...),
- a singular mass matrix (the report's S flag),
- a non-finite state,
- the protruding length r leaving (0, L2]: r > L2 is recorded as a warning (or stops the run with
  ``strict_geometry``); r <= 0 always stops it, the beam model being singular there.
  (Skipped for a plant whose ``checks_telescoping_geometry`` is False, e.g. the two-mass model; a plant may
  also name its coordinates, their units and its inputs: ``coordinate_labels``, ``coordinate_units``,
  ``rate_units``, ``input_names``, ``input_units``.)

Every event carries the time and the state.  Results are sampled on a uniform grid by the solver's dense
output, and the solver statistics (steps, RHS and Jacobian evaluations, LU decompositions, wall time) are
recorded with every run.
"""

from __future__ import annotations

import time as _time
import warnings as _warnings

import numpy as np

from .plant import INPUT_NAMES, INPUT_UNITS, SingularMassMatrixError
from .results import SimulationResult, result_labels
from .roots import brentq

#: solve_ivp methods; their classes come from scipy.integrate when this path runs (importing scipy.integrate
#: costs ~0.4 s, which the compiled path, also using this module's helpers, does not need)
SOLVER_NAMES = ("LSODA", "BDF", "Radau", "RK45", "DOP853")


def __getattr__(name):
    if name == "SOLVERS":  # name -> scipy.integrate solver class
        from scipy import integrate

        return {m: getattr(integrate, m) for m in SOLVER_NAMES}
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Stop(Exception):
    """Raised inside the right-hand side to end the run cleanly."""


class _NoBeam(_Stop):
    """A solver stage reached r <= 0, where the beam model is singular."""


class _NonFinite(_Stop):
    """The state or its derivative became NaN or infinite."""


def output_grid(t_end: float, output_step: float) -> np.ndarray:
    """Uniform sample times 0, Δ, 2Δ, … ≤ t_end (s)."""
    count = int(np.floor(t_end / output_step + 1e-9))
    return np.arange(count + 1) * output_step


class ClosedLoop:
    """The diagram: plant and controller wired together as one continuous system ẋ = F(t, x)."""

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
        u = np.asarray(self.controller.output(t, q, qd, z), dtype=float)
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
             closed_loop=None) -> SimulationResult:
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
        Stop (instead of warning) when r leaves (0, L2].
    coordinate_labels : sequence of str, optional
        Result column names of the coordinates (default: the report's r, theta, phi, q11, q12, …).
    progress : callable, optional
        ``progress(t, t_end)`` is called after every accepted step (s); for progress displays.
    closed_loop : ClosedLoop-like, optional
        Replaces ``ClosedLoop(plant, controller)``: an object with the same ``derivative(t, x)`` (raising the
        same exceptions), ``inputs``, ``rhs_evaluations``, ``plant`` and ``controller``, e.g. the compiled
        right-hand side of :class:`flexarm.compiled.CompiledLoop`.

    Returns
    -------
    SimulationResult
        Always returned, also when the run failed: ``status`` is then ``"failed"`` and ``message`` says when
        and why; the samples computed up to then are kept.
    """
    if method not in SOLVER_NAMES:
        raise ValueError(f"solver.method = {method!r}: must be one of {', '.join(SOLVER_NAMES)}")
    from scipy import integrate

    loop = ClosedLoop(plant, controller) if closed_loop is None else closed_loop
    z0 = controller.initial_state() if z0 is None else np.asarray(z0, dtype=float)
    x0 = np.concatenate([np.asarray(q0, float), np.asarray(qd0, float), z0])
    grid = output_grid(t_end, output_step)
    samples = np.full((grid.size, x0.size), np.nan)
    samples[0] = x0
    filled = 1
    checks = getattr(loop.plant, "checks_telescoping_geometry", True)
    L2 = plant.arm.L2 if checks else np.inf
    events: list[dict] = []
    warns: list[str] = []
    status, message = "completed", "reached t_end"
    outside = x0[0] > L2  # currently beyond the valid range (r > L2)?

    kwargs = {"rtol": rtol, "atol": atol, "max_step": max_step}
    if first_step is not None:
        kwargs["first_step"] = first_step
    wall0 = _time.perf_counter()
    steps = 0
    solver = None
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore", category=UserWarning)  # LSODA's "excess work" chatter -> status
        try:
            solver = getattr(integrate, method)(loop.derivative, 0.0, x0, t_end, **kwargs)
            while solver.status == "running":
                t_old, x_old = solver.t, solver.y.copy()
                msg = solver.step()
                if solver.status == "failed":
                    status, message = "failed", f"solver failure at t = {solver.t:.6g} s: {msg}"
                    events.append(_event("solver_failure", solver.t, solver.y, msg))
                    break
                steps += 1
                t_new, x_new = solver.t, solver.y
                if progress is not None:
                    progress(t_new, t_end)
                if not np.all(np.isfinite(x_new)):
                    status, message = "failed", f"non-finite state at t = {t_new:.6g} s"
                    events.append(_event("non_finite_state", t_new, x_old, "state became NaN/inf after this time"))
                    break
                dense = solver.dense_output()
                # Geometry: r must stay in (0, L2].
                r_new = x_new[0]
                stop_here = None
                if (r_new > L2) != outside:
                    tc = _crossing(lambda t: dense(t)[0] - L2, t_old, t_new)
                    kind = "geometry_exit" if not outside else "geometry_return"
                    text = (f"protruding length r exceeded L2 = {L2:g} m at t = {tc:.6g} s (the inside part of "
                            f"beam 2 would have negative length)" if not outside else
                            f"r returned inside (0, L2] at t = {tc:.6g} s")
                    events.append(_event(kind, tc, dense(tc), text))
                    if not outside:
                        warns.append(text)
                        if strict_geometry:
                            status, message = "failed", text + "; stopped (strict_geometry)"
                            stop_here = tc
                    outside = not outside
                if checks and r_new <= 0.0 and stop_here is None:
                    tc = _crossing(lambda t: dense(t)[0], t_old, t_new)
                    text = f"protruding length r reached 0 at t = {tc:.6g} s; the beam model is singular there"
                    events.append(_event("geometry_exit", tc, dense(tc), text))
                    status, message = "failed", text
                    stop_here = tc
                t_limit = t_new if stop_here is None else stop_here
                while filled < grid.size and grid[filled] <= t_limit + 1e-12 * max(1.0, t_limit):
                    samples[filled] = dense(min(grid[filled], t_new))
                    filled += 1
                if stop_here is not None:
                    break
        except (SingularMassMatrixError, _Stop, FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError,
                OverflowError, ValueError) as exc:
            t_fail = solver.t if solver is not None else 0.0
            x_fail = solver.y if solver is not None else x0
            if isinstance(exc, _NoBeam) and x_fail[0] > 0:
                # A trial stage went past r = 0 before the step could finish: estimate the crossing from
                # the last accepted state (r, ṙ) and keep everything up to that step.
                rate = x_fail[plant.dof]
                tc = t_fail + (x_fail[0] / -rate if rate < 0 else 0.0)
                text = (f"protruding length r reached 0 at t ~ {tc:.6g} s (extrapolated from the last accepted "
                        f"step at t = {t_fail:.6g} s, r = {x_fail[0]:.6g} m); the beam model is singular there")
                events.append(_event("geometry_exit", t_fail, x_fail, text))
                status, message = "failed", text
                exc = None
            if exc is not None:
                kind = ("singular_mass_matrix" if isinstance(exc, SingularMassMatrixError)
                        else "non_finite_state" if isinstance(exc, _NonFinite) else "model_failure")
                status = "failed"
                message = f"{kind.replace('_', ' ')} after t = {t_fail:.6g} s (last accepted step): {exc}"
                events.append(_event(kind, t_fail, x_fail, str(exc)))
    wall = _time.perf_counter() - wall0
    t = grid[:filled]
    X = samples[:filled]
    stats = {
        "method": method,
        "rtol": rtol,
        "atol": atol,
        "max_step": max_step,
        "first_step": first_step,
        "steps": steps,
        "rhs_evaluations": int(solver.nfev) if solver is not None else 0,
        "rhs_evaluations_total": loop.rhs_evaluations,
        "jacobian_evaluations": int(getattr(solver, "njev", 0)) if solver is not None else 0,
        "lu_decompositions": int(getattr(solver, "nlu", 0)) if solver is not None else 0,
        "wall_time_s": wall,
        "final_time": float(solver.t) if solver is not None else 0.0,
    }
    return _build_result(loop, t, X, status, message, events, warns, stats, coordinate_labels, metadata or {})


def _crossing(f, a: float, b: float) -> float:
    try:
        return float(brentq(f, a, b, xtol=1e-12))
    except ValueError:  # no sign change inside the step (the crossing was at an end point)
        return float(b)


def _event(kind: str, t: float, x, text: str) -> dict:
    return {"kind": kind, "time": float(t), "message": text, "state": [float(v) for v in np.asarray(x)]}


def _build_result(loop, t, X, status, message, events, warns, stats, labels, metadata,
                  derived=None) -> SimulationResult:
    """Label the samples and add inputs, energies and tip deflections.

    ``derived``, if given, holds those columns precomputed (``{"inputs": (m, 3), "energies": {"kinetic": …,
    "gravity": …, "strain": …, "total": …}, "tip": (m, 2)}``, as the compiled path computes them).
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
        U = np.array([loop.inputs(ti, xi) for ti, xi in zip(t, X)]).reshape(len(t), len(input_names))
        E = [plant.energies(xi[:d], xi[d : 2 * d]) for xi in X]
        energy = {key: np.array([e[key] for e in E]) for key in ("kinetic", "gravity", "strain", "total")}
        tip = (np.array([plant.tip_deflection(xi[:d]) for xi in X]).reshape(len(t), 2)
               if hasattr(plant, "tip_deflection") else None)
    else:
        U, energy, tip = derived["inputs"], derived["energies"], derived["tip"]
    for k, name in enumerate(input_names):
        data[name] = U[:, k]
        units[name] = input_units[k]
    for key in ("kinetic", "gravity", "strain", "total"):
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
