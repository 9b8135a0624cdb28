"""Case 2 of the report: beam 1 and the inside part of beam 2 rigid, the protruding part of beam 2 an
Euler–Bernoulli beam with n clamped–free assumed modes per transverse direction (docs/model.md)."""

from __future__ import annotations

import numpy as np

from ..generated import load_equations, load_jacobians
from ..modes import ClampedFreeModes
from ..labels import result_labels


class Case2Model:
    """The report's model (case 2) with ``n`` modes per direction (a :class:`~.protocol.StructuralModel`).

    Parameters
    ----------
    n : int
        Assumed (clamped–free) modes per transverse direction, V (in the plane of θ) and W.
    quadrature_points : int
        Gauss–Legendre points of the modal integrals.

    Attributes
    ----------
    eom : module
        The generated equations ``eom_n{n}`` (:func:`flexarm.generated.load_equations`).
    modes : flexarm.modes.ClampedFreeModes
        The shape functions Φ_i(ξ) of the protruding part, ξ = y/r.
    coordinate_labels : list of str
        Result names of the coordinates: r, theta, phi, q11 … q1n, q21 … q2n.
    """

    case = 2
    #: The tip deflections are linear in q (rows of :meth:`tip_deflection_matrix`, the same at every q).
    tip_is_linear = True

    def __init__(self, n: int, quadrature_points: int = 40):
        self.n = int(n)
        self.modes = ClampedFreeModes(self.n, quadrature_points)
        self.eom = load_equations(self.n)
        self.dof = self.eom.DOF
        self.coordinate_labels = result_labels(self.n)

    def constant_vector(self, arm) -> np.ndarray:
        """The constant vector ``p`` of the generated equations (order ``eom.PARAMETERS``): the arm's masses,
        lengths, mass per length, EI and g (SI), then the modal integrals, tip values Φ_i(1) and midpoint
        values Φ_i(1/2)."""
        values = {"m1": arm.m1, "mp": arm.mp, "L1": arm.L1, "L2": arm.L2, "mu": arm.mass_per_length,
                  "EI": arm.EI, "g": arm.g}
        tip = self.modes.tip_values()
        mid = self.modes.midpoint_values()
        for i in range(self.n):
            values[f"Pt{i + 1}"] = tip[i]
            values[f"Pm{i + 1}"] = mid[i]
        for name, (power, factors) in self.eom.INTEGRALS.items():
            values[name] = self.modes.integral(power, tuple(tuple(f) for f in factors))
        return np.array([values[name] for name in self.eom.PARAMETERS], dtype=float)

    def jacobians(self):
        """The generated exact Jacobians ``lin_n{n}`` (:mod:`flexarm.linear.linearize`)."""
        return load_jacobians(self.n)

    @property
    def flexible_groups(self) -> dict:
        """Indices of q per bending direction: {"V": [q1_1…], "W": [q2_1…]}."""
        return {"V": list(range(3, 3 + self.n)), "W": list(range(3 + self.n, 3 + 2 * self.n))}

    #: What the positions of :meth:`deflection_basis` are, and their symbol on a figure axis.
    shape_coordinate = "ξ = y/r along the protruding part of beam 2"
    shape_axis = ("ξ", "ξ = y / r [–]")

    def deflection_basis(self, r: float, s) -> np.ndarray:
        """Deflection of one direction at ξ = y/r = ``s`` of the protruding part per unit of each of its
        modal coordinates, shape (n, len(s)) (the rows of :attr:`flexible_groups` ``["V"]`` or ``["W"]``)."""
        return self.modes.shape(np.atleast_1d(np.asarray(s, dtype=float))).reshape(self.n, -1)

    #: The flexible block of M and the bending stiffness depend on the configuration only through r
    #: (M_ff = ρA2 r I + m_p Φ(1)Φ(1)ᵀ per direction; K = EI/r³ diag(ε_i⁴)).
    flexible_matrices_depend_on_r_only = True

    def bending_stiffness(self, arm, r: float) -> np.ndarray:
        """K of the bending strain energy ½ EI ∫₀ʳ (V_yy² + W_yy²) dy = ½ qᵀ K q on the flexible coordinates,
        shape (2n, 2n), N/m: EI ε_i⁴ / r³ on the diagonal (the clamped–free modes have ∫Φ_i''Φ_j'' = ε_i⁴ δ_ij)."""
        k = arm.EI * self.modes.eigenvalues**4 / r**3
        return np.diag(np.concatenate([k, k]))

    def tip_deflection_matrix(self, q=None) -> np.ndarray:
        """Rows mapping q to the payload's deflections (V, W) in m, shape (2, dof): Σ Φ_i(1) q1_i, Σ Φ_i(1) q2_i
        (linear in q: the same at every ``q``)."""
        C = np.zeros((2, self.dof))
        tip = self.modes.tip_values()
        C[0, 3 : 3 + self.n] = tip
        C[1, 3 + self.n : 3 + 2 * self.n] = tip
        return C

    def tip_deflection(self, q) -> tuple[float, float]:
        """The payload's deflections (V along j, W along k) in m at coordinates q."""
        tip = self.modes.tip_values()
        q = np.asarray(q, dtype=float)
        return float(tip @ q[3 : 3 + self.n]), float(tip @ q[3 + self.n :])

    def tip_deflections(self, X) -> np.ndarray:
        """The payload's deflections (V, W) in m of every row of ``X`` (samples × dof coordinates), shape
        (samples, 2): Σ Φ_i(1) q1_i and Σ Φ_i(1) q2_i per sample."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        tip = self.modes.tip_values()
        n = self.n
        return np.column_stack([X[:, 3 : 3 + n] @ tip, X[:, 3 + n : 3 + 2 * n] @ tip])
