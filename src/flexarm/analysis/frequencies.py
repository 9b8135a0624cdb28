"""Natural frequencies of the flexible motion about a given rigid motion.

With the rigid coordinates held at (q, q̇) (e.g. locked axes, or a steady spin), the flexible coordinates
obey, to first order about their equilibrium, M_ff q̈_f + G q̇_f + K_ff q_f = 0 with
K_ff = −∂f_f/∂q_f (bending, axial-force stiffening, spin softening) and G = −∂f_f/∂q̇_f (gyroscopic).
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

from .static import static_deflection


def flexible_stiffness(plant, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M_ff, K_ff, G) of the flexible coordinates at (q, q̇) (kg, N/m, kg/s blocks), from the exact
    generated Jacobians of the arm and its force elements (:func:`flexarm.linear.operating_point.flexible_matrices`,
    steady motion: q̈ = 0; G includes the structural damping, which the undamped frequencies below do not use)."""
    from ..linear.operating_point import flexible_matrices

    M, G, K = flexible_matrices(plant, q, qd)
    return M, K, G


def natural_frequencies(plant, rigid, rigid_rates=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Undamped natural frequencies (rad/s, ascending) of the flexible motion about its static equilibrium.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
    rigid : sequence of 3 floats
        r (m), θ (rad), φ (rad), held fixed.
    rigid_rates : sequence of 3 floats
        ṙ (m/s), θ̇ (rad/s), φ̇ (rad/s) of a steady rigid motion (e.g. a constant spin φ̇).

    Gyroscopic coupling is left out (it vanishes for the spin about the vertical with the arm horizontal);
    :func:`flexarm.analysis.modal.modal_analysis` keeps it and gives the mode shapes.
    """
    q = static_deflection(plant, rigid)
    qd = np.zeros(plant.dof)
    qd[:3] = rigid_rates
    M, K, _ = flexible_stiffness(plant, q, qd)
    w2 = linalg.eigh(K, M, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0.0, None))
