"""What the compiled kernel can run, and why not: the one place that decides the backend of a run.

:func:`select_backend` picks the path of ``solver.backend`` ("compiled", "compiled-rhs" or "reference") and
says why the compiled one was not taken; :func:`unsupported_reason` is the kernel's own check of a closed loop
(plant, drives, force elements, motions, controller, sensors, reference, events), from the packers of
:mod:`flexarm.compiled.packing`; :func:`elements_unsupported_reason` names the physical element or drive that
keeps a run on the reference path (docs/performance.md).
"""

from __future__ import annotations

from ..errors import ParameterError
from ..parameters.solver import AUTO_METHOD
from . import _layout
from ._radau import RADAU, radau_events_reason, radau_unsupported_reason
from .build import numba_available
from .packing import (
    MOTION_KINDS,
    UnsupportedByKernel,
    axis_drive,
    drive_kinds,
    element_kinds,
    kernel_element,
    kernel_event,
    linear_form,
    reference_pieces,
    sensor_packers,
)

#: Largest mode count the compiled path is offered for.
MAX_MODES = 6

def unsupported_reason(plant, controller, events: bool = True) -> str | None:
    """Why ``(plant, controller)`` cannot run compiled, or None if it can.  ``events=False``: the closed loop's
    right-hand side alone (its state events then stay in Python: the ``compiled-rhs`` path)."""
    if not numba_available():
        return "numba is not installed (pip install numba)"
    # the shipped plants' classes offer their equations (None for a subclass that does not say so); a third-party
    # plant's None: it runs in Python
    if plant.kernel_equations is None:
        return (f"plant {type(plant).__name__} offers no equations the kernel compiles (kernel_equations: "
                "the arm's and the two-mass model's classes do, a subclass only if it says so)")
    if plant.dof > 3 + 2 * MAX_MODES:
        if plant.model.case != 1 or not plant.model.n1:  # beam 2's modes alone (beam 1's, n1, are case 1's)
            return f"modes.n = {plant.n} > {MAX_MODES}: compiling the equations would take too long"
        return (f"{plant.dof - 3} flexible coordinates > {2 * MAX_MODES} (modes.n = {plant.n}, modes.n1 = "
                f"{plant.model.n1}): compiling the equations would take too long")
    drives = drive_kinds()
    for axis, wrapped in zip(("r", "theta", "phi"), plant.axis_drives):  # a plant with kernel equations has them
        drive, _ = axis_drive(wrapped)  # the drive inside a physical element's wrapper (the rigid stops' hold)
        if type(drive) not in drives:
            return f"drive {type(drive).__name__} of axis {axis} has no kernel code (flexarm.compiled.packing)"
    try:
        without = [e for e in plant.force_elements if kernel_element(e, plant) is None]
    except UnsupportedByKernel as exc:
        return str(exc)
    if without:
        names = ", ".join(e.name for e in without)
        return f"force elements ({names}) are evaluated in Python only (no kernel kind: flexarm.compiled.packing.ELEMENT_PACKERS)"
    for axis, drive in zip(("r", "theta", "phi"), plant.axis_drives):
        m = drive.prescribed_motion
        if m is not None and (type(m).__name__ not in MOTION_KINDS or type(m).__module__ != "flexarm.motion"):
            return f"prescribed motion of axis {axis} is a custom {type(m).__name__}"
    linear = linear_form(controller)
    if linear is None:
        return (f"controller {type(controller).__name__} is neither a LinearController nor the report's "
                "IntegralStateFeedback servo")
    plant_inputs = tuple(plant.input_names)
    if len(linear.input_names) != len(plant_inputs):
        return (f"controller drives {len(linear.input_names)} inputs; the plant has {len(plant_inputs)} "
                f"({', '.join(plant_inputs)})")
    packers = sensor_packers()
    # a sampled controller reads its sensors only at the sample instants, in Python (controller.update): the
    # kernel holds z between them and needs no sensor code
    kernel_sensors = linear.sensors if linear.sample_time is None else []
    for sensor in kernel_sensors:
        if type(sensor) not in packers:
            return f"sensor {type(sensor).__name__} has no kernel kind (flexarm.compiled.packing.SENSOR_PACKERS)"
    try:
        reference_pieces(linear)
        for sensor in kernel_sensors:
            packers[type(sensor)](sensor, _layout, plant.dof)
    except UnsupportedByKernel as exc:
        return str(exc)
    if not events:
        return None
    return events_unsupported_reason(declared_events(plant) + declared_events(controller))


def declared_events(obj) -> list:
    """The state events ``obj`` (a plant or a controller) declares with ``events()`` (flexarm.events)."""
    return list(obj.events())


def events_unsupported_reason(events) -> str | None:
    """Why the kernel cannot evaluate these state events' witnesses (naming them), or None."""
    names = [f"{e.kind} ({type(e).__name__})" for e in events if kernel_event(e) is None]
    if names:
        return (f"events {', '.join(names)} have witnesses the kernel cannot evaluate (linear ones, "
                "flexarm.events.linear_form, the condition limit and those of the physical elements and drives, "
                "flexarm.compiled.packing.EVENT_PACKERS): they run on the reference path")
    return None


def _rhs_unsupported_reason(plant) -> str | None:
    """Why the compiled right-hand side cannot evaluate ``plant``'s force elements, or None (its drives are
    :func:`unsupported_reason`'s: a drive that switches at its own events, the friction screw, has kernel code,
    and its mode is written into the kernel's axis record before every evaluation, CompiledLoop.sync_modes)."""
    kinds = element_kinds()
    names = [e.name for e in plant.force_elements if type(e) not in kinds]
    if names:
        return f"physical elements ({', '.join(names)}) run on the reference path (their forces are not compiled yet)"
    return None


def elements_unsupported_reason(plant) -> str | None:
    """Why the compiled path cannot run ``plant``'s physical elements and drives yet, or None.

    :func:`select_backend` asks this before the kernel's own checks, so the reason a run falls
    back to the reference path (``solver_stats["fallback_reason"]``) names the element (docs/performance.md).
    Force elements with a kernel kind (:func:`flexarm.compiled.packing.element_kinds`: the elastic stops' force,
    structural damping) are the kernel's to judge, and so are the events of event sources whose witnesses the
    kernel evaluates (:func:`flexarm.compiled.packing.kernel_event`: the elastic stops' contacts, the rigid stops'
    impacts and rests, a friction screw's stick and slip); an event source with other events is evaluated in
    Python only."""
    reason = _rhs_unsupported_reason(plant)
    if reason is not None:
        return reason
    names = [e.name for e in plant.event_sources if any(kernel_event(event) is None for event in e.events())]
    if names:
        return f"physical elements ({', '.join(names)}) have events the compiled loop does not evaluate yet"
    return None


def events_only_in_python(plant, controller=None) -> bool:
    """Whether ``plant``'s physical elements can run on the compiled right-hand side with their events left
    to the Python integration (SciPy's solver over the compiled RHS, ``solver_stats["backend"] =
    "compiled-rhs"``): the force elements have kernel kinds (:func:`_rhs_unsupported_reason`), and the
    events the kernel cannot evaluate only record (the elastic stops' contacts, peaks and releases).  The
    rigid stops' rests hold r by a mode of their own, so they stay on the reference path."""
    if _rhs_unsupported_reason(plant) is not None:
        return False
    # an event source that resets the state or holds a coordinate (the rigid stops) is not a recording
    if not all(e.records_only for e in plant.event_sources):
        return False
    from ..elements.contact import recording_event

    # any other event the kernel cannot evaluate (a user's) may switch what the compiled RHS does not see
    events = declared_events(plant) + (declared_events(controller) if controller is not None else [])
    return all(recording_event(e) for e in events if kernel_event(e) is None)


def select_backend(requested: str, plant, controller) -> tuple[str, str | None]:
    """("compiled", "compiled-rhs" or "reference", reason the compiled loop was not taken or None) for
    ``solver.backend``.  "compiled-rhs": the closed loop's right-hand side is compiled but some of its events
    are not (recording events without a kernel form, :func:`events_only_in_python`): SciPy's solver steps over the compiled RHS and the
    events stay in Python, about ten times faster than the reference path.

    Raises
    ------
    ParameterError
        for ``requested = "compiled"`` when numba cannot be imported.
    """
    if requested == "reference":
        return "reference", None
    if requested == "compiled" and not numba_available():
        raise ParameterError("solver.backend = 'compiled' needs numba (pip install numba); use 'auto' or "
                             "'reference'")
    # the physical elements first: their reason names the element, the kernel's only the code it lacks
    reason = elements_unsupported_reason(plant) or unsupported_reason(plant, controller)
    if reason is None:
        return "compiled", None
    if events_only_in_python(plant, controller) and unsupported_reason(plant, controller, events=False) is None:
        return "compiled-rhs", reason + ": SciPy's solver steps over the compiled right-hand side, events in Python"
    return "reference", reason if "reference path" in reason else reason + ": the run takes the reference path"


def run_path(requested: str, method: str, plant, controller) -> tuple[str, str | None]:
    """The path a run takes, ("compiled", "compiled-rhs" or "reference", reason or None): :func:`select_backend`
    for ``solver.backend``, and for ``solver.method`` other than DOP853 the compiled right-hand side under that
    SciPy method (the kernel integrates with its own DOP853 only; no reason is recorded, nothing fell back).
    ``method = "auto"`` keeps the backend: on the kernel the rule of :mod:`flexarm.compiled.method_choice` picks
    its Radau or its DOP853, off it the run takes DOP853 (:func:`flexarm.runner.run`).

    Raises
    ------
    ParameterError
        for ``requested = "compiled"`` when numba cannot be imported.
    """
    backend, reason = select_backend(requested, plant, controller)
    if method == AUTO_METHOD:  # the kernel chooses between its Radau and its DOP853 (flexarm.compiled.method_choice)
        return backend, reason
    if backend == "compiled" and method != "DOP853" and not (method == RADAU and radau_runs(plant, controller)):
        return "compiled-rhs", reason
    return backend, reason


def radau_runs(plant, controller) -> bool:
    """Whether a compiled closed loop asked for ``solver.method = "Radau"`` runs on the kernel's Radau IIA part
    (flexarm.compiled._radau): a continuous controller, and witnesses the part evaluates for every event the plant
    and controller declare (the validity events are linear or the condition number)."""
    if radau_unsupported_reason(controller) is not None:
        return False
    return radau_events_reason(declared_events(plant) + declared_events(controller)) is None
