"""The compiled closed loop: plant + servo right-hand side and a DOP853 integration loop in numba.

:func:`simulate` has the interface and the behaviour of :func:`flexarm.simulator.simulate` (uniform output
grid, events with the run kept up to a failure, solver statistics, progress callback) but runs the whole
integration in machine code.  It handles the report's servo (:class:`~flexarm.controllers.
IntegralStateFeedback` with a step :class:`~flexarm.controllers.Reference`) and the motion profiles of
:mod:`flexarm.motion`; :func:`unsupported_reason` says why anything else must take the reference path.
"""

from __future__ import annotations

import time as _time

import numpy as np
from ..dop853 import dop853_coefficients as _dop  # SciPy's tables without importing scipy.integrate

from .. import motion as _motion
from ..controllers.base import Reference
from ..controllers.integral_state_feedback import IntegralStateFeedback
from ..controllers.integral_state_feedback import AXES as _SERVO_AXES
from ..plant import SINGULAR_PIVOT_RATIO, FlexibleArm
from .build import kernel_for, numba_available

#: Motion-profile class -> kind code of the kernel's ``_motion_acceleration``.
_MOTION_KINDS = {_motion.Constant: 0, _motion.Ramp: 1, _motion.Sine: 2, _motion.SpinUp: 3,
                 _motion.Polynomial: 4, _motion.SmoothStep: 5}
_DRIVE_KINDS = {"leadscrew": 0, "free": 1, "prescribed": 2}
#: Largest mode count the compiled path is offered for (the generated code grows ~ n^2.5; n = 6 takes
#: ~1 min to compile once).
MAX_MODES = 6
INTEGRATOR = "DOP853"
#: Number of progress reports over a run (the loop returns to Python this often when a callback is given).
PROGRESS_REPORTS = 100
#: Step-size control of the compiled DOP853: (safety, min factor, max factor, PI beta); see _kernel_template.
#: beta = 0.04 (Hairer's value for DOPRI5) halves the rejected steps of the base run against SciPy's rule
#: (0.9, 0.2, 10.0, 0.0), which :func:`simulate` reproduces with ``step_control="scipy"``.
STEP_CONTROL = (0.9, 0.333, 6.0, 0.04)
SCIPY_STEP_CONTROL = (0.9, 0.2, 10.0, 0.0)
_TOO_SMALL_STEP = "Required step size is less than spacing between numbers."


def unsupported_reason(plant, controller) -> str | None:
    """Why ``(plant, controller)`` cannot run compiled, or None if it can."""
    if not numba_available():
        return "numba is not installed (pip install numba)"
    if type(plant) is not FlexibleArm:
        return f"plant {type(plant).__name__} is not the flexible arm (FlexibleArm)"
    if type(controller) is not IntegralStateFeedback:
        return f"controller {type(controller).__name__} is not the report's IntegralStateFeedback servo"
    if type(controller.reference) is not Reference:
        return f"reference {type(controller.reference).__name__} is not a step Reference"
    if tuple(controller.axes) != _SERVO_AXES or controller.n_inputs != len(_SERVO_AXES):
        return f"servo on axes {tuple(controller.axes)} is not the arm's (r, theta, phi) servo"
    if plant.dof > 3 + 2 * MAX_MODES:
        if getattr(plant.model, "case", 2) == 2:
            return f"modes.n = {plant.n} > {MAX_MODES}: compiling the equations would take too long"
        return (f"{plant.dof - 3} flexible coordinates > {2 * MAX_MODES} (modes.n = {plant.n}, modes.n1 = "
                f"{plant.model.n1}): compiling the equations would take too long")
    for axis, kind, m in zip(("r", "theta", "phi"), plant.drive_kinds, plant.motions):
        if kind == "prescribed" and m is not None and type(m) not in _MOTION_KINDS:
            return f"prescribed motion of axis {axis} is a custom {type(m).__name__}"
    return None


class CompiledLoop:
    """The closed loop of ``plant`` and ``controller`` as arrays for the compiled kernel.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
    controller : flexarm.controllers.IntegralStateFeedback
    purpose : {"loop", "rhs"}
        What to compile (or load) at once: the whole integration loop (:func:`simulate`), or only the
        right-hand side (:meth:`derivative`, for SciPy's solvers).
    """

    def __init__(self, plant, controller, purpose: str = "loop"):
        reason = unsupported_reason(plant, controller)
        if reason is not None:
            raise ValueError(f"cannot compile this closed loop: {reason}")
        t0 = _time.perf_counter()
        self.kernel = kernel_for(plant.eom)
        self.plant = plant
        self.controller = controller
        self.dof = plant.dof
        self.n_states = 2 * plant.dof + controller.n_states
        self.rhs_evaluations = 0
        k = self.kernel
        self.P = np.ascontiguousarray(plant.p, dtype=float)
        self.fw = np.ascontiguousarray(plant.force_weights, dtype=float)
        ci = np.zeros(k.CI_SIZE, dtype=np.int64)
        cf = np.zeros(k.CF_SIZE)
        mcount = max([len(m.coefficients) for m in plant.motions if isinstance(m, _motion.Polynomial)] + [4])
        mpar = np.zeros((3, mcount))
        ci[k.CI_DOF] = plant.dof
        ci[k.CI_NFREE] = len(plant.free_coordinates)
        ci[k.CI_NDRIVEN] = len(plant.driven_coordinates)
        for a, (kind, drive, m) in enumerate(zip(plant.drive_kinds, plant.drives, plant.motions)):
            ci[k.CI_KIND + a] = _DRIVE_KINDS[kind]
            cf[k.CF_LOCK + a] = drive.lock_threshold
            if kind == "prescribed" and m is not None:
                ci[k.CI_MOTION + a] = _MOTION_KINDS[type(m)]
                values = list(m.coefficients) if isinstance(m, _motion.Polynomial) else [
                    float(getattr(m, f)) for f in type(m)._FIELDS]
                ci[k.CI_MCOUNT + a] = len(values)
                mpar[a, : len(values)] = values
        arm = plant.arm
        cf[k.CF_MASS_R] = arm.m2 + arm.mp
        # D(r) is a quadratic in r (ArmParameters.pivot_inertia): its coefficients from three values.
        d_m, d_0, d_p = (arm.pivot_inertia(r) for r in (-1.0, 0.0, 1.0))
        cf[k.CF_PIVOT : k.CF_PIVOT + 3] = (d_0, (d_p - d_m) / 2, (d_p + d_m) / 2 - d_0)
        ref = controller.reference
        cf[k.CF_REF_START] = ref.start
        cf[k.CF_PIVOT_RATIO] = SINGULAR_PIVOT_RATIO
        ctl = np.zeros((7, 3))
        ctl[k.CTL_KP], ctl[k.CTL_KD], ctl[k.CTL_KI] = controller.kp, controller.kd, controller.ki
        ctl[k.CTL_USE_REF] = controller.uses_reference.astype(float)
        ctl[k.CTL_REF], ctl[k.CTL_REF_INITIAL] = ref.values, ref.initial
        ctl[k.CTL_LIN] = controller.linearization_point
        self.ci, self.cf, self.mpar, self.ctl = ci, cf, mpar, ctl
        self.free = np.ascontiguousarray(plant.free_coordinates, dtype=np.int64)
        self.driven = np.ascontiguousarray(plant.driven_coordinates, dtype=np.int64)
        self.step_control = np.array(STEP_CONTROL, dtype=float)  # see simulate(step_control=...)
        nf = len(plant.free_coordinates)
        self.work = k.new_work(plant.dof, nf, len(self.fw))
        self.params = (self.P, self.fw, ci, cf, self.free, self.driven, mpar, ctl, self.work)
        if purpose == "loop":
            self._warm_up()
        else:
            x = np.zeros(self.n_states)
            x[0] = 1.0
            self.rhs(0.0, x)
        #: Seconds spent importing and (on first use) compiling or loading the machine code.
        self.load_time_s = _time.perf_counter() - t0

    def _warm_up(self):
        """Compile (or load from the cache) the integration loop now, outside the timed integration."""
        x = np.zeros(self.n_states)
        x[0] = 1.0
        state = self._new_state(x, np.array([0.0, 1.0]))
        state["ist"][7] = 1  # skip the start-up evaluation: return at once
        self._advance(state, 0.0, 1.0, 1e-6, 1e-9, np.inf, np.inf)
        self.kernel.sample(state["fs"], state["ist"], state["y_old"], state["F"], state["samples"], state["grid"],
                           -1.0)
        self.derived(np.zeros(1), x[None, :])

    # ------------------------------------------------------------------ pieces
    def rhs(self, t: float, x) -> np.ndarray:
        """Closed-loop state derivative (for checks and benchmarks; Python-callable, one call per state)."""
        out = np.empty(self.n_states)
        code = self.kernel.rhs(float(t), np.asarray(x, dtype=float), out, *self.params)
        if code != self.kernel.RHS_OK:
            out[:] = np.nan
        return out

    def derivative(self, t: float, x) -> np.ndarray:
        """ẋ = F(t, x) like :meth:`flexarm.simulator.ClosedLoop.derivative` (same exceptions), compiled.

        For SciPy's solvers stepping over the compiled right-hand side (``simulate(..., closed_loop=self)``).
        """
        from ..plant import SingularMassMatrixError
        from ..simulator import _NoBeam, _NonFinite

        self.rhs_evaluations += 1
        x = np.asarray(x, dtype=float)
        out = np.empty(self.n_states)
        code = self.kernel.rhs(float(t), x, out, *self.params)
        if code == 0:
            return out
        k = self.kernel
        if code == k.RHS_NONFINITE_STATE:
            raise _NonFinite("the state became NaN or infinite")
        if code == k.RHS_NO_BEAM:
            raise _NoBeam(f"protruding length r = {x[0]:.6g} m <= 0: the beam model is singular there")
        if code == k.RHS_SINGULAR:
            raise SingularMassMatrixError(
                f"mass matrix of the free coordinates is singular (not positive definite) at t = {t:.6g} s, "
                f"r = {x[0]:.6g} m, theta = {x[1]:.6g} rad")
        raise _NonFinite(f"the state derivative became NaN or infinite at t = {t:.6g} s")

    def inputs(self, t, x) -> np.ndarray:
        """Servo inputs u (N, N·m, N·m) at (t, x), from the Python controller."""
        d = self.dof
        return np.asarray(self.controller.output(t, x[:d], x[d : 2 * d], x[2 * d :]), dtype=float)

    def derived(self, t, X):
        """Inputs (m, 3), raw energy terms (m, len(ENERGY_TERMS)) and tip deflections (m, 2) per sample."""
        linear_tip = getattr(self.plant.model, "case", 2) == 2  # the kernel's tip: Σ Φ_i(1) q_i
        tip = (np.ascontiguousarray(self.plant.modes.tip_values(), dtype=float).reshape(-1) if linear_tip
               else np.zeros((self.dof - 3) // 2))
        if tip.size == 0:
            tip = np.zeros(0)
        X = np.ascontiguousarray(X, dtype=float)
        U, E, T = self.kernel.derived_columns(X, self.dof, self.P, self.ctl, self.cf,
                                              np.ascontiguousarray(t, dtype=float), tip, len(self.kernel.ENERGY_TERMS))
        if not linear_tip:  # e.g. case 1: the tip depends on r (beam 1's end slope); the model computes it
            T = np.asarray(self.plant.model.tip_deflections(X[:, : self.dof]), dtype=float).reshape(-1, 2)
        return U, E, T

    def _new_state(self, x0, grid):
        n = x0.size
        samples = np.full((grid.size, n), np.nan)
        samples[0] = x0
        return {
            "fs": np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1e-4]), "ist": np.array([0, 0, 1, 0, 0, 0, 0, 0], dtype=np.int64), "y": x0.copy(),
            "f": np.zeros(n), "y_old": x0.copy(), "K": np.zeros((_dop.N_STAGES_EXTENDED, n)),
            "F": np.zeros((_dop.INTERPOLATOR_POWER, n)), "stage_x": np.zeros(n), "fail_x": np.zeros(n),
            "samples": samples, "grid": grid,
        }

    def _advance(self, s, t_stop, t_end, rtol, atol, max_step, L2):
        return self.kernel.advance(
            s["fs"], s["ist"], s["y"], s["f"], s["y_old"], s["K"], s["F"], s["stage_x"], s["fail_x"],
            s["samples"], s["grid"], float(t_stop), float(t_end), float(rtol), float(atol), float(max_step),
            float(L2), self.step_control, _dop.A, _dop.C, _dop.E3, _dop.E5, _dop.D, *self.params)

    def dense(self, s, t: float) -> np.ndarray:
        """Dense output of the last accepted step at time t (s)."""
        out = np.empty(self.n_states)
        self.kernel.dense_eval(s["F"], s["y_old"], s["fs"][2], s["fs"][3], float(t), out)
        return out


def simulate(plant, controller, q0, qd0, *, t_end: float = 10.0, output_step: float = 0.05,
             method: str = INTEGRATOR, rtol: float = 1e-7, atol: float = 1e-9, max_step: float = np.inf,
             first_step: float | None = None, strict_geometry: bool = False, z0=None, coordinate_labels=None,
             metadata: dict | None = None, progress=None, step_control=None):
    """Simulate the closed loop with the compiled DOP853 loop; same contract as :func:`flexarm.simulator.simulate`.

    ``method`` is the SciPy method the caller asked for; the compiled path always integrates with DOP853
    (see docs/performance.md) and records a different request as ``solver_stats["requested_method"]``.
    ``progress(t, t_end)`` is called about :data:`PROGRESS_REPORTS` times per run (not after every step).
    ``step_control``: None (:data:`STEP_CONTROL`), ``"scipy"`` (SciPy's DOP853 rule: the same steps as the
    reference path's DOP853 up to rounding) or a tuple (safety, min factor, max factor, beta).

    Raises
    ------
    ValueError
        if the closed loop cannot be compiled (see :func:`unsupported_reason`).
    """
    from ..simulator import _build_result, _crossing, _event, output_grid

    loop = CompiledLoop(plant, controller)
    if step_control is not None:
        loop.step_control = np.array(SCIPY_STEP_CONTROL if step_control == "scipy" else step_control, dtype=float)
    k = loop.kernel
    z0 = controller.initial_state() if z0 is None else np.asarray(z0, dtype=float)
    x0 = np.concatenate([np.asarray(q0, float), np.asarray(qd0, float), z0])
    grid = output_grid(t_end, output_step)
    s = loop._new_state(x0, grid)
    fs, ist, y = s["fs"], s["ist"], s["y"]
    L2 = plant.arm.L2
    events: list[dict] = []
    warns: list[str] = []
    status, message = "completed", "reached t_end"
    ist[3] = int(x0[0] > L2)
    chunk = t_end / PROGRESS_REPORTS if progress is not None else np.inf

    def rhs_failure(code, t_stage, x_stage):
        """The reference path's handling of an exception raised in the right-hand side."""
        nonlocal status, message
        t_fail, x_fail = float(fs[0]), y.copy()
        status = "failed"
        if code == k.RHS_NO_BEAM and x_fail[0] > 0:
            rate = x_fail[plant.dof]
            tc = t_fail + (x_fail[0] / -rate if rate < 0 else 0.0)
            message = (f"protruding length r reached 0 at t ~ {tc:.6g} s (extrapolated from the last accepted "
                       f"step at t = {t_fail:.6g} s, r = {x_fail[0]:.6g} m); the beam model is singular there")
            events.append(_event("geometry_exit", t_fail, x_fail, message))
            return
        if code == k.RHS_SINGULAR:
            kind = "singular_mass_matrix"
            text = (f"mass matrix of the free coordinates is singular (not positive definite) at t = {t_stage:.6g} "
                    f"s, r = {x_stage[0]:.6g} m, theta = {x_stage[1]:.6g} rad")
        elif code == k.RHS_NO_BEAM:
            kind = "model_failure"
            text = f"protruding length r = {x_stage[0]:.6g} m <= 0: the beam model is singular there"
        else:
            kind = "non_finite_state"
            text = ("the state became NaN or infinite" if code == k.RHS_NONFINITE_STATE
                    else f"the state derivative became NaN or infinite at t = {t_stage:.6g} s")
        message = f"{kind.replace('_', ' ')} after t = {t_fail:.6g} s (last accepted step): {text}"
        events.append(_event(kind, t_fail, x_fail, text))

    wall0 = _time.perf_counter()
    fs[1] = 0.0 if first_step is None else float(first_step)  # 0: SciPy's initial-step rule
    t_stop = min(chunk, t_end)
    while status == "completed":
        code = loop._advance(s, t_stop, t_end, rtol, atol, max_step, L2)
        if code == k.ADV_CHUNK:
            progress(float(fs[0]), t_end)
            t_stop = min(t_stop + chunk, t_end)
            continue
        if code == k.ADV_FINISHED:
            if progress is not None:
                progress(float(fs[0]), t_end)
            break
        t_new = float(fs[0])
        if code == k.ADV_TOO_SMALL_STEP:
            status, message = "failed", f"solver failure at t = {t_new:.6g} s: {_TOO_SMALL_STEP}"
            events.append(_event("solver_failure", t_new, y, _TOO_SMALL_STEP))
        elif code == k.ADV_NONFINITE_STEP:
            status, message = "failed", f"non-finite state at t = {t_new:.6g} s"
            events.append(_event("non_finite_state", t_new, s["y_old"], "state became NaN/inf after this time"))
        elif code == k.ADV_ATTENTION:
            # The events of this accepted step, exactly as flexarm.simulator.simulate handles them.
            t_old = float(fs[2])
            outside = bool(ist[3])
            r_new = y[0]
            stop_here = None
            if (r_new > L2) != outside:
                tc = _crossing(lambda t: loop.dense(s, t)[0] - L2, t_old, t_new)
                kind = "geometry_exit" if not outside else "geometry_return"
                text = (f"protruding length r exceeded L2 = {L2:g} m at t = {tc:.6g} s (the inside part of "
                        f"beam 2 would have negative length)" if not outside else
                        f"r returned inside (0, L2] at t = {tc:.6g} s")
                events.append(_event(kind, tc, loop.dense(s, tc), text))
                if not outside:
                    warns.append(text)
                    if strict_geometry:
                        status, message = "failed", text + "; stopped (strict_geometry)"
                        stop_here = tc
                ist[3] = int(not outside)
            if r_new <= 0.0 and stop_here is None:
                tc = _crossing(lambda t: loop.dense(s, t)[0], t_old, t_new)
                text = f"protruding length r reached 0 at t = {tc:.6g} s; the beam model is singular there"
                events.append(_event("geometry_exit", tc, loop.dense(s, tc), text))
                status, message = "failed", text
                stop_here = tc
            k.sample(fs, ist, s["y_old"], s["F"], s["samples"], grid, t_new if stop_here is None else stop_here)
        else:  # a right-hand-side failure inside a step
            rhs_failure(code, float(fs[4]), s["fail_x"].copy())
    wall = _time.perf_counter() - wall0
    filled = int(ist[2])
    t = grid[:filled]
    X = s["samples"][:filled]
    stats = {
        "method": INTEGRATOR,
        "rtol": rtol,
        "atol": atol,
        "max_step": max_step,
        "first_step": first_step,
        "steps": int(ist[0]),
        "rhs_evaluations": int(ist[1]),
        "rhs_evaluations_total": int(ist[1]),
        "jacobian_evaluations": 0,
        "lu_decompositions": 0,
        "rejected_steps": int(ist[6]),
        "wall_time_s": wall,
        "final_time": float(fs[0]),
        "backend": "compiled",
        "integrator": "DOP853 with dense output, numba-compiled loop (flexarm.compiled)",
        "compile_or_load_s": loop.load_time_s,
    }
    if method != INTEGRATOR:
        stats["requested_method"] = method
    U, E, tip = loop.derived(t, X)
    derived = {"inputs": U, "energies": _energy_columns(plant, E), "tip": tip}
    return _build_result(loop, t, X, status, message, events, warns, stats, coordinate_labels, metadata or {},
                         derived=derived)


def _energy_columns(plant, E) -> dict:
    """The energy columns of :meth:`flexarm.plant.FlexibleArm.energies` from the raw generated terms
    (``E``: one row per sample)."""
    return plant.combine_energies(E.T)
