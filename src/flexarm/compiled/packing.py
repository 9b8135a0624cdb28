"""How the compiled kernel evaluates what a closed loop is made of: the kernel codes and parameters of sensors,
force elements, drives, motions, references and state-event witnesses.

A *packer* turns one object of the closed loop into the integers and floats the kernel reads (the tables of
:class:`flexarm.compiled.loop.CompiledLoop`); an object without a packer, or whose parameters a packer refuses
(:class:`UnsupportedByKernel`, the message says why), is not the kernel's to run:
:mod:`flexarm.compiled.support` asks these tables before a run is offered to the kernel.
"""

from __future__ import annotations

import numpy as np

from . import _layout

#: flexarm.motion profile class name -> the kernel's motion code.
MOTION_KINDS = {"Constant": _layout.MOTION_NONE, "Ramp": _layout.MOTION_RAMP, "Sine": _layout.MOTION_SINE,
                 "SpinUp": _layout.MOTION_SPINUP, "Polynomial": _layout.MOTION_POLYNOMIAL,
                 "SmoothStep": _layout.MOTION_SMOOTHSTEP}
#: axes.<axis>.drive -> the kernel's drive code.
DRIVE_KINDS = {"leadscrew": _layout.DRIVE_LEADSCREW, "free": _layout.DRIVE_FREE,
               "prescribed": _layout.DRIVE_PRESCRIBED, "leadscrew_friction": _layout.DRIVE_FRICTION}

# ---------------------------------------------------------------------------------------------- sensors
def _pack_coordinate_sensor(sensor, k, dof):
    """CoordinateSensor: positions (SENSOR_COORDINATE) or rates (SENSOR_RATE) of listed coordinates."""
    indices = [int(i) for i in np.asarray(sensor.indices).ravel()]
    if any(not 0 <= i < dof for i in indices):
        raise UnsupportedByKernel(f"sensor coordinates {indices} outside 0..{dof - 1}")
    return (k.SENSOR_RATE if sensor.rates else k.SENSOR_COORDINATE), indices, []


def _pack_strain_gauges(sensor, k, dof):
    """RootStrainGauges: strains (SENSOR_STRAIN) or strain rates (SENSOR_STRAIN_RATE) at the root, from the
    sensor's own gains (h/2) Φ_i''(0) and coordinate layout (``gain``, ``r_index``, ``first``)."""
    gain = np.asarray(sensor.gain, dtype=float).ravel()
    n, (o1, o2), ir = int(sensor.n), sensor.first, int(sensor.r_index)
    if gain.size != n or not (0 <= ir < dof and 0 <= min(o1, o2) and max(o1, o2) + n <= dof):
        raise UnsupportedByKernel(f"strain gauges of {n} modes at coordinates {o1}, {o2} outside 0..{dof - 1}")
    return (k.SENSOR_STRAIN_RATE if sensor.rates else k.SENSOR_STRAIN), [ir, int(o1), int(o2), n], gain


def _pack_tip_accelerometer(sensor, k, dof):
    """TipAccelerometer: no kernel kind (it reads q̈ and the tip's kinematics; sampled controllers only)."""
    raise UnsupportedByKernel("sensor TipAccelerometer has no kernel kind: it differentiates the tip kinematics "
                       "(flexarm.kinematics) along q̈, which the kernel does not have; it runs on the reference path")


def _make_sensor_packers():
    from .. import sensors

    packers = {sensors.CoordinateSensor: _pack_coordinate_sensor,
               sensors.JointEncoders: _pack_coordinate_sensor,  # a CoordinateSensor of the rigid axes
               sensors.RootStrainGauges: _pack_strain_gauges,
               sensors.TipAccelerometer: _pack_tip_accelerometer}
    return {cls: _ideal_only(packer) for cls, packer in packers.items()}


def _ideal_only(packer):
    """``packer`` for ideal sensors: quantization and noise act at a sampled controller's sample instants
    (LinearController.measured), which the kernel does not run; such a sensor keeps the reference path."""

    def pack(sensor, k, dof):
        if np.any(np.asarray(sensor.resolution) > 0) or np.any(np.asarray(sensor.noise_std) > 0):
            raise UnsupportedByKernel(f"sensor {type(sensor).__name__} has quantization or noise (sensors.*_resolution, "
                               "*_noise): applied at sample instants on the reference path only")
        return packer(sensor, k, dof)

    pack.__doc__ = packer.__doc__
    return pack


#: Sensor class -> packer(sensor, layout, dof) returning (kind code, int parameters, float parameters): how a
#: sensor's channels are computed in the kernel (see "HOW TO EXTEND" in _kernel_template.py; ``layout`` has the
#: codes SENSOR_* of flexarm.compiled._layout).
SENSOR_PACKERS = None  # filled on first use (the sensors module is imported lazily)


def sensor_packers():
    global SENSOR_PACKERS
    if SENSOR_PACKERS is None:
        SENSOR_PACKERS = _make_sensor_packers()
    return SENSOR_PACKERS


class UnsupportedByKernel(Exception):
    """The closed loop has something the kernel does not compute (the message says what): that run keeps the
    reference (Python) path.  (As the compiled package's other refusals are named: ``UnsupportedEquation``.)"""


# ---------------------------------------------------------------------------------------------- force elements
def _pack_end_stops(element, k, plant):
    """ElasticEndStops: its stroke (r_min, r_max), stiffness k and damping c, on r (q[0], as
    ``ElasticEndStops.penetration`` reads it)."""
    if element.dof != plant.dof:
        raise UnsupportedByKernel(f"end stops built for {element.dof} coordinates on a plant of {plant.dof}")
    return k.ELEMENT_END_STOP, [0], [element.r_min, element.r_max, element.stiffness, element.damping], 0


def _pack_modal_damping(element, k, plant):
    """ModalDamping: per direction its coordinates and ζ_i, and its bending stiffness either as the coefficients
    k_i of K_ii(r) = k_i / r³ (case 2: the element's own ``stiffness`` at r = 1 m, checked to scale as 1/r³ and to
    be diagonal in the direction) or, for a model without that closed form (case 1), probed in the kernel from
    the generated elastic force exactly as ``ModalDamping.stiffness`` does; the kernel solves K φ = ω² M φ at
    each evaluation (M from the generated equations)."""
    name = type(element.model).__name__
    groups = [[int(i) for i in g] for g in element.groups]
    if any(len(element.ratios) < len(g) for g in groups):
        raise UnsupportedByKernel(f"structural damping of {name}: fewer damping ratios than modes in a direction")
    largest = max((len(g) for g in groups), default=0)
    scratch = 4 * largest * largest + 2 * largest
    if element._by_r:  # the model's flexible_matrices_depend_on_r_only (case 2: bending_stiffness has a closed form)
        q = np.zeros(plant.dof)
        q[0] = 1.0
        K1 = element.stiffness(q)
        q[0] = 2.0
        K2 = element.stiffness(q)
        ints, floats = [0, len(groups), 0], []
        closed_form = True
        for g in groups:
            block1, block2 = K1[np.ix_(g, g)], K2[np.ix_(g, g)]
            diagonal = np.diag(block1)
            if np.any(block1 != np.diag(diagonal)) or not np.allclose(8.0 * block2, block1, rtol=1e-13, atol=0.0):
                closed_form = False
                break
            ints += [len(g), *g]
            floats += [*diagonal, *element.ratios[: len(g)]]
        if closed_form:
            return k.ELEMENT_MODAL_DAMPING, ints, floats, scratch
    if "elastic" not in tuple(getattr(plant.eom, "FORCE_TERMS", ())):
        raise UnsupportedByKernel(f"structural damping of {name}: its equations have no elastic force term to take the "
                           "stiffness from; it runs on the reference path")
    flex = [i for g in groups for i in g]
    ints, floats = [0, len(groups), 1, len(flex), *flex], []
    for g in groups:
        ints += [len(g), *g]
        floats += [*element.ratios[: len(g)]]
    return k.ELEMENT_MODAL_DAMPING, ints, floats, len(flex) ** 2 + 4 * plant.dof + scratch


def _make_element_packers():
    from ..elements import ElasticEndStops, ModalDamping

    return {ElasticEndStops: _pack_end_stops, ModalDamping: _pack_modal_damping}


#: Force-element class -> packer(element, layout, plant) returning (ELEMENT_* code, int parameters, float
#: parameters, W scratch size): how the kernel evaluates the element's generalized force (the force section of
#: ``_rhs_body``); the parameters are read from the element object.
ELEMENT_PACKERS = None  # filled on first use (flexarm.elements imports SciPy)


def kernel_element(element, plant):
    """(code, ints, floats, scratch) of a force element the kernel evaluates, or None if it has no kernel kind.

    Raises
    ------
    UnsupportedByKernel
        if it has a kind but these parameters are outside what the kernel computes (the message says why).
    """
    packer = element_kinds().get(type(element))
    return None if packer is None else packer(element, _layout, plant)


def element_kinds() -> dict:
    """:data:`ELEMENT_PACKERS` (filled on first use)."""
    global ELEMENT_PACKERS
    if ELEMENT_PACKERS is None:
        ELEMENT_PACKERS = _make_element_packers()
    return ELEMENT_PACKERS


def linear_form(controller):
    """The controller as the LinearController the kernel runs, or None (``Controller.linear_form``: the report's
    servo gives its ``to_linear()``; a controller that is not exactly linear, None)."""
    return controller.linear_form()


def reference_pieces(linear):
    """The ``(c, x)`` PPoly pieces the kernel evaluates: one pair per referenced axis
    (``ReferenceSignal.pieces()``), then, for a controller with feed-forward efforts, one per input (the efforts
    take the reference's route), each checked to be what the kernel evaluates."""
    pieces = _signal_pieces(linear.reference, len(linear.axes), "reference", "axes")
    if linear.feedforward is not None:
        pieces += _signal_pieces(linear.feedforward, len(linear.input_names), "feed-forward", "inputs")
    return pieces


def _signal_pieces(signal, count: int, what: str, per: str):
    """``signal.pieces()`` as float arrays, checked: ``count`` ascending, finite 1-D PPolys."""
    try:
        pieces = [(np.asarray(c, dtype=float), np.asarray(x, dtype=float)) for c, x in signal.pieces()]
    except Exception as exc:  # noqa: BLE001 (a user's reference that cannot give its PPoly form: fall back)
        raise UnsupportedByKernel(f"{what} {type(signal).__name__} has no PPoly form ({type(exc).__name__}: {exc})") \
            from None
    if len(pieces) != count:
        raise UnsupportedByKernel(f"{what} {type(signal).__name__} gives {len(pieces)} PPolys for {count} {per}")
    for c, x in pieces:
        if np.ndim(c) != 2 or np.ndim(x) != 1 or np.size(x) < 2 or not x[-1] >= x[0]:
            raise UnsupportedByKernel(f"{what} {type(signal).__name__}: to_ppoly() must give 1-D ascending "
                              "scipy.interpolate.PPoly objects")
        if not (np.all(np.isfinite(x)) and np.all(np.diff(x) >= 0)):
            raise UnsupportedByKernel(f"{what} {type(signal).__name__}: PPoly breakpoints not finite and increasing")
    return pieces


def kernel_channels(linear, nsignals: int):
    """Map of the controller's bus channels to the kernel's bus: the kernel lays out the PPoly signals as
    [positions, velocities, accelerations] of all ``nsignals`` of them (reference axes, then feed-forward
    inputs), then the sensors' channels; the controller's bus holds the reference's three groups, the
    feed-forward efforts (positions only), then the sensors'.  Returns (map function, kernel bus size)."""
    nref = len(linear.axes)
    first_sensor = linear.n_signal_channels

    def kernel_channel(c: int) -> int:
        c = int(c)
        if c < 3 * nref:
            d, a = divmod(c, nref)
            return d * nsignals + a
        if c < first_sensor:
            return nref + (c - 3 * nref)
        return 3 * nsignals + (c - first_sensor)

    return kernel_channel, 3 * nsignals + len(linear.channels) - first_sensor


def kernel_event(event):
    """(EVENT_* code, indices, floats) of the witness of ``event`` as the kernel evaluates it, or None.

    An event class with a packer (:func:`event_packers`: a leadscrew's lock events, the condition limit and the
    tip-deflection checks of :mod:`flexarm.validity`, the events of the physical elements and drives) is packed by
    it (None if the packer finds no kernel form for this event); otherwise a :class:`~flexarm.events.LinearEvent`
    (``flexarm.events.linear_form``): the nonzero weights and their state indices, then the offset.
    """
    from ..events import linear_form as linear_event

    packer = event_packers().get(type(event))
    if packer is not None:
        return packer(event)
    form = linear_event(event)
    if form is not None:
        weights, offset = form
        nonzero = [int(i) for i in np.flatnonzero(weights)]
        return _layout.EVENT_LINEAR, nonzero, [float(weights[i]) for i in nonzero] + [float(offset)]
    return None


# ---------------------------------------------------------------------------------------------- events
def _pack_screw_stop(event):
    """A leadscrew's lock (flexarm.drives.lock_events.ScrewStops): ints the axis record (its index) and the state
    index of its rate; no floats (the kernel reads the threshold, mode and direction from the axis record)."""
    index = event.drive.index
    return _layout.EVENT_SCREW_STOP, [index, event.d + index], []


def _pack_screw_breakaway(event):
    """A leadscrew's breakaway (ScrewBreaksAway): ints the axis record and the input of the axis."""
    return _layout.EVENT_SCREW_BREAKAWAY, [event.drive.index, event.drive.index], []


def _pack_condition_limit(event):
    """The condition limit of :mod:`flexarm.validity`: log(max_condition)."""
    import math

    return _layout.EVENT_CONDITION, [], [math.log(event.limit)]


def _pack_tip_ratio(event):
    """The tip-deflection checks of :mod:`flexarm.validity` (SmallDeflection, Divergence: limit - hypot(V, W)/r):
    ints the number of V's terms and the coordinates of V's and W's terms, floats their coefficients and the
    limit, from the rows of the plant's ``tip_deflection_matrix()``; None (no kernel witness: the compiled path
    checks the output samples) for a plant whose tip is not linear in q (case 1)."""
    plant = event.tip.plant
    if not plant.model.tip_is_linear:
        return None
    rows = np.asarray(plant.model.tip_deflection_matrix(), dtype=float)
    terms = [np.flatnonzero(row) for row in rows]
    ints = [len(terms[0]), *(int(i) for t in terms for i in t)]
    floats = [float(rows[j, i]) for j, t in enumerate(terms) for i in t]
    return _layout.EVENT_TIP_RATIO, ints, floats + [float(event.limit)]


def _pack_elastic_peak(event):
    """An elastic stop's force peak (flexarm.elements.contact): n (k ṙ + c r̈), dF/dt of the stop force, while in
    contact.  The floats of the physical events begin with the mode their witness depends on (here: the contact
    on or off); they are packed again at the start of every segment (:meth:`CompiledLoop.refresh_events`)."""
    owner, n = event.owner, event.n
    d, stops = owner.stops.dof, owner.stops
    on = owner.contacts[event.side].active and owner.loop is not None
    return _layout.EVENT_AFFINE, [1, d, d], [float(on), 1.0, n * stops.stiffness, n * stops.damping, 0.0]


def _penetration(event, touch: bool):
    """An elastic stop's touch (while off) or release (while on): the penetration r - r_max (upper) or r_min - r
    (lower)."""
    owner, n, stops = event.owner, event.n, event.owner.stops
    active = owner.contacts[event.side].active
    weight, constant = (1.0, stops.r_max) if n > 0 else (-1.0, -stops.r_min)
    on = (not active) if touch else active
    return _layout.EVENT_AFFINE, [1, 0], [float(on), 1.0 if touch else -1.0, weight, constant]


def _pack_elastic_touch(event):
    """An elastic stop's contact begins (see :func:`_penetration`)."""
    return _penetration(event, touch=True)


def _pack_elastic_release(event):
    """An elastic stop's contact ends (see :func:`_penetration`)."""
    return _penetration(event, touch=False)


def _pack_impact(event):
    """A rigid stop's impact: on unless r rests on this stop; the side's sign n and the stop's r."""
    stops, n = event.stops, event.n
    return _layout.EVENT_IMPACT, [0, stops.plant.dof], [float(stops.resting != event.side), n,
                                                          stops.r_max if n > 0 else stops.r_min]


def _pack_rest(event):
    """A rigid stop's rest ends: r's free acceleration, on while r rests on this stop."""
    stops, d = event.stops, event.stops.plant.dof
    return _layout.EVENT_FREE_ACCELERATION, [0, d], [float(stops.resting == event.side and stops.loop is not None),
                                                     event.n]


def _pack_slip_stops(event):
    """A friction screw's slip stops (flexarm.drives.friction_events.SlipStops): ẋ d, on while sliding."""
    from ..drives.leadscrew_friction import STICK

    drive = event.drive
    on = drive.mode not in (None, STICK)
    return _layout.EVENT_AFFINE, [1, event.d + drive.index], [float(on), 1.0, float(drive.direction), 0.0]


def _pack_branch_reverses(event):
    """A friction screw's thread branch reverses (BranchReverses): on while sliding; direction, branch sign, g."""
    from ..drives.leadscrew_friction import FORWARD, STICK

    drive = event.drive
    on = drive.mode not in (None, STICK) and event.loop is not None
    sign = 1.0 if drive.mode == FORWARD else -1.0
    g = drive.g(drive.mode) if on else 1.0
    return _layout.EVENT_FRICTION_BRANCH, [drive.index], [float(on), float(drive.direction), sign, float(g)]


def _pack_breakaway(event):
    """A stuck friction screw breaks away (Breakaway) at its low or high side: on while stuck."""
    from ..drives.leadscrew_friction import STICK

    drive = event.drive
    on = drive.mode == STICK and event.loop is not None
    return _layout.EVENT_FRICTION_BREAKAWAY, [drive.index, 0 if event.side == "low" else 1], [float(on)]


def _make_event_packers():
    from ..drives.friction_events import BranchReverses, Breakaway, SlipStops
    from ..drives.lock_events import ScrewBreaksAway, ScrewStops
    from ..elements.contact import (
        _ElasticPeak,
        _ElasticRelease,
        _ElasticTouch,
        _Impact,
        _Rest,
    )
    from ..validity import ConditionLimit, Divergence, SmallDeflection

    return {ScrewStops: _pack_screw_stop, ScrewBreaksAway: _pack_screw_breakaway, ConditionLimit: _pack_condition_limit,
            SmallDeflection: _pack_tip_ratio, Divergence: _pack_tip_ratio,
            _ElasticTouch: _pack_elastic_touch, _ElasticRelease: _pack_elastic_release, _ElasticPeak: _pack_elastic_peak,
            _Impact: _pack_impact, _Rest: _pack_rest,
            SlipStops: _pack_slip_stops, BranchReverses: _pack_branch_reverses, Breakaway: _pack_breakaway}


#: State-event class -> packer(event) returning (EVENT_* code, int parameters, float parameters): how the kernel
#: evaluates the event's witness (the event section of _kernel_template.py).
EVENT_PACKERS = None  # filled on first use (flexarm.elements imports SciPy)


def event_packers() -> dict:
    """:data:`EVENT_PACKERS` (filled on first use)."""
    global EVENT_PACKERS
    if EVENT_PACKERS is None:
        EVENT_PACKERS = _make_event_packers()
    return EVENT_PACKERS


#: The kernel's event kinds whose floats depend on modes (packed again at every segment start).
MODAL_EVENTS = (_layout.EVENT_AFFINE, _layout.EVENT_IMPACT, _layout.EVENT_FREE_ACCELERATION,
                _layout.EVENT_FRICTION_BRANCH, _layout.EVENT_FRICTION_BREAKAWAY)

#: Event classes that act after a sampled controller's update where their witness is <= 0 (their kernel records
#: carry EVENT_JUMP_SENSITIVE): filled on first use.
JUMP_SENSITIVE_EVENTS: frozenset | None = None


def event_flags(event) -> int:
    """The flags of an event's kernel record: EVENT_JUMP_SENSITIVE for an event that acts after a sampled
    controller's update where its witness is <= 0 (a leadscrew's breakaway)."""
    global JUMP_SENSITIVE_EVENTS
    if JUMP_SENSITIVE_EVENTS is None:
        from ..drives.lock_events import ScrewBreaksAway

        JUMP_SENSITIVE_EVENTS = frozenset({ScrewBreaksAway})
    return _layout.EVENT_JUMP_SENSITIVE if type(event) in JUMP_SENSITIVE_EVENTS else 0


def acts_after_jumps(event) -> bool:
    """Whether ``event`` does something after a sampled controller's update (its ``after_jump`` is its own) that
    the kernel does not know how to see (only EVENT_JUMP_SENSITIVE ones): its run updates the controller in Python."""
    from ..events import StateEvent

    return type(event).after_jump is not StateEvent.after_jump and not event_flags(event)


# ---------------------------------------------------------------------------------------------- drives
def drive_kinds():
    """Drive class -> kernel drive code (flexarm.drives; the kernel implements these four)."""
    from ..drives import FreeDrive, LeadscrewDrive, PrescribedDrive
    from ..drives.leadscrew_friction import FrictionLeadscrewDrive

    return {LeadscrewDrive: DRIVE_KINDS["leadscrew"], FreeDrive: DRIVE_KINDS["free"],
            PrescribedDrive: DRIVE_KINDS["prescribed"], FrictionLeadscrewDrive: DRIVE_KINDS["leadscrew_friction"]}


def _unwrap_hold_on_stop(drive):
    return drive.inner, drive.stops


def _make_drive_wrappers():
    from ..elements.contact import _HoldOnStop

    return {_HoldOnStop: _unwrap_hold_on_stop}


#: Wrapper class -> unwrap(wrapper) returning (the drive inside, the element that holds its axis): drives wrapped by
#: physical elements (the rigid end stops hold r while it rests on one).  Filled on first use.
DRIVE_WRAPPERS = None


def axis_drive(drive):
    """(the drive, the rigid end stops that can hold its axis at rest or None): a drive wrapped by
    :class:`flexarm.elements.contact.ImpactEndStops` (held while r rests on a stop) is its inner drive with the
    stops' hold (the axis record's hold flag, written from ``stops.resting``)."""
    global DRIVE_WRAPPERS
    if DRIVE_WRAPPERS is None:
        DRIVE_WRAPPERS = _make_drive_wrappers()
    unwrap = DRIVE_WRAPPERS.get(type(drive))
    return (drive, None) if unwrap is None else unwrap(drive)


def _leadscrew_lock_state(drive) -> float:
    """A leadscrew's mode: the listing's self-locking screw, or the stick-slip screw's rest test, lock or turning."""
    from ..drives.leadscrew import LOCKED

    if not drive.stick_slip:
        return _layout.LOCK_LISTING
    if drive.mode is None:
        return _layout.LOCK_AT_REST_TEST
    return _layout.LOCK_LOCKED if drive.mode == LOCKED else _layout.LOCK_TURNING


def _friction_lock_state(drive) -> float:
    """A friction screw's mode: LOCK_LOCKED stuck, SLIDE_FORWARD, SLIDE_BACKWARD."""
    from ..drives.leadscrew_friction import FORWARD, STICK

    if drive.mode is None:  # not chosen yet: CompiledLoop.select_modes chooses it before an evaluation
        return _layout.LOCK_LOCKED
    return {STICK: _layout.LOCK_LOCKED, FORWARD: _layout.SLIDE_FORWARD}.get(drive.mode, _layout.SLIDE_BACKWARD)


def _friction_parameters(drive) -> list:
    """A friction screw's efficiencies g (forward, backward), screw inertia (kg) and largest force (N)."""
    return [float(drive.g_forward), float(drive.g_backward), float(drive.screw_inertia), float(drive.max_force)]


def _make_drive_modes():
    from ..drives import LeadscrewDrive
    from ..drives.leadscrew_friction import FrictionLeadscrewDrive

    return {LeadscrewDrive: (_leadscrew_lock_state, None),
            FrictionLeadscrewDrive: (_friction_lock_state, _friction_parameters)}


#: Drive class -> (lock_state(drive), parameters(drive) or None): the kernel's mode code of a drive with modes
#: (the axis record's lock state) and the parameters it packs in the motion parameters' slot.  Filled on first use.
DRIVE_MODES = None


def _drive_modes(drive):
    global DRIVE_MODES
    if DRIVE_MODES is None:
        DRIVE_MODES = _make_drive_modes()
    return DRIVE_MODES.get(type(drive), (None, None))


def lock_state(drive) -> float:
    """The kernel's lock state (``_layout.LOCK_*``) of a leadscrew drive's mode, a friction screw's mode
    (``LOCK_LOCKED`` stuck, ``SLIDE_FORWARD``, ``SLIDE_BACKWARD``), 0 for other drives."""
    state = _drive_modes(drive)[0]
    return 0.0 if state is None else state(drive)


def drive_parameters(drive) -> list | None:
    """The drive's own parameters the kernel reads in the axis record's motion-parameter slot, or None."""
    parameters = _drive_modes(drive)[1]
    return None if parameters is None else parameters(drive)
