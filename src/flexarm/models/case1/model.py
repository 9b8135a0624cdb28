"""The case-1 model a plant runs: generated equations, constant vector, coordinate labels, tip kinematics.

:class:`BothBeamsFlexible` is what :class:`flexarm.plant.FlexibleArm` needs from a model: the generated
module (same interface as case 2's), the constants ``p`` in its order, the coordinate names and result
labels, the exact Jacobians, and where the tip is (which, unlike case 2's, depends on r: the protruding part
turns with beam 1's end slope).
"""

from __future__ import annotations

import numpy as np

from ...errors import ParameterError
from ...modes import ClampedFreeModes
from . import kinematics
from .codegen import load_equations, load_jacobians
from .constants import constant_vector
from .shapes import end_values, shape_values


def result_labels(n1: int, n2: int) -> list[str]:
    """Result column names: r, theta, phi, q11.., q21.. (beam 2), v11.., w11.. (beam 1); an underscore
    separates direction and mode from ten modes on (q1_10)."""
    s2 = "_" if n2 >= 10 else ""
    s1 = "_" if n1 >= 10 else ""
    return (["r", "theta", "phi"] + [f"q1{s2}{i + 1}" for i in range(n2)] + [f"q2{s2}{i + 1}" for i in range(n2)]
            + [f"v1{s1}{k + 1}" for k in range(n1)] + [f"w1{s1}{k + 1}" for k in range(n1)])


class BothBeamsFlexible:
    """Case 1 of the report: both beams flexible (``model.case = 1``), the structural model of the plant (a
    :class:`~flexarm.models.protocol.StructuralModel`).

    Parameters
    ----------
    arm : flexarm.parameters.ArmParameters
        Arm data; ``arm.L1`` must be > 0 (beam 1 bends), ``arm.EI1`` is its flexural rigidity (N·m²).
    modes : flexarm.parameters.ModeSettings
        ``modes.n1`` modes of beam 1 and ``modes.n`` of beam 2 per transverse direction, and the quadrature
        points of beam 2's modal integrals.

    Attributes
    ----------
    case : int
        1.
    n, n1 : int
        Modes of beam 2 and of beam 1 per direction.
    eom : module
        Generated equations ``eom_c1_n{n1}_{n}`` (same interface as case 2's).
    modes : flexarm.modes.ClampedFreeModes
        Beam 2's shapes (its protruding part).
    dof, coordinates, coordinate_labels
        Number of coordinates, their names in the generated code and the result column names.
    """

    case = 1
    #: The tip is not linear in q (r times beam 1's end slope): :meth:`tip_deflections` computes it.
    tip_is_linear = False
    #: Not claimed for case 1 (beam 1's modes join the flexible block): the structural damping recomputes its
    #: matrices at every q rather than caching them per r.
    flexible_matrices_depend_on_r_only = False

    def __init__(self, arm, modes):
        if not arm.L1 > 0.0:
            raise ParameterError(f"arm.L1 = {arm.L1!r} is out of range for model.case = 1: must be > 0 (length of "
                                 f"beam 1, m; beam 1 is a flexible beam in case 1)")
        self.L1 = float(arm.L1)
        self.n = int(modes.n)
        self.n1 = int(modes.n1)
        self.eom = load_equations(self.n1, self.n)
        self.modes = ClampedFreeModes(self.n, modes.quadrature_points)
        self.dof = self.eom.DOF
        self.coordinates = tuple(self.eom.COORDINATES)
        self.coordinate_labels = result_labels(self.n1, self.n)

    def constant_vector(self, arm) -> np.ndarray:
        """The constant vector ``p`` of the generated equations (order ``eom.PARAMETERS``): the case-2 physical
        parameters, EI1, then beam 2's modal integrals, tip and midpoint values."""
        if float(arm.L1) != self.L1:
            raise ValueError(f"arm.L1 = {arm.L1} differs from the L1 = {self.L1} this model was built for")
        physical = {"m1": arm.m1, "mp": arm.mp, "L1": arm.L1, "L2": arm.L2, "mu": arm.mass_per_length,
                    "EI": arm.EI, "g": arm.g, "EI1": arm.EI1}
        return constant_vector(self.eom, physical, self.modes)

    def jacobians(self):
        """The generated exact Jacobians ``lin_c1_n{n1}_{n}``."""
        return load_jacobians(self.n1, self.n)

    @property
    def flexible_groups(self) -> dict:
        """Indices of q per bending direction: {"V": [q1…, v1…], "W": [q2…, w1…]} (beam 2's, then beam 1's)."""
        n, n1 = self.n, self.n1
        V = list(range(3, 3 + n)) + list(range(3 + 2 * n, 3 + 2 * n + n1))
        W = list(range(3 + n, 3 + 2 * n)) + list(range(3 + 2 * n + n1, 3 + 2 * n + 2 * n1))
        return {"V": V, "W": W}

    #: What the positions of :meth:`deflection_basis` are, and their symbol on a figure axis.
    shape_coordinate = "s = x/(L1 + r) along the arm from the pivot (beam 1 for x < L1)"
    shape_axis = ("s", "s = x / (L1 + r), from the pivot [–]")

    def deflection_basis(self, r: float, s) -> np.ndarray:
        """Deflection of one direction at s = x/(L1 + r) (0 at the pivot, 1 at the tip) per unit of each
        flexible coordinate of that direction (beam 2's modes, then beam 1's), shape (n + n1, len(s))."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        x = s * (self.L1 + r)
        out = np.zeros((self.n + self.n1, s.size))
        on1 = x <= self.L1
        out[self.n :, on1] = shape_values("polynomial", self.n1, x[on1] / self.L1)
        y = x[~on1] - self.L1
        val, slope = end_values(self.n1)
        out[self.n :, ~on1] = val[:, None] + slope[:, None] * y[None, :] / self.L1
        out[: self.n, ~on1] = self.modes.shape(y / r).reshape(self.n, -1)
        return out

    def bending_stiffness(self, arm, r: float) -> None:
        """No closed form of the bending stiffness in this model: None (N/m otherwise), and the structural damping
        takes K from the generated elastic force term, which is linear in the flexible coordinates."""
        return None

    # ------------------------------------------------------------------ kinematics
    def tip_deflection(self, q) -> tuple[float, float]:
        """Tip deflections (V, W), m: beam 1's end displacement and slope × r, plus beam 2's own bending."""
        return kinematics.tip_deflection(q, self.n1, self.n, self.L1, self.modes.tip_values())

    def tip_deflections(self, X) -> np.ndarray:
        """Tip deflections (samples, 2), m, for the coordinates in the rows of ``X``."""
        return kinematics.tip_deflections(X, self.n1, self.n, self.L1, self.modes.tip_values())

    def tip_deflection_matrix(self, q=None) -> np.ndarray:
        """∂(V_tip, W_tip)/∂q at ``q``, shape (2, dof), m per coordinate unit.

        The tip is not linear in q in case 1 (the protruding length r times beam 1's end slope): this is its
        linearization at q (default: undeflected at r = 0, i.e. without the r-dependent part), the output rows
        of :mod:`flexarm.linear.linearize`.
        """
        q = np.zeros(self.dof) if q is None else np.asarray(q, dtype=float)
        r = float(q[0])
        val, slope = end_values(self.n1)
        tip = self.modes.tip_values()
        n, n1 = self.n, self.n1
        _, _, S1, T1 = kinematics.beam1_end(q, n1, n, self.L1)
        C = np.zeros((2, self.dof))
        C[0, 0], C[1, 0] = S1, T1
        C[0, 3 : 3 + n] = tip
        C[1, 3 + n : 3 + 2 * n] = tip
        C[0, 3 + 2 * n : 3 + 2 * n + n1] = val + r * slope / self.L1
        C[1, 3 + 2 * n + n1 :] = val + r * slope / self.L1
        return C

    def deflection_along(self, q, x) -> np.ndarray:
        """(V, W) at distances ``x`` (m) from the pivot, shape (2, len(x))."""
        return kinematics.deflection_along(q, x, self.n1, self.n, self.L1, self.modes)
