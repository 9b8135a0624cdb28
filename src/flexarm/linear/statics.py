"""The arm's generalized force and its static equilibrium at rest, without the generated Jacobians.

:func:`generalized_force` is the one generalized force of the arm and its force elements (the force the
simulator integrates, without the drives) that every operating point is taken of
(:mod:`flexarm.linear.operating_point` re-exports it).  :func:`static_equilibrium` solves the flexible
coordinates' equilibrium at rest from that force alone, so that a run can read the static sag of its goal
(:func:`flexarm.runner.goal_warnings`) without loading the Jacobians and python-control, which a plain run
never needs (importing them costs more than a second; the equilibrium itself well under a millisecond).
"""

from __future__ import annotations

import numpy as np

from ..elements.base import summed_force

__all__ = ["generalized_force", "static_equilibrium"]


def generalized_force(plant, q, qd, t: float = 0.0) -> np.ndarray:
    """The generalized force f(q, q̇) of the arm and its force elements at (t, q, q̇), without the inputs.

    The right-hand side of M q̈ = f + u of the unconstrained equations: the generated model's forces
    (:meth:`flexarm.plant.FlexibleArm.forces`) plus each force element's ``generalized_force(t, q, qd)``
    (an engaged end stop's −k δ − c δ̇ on r, the modal damping's −C q̇_f), as the simulator adds them.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
        The arm.
    q, qd : array_like, shape (dof,)
        Coordinates (m, rad) and rates (m/s, rad/s).
    t : float
        Time, s (for time-dependent elements).

    Returns
    -------
    numpy.ndarray, shape (dof,)
        N for r and the modal coordinates, N·m for θ and φ.
    """
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    f = plant.forces(q, qd)
    if plant.force_elements:
        f = f + summed_force(plant.force_elements, t, q, qd, plant.dof)
    return f


def static_equilibrium(plant, rigid, t: float = 0.0) -> np.ndarray:
    """The coordinates with the joints at ``rigid``, at rest, and the flexible part in static equilibrium.

    At rest the flexible rows of :func:`generalized_force` are affine in the flexible coordinates q_f (the
    bending force is linear in them, the loads of gravity and the axial force's stiffening at rest constant
    or linear): their stiffness −∂f_f/∂q_f is the difference over a step of each flexible coordinate, exact
    to rounding, so the Newton step from q_f = 0 lands on the equilibrium and a second one removes the
    rounding.  The same point as :func:`flexarm.linear.operating_point.steady_equilibrium` at zero rates (which
    takes the stiffness from the generated Jacobians), to rounding, with 2 + (dof − 3) evaluations of the force
    and no Jacobians.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
        The arm.
    rigid : sequence of 3 floats
        The joints r (m), θ, φ (rad).
    t : float
        Time, s (for time-dependent force elements).

    Returns
    -------
    numpy.ndarray, shape (plant.dof,)
        The joints, then the flexible coordinates at equilibrium (m); NaN where no equilibrium is found to
        rounding (a force that is not finite, or one so large against the stiffness that no step in double
        precision resolves the stiffness: absurd inputs).

    Raises
    ------
    numpy.linalg.LinAlgError
        The flexible stiffness is singular at ``rigid`` (no unique equilibrium).
    """
    q = np.zeros(plant.dof)
    q[:3] = rigid
    qd = np.zeros(plant.dof)
    flex = np.arange(3, plant.dof)
    if flex.size == 0:
        return q
    f0 = generalized_force(plant, q, qd, t)[flex]
    # A difference over a step h carries the force's rounding, ~eps·|f0|/h against the stiffness K: with
    # f0 = K q_f that is eps·|q_f|/h relative, so the step must be at least the deflection found.  A unit step
    # (m) is that for every arm whose modal coordinates stay below 1 m (one pass); a larger deflection is
    # solved again with the step it had.
    step = 1.0
    for _ in range(4):
        K = np.empty((flex.size, flex.size))
        for k, j in enumerate(flex):
            probe = q.copy()
            probe[flex] = 0.0
            probe[j] = step
            K[:, k] = (f0 - generalized_force(plant, probe, qd, t)[flex]) / step
        q[flex] = np.linalg.solve(K, f0)
        q[flex] += np.linalg.solve(K, generalized_force(plant, q, qd, t)[flex])
        size = float(np.max(np.abs(q[flex])))
        if not size > step:  # (NaN too: judged below)
            break
        step = size
    # the equilibrium is one only if the force vanishes there to its rounding; else (a stiffness lost in the
    # rounding of a force too large for it) there is none to report
    residual = generalized_force(plant, q, qd, t)[flex]
    if not float(np.max(np.abs(residual))) <= 1e-9 * float(np.max(np.abs(f0))):
        q[flex] = np.nan
    return q
