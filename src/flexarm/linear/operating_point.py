"""Operating points of the closed loop: the flexible coordinates at equilibrium, the input that holds the arm,
and the controller state that gives it.

Every physical effect is counted once, the plant's force elements (``plant.force_elements``: structural
damping, elastic end stops) included: :func:`generalized_force` is the one generalized force of the arm and
its elements that the equilibrium, the holding input and the flexible matrices' Jacobians are taken of (the
force the simulator integrates, :meth:`flexarm.plant.FlexibleArm.solve`, without the drives).  E.g. an arm
held against an elastic end stop gets the holding input that balances the stop's k·δ.

One place computes the holding input (:func:`holding_input`: each drive answers for itself what holds its axis,
:meth:`flexarm.drives.Drive.holding_input`), so the stability maps, the controllers' design and the shapers'
start from the same operating point; each controller answers for itself which of its states gives that input
(:meth:`flexarm.controllers.Controller.holding_state`).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError, check_array, format_value
from ..plant_protocol import ArmPlant
from .linearize import force_element_linear_model, plant_jacobian_module
from .statics import generalized_force  # (its module: the statics a run reads without the Jacobians)

__all__ = ["generalized_force", "flexible_matrices", "steady_equilibrium", "holding_input", "holding_state",
           "holding_controller_state"]


def check_protrusion(plant, r, name: str) -> None:
    """Refuse an operating point's protruding length ``r`` (m) outside (0, arm.L2] of a telescoping ``plant``
    (``checks_telescoping_geometry``); ``name`` says what r is, for the message.  Another plant's first coordinate
    must be > 0, as before.

    Parameters
    ----------
    plant : Plant
        The plant the operating point is of.
    r : float
        The first coordinate of the operating point (r, m, of the arm).
    name : str
        How the caller gave r (``"rigid r"``).

    Raises
    ------
    flexarm.errors.ParameterError
        Naming ``name``, r and the range (at r = 0 the beam model is singular; beyond L2 the inside part of beam 2
        would have a negative length).
    """
    r = float(r)
    if not plant.checks_telescoping_geometry:
        if not r > 0.0:
            raise ParameterError(f"{name} = {format_value(r)} m is out of range: must be > 0 (the beam model is "
                                 "singular at r = 0)")
        return
    L2 = float(plant.arm.L2)
    if not 0.0 < r <= L2:
        raise ParameterError(f"{name} = {format_value(r)} m is out of range: must be > 0 and <= arm.L2 = {L2:g} m "
                             "(the protruding length of beam 2: the beam model is singular at r = 0, and beyond L2 "
                             "the inside part of beam 2 would have a negative length)")


def flexible_matrices(plant: ArmPlant, q, qd, qdd=None, t: float = 0.0,
                      element_damping: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M_ff, G, K) of the flexible coordinates at (t, q, q̇, q̈), exact: M_ff δq̈_f + G δq̇_f + K δq_f = 0.

    K = −[∂f/∂q − ∂(M a)/∂q]_ff and G = −[∂f/∂q̇]_ff of the generalized force of :func:`generalized_force`:
    the generated Jacobians of the arm's own forces (bending, axial-force stiffening, spin softening;
    gyroscopic and sliding terms) plus each force element's own ``jacobians(t, q, qd)`` (the modal damping's
    C(r) in G; an element's stiffness on the flexible coordinates in K).

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
    q, qd : array_like, shape (dof,)
        Coordinates (m, rad) and rates (m/s, rad/s).
    qdd : array_like, shape (dof,), optional
        Accelerations (m/s², rad/s²); default zero (steady motion).
    t : float
        Time, s.
    element_damping : bool
        Whether G includes the force elements' ∂Q/∂q̇ (their damping).  False gives the undamped problem
        whose natural frequencies and mode shapes :func:`flexarm.analysis.modal.modal_analysis` reports; the
        arm's own gyroscopic and sliding terms stay in G either way.

    Returns
    -------
    M_ff, G, K : numpy.ndarray, shape (dof − 3, dof − 3)
        kg, kg/s (N·s/m) and N/m blocks of the modal coordinates (m).
    """
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    a = np.zeros(plant.dof) if qdd is None else np.asarray(qdd, dtype=float)
    flex = np.arange(3, plant.dof)
    jac = plant_jacobian_module(plant)
    p, w = plant.param_values, plant.force_weights
    ql, qdl = q.tolist(), qd.tolist()
    dh = jac.inertial_jacobians(ql, qdl, p)
    dF = jac.force_jacobians(ql, qdl, p)
    df_dq = dh[0] + np.tensordot(w, dF[:, 0], axes=1)
    df_dqd = dh[1] + np.tensordot(w, dF[:, 1], axes=1)
    if plant.force_elements:  # each element's own linear model (linear/linearize.py, the same as the plant's A)
        _, dQ_dq, dQ_dqd = force_element_linear_model(plant, t, q, qd)
        df_dq = df_dq + dQ_dq
        if element_damping:
            df_dqd = df_dqd + dQ_dqd
    dMa = jac.mass_acceleration_jacobian(ql, a.tolist(), p)
    ix = np.ix_(flex, flex)
    M = plant.mass_matrix(q)[ix]
    return M, -df_dqd[ix], -(df_dq - dMa)[ix]


def steady_equilibrium(plant: ArmPlant, rigid, rigid_rates=(0.0, 0.0, 0.0), t: float = 0.0) -> np.ndarray:
    """Coordinates with the rigid part ``rigid`` and the flexible part in equilibrium on the steady motion.

    The flexible coordinates are at rest (q̇_f = 0, q̈_f = 0) while the rigid ones move at the constant
    ``rigid_rates`` (m/s, rad/s): centrifugal and gravity loads balance the (stiffened) elastic forces and
    whatever the force elements put on the flexible coordinates (:func:`generalized_force`).
    The flexible forces are affine in q_f there, so Newton's method converges in one step; two are taken.
    """
    q = np.zeros(plant.dof)
    q[:3] = rigid
    qd = np.zeros(plant.dof)
    qd[:3] = rigid_rates
    flex = np.arange(3, plant.dof)
    for _ in range(2):
        if flex.size == 0:
            break
        _, _, K = flexible_matrices(plant, q, qd, t=t)
        residual = generalized_force(plant, q, qd, t)[flex]
        q[flex] += np.linalg.solve(K, residual)
    return q


def holding_input(plant: ArmPlant, q, qd, t: float = 0.0) -> np.ndarray:
    """The inputs u (N, N·m, N·m) that hold the rigid axes at (q, q̇) on a steady motion: what each axis' drive
    needs against the generalized force the arm and its force elements put on its coordinate
    (:func:`generalized_force`; zero for a leadscrew, which holds by itself; the static force, negated, of a
    back-drivable axis: on a free r resting against an elastic end stop, the stop's k·δ is part of it)."""
    f = generalized_force(plant, q, qd, t)
    return np.array([drive.holding_input(f[k]) for k, drive in enumerate(plant.axis_drives)])


def holding_state(plant: ArmPlant, controller, rigid, rates=(0.0, 0.0, 0.0)):
    """The operating point (q, q̇, z) at which the closed loop holds the arm at ``rigid``.

    The joints at ``rigid`` on the steady ``rates``, the flexible coordinates at their (steady) static
    equilibrium and the controller's states that give exactly the holding input there
    (:meth:`flexarm.controllers.Controller.holding_state`: for the report's servo its integrators, zero for a
    leadscrew axis, the static generalized force for a free one): the equilibrium that
    ``linearize_closed_loop`` is to be given.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
        The arm.
    controller : flexarm.controllers.Controller
        The controller that holds it.
    rigid : sequence of 3 floats
        The joints r (m), θ, φ (rad).
    rates : sequence of 3 floats
        Steady joint rates ṙ (m/s), θ̇, φ̇ (rad/s); default at rest.

    Returns
    -------
    q : numpy.ndarray, shape (plant.dof,)
        Coordinates: the joints, then the modal coordinates at equilibrium (m).
    qd : numpy.ndarray, shape (plant.dof,)
        Rates: ``rates``, then zeros.
    z : numpy.ndarray, shape (controller.n_states,)
        Controller states (the servo's integrators, m·s and rad·s).

    Raises
    ------
    flexarm.errors.ParameterError
        If ``rigid`` or ``rates`` is not 3 finite numbers, or r is outside (0, arm.L2].
    """
    rigid = check_array("rigid", rigid, 3, what="the joints r (m), θ, φ (rad)")
    # (r = 0 was a ZeroDivisionError in the generated Jacobians, r < 0 a result, r beyond L2 a result too)
    check_protrusion(plant, rigid[0], "rigid r")
    rates = check_array("rates", rates, 3, what="the steady joint rates ṙ (m/s), θ̇, φ̇ (rad/s)")
    q = steady_equilibrium(plant, rigid, rates)
    qd = np.zeros(plant.dof)
    qd[:3] = rates
    z = controller.holding_state(q, qd, holding_input(plant, q, qd))
    return q, qd, z


def holding_controller_state(controller, plant, q, u_hold) -> np.ndarray:
    """Controller state that makes ``controller`` output ``u_hold`` at (q, 0) with the goal as reference
    (:meth:`flexarm.controllers.Controller.holding_state`)."""
    return controller.holding_state(np.asarray(q, dtype=float), np.zeros(plant.dof), np.asarray(u_hold, dtype=float))
