"""Static equilibrium of the flexible coordinates for given rigid coordinates."""

from __future__ import annotations

import numpy as np

from ..linear.statics import static_equilibrium


def static_deflection(plant, rigid, u=None) -> np.ndarray:
    """Coordinates q with the given rigid part (r, θ, φ) and the flexible part in static equilibrium.

    The one static equilibrium of the arm at rest, :func:`flexarm.linear.statics.static_equilibrium` (gravity
    load minus stiffness, including the axial-force stiffening of the selected options, and the force elements;
    NaN where none is found to rounding).

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
    rigid : sequence of 3 floats
        r (m), θ (rad), φ (rad).
    u : sequence of 3 floats, optional
        Inputs; they act on the rigid axes only and do not change the flexible equilibrium (not used).

    Returns
    -------
    numpy.ndarray, shape (dof,)
    """
    return static_equilibrium(plant, rigid)
