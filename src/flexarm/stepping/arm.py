"""The arm stepped from outside: :class:`SimulatedArm`.

A caller's loop (hardware-in-the-loop, a model-predictive controller, a learning agent) drives the arm the way
it drives the real one: hold inputs for a while, read the sensors, hold new inputs::

    import flexarm
    arm = flexarm.SimulatedArm("base", inputs="efforts")     # a scenario name, a TOML path or a RunConfig
    arm.reset(seed=0)
    for k in range(1000):
        obs = arm.observe()                                   # sensors, state, tip, validity
        arm.step(my_controller(obs), dt=1e-3)                 # efforts held for 1 ms

It is the simulator of ``flexarm run`` advanced by the caller (:mod:`flexarm.stepping.integration`): the
same plant, drives, end stops, damping and friction events, the same validity checks and stop criteria, on
the compiled kernel when ``flexarm run`` would use it (``config.solver.backend``), with the integrator state
carried from step to step.  What is held (:mod:`flexarm.stepping.held`):

=======================  ======================================================================================
``inputs=``              the caller holds
=======================  ======================================================================================
``"efforts"``            u = (F_c N, T_c_theta N·m, T_c_phi N·m), clipped to ``[limits]``; no controller runs
``"reference"``          the reference (r m, θ rad, φ rad) of the configured controller, which runs inside
``"residual"``           efforts added to the configured controller's output (on its own reference), then
                         clipped to ``[limits]``
``"reference+residual"`` both: the reference (3) then the residual efforts (3)
``"none"``               nothing: the configured run, advanced in steps (``step(None, dt)``)
=======================  ======================================================================================

Why "SimulatedArm": it stands in for the physical arm in a loop the caller owns (you command it and read its
sensors); ``flexarm.simulator`` already names the whole-run simulator, and to robotics engineers a "stepper"
is a motor.
"""

from __future__ import annotations

import copy
import math
import os
import warnings as _warnings
from dataclasses import dataclass, fields, replace

import numpy as np

from ..errors import ParameterError, check_array, format_value
from ..integration import GRID_TOL, STABILITY_LIMITS, fastest_rate_of
from ..parameters import Reference, RunConfig
from ..parameters.solver import AUTO_METHOD, MAX_FORCED_STEPS, RADAU
from ..parameters.sensors import SensorSettings
from ..run_warnings import RunWarning
from ..parameters.unread import unread_settings_warnings
from ..runner import (angle_warnings, build_controller, build_plant, check_inputs, config_warnings,
                      initial_controller_state, initial_state, turn_warnings)
from ..scenarios import load_scenario
from ..simulator import ClosedLoop, _build_result, run_events
from ..tip import add_tip_columns
from ..validity import DIVERGED
from .held import REFERENCE_NAMES, held_input_controller
from .integration import KernelConditionWitness, SteppedScipy, stepped_compiled, stepped_loop
from .observation import Observation, SensorSuite

__all__ = ["SimulatedArm", "ArmState", "INPUT_MODES", "MAX_TIME", "STEP_RESOLUTION", "check_time_step"]

#: The held references' names (:data:`flexarm.stepping.held.REFERENCE_NAMES`).
_HELD_REFERENCE_NAMES = frozenset(REFERENCE_NAMES)
#: One turn, rad: a held angle beyond it is warned of (flexarm.labels.turns_text's rule).
_TURN = 2 * math.pi
#: inputs= -> (efforts held, reference held, the configured controller runs inside).
INPUT_MODES = {"efforts": (True, False, False), "reference": (False, True, True), "residual": (True, False, True),
               "reference+residual": (True, True, True), "none": (False, False, True)}
#: The latest time a stepped arm reaches, s (about 11.6 days; step(), advance_to(), the environments' horizon).
#: A float64 time holds t to 2.2e-16·t: 2.2e-10 s at 1e6 s, 2e-5 of the shortest step the stiffest arm takes
#: (~1e-5 s), so runs of hours or days keep their steps; beyond it the times of the steps, events and samples
#: lose digits until a step no longer moves t (dt = 1e300 at rest jumped there).
MAX_TIME = 1e6
#: The coarsest relative resolution of a step dt that step() accepts: dt >= STEP_RESOLUTION·(t + dt), so that
#: the time reached, t + dt rounded to float64, is dt to 2.2e-16/STEP_RESOLUTION = 1e-4 (dt = 1e-9 s after
#: 1e6 s would be held for ~1.05e-9 s; after an hour dt >= 8e-9 s).
STEP_RESOLUTION = 2.2e-12
#: Stops at which the model broke down (flexarm.validity.record.BREAKDOWNS): after a tip deflection beyond the
#: small-deflection model they are a divergence.
#: The kernel's absolute tolerance with ``fixed_step``: every error estimate is ~0 against it, so every step is
#: accepted and grows to the cap (solver.max_step = fixed_step).  The tolerances enter the step-size control only.
FIXED_STEP_ATOL = 1e300
_BREAKDOWNS = ("non_finite_state", "singular_mass_matrix", "step_collapse", "solver_failure", "model_failure")
#: What an arm driven by the caller's efforts (no controller inside) does not read of its configuration, said once
#: as a warning of kind ``unread_settings`` when given (other than the defaults): the controller's choice and
#: implementation (``[controller]``: a sample time does not sample the held efforts), the reference's shaping and
#: feed-forward (``[feedforward]``'s efforts are not added to the caller's), the other controllers' sections and
#: the design model, the anti-windup, and the reference's profile (its goal r, θ, φ stays read:
#: :meth:`SimulatedArm.config_reference`, an environment's default goal).  ``[servo]`` is not named: the report's
#: servo is every configuration's controller, whose gains each scenario carries (the ``fast`` scenario's, the
#: environments' default configuration), not something the caller gave to an arm it drives.
EFFORTS_UNREAD = ("controller", "shaper", "feedforward", "strain_feedback", "lqr", "lqg", "design",
                  "limits.anti_windup", "limits.tracking_time",
                  *(f"reference.{f.name}" for f in fields(Reference) if f.name not in ("r", "theta", "phi")))


@dataclass(frozen=True)
class ArmState:
    """A saved state of a :class:`SimulatedArm` (:meth:`SimulatedArm.get_state`).

    Restore it with :meth:`SimulatedArm.set_state` or :meth:`SimulatedArm.reset` (``state=``), as often as
    wanted. Made by the arm, not by the caller.

    Attributes
    ----------
    t : float
        The time, s.
    x : ndarray
        The closed loop's state [q, q̇, z] (m, rad; m/s, rad/s; the controller's states), read-only (a state
        restores as it was saved; to start from changed coordinates and rates: ``reset(state=x[:2·dof])`` of a
        changed copy).

    Notes
    -----
    The other fields are the integration's and the discrete modes' bookkeeping (drives' lock states, end-stop
    contacts, event signs, the step size reached), private to the arm.
    """

    t: float
    x: np.ndarray
    _run: object
    _holders: tuple
    _arm: dict
    #: The token of the arm that made it (SimulatedArm._identity): its bookkeeping refers to that arm's drives,
    #: events and integration, so it restores on that arm only.
    _owner: object = None


def _load(config):
    """A RunConfig from a RunConfig, a scenario name or a TOML path."""
    if isinstance(config, (str, os.PathLike)):
        return load_scenario(config)
    # input validation of what the caller passed (not a plug-in's interface): a configuration is a RunConfig
    if not isinstance(config, RunConfig):
        raise ParameterError(f"config = {format_value(config)} ({type(config).__name__}) is invalid: must be a "
                             "RunConfig, a scenario name or the path of a TOML file")
    return config


def check_time_step(dt, t: float = 0.0, name: str = "dt") -> float:
    """Check a step dt taken from time t: > 0, finite, ending by :data:`MAX_TIME` and resolved by the time
    reached (dt >= :data:`STEP_RESOLUTION`·(t + dt), and >= STEP_RESOLUTION s before t = 1 s, where the
    integration takes a time within :data:`flexarm.integration.GRID_TOL` = 1e-12 s of its target as reached).

    Parameters
    ----------
    dt : float
        The step, s.
    t : float
        The time it starts from, s (>= 0).
    name : str
        The parameter's name in the message.

    Returns
    -------
    float
        dt as a float.

    Raises
    ------
    flexarm.errors.ParameterError
        Naming the parameter, its value and the range allowed at t.
    """
    # dt >= STEP_RESOLUTION·(t + dt), and >= STEP_RESOLUTION s before t = 1 s: the integration takes a time within
    # GRID_TOL·max(1, t) = 1e-12 s of its target as reached (dt = 1e-12 from t = 0 left t = 0, the step counted)
    lo = STEP_RESOLUTION * max(t, 1.0) / (1 - STEP_RESOLUTION)
    hi = MAX_TIME - t
    number = not isinstance(dt, bool) and isinstance(dt, (int, float, np.integer, np.floating))
    ok = number and math.isfinite(dt) and dt > 0 and lo <= dt <= hi
    if not ok:
        where, least = "", ""
        # (a string, None, a bool or an array is no value out of range: dt = '1e-3' "is out of range" read as a
        # bound the value missed)
        how = "out of range" if number else "invalid"
        if t:
            where = f" from t = {t:.9g} s"
        tiny = isinstance(dt, (int, float, np.integer, np.floating)) and 0 < dt < lo
        if t or tiny:
            why = ("the time reached resolves a step to 1e-4 of it" if t >= 1.0 else
                   f"a step within {GRID_TOL:g} s of its end does not move t")
            least = f", >= {lo:.3g} s ({why})"
        raise ParameterError(
            f"{name} = {format_value(dt)} is {how}{where}: must be > 0 s and finite{least} and <= {hi:.9g} s "
            f"(a stepped arm runs to t = {MAX_TIME:g} s at most, flexarm.stepping.arm.MAX_TIME: float64 times lose "
            "digits beyond it)")
    return float(dt)


class SimulatedArm:
    """The arm of ``config``, stepped by the caller (see the module docstring).

    Parameters
    ----------
    config : flexarm.parameters.RunConfig, str or os.PathLike
        The configuration, a scenario name or a TOML file (``flexarm run``'s).
    inputs : {"efforts", "reference", "residual", "reference+residual", "none"}
        What the caller holds (:data:`INPUT_MODES`); ``input_names`` and ``input_units`` list them in order.
    seed : int
        Seed of the observation noise (:mod:`flexarm.stepping.observation`); :meth:`reset` may give another.
    horizon : float, optional
        The run's nominal length, s (> 0 and <= :data:`MAX_TIME`; default ``solver.t_end``): it scales the
        step-collapse threshold (``solver.min_step_ratio`` × horizon) and the Zeno rule as in ``flexarm run``;
        stepping beyond it is allowed up to :data:`MAX_TIME`.
    sensors : flexarm.parameters.SensorSettings or dict, optional
        The sensors :meth:`observe` reads (resolution, noise, calibration; a dict: ``[sensors]`` keys over the
        configuration's).  Default ``config.sensors``.  They need no ``controller.sample_time``: the caller's
        loop samples them at each observation, whatever the controller (a configuration for ``flexarm run``
        refuses noise with a continuous controller, which would read ideal sensors; here the observations are
        the samples).  A sampled controller running inside keeps reading ``config.sensors``.
    fixed_step : float, optional
        A cheaper, less accurate integration for learning, asked for explicitly: DOP853 steps of this size (s),
        without error control (the kernel's tolerances set to accept every step; ``solver.max_step`` =
        ``fixed_step``), ending at each step's end.  Its error against the adaptive steps is measured in
        docs/stepping.md (``benchmarks/bench_stepping.py``); too long a step for the arm's fastest mode makes
        the integration blow up, which stops the run (``status`` "failed").  Default None: the adaptive steps
        at ``solver.rtol`` and ``solver.atol``, the integration of ``flexarm run`` (the equality of stepped and
        whole runs holds for it only).  Compiled kernel only.

    Attributes
    ----------
    plant, controller : the plant and the controller the loop runs (with the held states).
    backend : str
        ``"compiled"``, ``"compiled-rhs"`` or ``"reference"``, chosen as ``flexarm run`` chooses
        (``fallback_reason`` says why not compiled).
    channels, channel_units : tuple of str
        The sensor channels of :meth:`observe`.
    warnings : tuple of flexarm.run_warnings.RunWarning
        What ``flexarm run`` of this configuration would warn of before it starts
        (:func:`flexarm.runner.config_warnings`), but for ``solver.output_step``, which a stepped arm does not
        sample at: a goal whose static equilibrium lies outside the small-deflection model and a
        ``controller.sample_time`` too long for the design's fastest closed-loop pole (both of a controller that
        runs inside), a start or reference angle beyond one turn, the values nothing reads
        (kind ``unread_settings``: with ``inputs="efforts"`` also those only a controller reads,
        :data:`EFFORTS_UNREAD`, in the same one warning).  Each is also issued once, at construction, as a
        :class:`UserWarning` (``warnings.warn``), and is in :meth:`result`'s warnings.
    """

    def __init__(self, config, inputs: str = "efforts", *, seed: int = 0, horizon: float | None = None,
                 sensors=None, fixed_step: float | None = None):
        config = _load(config)
        self._identity = object()  # (ArmState._owner: a state restores on the arm that made it)
        if not isinstance(inputs, str) or inputs not in INPUT_MODES:
            raise ParameterError(f"inputs = {format_value(inputs)} is out of range: must be one of "
                                 f"{', '.join(repr(m) for m in INPUT_MODES)}")
        self.config = config
        self.input_mode = inputs
        efforts, reference, internal = INPUT_MODES[inputs]
        s = config.solver
        if horizon is not None and (isinstance(horizon, bool) or not isinstance(horizon, (int, float, np.integer,
                                                                                     np.floating))):
            raise ParameterError(f"horizon = {format_value(horizon)} is invalid: must be a number > 0 s and finite")
        self.horizon = float(s.t_end if horizon is None else horizon)
        if not 0 < self.horizon <= MAX_TIME:
            name = "horizon" if horizon is not None else "solver.t_end (the default horizon)"
            raise ParameterError(f"{name} = {format_value(self.horizon)} is out of range: must be > 0 s and <= "
                                 f"{MAX_TIME:g} s (a stepped arm runs to MAX_TIME at most)")
        plant = build_plant(config)
        if not plant.checks_telescoping_geometry:  # not an arm (plant_protocol.ArmPlant): no tip to observe
            raise ParameterError(f"plant = {config.plant!r} has no tip (tip_position): the stepped simulator "
                                 "observes an arm's tip; use plant = 'arm'")
        self.plant = plant
        controller = None
        if internal:
            check_inputs(config)
            controller = build_controller(config, plant)
            # (the caller's steps, not solver.output_step, sample a stepped arm)
            found = [w for w in config_warnings(config, controller, plant) if w.kind != "output_step"]
        else:
            # no controller inside: what flexarm run would say but for the sample time (of a controller), and what
            # only a controller reads, in one warning (EFFORTS_UNREAD)
            found = angle_warnings(config) + unread_settings_warnings(
                config, EFFORTS_UNREAD,
                f"an arm driven by the caller's efforts (inputs = {inputs!r}: no controller inside)")
        self.warnings: tuple[RunWarning, ...] = tuple(found)
        for w in self.warnings:
            _warnings.warn(w.text, UserWarning, stacklevel=2)
        if efforts or reference:
            from ..compiled.loop import linear_form

            lin = None if controller is None else linear_form(controller)
            if controller is not None and lin is None:
                raise ParameterError(f"controller.type = {config.controller.type!r} has no linear form: it cannot "
                                     f"take held inputs (inputs = {inputs!r}); use inputs = 'none' or 'efforts'")
            try:
                controller, held, _ = held_input_controller(lin, efforts=efforts, reference=reference,
                                                            u_max=config.limits.u_max())
            except ValueError as exc:
                raise ParameterError(f"inputs = {inputs!r}: {exc}") from None
        else:
            held = None
        self.controller = controller
        self.dof = plant.dof
        self.held_indices = np.zeros(0, dtype=np.intp) if held is None else 2 * self.dof + held.indices
        self.input_names = () if held is None else held.names
        self.input_units = () if held is None else held.units
        self.n_inputs = len(self.input_names)
        # a held reference's r and angles: checked as the configuration's reference (check_inputs); the fast check
        # of the common case compares with the same range (RunConfig.reference_r_range) and leaves the rest to it
        self._reference_slots = tuple((k, name) for k, name in enumerate(self.input_names) if held is not None
                                      and held.reference and name in _HELD_REFERENCE_NAMES)
        self._r_slot = next((k for k, name in self._reference_slots if name == "ref_r"), -1)
        self._r_range = config.reference_r_range()
        self._angle_slots = tuple(k for k, name in self._reference_slots if name != "ref_r")
        q0, qd0 = initial_state(config, plant)
        if held is None:  # the configured controller as a run has it: its start as the run's
            z0 = initial_controller_state(config, plant, controller, q0, qd0)
        elif internal and config.controller.initial_state == "hold":  # (solved over the held inputs otherwise;
            # without a controller inside, the caller's efforts: [controller] is unread and warned of as such)
            raise ParameterError(f"controller.initial_state = 'hold' with inputs = {inputs!r}: a stepped arm starts "
                                 "held only with its own controller (inputs = 'none'); use 'zero' or inputs = 'none'")
        else:
            z0 = controller.initial_state()
        self._x_config = np.concatenate([q0, qd0, z0])
        if reference:  # the held reference starts at the configured one
            ref = np.asarray(self.config_reference(), dtype=float)
            self._x_config[self.held_indices[:3]] = ref
        from ..compiled.support import run_path  # (as in the runner: the compiled package is loaded by runs only)

        self.backend, self.fallback_reason = run_path(s.backend, s.method, plant, controller)
        self.method, self.method_choice = ("DOP853" if s.method == AUTO_METHOD else s.method), None
        if self.backend == "compiled" and s.method == RADAU:
            # the kernel's own Radau integrates whole runs (its Newton state is not carried from step to step): a
            # stepped arm takes SciPy's Radau on the compiled right-hand side, the method asked for
            self.backend = "compiled-rhs"
        if fixed_step is not None:
            # (a NumPy float, np.float32(1e-3) of an array of steps, was refused as "0.0010000000474974513 is out of
            # range: must be > 0 s and finite", while horizon and dt take NumPy numbers)
            if isinstance(fixed_step, (bool, np.bool_)) or not isinstance(
                    fixed_step, (int, float, np.integer, np.floating)) or not (
                    fixed_step > 0 and math.isfinite(fixed_step)):
                raise ParameterError(f"fixed_step = {format_value(fixed_step)} is out of range: must be > 0 s and "
                                     "finite, or None (adaptive steps)")
            if self.backend != "compiled":
                raise ParameterError(f"fixed_step = {fixed_step!r} needs the compiled kernel (solver.backend); this "
                                     f"arm runs on the {self.backend!r} path: {self.fallback_reason}")
        self.fixed_step = None if fixed_step is None else float(fixed_step)
        self._build_loop()
        self._rho = self._fastest_rate()
        if s.method == AUTO_METHOD:
            self._choose_method()
        self.sensor_settings = observation_sensors(config.sensors, sensors)
        self.sensors = SensorSuite(plant, self.sensor_settings)
        self.tip = self.sensors.kinematics
        self.channels, self.channel_units = self.sensors.channels, self.sensors.units
        # observe()'s fields in the compiled readout's array: the channels, the tip, its deflections, q, q̇, z, u
        m, d, nx = len(self.channels), self.dof, len(self._x_config)
        self._cuts = (slice(0, m), slice(m, m + 3), slice(m + 3, m + 5), slice(m + 5, m + 5 + d),
                      slice(m + 5 + d, m + 5 + 2 * d), slice(m + 5 + 2 * d, m + 5 + nx), slice(m + 5 + nx, -1))
        self.seed = checked_seed(seed)
        self.run = None
        self._record = None
        self._start_signs: dict = {}  # the witnesses' signs at a start, by (q, q̇) (SteppedCompiled.prime)
        self._fresh = self._fresh_holders()  # the discrete state of a new arm, that restart() gives back
        self.restart()

    # ------------------------------------------------------------------ construction
    def _fastest_rate(self) -> float | None:
        """ρ, rad/s: the closed loop's fastest eigenvalue at the configured initial state, which the stiffness stop
        of each restart reads (:meth:`flexarm.integration.HybridIntegration.stop_if_stiff`; worked out once per
        arm); None where no stop applies: an implicit method, or a fixed step (asked for explicitly: its blow-up
        stops the run)."""
        if self.method not in STABILITY_LIMITS or self.fixed_step is not None:
            return None
        counted = self.loop.rhs_evaluations
        rho = fastest_rate_of(self.loop.derivative, [self._x_config])
        self.loop.rhs_evaluations = counted  # (the probe's evaluations are not the run's)
        return rho

    def _choose_method(self) -> None:
        """``solver.method = "auto"`` for a stepped arm: the rule of :mod:`flexarm.compiled.method_choice` up to its
        stiffness step (its trials integrate the whole horizon ahead, which a stepped arm does not know): DOP853
        unless its stability alone would need more than MAX_FORCED_STEPS steps over the horizon, then Radau
        (SciPy's, on the compiled right-hand side where the kernel runs the loop).  ``method_choice`` says which
        and why."""
        from ..compiled.method_choice import MethodChoice  # (as run_path: the compiled package is loaded by runs)

        if self.backend != "compiled":  # (run_path keeps the backend for "auto": the kernel or the reference path)
            choice = MethodChoice("DOP853", "not_compiled", f"the arm is on the {self.backend} path, where the rule "
                                  "does not choose (as flexarm run)")
        else:
            rho = self._rho or 0.0
            steps = self.horizon * rho / STABILITY_LIMITS["DOP853"]
            numbers = {"fastest_rad_s": rho, "stability_steps": steps}
            if steps > MAX_FORCED_STEPS:
                choice = MethodChoice(RADAU, "stiff", f"DOP853's stability alone needs {steps:.3g} steps over the "
                                      f"horizon {self.horizon:g} s (ρ = {rho:.3g} rad/s), more than "
                                      f"{MAX_FORCED_STEPS:,}", numbers)
            else:
                choice = MethodChoice("DOP853", "stepping", f"DOP853's stability needs {steps:.3g} steps over the "
                                      f"horizon {self.horizon:g} s (at most {MAX_FORCED_STEPS:,}); a stepped arm makes "
                                      "no trials (they would integrate the horizon ahead)", numbers)
        self.method_choice = choice.record()
        if choice.method == RADAU:
            self.method, self._rho = RADAU, None
            self.backend = "compiled-rhs"
            self._build_loop()

    def config_reference(self) -> tuple:
        """The configured reference's target.

        Returns
        -------
        tuple of float
            (r m, θ rad, φ rad).
        """
        ref = self.config.reference
        return (float(ref.r), float(ref.theta), float(ref.phi))

    def _build_loop(self) -> None:
        s = self.config.solver
        plant, controller = self.plant, self.controller
        nx = 2 * self.dof + controller.n_states
        limits = dict(strict_geometry=s.strict_geometry or s.validity == "strict", r_min=s.r_min,
                      max_condition=s.max_condition)
        deflection = dict(max_relative_deflection=s.max_relative_deflection,
                          diverged_relative_deflection=s.diverged_relative_deflection,
                          strict_deflection=s.validity == "strict")
        self.kernel_loop = self.backend == "compiled"
        if self.kernel_loop:
            from ..compiled.hybrid import AFTER_THE_RUN, TIP_RATIO_EVENTS
            from ..compiled.packing import kernel_event

            # a sampled controller's updates at the instants here, in Python (kernel_updates=False), not in the
            # kernel: the kernel's own sample updates would run on through the instants past the caller's time
            loop = stepped_loop()(plant, controller, kernel_updates=False)
            # (the tip-deflection checks too, as before the kernel had their witness: the stepped arm's lanes
            # evaluate linear witnesses and the condition limit only)
            events = [e for e in run_events(loop, nx, **limits, extra=())
                      if type(e) not in AFTER_THE_RUN + TIP_RATIO_EVENTS]
            loop.set_events(events)
            k = loop.kernel
            # the condition limits' witnesses evaluated by the kernel in the stepped run (KernelConditionWitness):
            # loops without discrete modes, whose evaluation changes nothing in the drives
            loop.replays = not (loop._mode_axes or loop._friction or loop._modal_events)  # (KernelReplay)
            # (the events' kernel forms: worked out once, not at every reset's new run)
            self._event_forms = [kernel_event(e) for e in events]
            self._witnesses = [] if not loop.replays else [
                (i, KernelConditionWitness(events[i], loop, form[2][0])) for i, form in enumerate(self._event_forms)
                if form is not None and form[0] == k.EVENT_CONDITION]
            loop.CF[k.CF_RTOL], loop.CF[k.CF_ATOL], loop.CF[k.CF_MAX_STEP] = s.rtol, s.atol, s.max_step
            if self.fixed_step is not None:  # every step accepted (its error estimate ~0 against atol), h capped
                # (a cap a little above the step: a control step of m fixed steps takes m, not m and a sliver
                # where the sum of m steps rounds below the step's end)
                loop.CF[k.CF_ATOL], loop.CF[k.CF_MAX_STEP] = FIXED_STEP_ATOL, self.fixed_step * (1 + 1e-6)
        else:
            if self.backend in ("compiled", "compiled-rhs"):
                from ..compiled import CompiledLoop

                loop = CompiledLoop(plant, controller, purpose="rhs")
            else:
                loop = ClosedLoop(plant, controller)
            events = run_events(loop, nx, **limits, **deflection)
        self.loop, self.events = loop, events
        # observe(): q̈ and the efforts from one evaluation of the compiled right-hand side (a CompiledLoop's)
        self._kernel_rhs = self.backend in ("compiled", "compiled-rhs")
        if self._kernel_rhs:
            self._usat_slot, self._n_efforts = loop.kernel.CI_W_USAT, int(loop.CI[loop.kernel.CI_NU])
        # the deflection checks the kernel leaves to the samples: made here at every step's end
        self.check_deflection = self.kernel_loop

    def _new_run(self, x0):
        s = self.config.solver
        first = s.first_step if self.fixed_step is None else self.fixed_step
        common = dict(t_end=self.horizon, grid=np.zeros(1), events=self.events, progress=None,
                      min_step=s.min_step_ratio * self.horizon, max_wall_time=np.inf, first_step=first)
        holds = self.input_mode == "efforts"  # u = sat(e): the held efforts are the inputs (Stepped.stop_held)
        if self.kernel_loop:
            return stepped_compiled()(self.loop, x0, held=self.held_indices, holds_inputs=holds,
                                      witnesses=self._witnesses, event_forms=self._event_forms, **common)
        return SteppedScipy(self.loop, x0, held=self.held_indices, holds_inputs=holds, method=self.method,
                            options={"rtol": s.rtol, "atol": s.atol, "max_step": s.max_step}, **common)

    # ------------------------------------------------------------------ the caller's loop
    @property
    def t(self) -> float:
        """The time reached, s."""
        return float(self.run.t)

    @property
    def x(self) -> np.ndarray:
        """The closed loop's state [q, q̇, z] (a copy)."""
        return self.run.x.copy()

    @property
    def status(self) -> str:
        """``"running"``, or the run's stop: ``"failed"`` or ``"diverged"`` (see :attr:`message`)."""
        return self._status

    @property
    def running(self) -> bool:
        """Whether the run goes on: False once it stopped (:attr:`status`, :attr:`message`).

        Returns
        -------
        bool
            True while :attr:`status` is ``"running"``.
        """
        return self._status == "running"

    @property
    def message(self) -> str:
        """Why the run stopped ("" while it runs)."""
        return self._message

    @property
    def records(self) -> list:
        """The run's event records so far (``flexarm run``'s ``result.events``)."""
        return self.run.events

    def reset(self, state=None, seed: int | None = None, record: bool = False) -> Observation:
        """Start again at t = 0 (or at ``state``) and return the first observation.

        Parameters
        ----------
        state : ArmState or array_like, optional
            None (the configuration's initial state), an :class:`ArmState` (restored exactly, its time included),
            or the plant's (q, q̇) as one array of 2·dof values (m, rad; m/s, rad/s), the controller and held
            inputs at their initial values.
        seed : int, optional
            The observation noise's seed, >= 0 (default: unchanged).
        record : bool
            Keep the state at every step's end, for :meth:`result`.

        Returns
        -------
        Observation
            The observation at the start.

        Raises
        ------
        flexarm.errors.ParameterError
            For a seed that is not an integer >= 0, a state of the wrong kind, shape or not finite, or with r
            outside the model's range (:meth:`check_r`), or a record that is not a bool.  A state whose θ or φ
            lies beyond one turn is warned of, as the configuration's ``initial.theta`` is
            (:func:`flexarm.runner.turn_warnings`: a ``UserWarning`` and in :meth:`result`'s warnings).
        """
        if not isinstance(record, (bool, np.bool_)):  # (record="no" was taken as true)
            raise ParameterError(f"record = {format_value(record)} is invalid: must be true or false")
        observation = self.restart(state, seed, record)
        return self.observe() if observation is None else observation

    def restart(self, state=None, seed: int | None = None, record: bool = False) -> Observation | None:
        """Do :meth:`reset` without its observation (the environments' reset, which observes the arm itself).

        Parameters
        ----------
        state : ArmState or array_like, optional
            As :meth:`reset`'s: None (the configuration's initial state), an :class:`ArmState`, or (q, q̇).
        seed : int, optional
            The observation noise's seed, >= 0 (default: unchanged).
        record : bool
            Keep the state at every step's end, for :meth:`result`.

        Returns
        -------
        Observation or None
            The observation after restoring an :class:`ArmState` (the one :meth:`reset` returns), else None.
        """
        if isinstance(state, ArmState):  # (refused before the arm's record and seed change)
            self._check_own(state)
        self._record = [] if record else None
        if seed is not None:
            self.seed = checked_seed(seed)
        if isinstance(state, ArmState):
            if self.run is None:
                self.run = self._new_run(self._x_config.copy())
            self.set_state(state)
            return self.observe()
        x0 = self._x_config.copy()
        if state is not None:
            qqd = np.asarray(state, dtype=float) if _numeric(state) else None
            if qqd is None or qqd.shape != (2 * self.dof,) or not np.all(np.isfinite(qqd)):
                # (q and q̇ as two arrays, or holding_state's (q, q̇, z): say how to make the one array)
                pair = ((isinstance(state, (tuple, list)) and len(state) in (2, 3) and not np.isscalar(state[0]))
                        or (qqd is not None and qqd.ndim == 2 and qqd.shape[0] == 2))
                hint = "; of separate q and q̇: np.concatenate([q, qd])" if pair else ""
                raise ParameterError(f"state = {format_value(state)} is invalid: must be an ArmState or (q, q̇) as "
                                     f"{2 * self.dof} finite numbers (m, rad; m/s, rad/s){hint}")
            self.check_r(qqd[0], f"state[0] ({self.plant.coordinate_labels[0]})")
            x0[: 2 * self.dof] = qqd
            # an angle beyond one turn, as the configuration's initial.theta warns of it (degrees typed for radians)
            found = turn_warnings({f"state[{i}] ({label})": float(qqd[i]) for i, (label, unit) in enumerate(zip(
                self.plant.coordinate_labels, self.plant.coordinate_units)) if unit == "rad"})
        else:
            found = []
        self._restore_fresh()
        self.run = self._new_run(x0)
        for w in found:
            self.run.warns.append(w)  # (in result()'s warnings)
            _warnings.warn(w.text, UserWarning, stacklevel=3)
        self.steps = 0
        self._largest = (0.0, 0.0)
        self._status, self._message = "running", ""
        self._warned = False
        self.run.start()
        if self._rho is not None and self.run.status == "completed":
            self.run.stop_if_stiff(self._rho)  # (ρ of the configured start, worked out once)
        self._after_advance()
        if self.kernel_loop:  # the first step resumes the kernel as the later ones do (its signs from an earlier start)
            self.run.prime(self._start_signs)
        if self._record is not None:
            self._record.append((self.run.t, self.run.x.copy()))
        return None

    def check_r(self, r: float, name: str, goal: bool = False) -> None:
        """Refuse a protruding length r (m) the model cannot start from or aim at.

        As the configuration refuses ``initial.r`` (:meth:`~flexarm.parameters.RunConfig.check_start_r`): r >
        solver.r_min and <= arm.L2 (within ``axes.r.stroke`` when the end stops act).  At or below r_min the run
        stops at once (at r <= 0 the beam has no length: its root strain, ∝ 1/r², is infinite); beyond L2 the
        inside part of beam 2 would have a negative length (the mass matrix is singular there).  A goal is also
        refused where the configuration refuses ``reference.r``
        (:meth:`~flexarm.parameters.RunConfig.check_reference_r`).  A plant without the telescoping geometry is
        not checked.

        Parameters
        ----------
        r : float
            The protruding length, m (finite).
        name : str
            What r is, for the message (e.g. ``"state[0] (r)"``, ``"initial.r"``, ``"goal.r"``).
        goal : bool
            Whether r is a goal (an environment's, :meth:`result`'s) rather than a start.

        Raises
        ------
        flexarm.errors.ParameterError
            Naming ``name``, r and the allowed range (m).
        """
        if not self.plant.checks_telescoping_geometry:  # no telescoping r (a plant that is not the arm)
            return
        config, r = self.config, float(r)
        if goal:  # first: a goal outside the range is refused in a goal's words, not a start's
            config.check_reference_r(r, name)
        config.check_start_r(r, name)

    def step(self, inputs, dt: float) -> None:
        """Hold the inputs for dt seconds (a zero-order hold) and integrate over it.

        After a stop (:attr:`status` not "running") the arm stays where it stopped and a step does nothing.

        Parameters
        ----------
        inputs : array_like or None
            The held inputs, ``input_names`` in ``input_units`` (efforts N, N·m; a reference m, rad), as many as
            :attr:`n_inputs`; None when the arm holds none (``inputs="none"``).
        dt : float
            How long they are held, s: > 0, ending by :data:`MAX_TIME` (1e6 s) and at least
            :data:`STEP_RESOLUTION`·(t + dt) (the time reached resolves dt to 1e-4; 2.2e-12·t), 2.2e-12 s
            before t = 1 s (:func:`check_time_step`).

        Raises
        ------
        flexarm.errors.ParameterError
            For inputs of the wrong shape, type, not finite or a held r reference out of range
            (:meth:`check_inputs`), or dt out of that range (:func:`check_time_step`).
        """
        dt = check_time_step(dt, self.run.t)
        self.advance_to(min(self.run.t + dt, MAX_TIME), inputs)  # (t + dt may round past MAX_TIME - t)

    def advance_to(self, t: float, inputs=None) -> None:
        """Hold the inputs from now until time t and integrate to it.

        Parameters
        ----------
        t : float
            The time to reach, s (>= :attr:`t` and <= :data:`MAX_TIME`, 1e6 s).
        inputs : array_like, optional
            The held inputs (``input_names`` in ``input_units``); None: keep the ones held.

        Raises
        ------
        flexarm.errors.ParameterError
            For inputs of the wrong shape, type or not finite, or t before the time reached, after MAX_TIME or
            not finite.
        """
        run = self.run
        holds = inputs is not None or self.n_inputs
        values = self.check_inputs(inputs) if holds else None
        try:
            reachable = bool(run.t <= t <= MAX_TIME)
        except (TypeError, ValueError):  # a str ('<=' not supported between 'float' and 'str'), an array
            reachable = False
        if not reachable:
            raise ParameterError(f"t = {format_value(t)} is out of range: must be finite, >= the time reached "
                                 f"{run.t:.9g} s and <= {MAX_TIME:g} s (a stepped arm runs to MAX_TIME at most: "
                                 "float64 times lose digits beyond it)")
        if self._status != "running":  # (checked after t, as step checks dt after a stop: a bad t is refused)
            return
        if holds:  # only once the call is accepted: a refused call leaves the inputs held before it
            run.hold(values)
        run.advance_to(t)
        self.steps += 1
        self._after_advance()
        if self._record is not None:
            self._record.append((run.t, run.x.copy()))

    def advance_held(self, t: float, values: np.ndarray) -> None:
        """Do :meth:`advance_to` without checking the inputs (the environments' step).

        For a caller that checked ``values`` and ``t`` itself, without the checks' cost.

        Parameters
        ----------
        t : float
            The time to reach, s (>= :attr:`t`, finite).
        values : ndarray
            The held inputs: a float64 array of ``input_names``, all finite.
        """
        if self._status != "running":
            return
        run = self.run
        run.hold(values)
        run.advance_to(t)
        self.steps += 1
        self._after_advance()
        if self._record is not None:
            self._record.append((run.t, run.x.copy()))

    def check_inputs(self, inputs) -> np.ndarray:
        """Check the inputs and return them as the float array the loop holds.

        Parameters
        ----------
        inputs : array_like or None
            The held inputs, ``input_names`` in ``input_units`` (efforts N, N·m; a reference m, rad), as many as
            :attr:`n_inputs`; None when the arm holds none (``inputs="none"``).

        Returns
        -------
        ndarray, shape (n_inputs,)
            A float64 copy.

        Raises
        ------
        flexarm.errors.ParameterError
            Naming the problem: inputs given to an arm that holds none, None or the wrong shape, not numbers, not
            finite.  A held r reference outside what the model follows
            (:meth:`~flexarm.parameters.RunConfig.reference_r_note`) and a held θ or φ reference beyond one turn
            are warned of (a ``UserWarning`` and the run's warnings, once per value), as the configuration's are.
        """
        n = self.n_inputs
        if type(inputs) is np.ndarray and inputs.dtype == np.float64 and inputs.shape == (n,) and n:
            # the fast check; NaN or inf make the sum non-finite
            if math.isfinite(float(inputs.sum())) and (not self._reference_slots or self._quiet_reference(inputs)):
                return inputs.copy()
        if n == 0:
            if inputs is None:
                return np.zeros(0)
            raise ParameterError(f"inputs = {format_value(inputs)}: this arm holds no inputs (inputs = "
                                 f"{self.input_mode!r}); pass None")
        if inputs is None:
            raise ParameterError(f"inputs = None: this arm holds {n} inputs ({', '.join(self.input_names)})")
        if not _numeric(inputs):
            raise ParameterError(f"inputs = {format_value(inputs)} is invalid: must be {n} real numbers "
                                 f"({', '.join(self.input_names)})")
        values = np.asarray(inputs, dtype=float)
        if values.shape != (n,):
            raise ParameterError(f"inputs of shape {values.shape} are invalid: must be shape ({n},) "
                                 f"({', '.join(self.input_names)})")
        if not np.all(np.isfinite(values)):
            bad = [name for name, v in zip(self.input_names, values) if not math.isfinite(v)]
            raise ParameterError(f"inputs {', '.join(bad)} = {values[~np.isfinite(values)].tolist()} are not finite")
        if self._reference_slots and not self._quiet_reference(values):
            self._check_reference(values)
        return values

    def _quiet_reference(self, values: np.ndarray) -> bool:
        """Whether the held reference in ``values`` is one the configuration takes without a word: r within
        :meth:`~flexarm.parameters.RunConfig.reference_r_range` and the angles within a turn."""
        v = values.tolist()  # (Python floats: comparing NumPy scalars costs a step's few per cent)
        k, (lo, hi) = self._r_slot, self._r_range
        if k >= 0 and not lo < v[k] <= hi:
            return False
        for i in self._angle_slots:
            if not -_TURN <= v[i] <= _TURN:
                return False
        return True

    def _check_reference(self, values: np.ndarray) -> None:
        """What a run says of its reference, said of a held one, once per held value, as a UserWarning and in the
        run's warnings: an r outside what the model follows
        (:meth:`~flexarm.parameters.RunConfig.reference_r_note`), an angle beyond one turn
        (:func:`flexarm.runner.turn_warnings`)."""
        found = turn_warnings({f"inputs {self.input_names[i]}": float(values[i]) for i in self._angle_slots})
        if self._r_slot >= 0:
            r = float(values[self._r_slot])
            note = self.config.reference_r_note(r, f"inputs {self.input_names[self._r_slot]}")
            if note:
                found.insert(0, RunWarning("reference_outside_model", note, {"ref_r": r}))
        for w in found:
            if w not in self.run.warns:
                self.run.warns.append(w)
                _warnings.warn(w.text, UserWarning, stacklevel=4)

    def _after_advance(self) -> None:
        """The deflection checks of the kernel path at the step's end, then the run's status."""
        run = self.run
        if self.check_deflection and run.status == "completed":
            self._deflection(run.t, run.x)
        if run.status != "completed" and self._status == "running":
            self._status, self._message = run.status, run.message
            last = run.events[-1] if run.events else {}
            if self._status == "failed" and last.get("kind") in _BREAKDOWNS and last.get("time", 0.0) > 0:
                ratio = self._ratio(np.asarray(last.get("state", run.x), dtype=float))
                if not ratio <= self.config.solver.max_relative_deflection:
                    self._status = DIVERGED
                    self._message = (f"diverged: the tip deflection grew beyond the small-deflection model (|tip|/r "
                                     f"{ratio:.3g} at the stop) until the model broke down: {run.message}")

    def _ratio(self, x) -> float:
        """|tip deflection|/r at state x (inf or NaN where it cannot be evaluated)."""
        q = x[: self.dof]
        V, W = self.tip.deflection(q)
        r = float(q[0])
        return math.hypot(V, W) / r if r != 0 else math.inf

    def _deflection(self, t, x) -> None:
        """|tip|/r at a step's end against ``solver.max_relative_deflection`` (a warning, a stop if strict) and
        ``solver.diverged_relative_deflection`` (status "diverged"): the checks flexarm.validity.record applies to
        the output samples of a path without the kernel's tip witness (a stepped arm's lanes have none)."""
        s = self.config.solver
        ratio = self._ratio(x)
        if ratio > self._largest[0] or not math.isfinite(ratio):
            self._largest = (ratio, t)
        run = self.run
        if ratio <= s.max_relative_deflection:
            return
        state = [float(v) for v in x]
        if not self._warned:
            self._warned = True
            text = (f"|tip deflection|/r exceeded solver.max_relative_deflection = {s.max_relative_deflection:g} by "
                    f"t = {t:.6g} s (seen at a step's end)")
            run.warns.append(RunWarning("small_deflection", text, {"max_relative_deflection": s.max_relative_deflection,
                                                                   "time": float(t)}))
            run.events.append({"kind": "small_deflection", "time": float(t), "message": text, "state": state,
                               "relative_deflection": ratio if math.isfinite(ratio) else None})
            if s.validity == "strict":
                run.status, run.message, run.stop_reason = "failed", text + "; stopped (solver.validity = 'strict')", \
                    "small_deflection"
                return
        if not ratio < s.diverged_relative_deflection:
            text = (f"diverged: |tip deflection|/r reached solver.diverged_relative_deflection = "
                    f"{s.diverged_relative_deflection:g} by t = {t:.6g} s (seen at a step's end)")
            run.events.append({"kind": DIVERGED, "time": float(t), "message": text, "state": state})
            run.status, run.message, run.stop_reason = DIVERGED, text, DIVERGED

    # ------------------------------------------------------------------ what the caller reads
    def efforts(self) -> np.ndarray:
        """The efforts acting now, after the actuator limits.

        Returns
        -------
        ndarray, shape (3,)
            (F_c N, T_c_theta N·m, T_c_phi N·m); NaN where the loop cannot evaluate them.
        """
        run = self.run
        try:
            with np.errstate(all="ignore"):
                return np.asarray(self.loop.inputs(run.t, run.x), dtype=float)
        except Exception:
            return np.full(3, np.nan)

    def acceleration(self) -> np.ndarray:
        """The accelerations now, with the inputs held until now.

        Returns
        -------
        ndarray, shape (dof,)
            The accelerations q̈ (m/s², rad/s²); NaN where the model cannot be evaluated.
        """
        run = self.run
        d = self.dof
        try:
            with np.errstate(all="ignore"):
                return np.asarray(self.loop.derivative(run.t, run.x), dtype=float)[d : 2 * d].copy()
        except Exception:
            return np.full(d, np.nan)

    def _reading(self):
        """(q̈, u) now from one evaluation of the compiled right-hand side: what :meth:`acceleration` and
        :meth:`efforts` return (the kernel's q̈ is what ``loop.derivative`` returns; its sat(u) is the Python
        controller's, summed in the same order: tests/test_stepping_observe.py compares them bit for bit), or None
        where the arm has no compiled right-hand side or the evaluation failed (then those two methods answer).
        """
        if not self._kernel_rhs:
            return None
        run, loop, d = self.run, self.loop, self.dof
        loop.rhs_evaluations += 1  # (as loop.derivative counts it)
        code, out = loop.evaluate(run.t, run.x)
        if code != 0:
            return None
        o = int(loop.CI[self._usat_slot])
        return out[d : 2 * d].copy(), loop.W[o : o + self._n_efforts].copy()

    def observe(self) -> Observation:
        """Read the arm now: the sensors, the state, the tip and the validity record.

        Returns
        -------
        Observation
            The sensor channels (with the configuration's seeded noise and resolution), q, q̇, z, the tip's position
            and deflection (m), the efforts acting, the status and the validity record.

        Notes
        -----
        A few µs (benchmarks/bench_stepping.py, "observe()"): q̈ and the efforts come from one compiled evaluation
        (:meth:`_reading`), the channels with their noise and resolution, the tip and its deflection from one
        compiled readout (:meth:`flexarm.stepping.observation.SensorSuite.readout`).  The values are those of
        :meth:`acceleration`, :meth:`efforts`, the sensors' own ``measure`` and the tip's kinematics, bit for bit
        (tests/test_stepping_observe.py, tests/test_stepping_readout.py).  The arrays of an observation are views of
        one array of its own (q, q̇, z of a copy of the state).
        """
        run = self.run
        d = self.dof
        suite = self.sensors
        out = None
        if self._kernel_rhs and suite.compiled:  # the evaluation and the readout in one compiled call
            loop = self.loop
            loop.rhs_evaluations += 1  # (as loop.derivative counts it)
            loop.prepare_evaluation(run.t, run.x)
            out = suite.observe(run.x, float(run.t), loop.call_table(), self.seed, self.steps)
            if out[-1] != 0:  # (the evaluation failed: the fallbacks below answer)
                out = None
        if out is not None:
            c = self._cuts
            sensors, position, deflection, q, qd, z, inputs = (out[c[0]], out[c[1]], out[c[2]], out[c[3]], out[c[4]],
                                                               out[c[5]], out[c[6]])
            V, W = deflection.tolist()
        else:
            x = run.x.copy()
            q, qd, z = x[:d], x[d : 2 * d], x[2 * d :]
            reading = self._reading()
            if reading is None:
                qdd = self.acceleration() if suite.needs_acceleration else None
                inputs = self.efforts()
            else:
                qdd = reading[0] if suite.needs_acceleration else None
                inputs = reading[1]
            out = suite.readout(x, qdd, self.seed, self.steps)
            if out is not None:
                m = len(self.channels)
                sensors, position, deflection = out[:m], out[m : m + 3], out[m + 3 :]
                V, W = deflection.tolist()
            else:
                tip = self.tip
                with np.errstate(all="ignore"):
                    V, W = tip.deflection(q)
                    position = np.asarray(tip.position(q), dtype=float)
                    sensors = suite.measure(run.t, q, qd, qdd, self.seed, self.steps)
                deflection = np.array([V, W])
        r = float(q[0])
        ratio = math.hypot(V, W) / r if r != 0 else math.inf  # (_ratio's)
        events, largest, status = run.events, self._largest, self._status
        validity = {"relative_deflection": ratio, "max_relative_deflection": largest[0], "at": largest[1],
                    "events": [e["kind"] for e in events] if events else [], "warnings": [w.text for w in run.warns]}
        if status != "running":
            last = events[-1] if events else {}
            validity["stop"] = {"kind": run.stop_reason, "time": float(last.get("time", run.t)),
                                "message": self._message}
        return Observation(float(run.t), sensors, self.channels, self.channel_units, q, qd, z, position, deflection,
                           inputs, status, validity)

    def result(self, goal=None):
        """The recorded steps' ends as a result with the columns of ``flexarm run``.

        The coordinates, rates, controller states with the held inputs, efforts, energies and tip since a
        ``reset(record=True)``: :func:`flexarm.analysis.metrics.run_metrics` and ``flexarm compare``'s figures of
        merit apply.

        Parameters
        ----------
        goal : tuple of float, optional
            The joint goal (r m, θ rad, φ rad) whose rigid tip is the tip's goal (default: the configured
            reference).

        Returns
        -------
        flexarm.results.SimulationResult
            One sample per recorded step end, SI units; its status "completed" while the arm runs, else the stop.

        Raises
        ------
        flexarm.errors.ParameterError
            If the steps were not recorded (``reset(record=True)`` first), or for a goal that is not 3 finite
            numbers or whose r is outside the model's range (:meth:`check_r`).
        """
        if self._record is None:
            raise ParameterError("result() needs the steps recorded: reset(record=True) first")
        if goal is not None:  # ("x" or (1, 0) was a ValueError of NumPy's in the tip columns, NaN a NaN tip goal)
            goal = check_array("goal", goal, 3, what="r m, θ rad, φ rad")
            self.check_r(goal[0], "goal[0] (r)", goal=True)
        t = np.array([t for t, _ in self._record])
        X = np.array([x for _, x in self._record]).reshape(len(t), -1)
        run = self.run
        labels = list(self.plant.coordinate_labels)
        derived = None
        if self.kernel_loop:
            U, E, tip = self.loop.derived(t, X)
            derived = {"inputs": U, "energies": self.loop.energy_columns(E, X), "tip": tip}
        stats = {**run.statistics(), "backend": self.backend, "steps_taken": self.steps}
        status = "completed" if self._status == "running" else self._status
        metadata = {"name": self.config.name, "description": self.config.description, "coordinates": labels,
                    "config": self.config.to_dict(), "stepped": {"inputs": self.input_mode}}
        result = _build_result(self.loop, t, X, status, self._message or "stepped", list(run.events),
                               list(run.warns), stats, labels, metadata, derived=derived)
        result.add_warnings(self.warnings, first=True)  # (as flexarm run's: the configuration's first)
        add_tip_columns(result, self.plant, goal=tuple(self.config_reference() if goal is None else goal))
        return result

    # ------------------------------------------------------------------ save and restore
    def _holders(self) -> list:
        """The objects whose attributes hold discrete state: the drives, force elements, event sources and the
        events themselves (lock modes, contacts)."""
        plant = self.plant
        out = [*plant.axis_drives, *plant.force_elements, *plant.event_sources, *self.events]
        seen, unique = set(), []
        for obj in out:
            if id(obj) not in seen and hasattr(obj, "__dict__"):
                seen.add(id(obj))
                unique.append(obj)
        return unique

    def _fresh_holders(self) -> tuple:
        """The holders' attributes now (a new arm's), to restore at each :meth:`restart`: (holders, the values kept
        by reference: numbers, strings, tuples of them, frozen dataclasses, the arm's structure (plant, loop, the
        holders themselves); the arrays, copied (restored into the same arrays); the others (mode records,
        contacts), deep-copied together), so that a restore costs a few µs, not a deep copy of the parameters."""
        holders = self._holders()
        memo = self._memo(holders)
        kept, arrays, copied = [], [], []
        for h in holders:
            k, c = {}, {}
            for key, value in vars(h).items():
                if _immutable(value, memo):
                    k[key] = value
                elif type(value) is np.ndarray:
                    arrays.append((h, key, value, value.copy()))
                else:
                    c[key] = value
            kept.append(k)
            copied.append(c)
        return tuple(holders), tuple(kept), tuple(arrays), copy.deepcopy(copied, dict(memo))

    def _restore_fresh(self) -> None:
        """Give the holders (drives, force elements, event sources, events) a new arm's discrete state: a friction
        screw's branch, a stick-slip screw's lock and direction, an end stop's contact or rest and the values its
        records start from.  The events' ``initialize`` at a start resets what each of them knows of; this restores
        everything (tests/test_stepping_reset.py compares a reset arm with a new one, attribute by attribute)."""
        holders, kept, arrays, copied = self._fresh
        if any(copied):
            copied = copy.deepcopy(copied, dict(self._memo(holders)))  # (one memo: objects shared stay shared)
        for h, k, c in zip(holders, kept, copied):
            state = vars(h)
            state.clear()
            state.update(k)
            state.update(c)
        for h, key, array, saved in arrays:
            array[...] = saved
            vars(h)[key] = array

    def _memo(self, holders) -> dict:
        """A deep copy's memo that keeps the arm's structure and the plant's shared parts
        (:meth:`flexarm.plant_protocol.Plant.shared_parts`) as they are: a copy refers to them, not to copies."""
        memo = {id(o): o for o in (self.plant, self.controller, self.loop, self.run, *holders)}
        for value in self.plant.shared_parts():
            if value is not None:
                memo[id(value)] = value
        return memo

    def get_state(self) -> ArmState:
        """The whole state now (continuous and discrete), to restore with :meth:`set_state`.

        Returns
        -------
        ArmState
            The time, [q, q̇, z] and the bookkeeping of the integration and the discrete modes; it may be restored
            any number of times.
        """
        holders = self._holders()
        memo = self._memo(holders)
        saved = tuple(copy.deepcopy(vars(h), dict(memo)) for h in holders)
        arm = {"steps": self.steps, "largest": self._largest, "status": self._status, "message": self._message,
               "warned": self._warned, "seed": self.seed, "dof": self.dof,
               "record": None if self._record is None else list(self._record)}
        x = self.run.x.copy()
        # read-only: the state restores from its bookkeeping, not from x, so an edited x (state.x[0] = 1.5) would
        # be ignored by set_state silently; to start from edited coordinates: reset(state=x[:2·dof] edited)
        x.flags.writeable = False
        return ArmState(t=float(self.run.t), x=x, _run=self.run.snapshot(), _holders=saved, _arm=arm,
                        _owner=self._identity)

    def _check_own(self, state) -> None:
        """Refuse (ParameterError) what is not an ArmState of this arm, before anything of the arm changes."""
        if not isinstance(state, ArmState):
            raise ParameterError(f"state = {format_value(state)} is invalid: must be an ArmState of this arm "
                                 "(SimulatedArm.get_state)")
        if state._owner is not self._identity:  # (was a TypeError or ValueError from copy.deepcopy, arm half-restored)
            head = f"state (t = {state.t:g} s) is another SimulatedArm's ArmState"
            why = ("a state restores on the arm that made it (its bookkeeping refers to that arm's drives, events and "
                   "integration)")
            other = state._arm.get("dof", self.dof)
            if other != self.dof:  # (state.x[:2·dof] proposed its modal coordinates as this arm's rates)
                raise ParameterError(f"{head}, of an arm of {other} coordinates (this one has {self.dof}): {why}; its "
                                     f"coordinates are state.x[:{other}], its rates state.x[{other}:{2 * other}]")
            raise ParameterError(f"{head}: {why}; to start this arm at its coordinates and rates: "
                                 f"reset(state=state.x[:{2 * self.dof}])")

    def set_state(self, state: ArmState) -> None:
        """Restore a state :meth:`get_state` returned.

        Parameters
        ----------
        state : ArmState
            A state of this arm.

        Raises
        ------
        flexarm.errors.ParameterError
            If ``state`` is not an ArmState of this arm (another arm's included, also of the same configuration).
        """
        self._check_own(state)
        holders = self._holders()
        memo = self._memo(holders)
        for h, saved in zip(holders, state._holders):
            vars(h).update(copy.deepcopy(saved, dict(memo)))
        self.run.restore(state._run)
        a = state._arm
        self.steps, self._largest, self._status, self._message = a["steps"], a["largest"], a["status"], a["message"]
        self._warned, self.seed = a["warned"], a["seed"]
        self._record = None if a["record"] is None else list(a["record"])


def checked_seed(seed) -> int:
    """The observation noise's seed as an int, or a ParameterError: an integer >= 0 (not a bool, a float or a
    NumPy Generator: the noise at step k is a fixed function of (seed, k), so the seed is a number)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        hint = (": draw one from it, e.g. int(rng.integers(2**31))" if isinstance(seed, np.random.Generator)
                else "")
        raise ParameterError(f"seed = {format_value(seed)} is invalid: must be an integer >= 0{hint}")
    return int(seed)


def observation_sensors(configured: SensorSettings, sensors) -> SensorSettings:
    """The sensors a stepped arm observes: ``sensors`` (a SensorSettings, or a dict of ``[sensors]`` keys over
    ``configured``), default ``configured``; ParameterError naming an unknown key or a bad value."""
    if sensors is None:
        return configured
    if isinstance(sensors, SensorSettings):
        return sensors
    if not isinstance(sensors, dict):
        raise ParameterError(f"sensors = {format_value(sensors)} is invalid: must be a SensorSettings or a dict of "
                             "[sensors] keys")
    known = {f.name for f in fields(SensorSettings)}
    unknown = sorted(set(sensors) - known)
    if unknown:
        raise ParameterError(f"sensors keys {unknown} are unknown: must be among {', '.join(sorted(known))}")
    return replace(configured, **sensors)


_SCALARS = (bool, int, float, complex, str, bytes, type(None), np.integer, np.floating, np.bool_)


def _immutable(value, shared: dict) -> bool:
    """Whether ``value`` can be restored by reference: a number, string or None, a tuple or frozenset of such, a
    frozen dataclass, or one of the ``shared`` objects (the arm's structure)."""
    if isinstance(value, _SCALARS) or id(value) in shared:
        return True
    if isinstance(value, (tuple, frozenset)):
        return all(_immutable(v, shared) for v in value)
    params = getattr(type(value), "__dataclass_params__", None)
    return params is not None and params.frozen


def _numeric(value) -> bool:
    """Whether ``value`` is a real number array-like (not strings, booleans, complex or objects)."""
    try:
        arr = np.asarray(value)
    except Exception:
        return False
    return arr.dtype.kind in "iuf"
