"""From a configuration to a result: build the plant and the servo, set the initial state, simulate.

This is the whole of ``flexarm run`` without the command line::

    from flexarm.scenarios import load_scenario
    from flexarm.runner import run
    result = run(load_scenario("base", ["arm.g=0"]))
    result.save("out/")
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Mapping, cast

import numpy as np

from .plants import build_plant, plant_class, require_config
from .results import SimulationResult
from .simulator import ClosedLoop, simulate
from .errors import ParameterError
from .labels import turns_text
from .run_warnings import RunWarning
from .validity.sampling import sampling_warnings
from .parameters.reference import unread_reference_warnings
from .parameters.unread import unread_settings_warnings

from .parameters import RunConfig

if TYPE_CHECKING:
    from .controllers.base import Controller
    from .plant_protocol import ArmPlant, Plant

__all__ = ["run", "run_with_progress", "prepare_run", "check_inputs", "build_plant", "build_controller",
           "initial_state", "initial_controller_state", "stop_criteria", "check_inputs_reads", "config_warnings", "angle_warnings",
           "turn_warnings", "goal_warnings", "goal_relative_deflection"]


def check_inputs(config: RunConfig) -> None:
    """Every check of ``config`` that needs no model, so that bad input is refused before any work: the
    reference of ``[reference]`` is built (each profile's limits checked; a table read and checked, as a regular
    file within its limits).  The checks of single values and of fields together run when the configuration is
    made (:class:`flexarm.parameters.RunConfig`); what remains after this needs the model (a controller design
    without a solution, :class:`flexarm.errors.DesignError`).

    Raises
    ------
    ParameterError
        Naming the parameter (or the table's line) and why.
    """
    if not plant_class(config).follows_reference:  # e.g. the two-mass servo follows its own step
        return
    from .references.profiles import reference_from_config

    reference_from_config(config)


def check_inputs_reads(config: RunConfig) -> tuple:
    """The parts of ``config`` :func:`check_inputs` reads (the plant's name, ``[reference]``, ``[initial]``): two
    configurations that share these objects pass or fail it alike, so a sweep checks each such set once.  Keep it
    beside :func:`check_inputs` and in step with it."""
    return (config.plant, config.reference, config.initial)


def build_controller(config: RunConfig, plant: Plant | None = None) -> Controller:
    """The controller of ``config`` on ``plant`` (default: the plant of ``config``).

    ``controller.type`` picks a plug-in of :mod:`flexarm.design.registry` (default ``"servo"``: the report's
    servo with the gains of ``config.servo``, exactly :class:`IntegralStateFeedback` for the report's step);
    ``[reference]``, ``[shaper]``, ``[limits]`` and ``controller.sample_time`` apply to every controller.
    For the two-mass model: the servo on x1 (``config.two_mass``).  See
    :func:`flexarm.design.configured.build_controller`.

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        A validated configuration.
    plant : Plant, optional
        The plant the controller is designed for and acts on (default: ``build_plant(config)``); a design
        that linearizes the arm (LQR, LQG, strain feedback) uses it.

    Returns
    -------
    Controller
        The controller, outputs F_c (N), T_c_theta and T_c_phi (N·m).
    """
    from .design.configured import build_controller as build

    require_config(config, "build_controller(config, plant)")
    return build(config, plant)


def initial_state(config: RunConfig, plant: Plant) -> tuple[np.ndarray, np.ndarray]:
    """(q0, q̇0) of a run of ``config`` on ``plant`` (:meth:`flexarm.plant_protocol.Plant.initial_state`)."""
    return plant.initial_state(config)


def initial_controller_state(config: RunConfig, plant: Plant, controller: Controller, q0, qd0) -> np.ndarray:
    """The controller's state z(0) of a run of ``config`` started at (``q0``, ``qd0``) (``controller.initial_state``).

    ``"zero"``: the controller's own start (:meth:`flexarm.controllers.Controller.initial_state`; the report's
    servo: integrators at zero). ``"hold"``: the state that makes the controller's output at t = 0 the static
    holding effort of the initial pose: the plant's drives answer what holds each axis against gravity, elastic
    and force-element loads at (q0, q̇0) (:func:`flexarm.linear.operating_point.holding_input`; zero for a
    leadscrew), the controller which of its states gives that input
    (:meth:`flexarm.controllers.Controller.holding_state`), as the design's operating points do.

    Parameters
    ----------
    config : RunConfig
        The run's configuration (``config.controller.initial_state``).
    plant : Plant
        Its plant.
    controller : Controller
        Its controller.
    q0, qd0 : numpy.ndarray, shape (dof,)
        The initial coordinates (m, rad) and rates (m/s, rad/s), :func:`initial_state`.

    Returns
    -------
    numpy.ndarray, shape (n_states,)
        z(0), in the controller's ``state_units``.

    Raises
    ------
    ParameterError
        ``"hold"`` where the plant states no holding effort or no state of the controller gives it (a
        controller without integrators, a sampled controller's held inputs).
    """
    z_own = np.asarray(controller.initial_state(), dtype=float)
    if config.controller.initial_state != "hold":
        return z_own
    from .linear.operating_point import holding_input

    q0, qd0 = np.asarray(q0, dtype=float), np.asarray(qd0, dtype=float)
    said = "controller.initial_state = 'hold'"
    if not plant.checks_telescoping_geometry:  # (the protocol's capability: only an arm's drives state a holding input)
        raise ParameterError(f"{said}: the {plant.kind} plant states no static holding effort of its initial pose "
                             "(only the arm's drives do); use 'zero'")
    try:
        with np.errstate(all="ignore"):
            u_hold = np.asarray(holding_input(cast("ArmPlant", plant), q0, qd0), dtype=np.float64)
            z = np.asarray(controller.holding_state(q0, qd0, u_hold), dtype=np.float64)
            u0 = np.asarray(controller.output(0.0, q0, qd0, z), dtype=np.float64)
            u_own = np.asarray(controller.output(0.0, q0, qd0, z_own), dtype=np.float64)
    except ParameterError as exc:  # (the controller's own: no state of it holds the pose at rest)
        raise ParameterError(f"{said}: {exc}; use 'zero'") from None
    except (OverflowError, ZeroDivisionError, ValueError, np.linalg.LinAlgError) as exc:
        raise ParameterError(f"{said}: the initial pose has no static holding effort the controller can give "
                             f"({exc}); use 'zero'") from None
    if u_hold.shape != u0.shape or not (np.isfinite(u_hold).all() and np.isfinite(z).all()):
        raise ParameterError(f"{said}: the plant states no finite static holding effort of its initial pose "
                             f"(a pose with no static equilibrium, or a plant without drives); use 'zero'")
    # the controller's output is linear in the state it solved for: exact to the rounding of its terms
    scale = max(1.0, float(np.max(np.abs(u_hold), initial=0.0)), float(np.max(np.abs(u_own), initial=0.0)))
    if not np.all(np.abs(u0 - u_hold) <= 1e-9 * scale):
        worst = int(np.argmax(np.abs(u0 - u_hold)))
        raise ParameterError(f"{said}: no state of the {type(controller).__name__} gives the holding effort of the "
                             f"initial pose (input {worst}: {u_hold[worst]:.6g} N or N·m needed, {u0[worst]:.6g} "
                             "given at t = 0; a controller without integrators or a sampled one's held inputs); "
                             "use 'zero'")
    return z


def run(config: RunConfig, controller: Controller | None = None, progress=None) -> SimulationResult:
    """Simulate ``config`` (with the report's servo unless ``controller`` is given).

    ``progress(t, t_end)``, if given, is called as the run advances (see :func:`flexarm.simulator.simulate`).
    ``config.solver.backend`` and ``method`` select the path (:func:`flexarm.compiled.support.run_path`); ``solver_stats["backend"]`` says
    which one ran, and ``solver_stats["fallback_reason"]`` why the compiled one did not, if it was asked for.

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        A validated configuration (``load_scenario``): arm, modes, drives, servo, references, solver.
    controller : flexarm.controllers.Controller, optional
        A controller to use instead of the one ``config`` describes (its inputs are then not checked
        against the configuration's references).
    progress : callable, optional
        ``progress(t, t_end)`` (s), called as the run advances.

    Returns
    -------
    SimulationResult
        The samples (SI units, ``result.units``), status and message, events, warnings, solver statistics
        and the configuration; returned also when the run stopped early (``status`` says why).
    """
    require_config(config, "run(config)")  # a scenario's name, a dict: one line, not an AttributeError deep inside
    if progress is not None and not callable(progress):  # (True, as run_sweep's progress takes: "not callable" later)
        raise TypeError(f"run(config, controller, progress): progress must be None or a callable progress(t, t_end) "
                        f"(s), not {type(progress).__name__} {progress!r:.60}")
    if isinstance(controller, (str, dict)):  # a controller's name: the configuration chooses it, not this argument
        raise TypeError(f"run(config, controller): controller must be a Controller (flexarm.build_controller(config, "
                        f"plant) makes one), not {type(controller).__name__} {controller!r:.60}; to run another "
                        "of the registered controllers, set it in the configuration: "
                        "load_scenario(name, ['controller.type=lqr'])")
    if controller is not None:  # (3 or a plant was an AttributeError from the kernel's packing)
        from .controllers.base import require_controller  # (the interface's module; the design loads the rest)

        require_controller(controller, "run(config, controller)")
    if controller is None:
        check_inputs(config)
    plant = build_plant(config)
    controller = controller if controller is not None else build_controller(config, plant)
    q0, qd0 = initial_state(config, plant)
    z0 = initial_controller_state(config, plant, controller, q0, qd0)
    s = config.solver
    labels = list(plant.coordinate_labels)
    from .compiled.method_choice import AUTO_METHOD, MethodChoice  # (here: the package is loaded by runs only)
    from .compiled.support import run_path

    backend, reason = run_path(s.backend, s.method, plant, controller)
    method, choice = s.method, None
    if method == AUTO_METHOD and backend != "compiled":  # the rule chooses on the kernel only (method_choice)
        method = "DOP853"
        choice = MethodChoice(method, "not_compiled", f"the run is on the {backend} path, where the rule does not "
                              "choose (the compiled Radau is the kernel's)").record()
    # the validity monitor (flexarm.validity's checks, flexarm.validity.record's record) reads these on every path
    kwargs = dict(
        t_end=s.t_end,
        output_step=s.output_step,
        method=method,
        rtol=s.rtol,
        atol=s.atol,
        max_step=s.max_step,
        first_step=s.first_step,
        strict_geometry=s.strict_geometry or s.validity == "strict",
        coordinate_labels=labels,
        progress=progress,
        metadata={"name": config.name, "description": config.description, "coordinates": labels,
                  "config": config.to_dict()},
    )
    kwargs.update(stop_criteria(s))
    if backend == "compiled":
        from . import compiled

        # reason=None: run_path has just asked the kernel's checks (not asked again in the loop's set-up)
        result = compiled.simulate(plant, controller, q0, qd0, reason=None, z0=z0, **kwargs)
        # (the deflection checks the kernel has no witness for are made on the samples)
        return _finish(result, plant, controller, config, evaluated_events=compiled.evaluated_checks(plant))
    closed_loop = None
    if backend == "compiled-rhs":
        from .compiled import CompiledLoop

        closed_loop = CompiledLoop(plant, controller, purpose="rhs")
    result = simulate(plant, controller, q0, qd0, closed_loop=closed_loop, z0=z0, **kwargs)
    result.solver_stats["backend"] = "compiled-rhs" if closed_loop is not None else "reference"
    if closed_loop is not None:
        result.solver_stats["compile_or_load_s"] = closed_loop.load_time_s
    if reason is not None:
        result.solver_stats["fallback_reason"] = reason
    if choice is not None:
        result.solver_stats["method_choice"] = choice
    return _finish(result, plant, controller, config, evaluated_events=True)


def _finish(result: SimulationResult, plant: Plant, controller: Controller, config: RunConfig,
            evaluated_events: bool | frozenset[str]) -> SimulationResult:
    """The result completed by its plant (:meth:`flexarm.plant_protocol.Plant.finish`: the arm's validity record
    and tip columns), with the configuration's warnings first (:func:`config_warnings`)."""
    plant.finish(result, config, controller, ClosedLoop(plant, controller), evaluated_events)
    result.add_warnings(config_warnings(config, controller, plant), first=True)
    return result


def config_warnings(config: RunConfig, controller: Controller, plant: Plant | None = None) -> list[RunWarning]:
    """What a run of ``config`` with ``controller`` warns of before it starts.

    With ``plant``, first a goal whose static equilibrium lies outside the small-deflection model
    (:func:`goal_warnings`), then an output step or sample time too long for the controller's fastest
    closed-loop pole (:func:`flexarm.validity.sampling.sampling_warnings`), then the angles beyond one turn
    (:func:`angle_warnings`), then the ``[reference]`` fields that no axis's profile reads
    (:func:`flexarm.parameters.reference.unread_reference_warnings`; a plant that reads no ``[reference]``, the
    two-mass model, none), then what the plant does not read at all
    (:func:`flexarm.parameters.unread.unread_settings_warnings`).

    Parameters
    ----------
    config : RunConfig
        The run's configuration.
    controller : Controller
        Its controller (``sample_time``, ``loop_frequency``).
    plant : Plant, optional
        The run's plant, built from ``config`` (:func:`build_plant`); without it the goal is not checked.

    Returns
    -------
    list of flexarm.run_warnings.RunWarning
        In that order; empty for every bundled scenario.
    """
    return ((goal_warnings(config, plant) if plant is not None else [])
            + sampling_warnings(config.solver.output_step, controller.sample_time, controller.loop_frequency,
                                controller.sampled_design)
            + angle_warnings(config)
            + (unread_reference_warnings(config.reference) if config.plant_settings.reads_arm else [])
            + unread_settings_warnings(config))


def goal_relative_deflection(config: RunConfig, plant: Plant) -> float:
    """The tip deflection over r of ``plant`` held at rest at the goal of ``config`` (m/m), or NaN.

    The joints at ``reference.r``, ``.theta``, ``.phi``, the flexible coordinates in static equilibrium under
    gravity and the force elements (:func:`flexarm.linear.statics.static_equilibrium`: the point the goal's
    linearization is taken at, :func:`flexarm.design.model.goal_linearization`, computed without the Jacobians),
    then the plant's ``tip_deflection`` over r (:func:`flexarm.validity.relative_deflection`).

    Parameters
    ----------
    config : RunConfig
        The run's configuration (its ``[reference]``).
    plant : Plant
        Its plant, an arm (``checks_telescoping_geometry``).

    Returns
    -------
    float
        The tip deflection over r of the goal's static equilibrium; NaN where it cannot be solved (a singular
        stiffness, a force that overflows: absurd inputs, which the run's own checks report).
    """
    from .design.model import goal_of  # (a light module: no design or linearization is loaded with it)
    from .linear.statics import static_equilibrium  # (the statics only: no Jacobians, no python-control)
    from .validity import relative_deflection

    goal = goal_of(config)
    arm = cast("ArmPlant", plant)
    try:
        with np.errstate(all="ignore"):
            q = static_equilibrium(arm, goal)
            V, W = arm.tip_deflection(q)
            ratio = float(relative_deflection(V, W, float(q[0])))
    except (OverflowError, ZeroDivisionError, ValueError, np.linalg.LinAlgError):
        # no equilibrium to judge (absurd inputs: the generated forces overflow, the stiffness is singular): no
        # warning, the run's own checks (non-finite state, singular mass matrix, divergence) report what happens
        return float("nan")
    return ratio if np.isfinite(ratio) else float("nan")  # (likewise a force that is not finite)


def goal_warnings(config: RunConfig, plant: Plant) -> list[RunWarning]:
    """The warning of a goal whose static equilibrium lies outside the small-deflection model.

    Of kind ``goal_outside_model``: the tip deflection over r of the arm held at rest at its goal
    (:func:`goal_relative_deflection`) beyond ``solver.max_relative_deflection``
    (:meth:`flexarm.parameters.RunConfig.goal_deflection_note`).

    Parameters
    ----------
    config : RunConfig
        The run's configuration.
    plant : Plant
        Its plant.

    Returns
    -------
    list of flexarm.run_warnings.RunWarning
        That one warning (its quantity ``goal_relative_deflection``, m/m), or none: within the limit, a plant
        that is not an arm (the two-mass model: no tip), an r goal outside the range the model follows (warned
        of as ``reference_outside_model``: its equilibrium describes no arm), or an equilibrium that could not
        be solved (absurd inputs, which the run's own checks report).
    """
    if not plant.checks_telescoping_geometry:  # (the protocol's capability: an arm, with a tip)
        return []
    if config.reference_r_note(float(config.reference.r)):  # the goal is outside the model already, said so
        return []
    ratio = goal_relative_deflection(config, plant)
    note = config.goal_deflection_note(ratio)  # ('' for NaN: no equilibrium, no warning)
    return [RunWarning("goal_outside_model", note, {"goal_relative_deflection": ratio})] if note else []


def angle_warnings(config: RunConfig) -> list[RunWarning]:
    """The warnings of a start or step reference of θ or φ beyond one turn (``initial.theta = 30``: degrees typed
    for radians is a valid pose, run without a word): :func:`flexarm.labels.turns_text`, of kind ``angle_turns``.

    Parameters
    ----------
    config : RunConfig
        The run's configuration.

    Returns
    -------
    list of flexarm.run_warnings.RunWarning
        One per such angle (``initial.theta = 30 rad is 4.77 turns; ...``; the quantity is the angle, rad, by
        its parameter's name); empty when every one is within a turn.
    """
    return turn_warnings({f"{section}.{axis}": float(getattr(getattr(config, section), axis))
                          for section in ("initial", "reference") for axis in ("theta", "phi")})


def turn_warnings(angles: Mapping[str, float]) -> list[RunWarning]:
    """The warnings of angles beyond one turn, by the names they were given under: the one rule of a
    configuration's angles (:func:`angle_warnings`), a stepped arm's start state and its held references
    (:class:`flexarm.SimulatedArm`), of kind ``angle_turns``.

    Parameters
    ----------
    angles : mapping of str to float
        The angles, rad, by what they are (``"initial.theta"``, ``"state[1] (theta)"``).

    Returns
    -------
    list of flexarm.run_warnings.RunWarning
        One per angle beyond one turn (:func:`flexarm.labels.turns_text`; the quantity is the angle, rad, by its
        name), in the mapping's order; empty when every one is within a turn.
    """
    out = []
    for name, angle in angles.items():
        text = turns_text(f"{name} =", angle)
        if text:
            out.append(RunWarning("angle_turns", text, {name: float(angle)}))
    return out


def stop_criteria(solver) -> dict:
    """The stop criteria of ``config.solver`` as keyword arguments of :func:`flexarm.simulator.simulate`."""
    return {"r_min": solver.r_min, "max_condition": solver.max_condition, "min_step_ratio": solver.min_step_ratio,
            "max_wall_time": solver.max_wall_time, "max_relative_deflection": solver.max_relative_deflection,
            "diverged_relative_deflection": solver.diverged_relative_deflection,
            "strict_deflection": solver.validity == "strict"}


def prepare_run(config, stream=None, enabled: bool = True) -> None:
    """Before a run: say what will be slow, with an estimate, and do the derivation under a :class:`Phase`.

    - ``modes.n`` whose equations are not shipped (n >= 5): derived once with SymPy (seconds to a minute), cached;
    - ``modes.n`` above the compiled path's limit: the run uses the reference (NumPy/SciPy) path.
    """
    import sys

    from .progress import Phase, derivation_estimate_s

    stream = stream if stream is not None else sys.stderr
    if not plant_class(config).generated_equations:
        return
    from .generated import equations_available, load_equations
    from .parameters.model import SHIPPED_MODES

    n = config.modes.n
    if n not in SHIPPED_MODES and not equations_available(n):
        with Phase(f"modes.n = {n}: deriving the equations of motion with SymPy (shipped: n = "
                   f"{SHIPPED_MODES[0]}-{SHIPPED_MODES[-1]}; first use only, then cached)",
                   derivation_estimate_s(n), stream=stream, enabled=enabled):
            load_equations(n)
    if config.solver.backend != "reference":
        from .compiled.support import MAX_MODES as COMPILED_MODES

        if n > COMPILED_MODES:
            stream.write(f"flexarm: modes.n = {n} > {COMPILED_MODES}: the run uses the reference (NumPy/SciPy) path, "
                         "not the compiled one (compiling would take too long); expect it to take minutes\n")
            stream.flush()


def run_with_progress(config, stream=None, enabled: bool = True, label: str = "", delay: float = 1.5):
    """:func:`run` with :func:`prepare_run` first and a progress line over simulated time
    (shown only when the run takes longer than ``delay`` seconds)."""
    prepare_run(config, stream, enabled)
    head = f"{label} t =".strip()
    from .progress import Progress

    with Progress(config.solver.t_end, label=head, unit="s", stream=stream, enabled=enabled, delay=delay) as bar:
        result = run(config, progress=lambda t, _end: bar.update(t))
        bar.update(result.t[-1] if len(result.t) else 0.0, note=f"({result.status})")
    return result
