"""Static equilibrium of the flexible coordinates for given rigid coordinates."""

from __future__ import annotations

import numpy as np


def static_deflection(plant, rigid, u=None) -> np.ndarray:
    """Coordinates q with the given rigid part (r, θ, φ) and the flexible part in static equilibrium.

    At rest (q̇ = 0) the flexible equations are affine in the modal coordinates (gravity load minus
    stiffness, including the axial-force stiffening of the selected options), so one linear solve with the
    exact Jacobian of the generated forces gives the equilibrium.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
    rigid : sequence of 3 floats
        r (m), θ (rad), φ (rad).
    u : sequence of 3 floats, optional
        Inputs; they act on the rigid axes only and do not change the flexible equilibrium.

    Returns
    -------
    numpy.ndarray, shape (dof,)
    """
    q = np.zeros(plant.dof)
    q[:3] = rigid
    zero = np.zeros(plant.dof)
    flex = np.arange(3, plant.dof)
    if flex.size == 0:
        return q
    f0 = plant.forces(q, zero, u)[flex]
    # The forces are affine in the flexible coordinates at rest: columns of the stiffness by unit steps.
    K = np.empty((flex.size, flex.size))
    for col, k in enumerate(flex):
        dq = q.copy()
        dq[k] = 1.0
        K[:, col] = f0 - plant.forces(dq, zero, u)[flex]
    q[flex] = np.linalg.solve(K, f0)
    return q
