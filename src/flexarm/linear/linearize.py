"""Exact linearization of the arm and of the closed loop about any operating point.

The plant is ``M(q) q̈ = f(q, q̇) + B u`` with the axis drives of :class:`flexarm.plant.FlexibleArm`.  About an
operating point (q, q̇, u) — an equilibrium or any point of a trajectory — the state x = (q, q̇) obeys, to
first order, δẋ = A δx + B δu, with ẋ₀ = F(x₀, u₀) the (possibly non-zero) drift of the point itself.
A and B come from the symbolic Jacobians generated from the same derivation as the equations of motion
(``flexarm/generated/lin_n{n}.py``, see :mod:`flexarm.derivation.linear_codegen`), not from finite
differences.  The free coordinates F obey M_FF q̈_F = f_F − M_FC q̈_C, so

    M_FF δq̈_F = [∂f/∂q − ∂(M a)/∂q]_F δq + [∂f/∂q̇]_F δq̇ + B_F δu − M_FC δq̈_C,

where a is the full acceleration vector at the point (the ∂(M a)/∂q term matters away from equilibrium) and
δq̈_C the change of the driven accelerations.  f includes the generalized force Q of the plant's force
elements (``plant.force_elements``: structural damping, elastic end stops), and ∂f/∂q, ∂f/∂q̇ their
Jacobians, which each element gives for itself: ``element.jacobians(t, q, qd)`` → (∂Q/∂q, ∂Q/∂q̇), dof × dof
(a required part of the force-element protocol, :attr:`flexarm.plant.FlexibleArm.force_elements`; the modal
damping's ∂C/∂q is a central difference, exactly zero at rest, the end stops are piecewise linear — see
their docstrings).  A turning screw's axis moves with the elements' force on it by the drive's
``linear_mobility`` (the plant's ``AxisEquation.mobility``).  The axis drives:

``leadscrew`` axis, driven (turning: |u| at or above its lock threshold, or any u ≠ 0 at the report's 0)
    q̈_r = F_c/(m2 + mp), q̈_θ = T_c/D(r): δq̈_θ = δT_c/D − T_c D'(r)/D² δr; nothing else enters.
``leadscrew`` axis, locked
    rate and acceleration are zero (as the simulator does): its rows of A and its column of B are zero.
    With the report's lock threshold 0 the locked set {u = 0} has no interior: any input perturbation
    unlocks the axis, so a locked linearization is one-sided.  ``leadscrew="auto"`` (the plant's own
    :meth:`~flexarm.plant.FlexibleArm.axis_locked` at u) is the default of :func:`linearize_plant`;
    :func:`linearize_closed_loop` defaults to ``"driven"`` because the servo's output passes through zero
    only instantaneously (choose ``"auto"`` or ``"locked"`` for a non-zero threshold's dead zone).
``prescribed`` axis
    q̈ = a(t) is fixed: δq̈ = 0, δq̇ integrates to δq (a double zero eigenvalue: a perturbation of a
    prescribed coordinate is simply not corrected, exactly as in the nonlinear simulator).
``free`` axis
    its full Lagrange equation, coupled to everything.

State names are the result columns: ``r, theta, phi, q11, …, q21, …``, their rates ``r_dot, …`` and, for
the closed loop, the controller states ``z_r, z_theta, z_phi``.  Plant inputs ``F_c, T_c_theta,
T_c_phi`` (N, N·m, N·m); closed-loop inputs the references ``ref_r, ref_theta, ref_phi`` (m, rad, rad)
and input disturbances ``d_F_c, d_T_c_theta, d_T_c_phi`` added to the servo's output.  Outputs: every
state, the tip deflections ``tip_V, tip_W`` (m) and, for the closed loop, the control efforts.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from types import ModuleType

import control
import numpy as np

from ..controllers.base import ControllerJacobians, Reference  # noqa: F401  (ControllerJacobians: re-exported)
from ..controllers.linear import linear_controller_bus  # noqa: F401  (re-exported)
from ..elements.base import summed_force
from ..errors import ParameterError, check_array, check_real, format_value
from ..plant import INPUT_NAMES, RIGID_AXES
from ..plant_protocol import ArmPlant
from ..sensors import sensor_jacobian  # noqa: F401  (re-exported)

# ControllerJacobians, linear_controller_bus and sensor_jacobian live beside the controllers and sensors they
# describe (here, in the layer above, the controllers' exact Jacobians would have to import upward); they are
# importable from here as before.

LEADSCREW_MODES = ("auto", "driven", "locked")


def load_jacobians(n: int) -> ModuleType:
    """The generated exact-Jacobian module ``lin_n{n}`` of case 2 (shipped for n = 0..4, else derived once and
    cached next to the equations of motion in :func:`flexarm.provenance.version_folder`)."""
    from ..generated import load_jacobians as load

    return load(n)


def plant_jacobian_module(plant) -> ModuleType:
    """The generated exact Jacobians of the arm's structural model (``plant.model.jacobians()``,
    :class:`flexarm.models.protocol.StructuralModel`: case 2's ``lin_n{n}``, case 1's ``lin_c1_…``)."""
    return plant.model.jacobians()


def state_names(plant) -> list[str]:
    """Plant state names: coordinates (``r, theta, phi, q11, …``) then their rates (``r_dot, …``)."""
    labels = list(plant.coordinate_labels)
    return labels + [f"{name}_dot" for name in labels]


def tip_output_matrix(plant, q=None) -> np.ndarray:
    """Rows mapping the plant state to the tip deflections (tip_V, tip_W) in m, shape (2, 2·dof), linearized
    at the coordinates ``q`` (case 2's tip is linear in q; case 1's depends on r)."""
    C = np.zeros((2, 2 * plant.dof))
    C[:, : plant.dof] = plant.model.tip_deflection_matrix(q)
    return C


@dataclass
class PlantLinearization:
    """δẋ = A δx + B δu about (q, q̇, u) with x = (q, q̇); ``drift`` is ẋ at the point itself.

    Attributes
    ----------
    A : ndarray, shape (2·dof, 2·dof)
    B : ndarray, shape (2·dof, 3)
    drift : ndarray, shape (2·dof,)
        (q̇-rate, q̈) at the operating point (zero at an equilibrium), SI units.
    locked : ndarray of bool, shape (3,)
        Which rigid axes were treated as locked leadscrews.
    accelerations : ndarray, shape (dof,)
        q̈ at the operating point.
    """

    A: np.ndarray
    B: np.ndarray
    drift: np.ndarray
    locked: np.ndarray
    accelerations: np.ndarray
    state_names: list = field(default_factory=list)


def _locked_axes(plant: ArmPlant, u, leadscrew: str) -> np.ndarray:
    if leadscrew not in LEADSCREW_MODES:
        raise ParameterError(f"leadscrew = {leadscrew!r}: must be one of {', '.join(LEADSCREW_MODES)}")
    is_screw = np.array([drive.can_lock for drive in plant.axis_drives])
    if leadscrew == "auto":
        return plant.axis_locked(u)
    return is_screw & (leadscrew == "locked")


def force_element_linear_model(plant, t, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The plant's force elements at (t, q, q̇): their summed generalized force Q (dof,) and its Jacobians ∂Q/∂q,
    ∂Q/∂q̇ (dof × dof), each element's own ``jacobians(t, q, qd)`` (zeros without elements); N, N·m and their
    derivatives per m, rad, m/s, rad/s."""
    dof = plant.dof
    applied = summed_force(plant.force_elements, t, q, qd, dof)
    dQ_dq, dQ_dqd = np.zeros((dof, dof)), np.zeros((dof, dof))
    for element in plant.force_elements:
        Jq, Jqd = element.jacobians(t, q, qd)
        dQ_dq += Jq
        dQ_dqd += Jqd
    return applied, dQ_dq, dQ_dqd


def _dof(plant) -> int:
    """``plant.dof``, or a TypeError saying what to pass (a RunConfig given as the plant raised AttributeError)."""
    try:
        return plant.dof
    except AttributeError:
        raise TypeError(f"plant must be a Plant (flexarm.build_plant(config) makes one), not "
                        f"{type(plant).__name__}") from None


def _operating_point(plant, dof: int, q, qd) -> tuple[np.ndarray, np.ndarray]:
    """(q, q̇) as float arrays of ``dof`` finite numbers with r > 0, or a ParameterError naming the one refused (a
    NaN modal coordinate gave a matrix of NaNs, a 2-D q a broadcasting error from inside the controller).

    r beyond arm.L2 is linearized, as a run goes there (``solver.strict_geometry`` off: a warning of the validity
    record, not a stop) — the report's case 1 reaches 2.03 m on its 2 m beam, and the step-size analysis
    linearizes the points of its trajectory; an equilibrium to hold (:func:`holding_state`) must lie in (0, L2]."""
    q = check_array("q", q, dof, what=f"the operating point's {dof} coordinates, m and rad")
    qd = check_array("qd", qd, dof, what=f"the operating point's {dof} rates, m/s and rad/s")
    if not q[0] > 0.0:
        raise ParameterError(f"q[0] (r) = {format_value(float(q[0]))} m is out of range: must be > 0 (the beam model "
                             "is singular at r = 0)")
    return q, qd


def _require_regular(plant, q, M_ff) -> None:
    """Refuse an operating point whose mass matrix of the free coordinates is singular to working precision (its
    condition number at least 1/ε): no linear model exists there (``arm.mp = 1e300`` against the beam's modal masses
    of ~1 kg was numpy's LinAlgError traceback from the stability map), as a run stops there (validity.checks)."""
    condition = float(np.linalg.cond(M_ff)) if np.isfinite(M_ff).all() else float("inf")
    if not condition < 1.0 / np.finfo(float).eps:
        pose = ", ".join(f"{name} = {float(x):g}" for name, x in zip(list(plant.coordinate_labels)[:3], q[:3]))
        raise ParameterError(f"the mass matrix of the free coordinates at the operating point ({pose}) is singular to "
                             f"working precision (condition number {condition:.3g}, at least 1/ε = 4.5e+15): no "
                             "linear model exists there; a parameter is out of any physical range (flexarm config "
                             "shows them)")


def plant_jacobians(plant: ArmPlant, q, qd, u=(0.0, 0.0, 0.0), t: float = 0.0, leadscrew: str = "auto") -> PlantLinearization:
    """Exact Jacobians of the plant's state derivative (with its axis drives and force elements) at (t, q, q̇, u).

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
    q, qd : array_like, shape (dof,)
        Coordinates (m, rad) and rates (m/s, rad/s).
    u : array_like, shape (3,)
        Inputs F_c (N), T_c_theta (N·m), T_c_phi (N·m).
    t : float
        Time (s); only prescribed axes use it (their accelerations a(t)).
    leadscrew : {"auto", "driven", "locked"}
        Lock state of the leadscrew axes: as the plant decides from u (``auto``), or forced.
    """
    dof = _dof(plant)
    q, qd = _operating_point(plant, dof, q, qd)
    u = check_array("u", u, 3, what="the inputs F_c (N), T_c_theta, T_c_phi (N·m)")
    jac = plant_jacobian_module(plant)
    p = plant.param_values
    ql, qdl = q.tolist(), qd.tolist()
    w = plant.force_weights
    dh = jac.inertial_jacobians(ql, qdl, p)
    dF = jac.force_jacobians(ql, qdl, p)
    df_dq = dh[0] + np.tensordot(w, dF[:, 0], axes=1)
    df_dqd = dh[1] + np.tensordot(w, dF[:, 1], axes=1)
    f = plant.forces(q, qd, u)
    elements = bool(plant.force_elements)
    if elements:  # structural damping, end stops: each gives its force and its own linear model
        applied, dQ_dq, dQ_dqd = force_element_linear_model(plant, t, q, qd)
        f += applied
        df_dq += dQ_dq
        df_dqd += dQ_dqd
    locked = _locked_axes(plant, u, leadscrew)
    M = plant.mass_matrix(q)
    _require_regular(plant, q, M[np.ix_(plant.free_coordinates, plant.free_coordinates)])

    # accelerations of the driven axes and their derivatives
    a = np.zeros(dof)
    da_dq = np.zeros((dof, dof))
    da_dqd = np.zeros((dof, dof))
    da_du = np.zeros((dof, 3))
    rate_gain = np.ones(dof)
    for k, drive in enumerate(plant.axis_drives):  # each drive gives its own part of the axis equation
        model = drive.linear_model(t, q, u[k], bool(locked[k]))
        if model is not None:
            a[k], da_dq[k, 0], da_du[k, k], rate_gain[k] = model
            if elements:  # a turning screw moves with the elements' force on its axis (as the plant's does)
                mobility, dmobility_dr = drive.linear_mobility(t, q, u[k], bool(locked[k]))
                a[k] += mobility * applied[k]
                da_dq[k] += mobility * dQ_dq[k]
                da_dq[k, 0] += dmobility_dr * applied[k]
                da_dqd[k] = mobility * dQ_dqd[k]
    F, C = plant.free_coordinates, plant.driven_coordinates
    M_ff = M[np.ix_(F, F)]
    M_fc = M[np.ix_(F, C)]
    a[F] = np.linalg.solve(M_ff, f[F] - M_fc @ a[C])
    dMa_dq = jac.mass_acceleration_jacobian(ql, a.tolist(), p)
    Bq = np.zeros((dof, 3))
    Bq[:3, :3] = np.eye(3)
    rhs_q = (df_dq - dMa_dq)[F] - M_fc @ da_dq[C]
    rhs_qd = df_dqd[F] - M_fc @ da_dqd[C] if elements else df_dqd[F]
    rhs_u = Bq[F] - M_fc @ da_du[C]
    sol = np.linalg.solve(M_ff, np.hstack([rhs_q, rhs_qd, rhs_u]))
    da_dq[F] = sol[:, :dof]
    da_dqd[F] = sol[:, dof : 2 * dof]
    da_du[F] = sol[:, 2 * dof :]
    A = np.zeros((2 * dof, 2 * dof))
    A[:dof, dof:] = np.diag(rate_gain)
    A[dof:, :dof] = da_dq
    A[dof:, dof:] = da_dqd
    B = np.vstack([np.zeros((dof, 3)), da_du])
    drift = np.concatenate([rate_gain * qd, a])
    return PlantLinearization(A=A, B=B, drift=drift, locked=locked, accelerations=a, state_names=state_names(plant))


def check_equilibrium(drift, names, tolerance: float | None) -> None:
    """Refuse an operating point whose drift ẋ₀ exceeds ``tolerance`` (the linear model leaves the drift out).

    Like Drake's ``Linearize(..., equilibrium_check_tolerance=...)``: ``None`` skips the check (a point of a
    trajectory is linearized on purpose); otherwise every component of ẋ₀ must satisfy |ẋ₀ᵢ| ≤ tolerance, in
    the SI unit of its state per second (m/s or rad/s for a coordinate, m/s² or rad/s² for a rate).

    Raises
    ------
    ParameterError
        Naming the state with the largest drift, its value and the tolerance.
    """
    if tolerance is None:
        return
    tolerance = check_real("equilibrium_check_tolerance", tolerance, lo=0.0,
                           what="largest drift |ẋ₀| accepted at the operating point, SI units per second")
    drift = np.asarray(drift, dtype=float)
    worst = int(np.argmax(np.abs(drift)))
    if not np.abs(drift[worst]) <= tolerance:  # (NaN drift is refused too)
        raise ParameterError(
            f"the operating point is not an equilibrium: d({names[worst]})/dt = {drift[worst]:.6g} (SI units per "
            f"second) there, beyond equilibrium_check_tolerance = {tolerance:g} (the largest of the {drift.size} "
            f"state rates); pass the equilibrium (flexarm.holding_state gives it), or "
            f"equilibrium_check_tolerance=None to linearize a point of a trajectory")


def linearize_plant(plant: ArmPlant, q, qd, u=(0.0, 0.0, 0.0), t: float = 0.0, leadscrew: str = "auto",
                    equilibrium_check_tolerance: float | None = None) -> control.StateSpace:
    """The plant linearized about (q, q̇, u) as a named :class:`control.StateSpace`.

    States ``r, theta, phi, q11, …, r_dot, …``; inputs ``F_c, T_c_theta, T_c_phi``; outputs every state
    then ``tip_V, tip_W`` (m).  The drift ẋ₀ of a non-equilibrium point is not part of the system; get it
    from :func:`plant_jacobians`.  See the module docstring for the axis drives.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
        The arm (its model and parameters).
    q, qd : array_like, shape (dof,)
        The operating point: coordinates r (m), θ, φ (rad), q11 … (m), and their rates (m/s, rad/s).
    u : array_like, shape (3,)
        Inputs at the operating point: F_c (N), T_c_theta, T_c_phi (N·m).
    t : float
        Time of the operating point, s (for time-dependent forces; 0 otherwise).
    leadscrew : {"auto", "driven", "locked"}
        How a leadscrew axis is linearized: turning, held by its self-locking, or as the plant's own
        lock state at (q̇, u) decides ("auto").
    equilibrium_check_tolerance : float, optional
        If given, refuse (``ParameterError``) a point whose drift has a component larger than this (SI units of
        the state per second); default ``None``: no check, as in Drake.

    Returns
    -------
    control.StateSpace
        A = ∂ẋ/∂x (1/s and their products with the state units), B = ∂ẋ/∂u, C the states then the tip
        deflections (m), D = 0; named states, inputs and outputs (``P.state_labels``, ``P.input_labels``).
    """
    lin = plant_jacobians(plant, q, qd, u, t, leadscrew)
    check_equilibrium(lin.drift, lin.state_names, equilibrium_check_tolerance)
    nx = lin.A.shape[0]
    C = np.vstack([np.eye(nx), tip_output_matrix(plant, q)])
    D = np.zeros((C.shape[0], 3))
    return control.ss(lin.A, lin.B, C, D, states=lin.state_names, inputs=list(INPUT_NAMES),
                      outputs=lin.state_names + ["tip_V", "tip_W"], name="plant")


def controller_jacobians(controller, t, q, qd, z) -> ControllerJacobians:
    """Jacobians of a controller's output and state derivative: its own
    :meth:`~flexarm.controllers.Controller.linear_jacobians`.

    Exact for :class:`~flexarm.controllers.IntegralStateFeedback` and for a continuous
    :class:`~flexarm.controllers.LinearController` (linear in its bus; the sensors' own Jacobians, the
    reference inputs being the position channels ``ref_<axis>``; unsaturated); for any other
    :class:`~flexarm.controllers.Controller`, central differences (the plant part stays exact), and no
    reference input.
    """
    return controller.linear_jacobians(t, q, qd, z)


@dataclass
class ClosedLoopLinearization:
    """δẋ = A δx + B δw of the closed loop, x = (q, q̇, z), w = (references, input disturbances)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    drift: np.ndarray
    u: np.ndarray
    locked: np.ndarray
    state_names: list
    input_names: list
    output_names: list
    exact: bool


def _with_reference(controller, reference):
    if reference is None:
        return controller
    c = copy.copy(controller)
    c.reference = Reference(np.asarray(reference, dtype=float))
    return c


def closed_loop_jacobians(plant: ArmPlant, controller, q, qd, z=None, t: float = 0.0, reference=None,
                          leadscrew: str = "driven") -> ClosedLoopLinearization:
    """Exact Jacobians of the closed loop (plant + controller) at (t, q, q̇, z).

    Parameters
    ----------
    reference : sequence of 3 floats, optional
        References (r m, θ rad, φ rad) to use instead of the controller's own at time t.
    leadscrew : {"driven", "auto", "locked"}
        Lock state of the leadscrew axes (see the module docstring; default driven).
    """
    dof = _dof(plant)
    q, qd = _operating_point(plant, dof, q, qd)
    try:
        n_z = controller.n_states
    except AttributeError:
        raise TypeError(f"controller must be a Controller (flexarm.build_controller(config, plant) makes one), not "
                        f"{type(controller).__name__}") from None
    # (a z or a reference of the wrong size was broadcast: a short z gave a StateSpace of the wrong integrators)
    z = np.zeros(n_z) if z is None else check_array("z", z, n_z, what=f"the controller's {n_z} states")
    if reference is not None:
        reference = check_array("reference", reference, 3, what="the references r (m), θ, φ (rad)")
    check_real("t", t, what="time of the operating point, s", allow_inf=True)
    controller = _with_reference(controller, reference)
    u = np.asarray(controller.output(t, q, qd, z), dtype=float)
    zd = np.asarray(controller.state_derivative(t, q, qd, z), dtype=float)
    lin = plant_jacobians(plant, q, qd, u, t, leadscrew)
    cj = controller_jacobians(controller, t, q, qd, z)
    nx, nz = 2 * dof, controller.n_states
    nr = cj.Kr.shape[1]
    A = np.zeros((nx + nz, nx + nz))
    A[:nx, :nx] = lin.A + lin.B @ cj.Kx
    A[:nx, nx:] = lin.B @ cj.Kz
    A[nx:, :nx] = cj.Zx
    A[nx:, nx:] = cj.Zz
    B = np.zeros((nx + nz, nr + 3))
    B[:nx, :nr] = lin.B @ cj.Kr
    B[nx:, :nr] = cj.Zr
    B[:nx, nr:] = lin.B
    names = lin.state_names + list(controller.state_names)
    C = np.vstack([np.eye(nx + nz), np.hstack([tip_output_matrix(plant, q), np.zeros((2, nz))]),
                   np.hstack([cj.Kx, cj.Kz])])
    D = np.zeros((C.shape[0], nr + 3))
    D[nx + nz + 2 :, :nr] = cj.Kr
    D[nx + nz + 2 :, nr:] = np.eye(3)
    inputs = [f"ref_{a}" for a in RIGID_AXES][:nr] + [f"d_{name}" for name in INPUT_NAMES]
    outputs = names + ["tip_V", "tip_W"] + list(INPUT_NAMES)
    return ClosedLoopLinearization(A=A, B=B, C=C, D=D, drift=np.concatenate([lin.drift, zd]), u=u,
                                   locked=lin.locked, state_names=names, input_names=inputs,
                                   output_names=outputs, exact=cj.exact)


def linearize_closed_loop(plant: ArmPlant, controller, q, qd, z=None, t: float = 0.0, reference=None,
                          leadscrew: str = "driven",
                          equilibrium_check_tolerance: float | None = None) -> control.StateSpace:
    """The closed loop (plant + controller) linearized at (t, q, q̇, z) as a named :class:`control.StateSpace`.

    States ``r, …, q22_dot, z_r, z_theta, z_phi``; inputs ``ref_r, ref_theta, ref_phi`` (the servo's
    references; only for :class:`~flexarm.controllers.IntegralStateFeedback`) and ``d_F_c, d_T_c_theta,
    d_T_c_phi`` (input disturbances, N and N·m); outputs the states, ``tip_V, tip_W`` and the control efforts
    ``F_c, T_c_theta, T_c_phi``.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
        The arm.
    controller : flexarm.controllers.Controller
        The controller closing the loop (exact Jacobians for the report's servo and linear controllers,
        central differences for others).
    q, qd : array_like, shape (dof,)
        The operating point: coordinates (m, rad) and rates (m/s, rad/s); the caller passes the equilibrium
        (e.g. ``holding_state``).
    z : array_like, shape (controller.n_states,), optional
        The controller's states there (default zeros); for the servo, its integrators (m·s, rad·s).
    t : float
        Time of the operating point, s.
    reference : sequence of 3 floats, optional
        References (r m, θ rad, φ rad) to use instead of the controller's own at time ``t``.
    leadscrew : {"driven", "auto", "locked"}
        How a leadscrew axis is linearized (default "driven": the servo's output passes through zero only
        instantaneously).
    equilibrium_check_tolerance : float, optional
        If given, refuse (``ParameterError``) a point whose drift (plant and controller states) has a component
        larger than this, SI units of the state per second; default ``None``: no check, as in Drake.

    Returns
    -------
    control.StateSpace
        The closed loop's A, B, C, D with named states, inputs and outputs (SI units of each signal).
    """
    lin = closed_loop_jacobians(plant, controller, q, qd, z, t, reference, leadscrew)
    check_equilibrium(lin.drift, lin.state_names, equilibrium_check_tolerance)
    return control.ss(lin.A, lin.B, lin.C, lin.D, states=lin.state_names, inputs=lin.input_names,
                      outputs=lin.output_names, name="closed_loop")
