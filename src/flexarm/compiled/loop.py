"""The compiled closed loop's tables: plant + linear controller + event witnesses as flat arrays for the kernel.

:class:`CompiledLoop` builds the configuration ``CF``/``CI`` (model constants, drive table, controller matrices,
PPolys, event witnesses, DOP853 coefficients and the offsets of everything) and the work arrays ``W``/``IW``
(integrator state, stages, scratch) of the kernel (``_kernel_template.py``), and calls its modes; the run itself
(segments, events, sample instants, stops) is :mod:`flexarm.compiled.hybrid`.  The controller is the generic
linear block of :class:`~flexarm.controllers.linear.LinearController`, continuous or sampled (between the sample
instants the kernel holds z; the update runs at t_k in Python): the report's servo runs as
``IntegralStateFeedback.to_linear()``; references are evaluated from ``ReferenceSignal.to_ppoly()``, sensors by
kind code (:data:`SENSOR_PACKERS`), event witnesses by :func:`kernel_event`.  :func:`unsupported_reason` says
why anything else must take the reference path.
"""

from __future__ import annotations

import ctypes
import time as _time

import numpy as np

from . import _dop853 as _dop
from . import _verner
from . import _layout
from .build import ALL_FEATURES, Kernel, kernel_for
from .packing import (
    MODAL_EVENTS,
    MOTION_KINDS,
    UnsupportedByKernel,
    acts_after_jumps,
    axis_drive,
    drive_kinds,
    drive_parameters,
    event_flags,
    kernel_channels,
    kernel_element,
    kernel_event,
    linear_form,
    lock_state,
    reference_pieces,
    sensor_packers,
)
from .support import events_unsupported_reason, unsupported_reason

INTEGRATOR = "DOP853"
#: The pair a sampled controller's run integrates with unless it asks for SciPy's DOP853 steps (:meth:`CompiledLoop.
#: set_pair`): Verner's efficient 7(6), 10 evaluations per sample interval against DOP853's 12
#: (docs/performance.md "Sampled controllers").
VERNER76 = "Verner76"
#: A sampled controller's run that starts with DOP853 and takes Verner's pair where it is cheaper, by the
#: measured evaluations per sample interval (the default of :func:`flexarm.compiled.hybrid.simulate`).
AUTO_PAIR = "auto"
#: Number of progress reports over a run at fixed simulated times (t_end / PROGRESS_REPORTS apart).
PROGRESS_REPORTS = 100
#: Wall time (s) the kernel runs before it returns to Python (its evaluation budget is adapted to this).
CALL_SECONDS = 0.05
#: A progress callback is also called when this much wall time (s) passed since its last call.
PROGRESS_SECONDS = 0.1
#: Evaluations of the first call of a run (before the time per evaluation is known).
FIRST_BUDGET = 2000
#: Step-size control of the compiled DOP853: (safety, min factor, max factor, PI beta); see _kernel_template.
#: beta = 0.04 (Hairer's value for DOPRI5) halves the rejected steps of the base run against SciPy's rule
#: (0.9, 0.2, 10.0, 0.0), which :func:`simulate` reproduces with ``step_control="scipy"``.
STEP_CONTROL = (0.9, 0.333, 6.0, 0.04)
SCIPY_STEP_CONTROL = (0.9, 0.2, 10.0, 0.0)
#: The step-size control of a sampled controller's run (either pair): SciPy's factors without the PI term.  The
#: segment after each update starts with the error memory of a restart (1e-4), and the PI term then shrinks every
#: interval's first step by (1e-4)^0.04 = 0.69; measured on base with sample_time = 0.001 (10 s), Verner's pair:
#: 10 517 steps, 105 678 evaluations against STEP_CONTROL's 10 983, 109 873; DOP853 at sample_time = 0.002:
#: 64 467 evaluations against 114 860.
SAMPLED_STEP_CONTROL = SCIPY_STEP_CONTROL
_TOO_SMALL_STEP = "Required step size is less than spacing between numbers."


# ---------------------------------------------------------------------------------------------- tables
class _Tables:
    """Builds CI, CF and the size of W: appends tables and writes their offsets into the named CI slots."""

    def __init__(self, k):
        self.k = k
        self.ci = [0] * k.CI_SIZE
        self.cf = np.zeros(k.CF_SCALARS)  # the scalar slots; the tables follow as arrays (a 10^6-row reference
        self._cf_tables: list = []        # table is 10^7 floats: never a Python list of them)
        self._cf_size = k.CF_SCALARS
        self.w = k.W_SCALARS

    def ints(self, slot, values):
        offset = len(self.ci)
        if slot is not None:
            self.ci[slot] = offset
        self.ci.extend(int(v) for v in values)
        return offset

    def floats(self, slot, values):
        offset = self._cf_size
        if slot is not None:
            self.ci[slot] = offset
        table = np.array(values, dtype=float).ravel()
        self._cf_tables.append(table)
        self._cf_size += table.size
        return offset

    def float_table(self) -> np.ndarray:
        """CF: the scalar slots, then every table in the order appended."""
        return np.concatenate([self.cf, *self._cf_tables])

    def work(self, slot, size):
        self.ci[slot] = self.w
        self.w += int(size)


def _plant_tables(plant):
    """What the kernel needs of the plant, read from its documented attributes (FlexibleArm, TwoMassSystem: the
    plant interface's ``kernel_equations``, ``p``, ``force_weights``, free and driven coordinates, the drives of
    flexarm.drives, checked by :func:`unsupported_reason`).  The arm's parameters (``plant.arm``) are read only
    for what the arm has: its rigid axes' inertias and its telescoping geometry.

    Returns a dict: dof, p, force_weights, free, driven, axes (per rigid axis: coordinate, input, drive kind
    code, motion kind code, motion parameters, lock threshold, leadscrew inertia polynomial (c0, c1, c2) and
    its variable's coordinate), inputs (the coordinate each input acts on), geometry (index of r, or -1), tip
    (the tip-deflection columns as (indices, coefficients)) and the number of energy terms.
    """
    from .. import motion as _motion

    axes = []
    pivot = None
    codes = drive_kinds()
    for a, (drive, wrapped) in enumerate(zip(plant.drives, plant.axis_drives)):
        inner, stops = axis_drive(wrapped)  # the drive itself, and the rigid stops that can hold its axis
        motion_kind, values = 0, []
        m = inner.prescribed_motion
        if m is not None:
            motion_kind = MOTION_KINDS[type(m).__name__]
            values = list(m.coefficients) if isinstance(m, _motion.Polynomial) else [
                float(getattr(m, f)) for f in type(m)._FIELDS]
        arm = plant.arm  # a plant with rigid axes is the arm
        if a > 0 and pivot is None:  # D(r) is a quadratic in r (ArmParameters.pivot_inertia): from three values
            d_m, d_0, d_p = (arm.pivot_inertia(r) for r in (-1.0, 0.0, 1.0))
            pivot = (d_0, (d_p - d_m) / 2, (d_p + d_m) / 2 - d_0)
        inertia = (arm.m2 + arm.mp, 0.0, 0.0) if a == 0 else pivot
        parameters = drive_parameters(inner)
        if parameters is not None:  # the drive's parameters in the motion parameters' slot (a friction screw)
            values = parameters
        axes.append({"coordinate": a, "input": a, "kind": codes[type(inner)], "motion": motion_kind,
                     "motion_parameters": values, "lock": float(drive.lock_threshold), "inertia": inertia,
                     "inertia_variable": 0, "lock_state": lock_state(inner),
                     "direction": float(inner.direction),
                     "held": 1.0 if stops is not None and stops.resting is not None else 0.0,
                     "switches": inner.switches_by_events or stops is not None,
                     "stops_held": bool(inner.can_stop_held)})
    geometry = bool(plant.checks_telescoping_geometry)
    return {
        "dof": plant.dof, "p": np.asarray(plant.p, dtype=float), "force_weights": np.asarray(plant.force_weights),
        "free": [int(i) for i in plant.free_coordinates], "driven": [int(i) for i in plant.driven_coordinates],
        # the coordinate each input acts on; -1 - a: a friction screw's force on axis record a (_rhs_body)
        "axes": axes, "inputs": [-1 - i if a["kind"] == _layout.DRIVE_FRICTION else i for i, a in enumerate(axes)],
        "dynamic": any(a["switches"] for a in axes),
        "geometry": 0 if geometry else -1,
        "tip": _tip_rows(plant) or [], "energy_terms": len(plant.eom.ENERGY_TERMS),
        "L2": float(plant.arm.L2) if geometry else 0.0,
    }


#: The event witnesses every kernel evaluates (the validity checks': linear forms, the condition limit, the
#: tip-deflection ratio); the others are the template's "extended" feature group (flexarm.compiled.build.FEATURES).
BASIC_EVENTS = (_layout.EVENT_LINEAR, _layout.EVENT_CONDITION, _layout.EVENT_TIP_RATIO)
#: The drive kinds every kernel has; the others (friction screws, prescribed motions) are "extended".
BASIC_DRIVES = (_layout.DRIVE_LEADSCREW, _layout.DRIVE_FREE)


def required_features(plant_tables: dict, sampled: bool, n_elements: int, event_codes=()) -> frozenset:
    """The template's feature groups (flexarm.compiled.build.FEATURES) a closed loop needs: "extended" for a
    sampled controller, a partition that follows the drives' modes, a drive kind beyond BASIC_DRIVES, a force
    element, or an event witness beyond BASIC_EVENTS; none for the report's loops (the base run), whose kernel
    then compiles a fifth less template (its first build: 30-45 % less CPU).  The code left out is code those runs
    never execute, so they compute the same bits with either kernel."""
    extended = (sampled or bool(plant_tables["dynamic"]) or n_elements > 0
                or any(a["kind"] not in BASIC_DRIVES for a in plant_tables["axes"])
                or any(code not in BASIC_EVENTS for code in event_codes))
    return frozenset({"extended"}) if extended else frozenset()


def _tip_rows(plant):
    """The tip deflections (V, W) as sums coefficient x coordinate, the rows of the model's
    ``tip_deflection_matrix()``, when the tip is linear in q (case 2: Φ_i(1) q1_i and Φ_i(1) q2_i); None when it
    is not (case 1: beam 1's end slope times r), and the model computes them (``tip_deflections``), or the plant
    has no tip (its ``checks_telescoping_geometry`` is False: the two-mass model)."""
    if not plant.checks_telescoping_geometry or not plant.model.tip_is_linear:
        return None
    rows = np.asarray(plant.model.tip_deflection_matrix(), dtype=float)
    return [([int(i) for i in np.flatnonzero(row)], [float(v) for v in row[np.flatnonzero(row)]]) for row in rows]


def _nonzero_entries(M):
    """The nonzero entries (column, row, value) of M in column order, rows ascending: LinearController adds the
    nonzero columns in order (``_ordered_sum``); a zero entry adds nothing to a finite sum."""
    M = np.asarray(M, dtype=float)
    if M.ndim != 2 or not M.size:
        return []
    return [(int(j), int(i), float(M[i, j])) for j in range(M.shape[1]) if M[:, j].any()
            for i in range(M.shape[0]) if M[i, j] != 0.0]


class CompiledLoop:
    """The closed loop of ``plant`` and ``controller`` as flat arrays for the compiled kernel.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
    controller : flexarm.controllers.LinearController or flexarm.controllers.IntegralStateFeedback
        A continuous LinearController with supported sensors, or the report's servo (run as ``to_linear()``).
    purpose : {"loop", "rhs"}
        What to compile (or load) at once: the integration loop and the result columns (:func:`simulate`), or
        only the Python-callable right-hand side (:meth:`derivative`, for SciPy's solvers).
    """

    def __init__(self, plant, controller, purpose: str = "loop", events=None, kernel_updates: bool = True,
                 reason: str | None = ""):
        # as a right-hand side for SciPy's solvers the events are the Python integration's, not the kernel's
        if reason == "":  # (the caller may pass the reason it already has)
            reason = unsupported_reason(plant, controller, events=purpose != "rhs")
        if reason is not None:
            raise ValueError(f"cannot compile this closed loop: {reason}")
        t0 = _time.perf_counter()
        self.plant = plant
        self.controller = controller
        self.linear = linear_form(controller)
        self._kernel: Kernel | None = None
        self._kernel_s = 0.0  # seconds spent loading (or building) kernels after __init__
        self.dof = plant.dof
        self.n_states = 2 * plant.dof + controller.n_states
        self.nx = self.n_states
        self.rhs_evaluations = 0
        #: Whether a sampled controller's updates may run in the kernel (False: every sample instant returns to
        #: Python, which updates the controller: flexarm's stepping mechanism; see :meth:`updates_in_kernel`).
        self.kernel_updates = bool(kernel_updates)
        #: The explicit pair of a sampled controller's run (INTEGRATOR or VERNER76; a continuous one's is DOP853).
        self.pair = INTEGRATOR
        self._spare = np.zeros(max(2 * self.nx, 1))  # S / grid / out of the modes that do not use them
        self._spare_ptr = self._spare.ctypes.data
        self._table: tuple | None = None  # call_table's (the kernel's arguments it is for, the table)
        if purpose == "rhs" or events is not None:  # the tables now (a run's loop builds them with its events)
            self.set_events(events or ())
        if purpose == "rhs":
            x = np.zeros(self.n_states)
            x[0] = 1.0
            self.rhs(0.0, x)
        self._setup_s = _time.perf_counter() - t0 - self._kernel_s

    @property
    def load_time_s(self) -> float:
        """Seconds spent importing and (on first use) compiling or loading the machine code."""
        return self._setup_s + self._kernel_s

    @property
    def kernel(self):
        """The loaded kernel (flexarm.compiled.build.Kernel) with the feature groups this closed loop needs
        (:func:`required_features`; its events count from :meth:`set_events` on): take it after set_events."""
        if self._kernel is None:
            self._use_kernel(self._features())
        return self._kernel

    def _features(self, event_codes=()) -> frozenset:
        return required_features(_plant_tables(self.plant), self.linear is not None and self.linear.sample_time
                                 is not None, len(self.plant.force_elements), event_codes)

    def _use_kernel(self, features) -> None:
        """Load (or build) the kernel with at least ``features`` (a kernel has either none or all of them: two
        variants per model, few builds for a test suite)."""
        t0 = _time.perf_counter()
        self._kernel = kernel_for(self.plant.kernel_equations, features and ALL_FEATURES)
        self._kernel_s += _time.perf_counter() - t0

    # ------------------------------------------------------------------ configuration
    def set_pair(self, pair: str) -> None:
        """Integrate a sampled controller's run with ``pair``: :data:`INTEGRATOR` (DOP853), :data:`VERNER76`
        (Verner's efficient 7(6): its inputs jump at every sample instant, so every interval begins a step, and
        where the interval caps the step the 7(6) pair's 10 evaluations pass the same rtol/atol as DOP853's 12)
        or :data:`AUTO_PAIR` (DOP853 first; the run's driver switches by the measured cost per interval,
        :class:`flexarm.compiled.hybrid.CompiledIntegration`); a continuous controller's run keeps DOP853.  Takes
        effect at the next :meth:`set_events`."""
        if pair not in (INTEGRATOR, VERNER76, AUTO_PAIR):
            raise ValueError(f"pair = {pair!r}: must be {INTEGRATOR!r}, {VERNER76!r} or {AUTO_PAIR!r}")
        self.pair = pair

    def use_pair(self, pair: str) -> None:
        """Integrate on with ``pair`` from the next kernel call (at a step boundary: the state, its derivative,
        the step size and the last step's dense output, in the same form for both pairs, carry over)."""
        self.CI[self.kernel.CI_I_TABLEAU], self.CI[self.kernel.CI_F_TAB_C], self.CI[self.kernel.CI_PAIR] = (
            self._pair_tables[pair])

    @property
    def method(self) -> str:
        """The pair the kernel integrates this loop with (after :meth:`set_events`)."""
        return VERNER76 if int(self.CI[self.kernel.CI_PAIR]) == self.kernel.PAIR_VERNER76 else INTEGRATOR

    def set_events(self, events) -> None:
        """Rebuild the tables with the witnesses of ``events`` (flexarm.events.StateEvent objects, each one
        :func:`kernel_event` can pack) in the event table; the integration state is reset."""
        packed = [kernel_event(e) for e in events]
        if any(p is None for p in packed):
            raise ValueError(f"cannot compile this closed loop: {events_unsupported_reason(events)}")
        needed = self._features([code for code, _, _ in packed])
        if self._kernel is None or not needed <= self._kernel.features:
            self._use_kernel(needed)
        self._build_tables(packed, list(events))
        # raw data pointers of the kernel's arrays (they are not reallocated until the next set_events)
        self._args = (self.W.ctypes.data, self.IW.ctypes.data, self.CF.ctypes.data, self.CI.ctypes.data)

    def _build_tables(self, events=(), events_objects=()):
        k, lin = self.kernel, self.linear
        pt = _plant_tables(self.plant)
        tb = _Tables(k)
        ci, cf = tb.ci, tb.cf
        dof = pt["dof"]
        nz, nu, nw = lin.n_states, len(lin.input_names), len(lin.inputs)
        nx = 2 * dof + nz
        pieces = reference_pieces(lin)
        nref = len(pieces)  # reference axes and feed-forward inputs: the kernel's PPoly signals
        packers = sensor_packers()
        sampled = lin.sample_time is not None
        # a sampled controller's sensors are read by its updates only: in the kernel if it runs them there
        updates = sampled and self.updates_in_kernel(events_objects)
        sensors = [packers[type(s)](s, k, dof) for s in lin.sensors] if not sampled or updates else []
        kernel_channel, nch = kernel_channels(lin, nref)
        nf, nd = len(pt["free"]), len(pt["driven"])
        dynamic = bool(pt["dynamic"])
        nf_max = dof if dynamic else nf  # a partition that follows the drives' modes may free every coordinate
        nterms = len(pt["force_weights"])
        for slot, value in ((k.CI_DOF, dof), (k.CI_NX, nx), (k.CI_NZ, nz), (k.CI_NU, nu), (k.CI_NW, nw),
                            (k.CI_NCH, nch), (k.CI_NAXES, len(pt["axes"])), (k.CI_NFREE, nf),
                            (k.CI_NDRIVEN, nd), (k.CI_NTERMS, nterms), (k.CI_GEOM, pt["geometry"]),
                            (k.CI_NREF, nref), (k.CI_NSENSORS, len(sensors)), (k.CI_NENERGY, pt["energy_terms"]),
                            (k.CI_NTIP, len(pt["tip"]))):
            ci[slot] = int(value)
        ci[k.CI_ENERGIES] = k.energies_address  # the model's own callback: the kernel is every model's
        # plant
        tb.ints(k.CI_I_FREE, pt["free"] + [0] * (dof - nf if dynamic else 0))  # capacity dof when dynamic
        tb.ints(k.CI_I_DRIVEN, pt["driven"] + [0] * (dof - nd if dynamic else 0))
        ci[k.CI_DYNAMIC] = int(dynamic)
        # the axes an update in the kernel that holds 0 may stop (Drive.can_stop_held): it returns to Python then
        ci[k.CI_HELD_STOPS] = sum(1 << a for a, axis in enumerate(pt["axes"]) if axis["stops_held"])
        tb.floats(k.CI_F_P, pt["p"])
        tb.floats(k.CI_F_FW, pt["force_weights"])
        motion_offsets = [tb.floats(None, a["motion_parameters"]) for a in pt["axes"]]
        tb.ints(k.CI_I_AXES, [v for a, mo in zip(pt["axes"], motion_offsets) for v in (
            a["coordinate"], a["input"], a["kind"], a["motion"], len(a["motion_parameters"]), mo,
            a["inertia_variable"])])
        tb.floats(k.CI_F_AXES, [v for a in pt["axes"] for v in (a["lock"], *a["inertia"], a["lock_state"],
                                                                 a["direction"], a["held"])])
        # the drives with modes the kernel reads (sync_modes): stick-slip leadscrews, friction screws, and the
        # rigid stops that hold an axis
        self._mode_axes = []
        for a, wrapped in enumerate(self.plant.axis_drives):
            drive, stops = axis_drive(wrapped)
            if drive.has_mode or stops is not None:
                self._mode_axes.append((a, drive, stops))
        # the friction screws, whose mode CompiledLoop.select_modes chooses before an evaluation when it has none
        codes = drive_kinds()
        self._friction = [drive for _, drive, _ in self._mode_axes if codes[type(drive)] == _layout.DRIVE_FRICTION]
        tb.ints(k.CI_I_INPUTS, pt["inputs"])
        tb.ints(k.CI_I_TIP, [v for idx, _ in pt["tip"] for v in (len(idx), *idx)])
        # force elements (kernel_element): [count, (kind, CI offset of ints, CF offset of floats, address of the
        # kernel part that computes the kind, or 0 when _rhs_body does) ...]; a part is compiled on first use
        elements = [kernel_element(e, self.plant) for e in self.plant.force_elements]
        tb.ints(k.CI_I_ELEMENTS, [len(elements)] + [
            v for code, ints, floats, _ in elements
            for v in (code, tb.ints(None, ints), tb.floats(None, floats),
                      k.part(_layout.ELEMENT_PARTS[code]) if code in _layout.ELEMENT_PARTS else 0)])
        tb.floats(k.CI_F_TIP, [c for _, coef in pt["tip"] for c in coef])
        # controller: bus (reference channels, then the sensors' channels), inputs, matrices, limits
        used = {kernel_channel(c) for c in lin.input_channel} | {kernel_channel(c) for c in lin.setpoint_channel
                                                                  if c >= 0}
        pairs = [(c // nref, c % nref) for c in range(3 * nref) if c in used]  # (derivative, axis), bus order
        tb.ints(k.CI_I_REFUSE, [len(pairs)] + [v for pair in pairs for v in pair])
        records = []
        for c, x in pieces:
            ob = tb.floats(None, x)
            oc = tb.floats(None, np.ascontiguousarray(c, dtype=float))
            records += [x.size, c.shape[0], ob, oc]
        tb.ints(k.CI_I_PPOLY, records)
        bus, records = 3 * nref, []
        for sensor, (code, ints, floats) in zip(lin.sensors, sensors):
            channels = len(sensor.channels)
            records += [code, channels, bus, tb.ints(None, ints), tb.floats(None, floats)]
            bus += channels
        if sensors and bus != nch:
            raise ValueError(f"sensor channels {bus - 3 * nref} do not fill the bus ({nch - 3 * nref})")
        tb.ints(k.CI_I_SENSORS, records)
        tb.ints(k.CI_I_WIN, [v for a, b in zip(lin.input_channel, lin.setpoint_channel)
                             for v in (kernel_channel(a), kernel_channel(b) if b >= 0 else -1)])
        tb.floats(k.CI_F_SETPOINT, lin.setpoint_value)
        nb = lin.n_block_states
        if lin.sample_time is None:
            mats = {"D": lin.D.reshape(nu, nw), "C": lin.C.reshape(nu, nz), "A": lin.A.reshape(nz, nz),
                    "B": lin.B.reshape(nz, nw), "K": lin.K_aw.reshape(nz, nu)}
            update = {name: np.zeros((0, 0)) for name in mats}
        else:  # between the sample instants: u = the held inputs z[nb : nb + nu] (already saturated), ż = 0
            C = np.zeros((nu, nz))
            C[np.arange(nu), nb + np.arange(nu)] = 1.0
            mats = {"D": np.zeros((nu, nw)), "C": C, "A": np.zeros((nz, nz)), "B": np.zeros((nz, nw)),
                    "K": np.zeros((nz, nu))}
            # the update at t_k (LinearController.update): u = D w + C x_c, x_c <- A x_c + B w + K_aw (sat(u) - u)
            # on the block states z[:nb] (the rows and columns of the held inputs are zero)
            update = {"D": lin.D.reshape(nu, nw), "C": np.zeros((nu, nz)), "A": np.zeros((nz, nz)),
                      "B": np.zeros((nz, nw)), "K": np.zeros((nz, nu))}
            update["C"][:, :nb] = lin.C.reshape(nu, nb)
            update["A"][:nb, :nb] = lin.A.reshape(nb, nb)
            update["B"][:nb] = lin.B.reshape(nb, nw)
            update["K"][:nb] = lin.K_aw.reshape(nb, nu)
        for m, name in enumerate(("D", "C", "A", "B", "K")):
            for slots, matrices in (((k.CI_I_COLS, k.CI_F_D), mats), ((k.CI_I_COLS_UPDATE, k.CI_F_UPDATE), update)):
                entries = _nonzero_entries(matrices[name])
                ci[slots[0] + m] = tb.ints(None, [len(entries)] + [v for j, i, _ in entries for v in (j, i)])
                ci[slots[1] + m] = tb.floats(None, [value for _, _, value in entries])
        ci[k.CI_SAMPLED] = int(sampled)
        ci[k.CI_UPDATES] = int(updates)
        ci[k.CI_NB] = nb
        ci[k.CI_DELAY] = int(lin.delay)
        tb.floats(k.CI_F_UMAX, lin.u_max)
        # each pair's rows of A without their zero coefficients, the Euler row of the initial-step rule, the error
        # estimates, the dense output's rows: DOP853's, and for a sampled controller Verner's 7(6) (set_pair);
        # use_pair points CI_I_TABLEAU, CI_F_TAB_C and CI_PAIR at one of them
        self._pair_tables = {}
        for pair in (INTEGRATOR, VERNER76) if sampled else (INTEGRATOR,):
            if pair == VERNER76:
                A_rows, nodes, error, dense = _verner.verner76_rows()
                A, estimates = np.array(A_rows), (error, ())
            else:
                A, nodes, estimates, dense = np.array(_dop.A, dtype=float), list(_dop.C), (_dop.E5, _dop.E3), _dop.D
            rows = [[(j, A[r, j]) for j in range(r) if A[r, j] != 0.0] for r in range(A.shape[0])] + [[(0, 1.0)]]
            rows += [[(j, float(v)) for j, v in enumerate(E) if v != 0.0] for E in estimates]
            rows += [[(j, float(v)) for j, v in enumerate(row) if v != 0.0] for row in dense]
            assert len(rows) == k.TAB_ROWS
            index = tb.ints(None, [0] * (2 * len(rows)))
            for r, entries in enumerate(rows):
                ci[index + 2 * r] = tb.ints(None, [len(entries)] + [j for j, _ in entries])
                ci[index + 2 * r + 1] = tb.floats(None, [a for _, a in entries])
            self._pair_tables[pair] = (index, tb.floats(None, list(nodes) + [1.0]),
                                       k.PAIR_VERNER76 if pair == VERNER76 else k.PAIR_DOP853)
        first = VERNER76 if self.pair == VERNER76 and sampled else INTEGRATOR
        ci[k.CI_I_TABLEAU], ci[k.CI_F_TAB_C], ci[k.CI_PAIR] = self._pair_tables[first]
        # event witnesses (kernel_event); the modal ones are packed again at every segment (refresh_events)
        records, self._modal_events = [], []
        for event, (code, indices, floats) in zip(events_objects, events):
            nnz = len(indices) - 1 if code == k.EVENT_AFFINE else len(indices)
            offset = tb.floats(None, floats)
            records += [code, nnz, tb.ints(None, indices), offset, event_flags(event)]
            if code in MODAL_EVENTS:
                self._modal_events.append((event, offset, len(floats)))
        tb.ints(k.CI_I_EVENTS, [len(events)] + records)
        # work arrays
        for slot, size in ((k.CI_W_Y, nx), (k.CI_W_F, nx), (k.CI_W_YOLD, nx), (k.CI_W_K, 16 * nx),
                           (k.CI_W_DENSE, 7 * nx), (k.CI_W_X, nx), (k.CI_W_FAILX, nx), (k.CI_W_OUT, nx),
                           (k.CI_W_M, dof * dof), (k.CI_W_H, dof), (k.CI_W_L, nf_max * nf_max),
                           (k.CI_W_B, nf_max), (k.CI_W_QDD, dof), (k.CI_W_U, nu), (k.CI_W_USAT, nu),
                           (k.CI_W_BUS, nch), (k.CI_W_WIN, nw), (k.CI_W_SCR, 2 * nx),
                           (k.CI_W_LINV, nf_max * nf_max), (k.CI_W_SIGNS, len(events)), (k.CI_W_APPLIED, dof),
                           (k.CI_W_ELEMENT, max([e[3] for e in elements], default=0)), (k.CI_W_ADDED, dof),
                           (k.CI_W_LU, (nf_max * nf_max + nf_max) if dynamic else 0), (k.CI_W_PROBE, nx)):
            tb.work(slot, size)
        from ..plant import SINGULAR_PIVOT_RATIO

        cf[k.CF_PIVOT_RATIO] = SINGULAR_PIVOT_RATIO
        cf[k.CF_L2] = pt["L2"]
        self.CI = np.array(ci, dtype=np.int64)
        self.CF = tb.float_table()
        self.W = np.zeros(tb.w)
        self.IW = np.zeros(k.IW_SIZE, dtype=np.int64)
        self.set_step_control(STEP_CONTROL)
        self.nx = nx

    def set_step_control(self, control):
        """(safety, min factor, max factor, PI beta) of the step-size rule (see :data:`STEP_CONTROL`)."""
        k = self.kernel
        self.CF[[k.CF_SAFETY, k.CF_MIN_FACTOR, k.CF_MAX_FACTOR, k.CF_BETA]] = np.asarray(control, dtype=float)

    def _view(self, slot, size=None):
        o = int(self.CI[slot])
        return self.W[o : o + (self.nx if size is None else size)]

    # ------------------------------------------------------------------ pieces
    def _call(self, mode, S, grid, ngrid, out, t_arg, n_arg) -> int:
        """The kernel in ``mode`` (S, grid, out: data pointers)."""
        k = self.kernel
        return int(k.kernel(mode, *self._args, S, grid, int(ngrid), out, float(t_arg), int(n_arg), k.rhs_address))

    def updates_in_kernel(self, events=()) -> bool:
        """Whether a sampled controller's updates can run in the kernel with these events: the controller is the
        kernel's LinearController itself, its sensors have kernel kinds and are ideal (quantization and seeded
        noise are applied in Python: LinearController.measured), and no event acts after an update in a way the
        kernel cannot see (:func:`acts_after_jumps`).  Otherwise the kernel returns at every sample instant and
        Python updates the controller (the stepping mechanism: advance to t_k with the inputs held)."""
        lin = self.linear
        if lin is None or lin.sample_time is None or lin is not self.controller or not self.kernel_updates:
            return False
        packers = sensor_packers()
        try:
            for sensor in lin.sensors:
                if type(sensor) not in packers:
                    return False
                packers[type(sensor)](sensor, self.kernel, self.dof)
        except UnsupportedByKernel:
            return False
        return not any(acts_after_jumps(e) for e in events)

    def sync_modes(self) -> None:
        """Write the drives' discrete modes (a stick-slip leadscrew's lock state and direction, a friction screw's
        mode and direction, a rigid stop's hold of its axis) into the kernel's axis records: the equations and
        witnesses the kernel evaluates read them there."""
        if not self._mode_axes:
            return
        k = self.kernel
        fa = int(self.CI[k.CI_F_AXES])
        for a, drive, stops in self._mode_axes:
            o = fa + a * k.AXIS_FREC
            self.CF[o + 4] = lock_state(drive)
            self.CF[o + 5] = float(drive.direction)
            self.CF[o + 6] = 1.0 if stops is not None and stops.resting is not None else 0.0

    def refresh_events(self) -> None:
        """Pack the modal events' floats again (:data:`MODAL_EVENTS`: which contact is on, the stop r rests on,
        a friction screw's mode): their witnesses in the kernel see the modes the last event left."""
        for event, offset, size in self._modal_events:
            floats = kernel_event(event)[2]
            self.CF[offset : offset + size] = floats

    def select_modes(self, t: float, x) -> None:
        """Let a friction screw without a mode yet choose it from the state, as its equation does on the reference
        path (the plant's ``axis_equations`` with the Python controller's inputs)."""
        if any(drive.mode is None for drive in self._friction):
            d = self.dof
            q, qd = np.asarray(x[:d], dtype=float), np.asarray(x[d : 2 * d], dtype=float)
            self.plant.axis_equations(t, q, qd, self.inputs(t, np.asarray(x, dtype=float)))

    def evaluate(self, t: float, x, repeat: int = 1):
        """(RHS_* code, derivative) at (t, x) from the kernel (``repeat`` > 1: that many evaluations, for
        benchmarks), in the drives' current modes."""
        if self._friction:
            self.select_modes(t, x)
        self.sync_modes()
        buf = np.empty(2 * self.nx)
        buf[: self.nx] = x
        sp = self._spare_ptr
        code = self._call(self.kernel.MODE_RHS, sp, sp, 0, buf.ctypes.data, t, repeat)
        return code, buf[self.nx :]

    def prepare_evaluation(self, t: float, x) -> None:
        """What :meth:`evaluate` does before its kernel call (a friction screw's mode chosen, the drives' modes
        written), for a compiled caller that evaluates through :meth:`call_table`."""
        if self._friction:
            self.select_modes(t, x)
        self.sync_modes()

    def call_table(self) -> np.ndarray:
        """int64 [kernel address, W, IW, CF, CI, spare addresses, right-hand side address, offset of sat(u) in W,
        nu]: what a compiled caller needs to evaluate the right-hand side through the kernel's address as
        :meth:`evaluate` does (MODE_RHS; flexarm.stepping's readout), valid until the next :meth:`set_events`."""
        table = self._table
        if table is None or table[0] is not self._args:
            k = self.kernel
            values = [ctypes.cast(k.kernel, ctypes.c_void_p).value, *self._args, self._spare_ptr, k.rhs_address,
                      int(self.CI[k.CI_W_USAT]), int(self.CI[k.CI_NU])]
            table = self._table = (self._args, np.array(values, dtype=np.int64))
        return table[1]

    def rhs(self, t: float, x) -> np.ndarray:
        """Closed-loop state derivative (for checks and benchmarks; Python-callable, one call per state)."""
        code, out = self.evaluate(t, x)
        if code != self.kernel.RHS_OK:
            out[:] = np.nan
        return out

    def derivative(self, t: float, x) -> np.ndarray:
        """ẋ = F(t, x) like :meth:`flexarm.simulator.ClosedLoop.derivative` (same exceptions), compiled.

        For SciPy's solvers stepping over the compiled right-hand side (``simulate(..., closed_loop=self)``).
        """
        self.rhs_evaluations += 1
        x = np.asarray(x, dtype=float)
        code, out = self.evaluate(t, x)
        if code == 0:
            return out
        raise self.failure(code, t, x)

    def failure(self, code: int, t: float, x) -> Exception:
        """The exception :meth:`flexarm.simulator.ClosedLoop.derivative` raises for the failed check ``code``
        (RHS_*) at (t, x): the same classes and messages, so both paths name a failure alike."""
        from ..plant import condition_number
        from ..failures import (NoBeamError, NonFiniteModelError, NonFiniteStateError, SingularMassMatrixError,
                                failure_messages)

        k = self.kernel
        if code == k.RHS_NONFINITE_STATE:
            return NonFiniteStateError(failure_messages.non_finite_state)
        if code == k.RHS_NO_BEAM:
            return NoBeamError(failure_messages.no_beam(x[0]))
        if code == k.RHS_NONFINITE_INPUTS:
            return NonFiniteStateError(failure_messages.non_finite_inputs(t))
        if code == k.RHS_NONFINITE_MASS:
            return NonFiniteModelError(failure_messages.non_finite_mass(t, x[0]))
        if code == k.RHS_NONFINITE_FORCES:
            return NonFiniteModelError(failure_messages.non_finite_forces(t))
        if code == k.RHS_SINGULAR:
            d = self.dof
            try:
                if self.plant.checks_telescoping_geometry:  # an arm (ArmPlant): the block its drives leave free
                    kappa = float(self.plant.free_block_condition(t, x[:d], x[d : 2 * d], self.inputs(t, x)))
                else:  # a plant of the protocol alone (the two masses): every coordinate is free
                    kappa = condition_number(np.asarray(self.plant.mass_matrix(x[:d]), dtype=float))
            except (ArithmeticError, ValueError):
                kappa = np.inf
            where = tuple(zip(self.plant.coordinate_labels[:2], x[:2], self.plant.coordinate_units[:2]))
            return SingularMassMatrixError(failure_messages.singular_mass(kappa, t, where), kappa)
        return NonFiniteStateError(failure_messages.non_finite_derivative(t))

    def inputs(self, t, x) -> np.ndarray:
        """Controller inputs u (N, N·m, N·m) at (t, x), from the Python controller."""
        d = self.dof
        return np.asarray(self.controller.output(t, x[:d], x[d : 2 * d], x[2 * d :]), dtype=float)

    def derived(self, t, X):
        """Inputs (m, nu), raw energy terms (m, len(ENERGY_TERMS)) and tip deflections (m, ntip) per sample (None
        for a plant without a tip)."""
        k = self.kernel
        X = np.ascontiguousarray(X, dtype=float)
        t = np.ascontiguousarray(t, dtype=float)
        m = X.shape[0]
        if X.shape != (m, self.nx) or t.shape != (m,):
            raise ValueError(f"samples of shape {X.shape} and times {t.shape}: expected ({m}, {self.nx}) and ({m},)")
        nu, ne, nt = (int(self.CI[s]) for s in (k.CI_NU, k.CI_NENERGY, k.CI_NTIP))
        out = np.empty(max(m * (nu + ne + nt), 1))
        self._call(k.MODE_DERIVED, X.ctypes.data, t.ctypes.data, m, out.ctypes.data, 0.0, m)
        U, E = out[: m * nu].reshape(m, nu), out[m * nu : m * (nu + ne)].reshape(m, ne)
        if nt:
            T = out[m * (nu + ne) : m * (nu + ne + nt)].reshape(m, nt)
        elif self.plant.checks_telescoping_geometry:  # an arm's tip that is not linear in q (case 1): the model's
            T = np.asarray(self.plant.model.tip_deflections(X[:, : self.dof]), dtype=float).reshape(m, 2)
        else:  # a plant without a tip (the two-mass model): no tip columns, as on the reference path
            T = None
        return U, E, T

    def energy_columns(self, E, X) -> dict:
        """The energy columns of :meth:`flexarm.plant.FlexibleArm.energies` (J) from the raw generated terms ``E``
        (one row per sample, :meth:`derived`) and, for the force elements' potentials (``element.energy``: an end
        stop's ½ k δ²), the samples ``X``."""
        plant = self.plant
        out = plant.combine_energies(E.T)
        d = self.dof
        for element in plant.force_elements:
            # an element's energies of all samples at once (ForceElement.energy_series: energy() per sample unless
            # the element vectorises it; the modal damping's zeros: one call per sample was 7 ms of a 10 s run at
            # 1 kHz output, about 7 % of an identification run)
            e = np.asarray(element.energy_series(X[:, :d], X[:, d : 2 * d]), dtype=float)
            out[element.name] = e
            out["total"] = out["total"] + e
        return out

    def attach(self, S, grid) -> None:
        """Use the sample matrix S (m, nx) and the grid (m,) in the following integration calls."""
        if S.shape != (grid.size, self.nx) or not (S.flags.c_contiguous and grid.flags.c_contiguous):
            raise ValueError("samples and grid must be C-contiguous, of shapes (m, nx) and (m,)")
        self._S, self._grid = S, grid  # keep them alive while the kernel writes into them
        self._run = (S.ctypes.data, grid.ctypes.data, grid.size)

    def advance(self, t_stop: float, budget: int) -> int:
        """Integrate (the kernel's MODE_ADVANCE) until t_stop, an event or ``budget`` evaluations."""
        S, grid, ngrid = self._run
        return self._call(self.kernel.MODE_ADVANCE, S, grid, ngrid, self._spare_ptr, t_stop, budget)

    def sample_until(self, t_limit: float) -> None:
        """Write the grid samples up to t_limit from the dense output of the last accepted step."""
        S, grid, ngrid = self._run
        self._call(self.kernel.MODE_SAMPLE, S, grid, ngrid, self._spare_ptr, t_limit, 0)

    def dense(self, t: float) -> np.ndarray:
        """Dense output of the last accepted step at time t (s)."""
        out = np.empty(self.nx)
        sp = self._spare_ptr
        self._call(self.kernel.MODE_DENSE, sp, sp, 0, out.ctypes.data, t, 0)
        return out
