"""What an FMU of a flexarm configuration holds: its tables, its variables, and what cannot be exported (and why).

:func:`describe` builds the plant and controller of a configuration (:mod:`flexarm.runner`) and reads them the
way the compiled kernel reads them (:mod:`.upstream`): the plant's right-hand side runs in the FMU as the kernel's
own code (:mod:`.kernel_c`) on the kernel's tables (:class:`KernelTables`: drives, prescribed motions, force
elements, the constant vector of the generated equations), the controller as its linear form (the reference's
PPolys, the sensors as the kernel packs them, the block's matrices).  Every number comes from there, none is
retyped.  Configurations the FMU cannot represent raise :class:`ExportRefused` naming the reason.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import upstream as up


class ExportRefused(up.ParameterError):
    """The configuration has something the FMU cannot represent (the message says what and why).

    Parameters
    ----------
    reason : str
        What the FMU cannot represent and why, in the configuration's keys.
    instead : str
        What to do instead where the FMU is exported without the controller (the arm alone, its inputs the
        efforts) and the refused thing is the controller; "" where nothing more is to be said.
    """

    def __init__(self, reason: str, instead: str = ""):
        super().__init__(f"cannot export this configuration: {reason}")
        self.reason = reason
        self.instead = instead


#: flexarm unit -> (FMI unit name, SI base-unit exponents)
UNITS = {
    "m": ("m", {"m": 1}), "rad": ("rad", {"rad": 1}), "m/s": ("m/s", {"m": 1, "s": -1}),
    "rad/s": ("rad/s", {"rad": 1, "s": -1}), "m/s^2": ("m/s2", {"m": 1, "s": -2}),
    "m/s²": ("m/s2", {"m": 1, "s": -2}), "rad/s^2": ("rad/s2", {"rad": 1, "s": -2}),
    "N": ("N", {"kg": 1, "m": 1, "s": -2}), "N*m": ("N.m", {"kg": 1, "m": 2, "s": -2}),
    "N·m": ("N.m", {"kg": 1, "m": 2, "s": -2}), "N·m²": ("N.m2", {"kg": 1, "m": 3, "s": -2}),
    "kg": ("kg", {"kg": 1}), "m/s²-": ("m/s2", {"m": 1, "s": -2}), "N/m": ("N/m", {"kg": 1, "s": -2}),
    "N·s/m": ("N.s/m", {"kg": 1, "s": -1}), "m*s": ("m.s", {"m": 1, "s": 1}), "rad*s": ("rad.s", {"rad": 1, "s": 1}),
    "s": ("s", {"s": 1}), "1/s": ("1/s", {"s": -1}),
}

EVENT_STOP_UPPER, EVENT_STOP_LOWER, EVENT_LOCK, EVENT_R_MIN = 0, 1, 2, 3
#: The other validity events of a flexarm run as event indicators (model exchange): r passing arm.L2 (a warning),
#: |tip deflection|/r passing solver.max_relative_deflection (a warning; a stop if solver.validity = 'strict') and
#: reaching solver.diverged_relative_deflection (the stop as diverged), flexarm.validity.checks.
EVENT_L2, EVENT_SMALL_DEFLECTION, EVENT_DIVERGED = 4, 5, 6
#: How a tunable parameter p reaches an entry of the kernel's float configuration CF (value v0 at export, p0 the
#: exported parameter): SET v = p; SCALE v = v0 (p / p0) (proportional to p); AFFINE v = v0 + (p − p0) slope.
#: At p = p0 every kind gives v0 exactly: the exported configuration computes the kernel's numbers.
PATCH_SET, PATCH_SCALE, PATCH_AFFINE = 0, 1, 2
#: The derived outputs (m.out[]): name, unit, description.
OUTPUTS = (
    ("tip_x", "m", None), ("tip_y", "m", None), ("tip_z", "m", None), ("tip_V", "m", None), ("tip_W", "m", None),
    ("strain_V", "", "bending strain at the root of beam 2 in the plane of θ (gauge at h/2 = sensors.strain_half_depth)"),
    ("strain_W", "", "bending strain at the root of beam 2 normal to the plane of θ"),
    ("tip_ax", "m/s^2", "payload acceleration along I (inertial), deflection included"),
    ("tip_ay", "m/s^2", "payload acceleration along J (vertical, up), deflection included"),
    ("tip_az", "m/s^2", "payload acceleration along K, deflection included"),
    ("F_c", "N", None), ("T_c_theta", "N*m", None), ("T_c_phi", "N*m", None),
)
OUT_INDEX = {name: k for k, (name, _, _) in enumerate(OUTPUTS)}
EFFORTS = ("F_c", "T_c_theta", "T_c_phi")
AXES = ("r", "theta", "phi")
#: The tunable parameters of the arm that change numbers, not structure: name -> entry of the constant vector.
ARM_PARAMETERS = {"arm.EI": "EI", "arm.mp": "mp", "arm.g": "g"}


@dataclass
class Variable:
    """One FMI variable: ``kind`` (state, derivative, input, output, parameter, event) and its index there."""

    name: str
    kind: str
    index: int
    unit: str = ""
    description: str = ""
    causality: str = "local"
    variability: str = "continuous"
    initial: str | None = None
    start: float | None = None
    nominal: float | None = None
    derivative_of: str | None = None
    vr: int = -1


@dataclass
class KernelTables:
    """The compiled kernel's configuration of the plant, for the FMU's C copy of the kernel's code.

    ``ci``/``cf``: the int and float configuration in the kernel's layout (flexarm.compiled._layout), with the
    slots the plant's part of the right-hand side reads filled as the kernel's own table builder
    (``CompiledLoop._build_tables``) fills them, from the kernel's packers; ``w``: the work array's regions
    (name -> offset) and ``w_size``; ``parts``: the force-element parts the configuration uses (their kernel
    names, in the order of their ids 1, 2, ...); ``axis_floats``: CF offset of each axis' record;
    ``element_floats``: (kind code, CF offset of its float parameters, the floats, the element) per force
    element; ``axes``: the kernel's record of each rigid axis (``kind``: DRIVE_* code, ``lock``, ``inertia``, …).
    """

    ci: list
    cf: list
    w: dict
    w_size: int
    parts: list
    axis_floats: list
    element_floats: list
    axes: list
    #: The names of the CI and CF slots filled (the translated code may read no other).
    filled: frozenset = frozenset()


@dataclass
class FmuModel:
    """Everything the C sources and the model description are made of."""

    name: str
    description: str
    with_controller: bool
    eom_text: str
    dof: int
    n_modes: int
    kernel: KernelTables
    locks: list
    end_stops: tuple | None
    tip_rows: list
    L1: float
    strain_gain: list
    x0: list
    x_nominal: list
    state_names: list
    state_units: list
    inputs: list  # (name, unit, description, start)
    parameters: list  # (name, unit, description, start, variability)
    patches: list  # (parameter index, CF index, PATCH_* kind, slope)
    events: list  # (kind, axis)
    contact_events: bool = False  # the elastic stops' contacts, at which flexarm restarts its integration
    #: Per axis (r, θ, φ): 1 where its drive can stop the moving axis at a held zero of its input
    #: (Drive.can_stop_held, the listing's self-locking leadscrew): the FMU's held-zero lock.
    held_stops: list = field(default_factory=lambda: [0, 0, 0])
    #: Per axis: 1 where a bundled continuous controller's output is 0 throughout (no term on that input: its
    #: Controller.held_zeros from t = 0) on an axis that can stop held; the FMU stops it when initialized.
    held_from_start: list = field(default_factory=lambda: [0, 0, 0])
    L2: float = math.inf  # beam 2's length, m: a start value of r outside (0, L2] is refused at initialization
    #: solver.r_min resolved ('auto': 10·sqrt(arm.A2)), m: where a flexarm run of the configuration stops (status
    #: failed), and the FMU with it (co-simulation: the crossing located in doStep; model exchange: an event
    #: indicator r − r_min and terminateSimulation at its event)
    r_min: float = 0.0
    #: solver.max_relative_deflection and solver.diverged_relative_deflection (inf: no such check), and whether
    #: the first stops the run (solver.validity = 'strict'): the run's small-deflection warning and its stop as
    #: diverged (flexarm.validity.checks.SmallDeflection, Divergence), which the FMU locates as the crossings above
    max_relative_deflection: float = math.inf
    diverged_relative_deflection: float = math.inf
    strict_deflection: bool = False
    controller: dict = field(default_factory=dict)
    #: Exported without the controller: why ``with_controller`` would refuse to bundle it (None: it would not).
    bundle_refused: ExportRefused | None = None
    solver: dict = field(default_factory=dict)
    variables: list = field(default_factory=list)

    @property
    def nx(self) -> int:
        return len(self.x0)

    @property
    def sampled(self) -> bool:
        return bool(self.controller.get("sample_time"))


def _refuse(reason: str, instead: str = ""):
    raise ExportRefused(reason, instead)


# ---------------------------------------------------------------------------------------------- the plant
def _check_drives(config, plant) -> None:
    kinds = up.kernel_drive_kinds()
    for axis, drive, motion in zip(AXES, plant.axis_drives, plant.motions):
        if type(drive) not in kinds or kinds[type(drive)] == up.layout.DRIVE_FRICTION:
            settings = getattr(config.axes, axis)
            _refuse(f"the {axis} axis' drive {type(drive).__name__} (axes.{axis}.drive = {settings.drive!r}): the "
                    "FMU runs the kernel's drives (leadscrew, free, prescribed); the friction screw's stick–slip "
                    "switches modes at state events the FMU does not have")
        if drive.has_mode:  # a leadscrew with a breakaway force (the friction screw is refused above)
            _refuse(f"the {axis} axis' leadscrew sticks and slips (axes.{axis}.lock_threshold = "
                    f"{drive.breakaway} {'N' if axis == 'r' else 'N·m'} > 0): its lock and breakaway are state events with a mode the FMU "
                    "does not have (lock_threshold = 0, the report's self-locking screw, exports)")
        if kinds[type(drive)] == up.layout.DRIVE_PRESCRIBED and motion is not None and (
                type(motion).__name__ not in up.KERNEL_MOTIONS or type(motion).__module__ != "flexarm.motion"):
            _refuse(f"the prescribed motion of axis {axis} is a custom {type(motion).__name__} (the kernel's "
                    "profiles of flexarm.motion only)")


def kernel_tables(plant, nz: int, nw: int, nch: int, zdot: dict) -> KernelTables:
    """The kernel's configuration of ``plant`` (see :class:`KernelTables`) for a state of 2 dof + ``nz`` entries,
    ``nw`` block inputs, ``nch`` bus channels and the controller-state derivative ż = A z + B w + K (sat(u) − u)
    of ``zdot`` (name -> the matrix's nonzero entries (column, row, value) in the kernel's order; empty: ż = 0)."""
    L = up.layout
    pt = up.kernel_plant_tables(plant)
    ci, cf = [0] * L.CI_SIZE, [0.0] * L.CF_SCALARS
    filled_ci = set()

    def put(slot, value):
        ci[slot] = int(value)
        filled_ci.add(slot)

    def ints(slot, values):
        offset = len(ci)
        if slot is not None:
            put(slot, offset)
        ci.extend(int(v) for v in values)
        return offset

    def floats(slot, values):
        offset = len(cf)
        if slot is not None:
            put(slot, offset)
        cf.extend(float(v) for v in np.asarray(values, dtype=float).ravel())
        return offset

    dof = pt["dof"]
    nf, nd = len(pt["free"]), len(pt["driven"])
    for slot, value in ((L.CI_DOF, dof), (L.CI_NX, 2 * dof + nz), (L.CI_NZ, nz), (L.CI_NU, 3), (L.CI_NW, nw),
                        (L.CI_NCH, nch), (L.CI_NAXES, len(pt["axes"])), (L.CI_NFREE, nf), (L.CI_NDRIVEN, nd),
                        (L.CI_NTERMS, len(pt["force_weights"])), (L.CI_GEOM, pt["geometry"])):
        put(slot, value)
    ints(L.CI_I_FREE, pt["free"])
    ints(L.CI_I_DRIVEN, pt["driven"])
    floats(L.CI_F_P, pt["p"])
    floats(L.CI_F_FW, pt["force_weights"])
    motion_offsets = [floats(None, a["motion_parameters"]) for a in pt["axes"]]
    ints(L.CI_I_AXES, [v for a, mo in zip(pt["axes"], motion_offsets) for v in (
        a["coordinate"], a["input"], a["kind"], a["motion"], len(a["motion_parameters"]), mo, a["inertia_variable"])])
    if pt["dynamic"]:  # the kernel's partition that follows the drives' modes (friction screws, rigid stops)
        _refuse("the drives switch between free and driven (a friction screw or a rigid end stop's hold)")
    put(L.CI_DYNAMIC, 0)
    axes_f = floats(L.CI_F_AXES, [v for a in pt["axes"] for v in (a["lock"], *a["inertia"], a["lock_state"],
                                                                  a["direction"], a["held"])])
    ints(L.CI_I_INPUTS, pt["inputs"])
    parts, records, element_floats, scratch = [], [], [], 0
    for element in plant.force_elements:
        try:
            packed = up.kernel_element(element, plant)
        except up.KernelUnsupported as exc:
            _refuse(f"force element {element.name}: {exc}")
        if packed is None:
            _refuse(f"force element {element.name} has no kernel kind (the "
                    "FMU runs the kernel's force elements: elastic end stops and modal damping)")
        code, e_ints, e_floats, size = packed
        part = 0
        if code in L.ELEMENT_PARTS:
            name = L.ELEMENT_PARTS[code]
            if name not in parts:
                parts.append(name)
            part = parts.index(name) + 1  # the part's id in the FMU (the kernel keeps its address there)
        io, fo = ints(None, e_ints), floats(None, e_floats)
        records += [code, io, fo, part]
        element_floats.append((code, fo, [float(v) for v in e_floats], element))
        scratch = max(scratch, int(size))
    ints(L.CI_I_ELEMENTS, [len(plant.force_elements)] + records)
    for m, name in enumerate(("D", "C", "A", "B", "K")):
        entries = zdot.get(name, [])
        put(L.CI_I_COLS + m, ints(None, [len(entries)] + [v for j, i, _ in entries for v in (j, i)]))
        put(L.CI_F_D + m, floats(None, [value for _, _, value in entries]))
        # a sampled controller's update matrices (the kernel's in-loop update): the FMU's runtime updates it itself
        put(L.CI_I_COLS_UPDATE + m, ints(None, [0]))
        put(L.CI_F_UPDATE + m, floats(None, []))
    cf[L.CF_PIVOT_RATIO] = up.SINGULAR_PIVOT_RATIO
    nx = 2 * dof + nz
    w, size = {}, 0
    for region, slot, length in (("X", None, nx), ("DX", None, nx), ("QDD", L.CI_W_QDD, dof),
                                 ("M", L.CI_W_M, dof * dof), ("H", L.CI_W_H, dof), ("L", L.CI_W_L, nf * nf),
                                 ("B", L.CI_W_B, nf), ("U", L.CI_W_U, 3), ("USAT", L.CI_W_USAT, 3),
                                 ("WIN", L.CI_W_WIN, nw), ("BUS", L.CI_W_BUS, nch), ("APPLIED", L.CI_W_APPLIED, dof),
                                 ("ELEMENT", L.CI_W_ELEMENT, scratch), ("ADDED", L.CI_W_ADDED, dof),
                                 ("LU", L.CI_W_LU, 0)):
        w[region] = size
        if slot is not None:
            put(slot, size)
        size += max(int(length), 1)
    names = {getattr(L, n): n for n in dir(L) if n.startswith("CI_") and n != "CI_SIZE"}
    filled = {names[slot] for slot in filled_ci if slot in names} | {"CF_PIVOT_RATIO"}
    return KernelTables(ci, cf, w, size, parts, [axes_f + a * L.AXIS_FREC for a in range(len(pt["axes"]))],
                        element_floats, pt["axes"], frozenset(filled))


# ---------------------------------------------------------------------------------------------- the controller
def _derivative_pieces(pp, order: int):
    """(c, x) of d^order/dt^order of a PPoly as flexarm's PPolyReference takes it for its velocity and
    acceleration (its own derivative function)."""
    d = pp if order == 0 else up.reference_derivative(pp, order)
    return np.asarray(d.c, dtype=float), np.asarray(d.x, dtype=float)


def _refuse_uncomputed(lin, missing: list, feedforward) -> None:
    """Refuse a controller whose bus has channels the FMU does not compute, naming them by the configuration's
    keys (``feedforward`` its [feedforward] settings) and saying what would make the configuration exportable."""
    ff = [lin.channels[i] for i in lin.feedforward_channels]
    other = [c for c in missing if c not in ff]
    if other or not ff:
        _refuse(f"the controller reads the bus channels {', '.join(other or missing)}, which the FMU does not "
                "compute (it computes the reference's ref_* channels and the channels of the sensors it packs)")
    table = feedforward.table
    source = f"feedforward.table = {str(table)!r}" if table else "its feed-forward table"
    replay = (f"the table's columns, interpolated {feedforward.interpolation!r} from feedforward.start = "
              f"{feedforward.start:g} s")
    efforts = ", ".join(lin.input_names)
    if all(int(c) in lin.feedforward_channels for c in lin.input_channel):  # no block input reads the reference or a sensor
        _refuse(f"the controller applies the efforts of {source} alone (its bus channels {', '.join(ff)}; no "
                "feedback), and the FMU computes no feed-forward table (it bundles a feedback on the reference and "
                f"the sensors); export the arm alone instead (with_controller=False): its inputs are the "
                f"efforts {efforts}, to be given {replay}",
                instead=f"give them the efforts of {source}: {replay} (the FMU cannot bundle this controller: "
                "it computes no feed-forward table)")
    _refuse(f"the controller adds the efforts of {source} (its bus channels {', '.join(ff)}) to its feedback, and "
            "the FMU computes no feed-forward table; with feedforward.table = '' its feedback is bundled, without "
            "those efforts, or export the arm alone (with_controller=False), its inputs the efforts",
            instead=f"with feedforward.table = '' its feedback could be bundled (with_controller=True), without the "
            f"efforts of {source}, which the FMU cannot compute")


def _controller_tables(lin, plant, feedforward) -> dict:
    sampled = lin.sample_time is not None
    if tuple(lin.input_names) != EFFORTS:
        _refuse(f"the controller's inputs {lin.input_names} are not the arm's efforts F_c, T_c_theta, T_c_phi")
    pieces = [(np.asarray(c, float), np.asarray(x, float)) for c, x in lin.reference.pieces()]
    if len(pieces) != 3 or any(c.ndim != 2 or x.ndim != 1 or x.size < 2 for c, x in pieces):
        _refuse("the reference does not give one PPoly per rigid axis")
    packers = up.kernel_sensor_packers()
    sensors, bus, resolution = [], 3 * len(pieces), [0.0] * (3 * len(pieces))
    for s in lin.sensors:
        packer = packers.get(type(s))
        if packer is None:
            _refuse(f"{s.title()} has no kernel kind")
        if np.any(np.asarray(s.noise_std) > 0):
            noise = s.noise_text()
            _refuse(f"{s.title()} has measurement noise ({noise}): flexarm draws it from NumPy's seeded generator "
                    f"at each sample, which the FMU does not reproduce; set {'them' if ', ' in noise else 'it'} to 0 "
                    "to bundle the controller")
        ideal = copy.copy(s)
        ideal.resolution = np.zeros_like(np.asarray(s.resolution, dtype=float))  # quantized at sample instants
        try:
            code, ints, floats = packer(ideal, up.layout, plant.dof)
        except up.KernelUnsupported as exc:
            _refuse(str(exc))
        sensors.append({"kind": code, "channels": len(s.channels), "bus": bus, "ints": list(ints),
                        "floats": [float(v) for v in floats]})
        resolution += [float(v) for v in np.broadcast_to(np.asarray(s.resolution, float), (len(s.channels),))]
        bus += len(s.channels)
    if bus != len(lin.channels):
        computed = set(lin.channels[:3 * len(pieces)]) | {c for s in lin.sensors for c in s.channels}
        _refuse_uncomputed(lin, [c for c in lin.channels if c not in computed], feedforward)
    if any(r > 0 for r in resolution) and not sampled:
        _refuse("quantized sensors need a sampled controller")
    goal = [float(lin.reference.position(max(float(x[-1]), 0.0) + 1e9)[a]) for a, (_, x) in enumerate(pieces)]
    out = {"pieces": pieces, "sensors": sensors, "nch": bus, "w_in": [int(c) for c in lin.input_channel],
           "w_sp": [int(c) for c in lin.setpoint_channel], "w_spv": [float(v) for v in lin.setpoint_value],
           "u_max": [float(v) for v in lin.u_max], "nz": int(lin.n_states), "nb": int(lin.n_block_states),
           "goal": goal, "state_names": list(lin.state_names), "state_units": list(lin.state_units),
           "name": lin.name, "sample_time": lin.sample_time, "delay": int(lin.delay),
           "resolution": resolution}
    block = {m: up.nonzero_entries(getattr(lin, a)) for m, a in (("D", "D"), ("C", "C"), ("A", "A"), ("B", "B"),
                                                                  ("K", "K_aw"))}
    if sampled:
        for s in lin.sensors:
            if s.needs_acceleration:
                _refuse(f"{s.title()} reads q̈ at the sample instants, which the FMU's update does "
                        "not compute")
        ppolys = lin.reference.to_ppoly()
        out["update_pieces"] = [[_derivative_pieces(pp, d) for d in (0, 1, 2)] for pp in ppolys]
        out["update"] = block  # the discrete block, applied at the sample instants
        out["zdot"] = {}  # between them z is held
    else:
        out["output"] = {"D": block["D"], "C": block["C"]}
        out["zdot"] = {"A": block["A"], "B": block["B"], "K": block["K"]}
    return out


def _bundled_controller(ctl, plant, config) -> dict:
    """The tables of the controller ``ctl`` bundled in the FMU of ``config``; :class:`ExportRefused` where it
    cannot be (the one check of ``with_controller=True``)."""
    lin = up.kernel_linear_form(ctl)
    if lin is None:
        _refuse(f"controller {type(ctl).__name__} has no linear form; the FMU bundles linear controllers "
                "(servo, servo+strain, lqr, lqg)")
    return _controller_tables(lin, plant, config.feedforward)


# ---------------------------------------------------------------------------------------------- describe
def describe(config, with_controller: bool = False) -> FmuModel:
    """The FMU content of ``config`` (a :class:`flexarm.parameters.RunConfig`), the controller bundled or not.

    Raises
    ------
    ExportRefused
        for what the FMU cannot represent: the two-mass plant, case 1, the friction leadscrew, custom motions,
        rigid (impact) end stops; with ``with_controller`` controllers without a linear form, noisy sensors or
        the accelerometer.
    """
    if not config.plant_settings.reads_arm:
        _refuse(f"plant = {config.plant!r}: only the flexible arm is exported")
    plant = up.build_plant(config)
    model = plant.model
    if model.case != 2:
        _refuse("model.case = 1 (both beams flexible): its tip position is not linear in the coordinates and has no "
                "C form yet; export case 2")
    switching = [e for e in plant.events() if not up.recording_event(e)]
    if switching and config.axes.r.end_stop == "impact":
        _refuse(f"axes.r.end_stop = {config.axes.r.end_stop!r}: rigid end stops reset the velocity at impacts, "
                "which needs state events the FMU does not have; use 'elastic' stops")
    _check_drives(config, plant)
    if switching:
        _refuse(f"the plant's state events {sorted({e.kind for e in switching})} "
                "change its state or equations, which needs state events the FMU does not have")
    eom = plant.eom
    names = list(eom.PARAMETERS)
    q0, qd0 = up.initial_state(config, plant)
    labels = list(plant.coordinate_labels)
    state_names = labels + [f"{c}_dot" for c in labels]
    units = ["m", "rad", "rad"] + ["m"] * (plant.dof - 3)
    state_units = units + [u + "/s" for u in units]
    x0 = list(np.concatenate([q0, qd0]))
    s = config.solver
    nominal_flex = s.atol / s.rtol  # the scale below which flexarm's tolerances treat a coordinate as absolute
    x_nominal = [1.0, 1.0, 1.0] + [nominal_flex] * (plant.dof - 3)
    x_nominal = x_nominal + x_nominal
    controller, nz, nw, nch = {}, 0, 0, 0
    ctl = up.build_controller(config, plant)
    # the co-simulation integrates as flexarm integrates this configuration: the compiled loop's DOP853 and step
    # rule, or SciPy's DOP853 rule where flexarm's SciPy solver steps over the compiled right-hand side (events
    # the kernel has no form for; the elastic stops' contacts have one: the compiled loop's rule, restarts there)
    backend, _ = up.select_backend(config.solver.backend, plant, ctl)
    step_control = up.STEP_CONTROL if backend == "compiled" else up.SCIPY_STEP_CONTROL
    bundle_refused = None
    if with_controller:
        controller = _bundled_controller(ctl, plant, config)
        nz, nw, nch = controller["nz"], len(controller["w_in"]), controller["nch"]
        z0 = list(up.initial_controller_state(config, plant, ctl, q0, qd0))
        x0 += z0
        state_names += controller["state_names"]
        state_units += [u or "" for u in controller["state_units"]]
        x_nominal += [1.0] * len(z0)
        inputs = [(f"{a}_ref", u, f"setpoint of {a}: the reference's final value (moving it shifts the configured "
                   f"reference by the change)", controller["goal"][k])
                  for k, (a, u) in enumerate((("r", "m"), ("theta", "rad"), ("phi", "rad")))]
    else:
        try:  # what with_controller=True would say, for the note that the controller is left out
            _bundled_controller(ctl, plant, config)
        except ExportRefused as refusal:
            bundle_refused = refusal
        inputs = [(name, unit, up.column_description(name), 0.0)
                  for name, unit in (("F_c", "N"), ("T_c_theta", "N*m"), ("T_c_phi", "N*m"))]
    kt = kernel_tables(plant, nz, nw, nch, controller.get("zdot", {}))
    for k, axis in enumerate(AXES):
        if kt.axes[k]["kind"] == up.layout.DRIVE_PRESCRIBED:  # the effort acts on nothing: the motion is imposed
            name, unit, what, start = inputs[k]
            inputs[k] = (name, unit, f"{what} (no effect: axes.{axis}.drive = 'prescribed' imposes the motion)",
                         start)
    # the held-zero lock (flexarm's HybridIntegration._stop_held): axis k is coordinate k and input k of the arm
    if any((a["coordinate"], a["input"]) != (k, k) for k, a in enumerate(kt.axes)):
        _refuse("the rigid axes are not coordinates and inputs 0, 1, 2 (r, θ, φ) in order")
    held_stops = [int(bool(drive.can_stop_held)) for drive in plant.axis_drives]
    held_from_start = [0, 0, 0]
    if with_controller and not controller.get("sample_time"):
        held_from_start = [int(held_stops[k] and 0.0 in ctl.held_zeros([k])) for k in range(3)]
    elif not with_controller:
        for k, axis in enumerate(AXES):
            if held_stops[k]:
                name, unit, what, start = inputs[k]
                inputs[k] = (name, unit, f"{what}; held at exactly 0 while {axis} moves, its self-locking leadscrew "
                             "stops the axis (co-simulation: at the doStep's start, the input's derivative 0; model "
                             "exchange: only in event mode, docs/fmu.md)", start)
    parameters, patches = _parameters(config, plant, kt, names)
    locks = [float(a["lock"]) if a["kind"] == up.layout.DRIVE_LEADSCREW else 0.0 for a in kt.axes]
    end_stops = next(((cf[0], cf[1]) for code, _, cf, _ in kt.element_floats if code == up.layout.ELEMENT_END_STOP),
                     None)
    contact_events = end_stops is not None and any(up.recording_event(e) for e in plant.events())
    events = []
    if end_stops is not None:
        events += [(EVENT_STOP_UPPER, 0), (EVENT_STOP_LOWER, 0)]
    events += [(EVENT_LOCK, a) for a in range(3) if locks[a] > 0]
    events += [(EVENT_R_MIN, 0)]  # every arm: the run ends where r reaches solver.r_min
    events += [(EVENT_L2, 0)]  # ... and warns where r passes L2
    if math.isfinite(s.max_relative_deflection):
        events += [(EVENT_SMALL_DEFLECTION, 0)]
    if math.isfinite(s.diverged_relative_deflection):
        events += [(EVENT_DIVERGED, 0)]
    gauges_gain = []
    if plant.n:  # the strain outputs: root gauges at the configured half depth (what the servo+strain reads)
        gauges_gain = [float(v) for v in up.RootStrainGauges(plant.modes, config.sensors.strain_half_depth).gain]
    fm = FmuModel(
        name=config.name, description=config.description, with_controller=with_controller,
        eom_text=Path(eom.__file__).read_text(encoding="utf-8"), dof=plant.dof, n_modes=plant.n, kernel=kt,
        locks=locks, end_stops=end_stops,
        tip_rows=[list(map(float, row)) for row in np.asarray(model.tip_deflection_matrix(), dtype=float)],
        L1=float(config.arm.L1), L2=float(config.arm.L2), r_min=float(config.reference_r_range()[0]),
        max_relative_deflection=float(s.max_relative_deflection),
        diverged_relative_deflection=float(s.diverged_relative_deflection), strict_deflection=s.validity == "strict",
        strain_gain=gauges_gain,
        x0=[float(v) for v in x0], x_nominal=x_nominal, state_names=state_names, state_units=state_units,
        inputs=inputs, parameters=parameters, patches=patches, events=events, controller=controller,
        contact_events=contact_events, held_stops=held_stops, held_from_start=held_from_start,
        bundle_refused=bundle_refused,
        solver={"step_control": tuple(float(v) for v in step_control), "backend": backend,
                "max_step": float(s.max_step),
                "first_step": float(s.first_step or 0.0), "t_end": float(s.t_end), "output_step": float(s.output_step)},
    )
    fm.variables = _variables(fm)
    return fm


def _parameters(config, plant, kt: KernelTables, names: list) -> tuple[list, list]:
    """The FMU's parameters (name, unit, description, start, variability) and how each tunable one reaches the
    kernel's float configuration (:data:`PATCH_SET` …)."""
    L = up.layout
    p_offset = kt.ci[L.CI_F_P]
    parameters, patches = [], []

    def add(dotted, start, variability="tunable", what=None):
        unit, doc, rng = up.PARAMETER_DOCS[dotted.split("[")[0]]
        parameters.append((dotted, unit, what or f"{doc} ({rng})", float(start), variability))
        return len(parameters) - 1

    index = {}
    for dotted, symbol in ARM_PARAMETERS.items():
        index[symbol] = add(dotted, getattr(config.arm, dotted.split(".")[1]))
        patches.append((index[symbol], p_offset + names.index(symbol), PATCH_SET, 0.0))
    # the leadscrews' driven inertia (m2 + mp, or D(r) of eq. 42) is linear in mp: the kernel's coefficients at
    # the exported mp, and their change per kg, from the kernel's own plant tables of the arm with mp + 1 kg
    mp0 = float(config.arm.mp)
    shifted = copy.copy(plant)
    shifted.arm = dataclasses.replace(plant.arm, mp=mp0 + 1.0)
    at0, at1 = up.kernel_plant_tables(plant)["axes"], up.kernel_plant_tables(shifted)["axes"]
    for a, axis in enumerate(kt.axes):
        if axis["kind"] == L.DRIVE_LEADSCREW:
            for j in range(3):
                slope = float(at1[a]["inertia"][j]) - float(at0[a]["inertia"][j])
                if slope != 0.0:
                    patches.append((index["mp"], kt.axis_floats[a] + 1 + j, PATCH_AFFINE, slope))
    for code, fo, floats, element in kt.element_floats:
        if code == L.ELEMENT_END_STOP:
            for j, key in ((2, "stop_stiffness"), (3, "stop_damping")):
                patches.append((add(f"axes.r.{key}", floats[j]), fo + j, PATCH_SET, 0.0))
        elif code == L.ELEMENT_MODAL_DAMPING:
            patches += _damping_patches(config, plant, element, fo, index["EI"], add)
    for key in ("rtol", "atol"):
        unit, what, rng = up.PARAMETER_DOCS[f"solver.{key}"]
        parameters.append((f"solver.{key}", "", f"co-simulation: {what} of the embedded DOP853 ({rng})",
                           float(getattr(config.solver, key)), "fixed"))
    return parameters, patches


def _damping_patches(config, plant, element, fo: int, ei_parameter: int, add) -> list:
    """The modal damping's tunables: its ζ_i (``arm.damping_ratio``, one value or one per mode, as configured)
    and its stiffness coefficients k_i of K_ii = k_i / r³, proportional to EI (checked on the model's own
    bending stiffness at twice EI)."""
    code, e_ints, e_floats, _ = up.kernel_element(element, plant)
    if e_ints[2]:
        _refuse("structural damping of a model without a closed-form bending stiffness (probed from the elastic "
                "force): not exported")
    groups, pos, k_entries, z_entries = e_ints[1], 3, [], []
    base = 0
    for _ in range(groups):
        n = e_ints[pos]
        k_entries += [base + i for i in range(n)]
        z_entries += [(base + n + i, i) for i in range(n)]
        pos += 1 + n
        base += 2 * n
    ratios = list(element.ratios)
    if any(e_floats[j] != ratios[i] for j, i in z_entries):
        _refuse("structural damping: the kernel's packing of the damping ratios is not the one this export knows")
    patches = []
    zeta = config.arm.damping_ratio
    if isinstance(zeta, tuple):
        for i in range(len(ratios)):
            k = add(f"arm.damping_ratio[{i + 1}]", ratios[i],
                    what=f"modal damping ratio ζ of mode {i + 1} in both bending directions")
            patches += [(k, fo + j, PATCH_SET, 0.0) for j, mode in z_entries if mode == i]
    else:
        k = add("arm.damping_ratio", ratios[0])
        patches += [(k, fo + j, PATCH_SET, 0.0) for j, _ in z_entries]
    arm2 = dataclasses.replace(plant.arm, EI=2.0 * plant.arm.EI)
    K1 = np.asarray(element.model.bending_stiffness(plant.arm, 1.0), dtype=float)
    K2 = np.asarray(element.model.bending_stiffness(arm2, 1.0), dtype=float)
    if np.allclose(K2, 2.0 * K1, rtol=1e-13, atol=0.0):
        patches += [(ei_parameter, fo + j, PATCH_SCALE, 0.0) for j in k_entries]
    else:
        _refuse("structural damping: the bending stiffness is not proportional to arm.EI, so EI could not be tuned")
    return patches


def _variables(fm: FmuModel) -> list:
    out = []
    for i, (name, unit) in enumerate(zip(fm.state_names, fm.state_units)):
        out.append(Variable(name, "state", i, unit, up.column_description(name), causality="output",
                            initial="exact", start=fm.x0[i], nominal=fm.x_nominal[i]))
    for i, name in enumerate(fm.state_names):
        unit = fm.state_units[i]
        out.append(Variable(f"der({name})", "derivative", i, _rate_unit(unit), f"time derivative of {name}",
                            derivative_of=name))
    for k, (name, unit, what, start) in enumerate(fm.inputs):
        out.append(Variable(name, "input", k, unit, what, causality="input", start=start))
    for k, (name, unit, what) in enumerate(OUTPUTS):
        if name in EFFORTS and not fm.with_controller:
            continue
        out.append(Variable(name, "output", k, unit, what or up.column_description(name), causality="output"))
    for k, (name, unit, what, start, variability) in enumerate(fm.parameters):
        out.append(Variable(name, "parameter", k, unit, what, causality="parameter", variability=variability,
                            start=start))
    for k, (kind, axis) in enumerate(fm.events):
        what = {EVENT_STOP_UPPER: "r − r_max: > 0 while the upper end stop is compressed",
                EVENT_STOP_LOWER: "r_min − r: > 0 while the lower end stop is compressed",
                EVENT_LOCK: f"|u| − lock_threshold of axis {AXES[axis]}: <= 0 while its screw is locked",
                EVENT_R_MIN: f"r − solver.r_min (r_min = {fm.r_min:.6g} m): the simulation terminates where it "
                             "reaches 0, as a flexarm run stops there (below it the protruding part is no beam)",
                EVENT_L2: f"arm.L2 − r (L2 = {fm.L2:g} m): < 0 while r is beyond L2 (the inside part of beam 2 would "
                          "have negative length), where a flexarm run warns",
                EVENT_SMALL_DEFLECTION: f"solver.max_relative_deflection − |tip deflection|/r (limit "
                                        f"{fm.max_relative_deflection:g}): < 0 while the small-deflection beam model "
                                        "is no longer accurate, where a flexarm run "
                                        + ("stops (solver.validity = 'strict')" if fm.strict_deflection else "warns"),
                EVENT_DIVERGED: f"solver.diverged_relative_deflection − |tip deflection|/r (limit "
                                f"{fm.diverged_relative_deflection:g}): the simulation terminates where it reaches 0, "
                                "as a flexarm run stops there as diverged"}[kind]
        out.append(Variable(f"event_indicator_{k}", "event", k, "", what))
    for vr, v in enumerate(out):
        v.vr = vr
    return out


def _rate_unit(unit: str) -> str:
    if unit in ("", "1"):
        return "1/s"
    if unit.endswith("*s"):
        return unit[:-2]
    if unit.endswith("/s"):
        return unit + "^2" if unit.count("/") == 1 else unit
    return unit + "/s"

