"""What a structural model is to the arm: the :class:`StructuralModel` protocol.

A structural model says which parts of the arm bend and with which shape functions
(:class:`~flexarm.models.case2.Case2Model`, :class:`~flexarm.models.case1.BothBeamsFlexible`).  The plant
(:class:`flexarm.plant.FlexibleArm`), the linearization, the structural damping, the tip columns, the sensors
and the compiled kernel ask a model only what this protocol names; a capability that only some models have
is a member every model declares (e.g. :attr:`StructuralModel.tip_is_linear`,
:meth:`StructuralModel.bending_stiffness` returning None), never a probe for a method.

Units are SI: lengths and deflections in m, angles in rad, stiffnesses in N/m.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any, Protocol, Sequence, runtime_checkable

import numpy as np

from ..modes import ClampedFreeModes

__all__ = ["StructuralModel"]


@runtime_checkable
class StructuralModel(Protocol):
    """The flexible bodies of the arm and their generated equations.

    Attributes
    ----------
    case : int
        The report's case: 2 (only the protruding part of beam 2 bends) or 1 (both beams bend).
    n : int
        Assumed modes of beam 2 per transverse direction.
    dof : int
        Number of generalized coordinates q (``eom.DOF``).
    eom : module
        The generated equations (``mass_matrix``, ``inertial_forces``, ``generalized_forces``, ``energies`` and
        the constants ``DOF``, ``COORDINATES``, ``PARAMETERS``, ``FORCE_TERMS``, ``ENERGY_TERMS``).
    modes : flexarm.modes.ClampedFreeModes
        Beam 2's shape functions Φ_i(ξ) of its protruding part, ξ = y/r.
    coordinate_labels : sequence of str
        Result column names of q (r, theta, phi, q11, …).
    tip_is_linear : bool
        Whether the tip deflections are linear in q, the same rows :meth:`tip_deflection_matrix` at every q
        (case 2); else (case 1: r times beam 1's end slope) :meth:`tip_deflections` computes them.
    flexible_matrices_depend_on_r_only : bool
        Whether the flexible block of M and the bending stiffness depend on the configuration only through r
        (case 2), which lets the structural damping cache its matrices per r.
    shape_coordinate : str
        What the positions of :meth:`deflection_basis` are.
    shape_axis : tuple of str
        Their symbol and a figure axis label.
    """

    case: int
    n: int
    dof: int
    eom: ModuleType
    modes: ClampedFreeModes
    coordinate_labels: Sequence[str]
    tip_is_linear: bool
    flexible_matrices_depend_on_r_only: bool
    shape_coordinate: str
    shape_axis: tuple[str, str]

    def constant_vector(self, arm: Any) -> np.ndarray:
        """The constant vector ``p`` of the generated equations (order ``eom.PARAMETERS``), SI.

        Parameters
        ----------
        arm : flexarm.parameters.ArmParameters
            Masses (kg), lengths (m), mass per length (kg/m), EI (N·m²) and g (m/s²).

        Returns
        -------
        ndarray, shape (len(eom.PARAMETERS),)
            The physical parameters, then the modal integrals and shape values.
        """
        ...

    def jacobians(self) -> ModuleType:
        """The generated exact Jacobians of ``eom`` (:mod:`flexarm.linear.linearize`).

        Returns
        -------
        module
            The generated Jacobian module of this model and mode count.
        """
        ...

    @property
    def flexible_groups(self) -> dict:
        """Indices of q per bending direction, ``{"V": [...], "W": [...]}``."""
        ...

    def deflection_basis(self, r: float, s: Any) -> np.ndarray:
        """Deflection of one direction at positions ``s`` per unit of each of its flexible coordinates.

        Parameters
        ----------
        r : float
            Protruding length, m.
        s : array_like
            Positions along the arm (:attr:`shape_coordinate`, dimensionless).

        Returns
        -------
        ndarray, shape (len(flexible_groups["V"]), len(s))
            m per m of modal coordinate.
        """
        ...

    def bending_stiffness(self, arm: Any, r: float) -> np.ndarray | None:
        """The bending stiffness K of ½ qᵀ K q on the flexible coordinates in closed form, if the model has one.

        Parameters
        ----------
        arm : flexarm.parameters.ArmParameters
            The arm (EI in N·m²).
        r : float
            Protruding length, m.

        Returns
        -------
        ndarray, shape (dof - 3, dof - 3), or None
            K in N/m (case 2: EI ε_i⁴/r³ on the diagonal); None for a model without a closed form (case 1),
            whose stiffness follows from the generated elastic force term.
        """
        ...

    def tip_deflection(self, q: Any) -> tuple[float, float]:
        """The payload's deflections at coordinates q.

        Parameters
        ----------
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, modal coordinates m).

        Returns
        -------
        V, W : float
            Deflections along the arm's body axes j and k, m.
        """
        ...

    def tip_deflections(self, X: Any) -> np.ndarray:
        """:meth:`tip_deflection` of every row of ``X``.

        Parameters
        ----------
        X : array_like, shape (samples, dof)
            Coordinates (m, rad), one sample per row.

        Returns
        -------
        ndarray, shape (samples, 2)
            (V, W) per sample, m.
        """
        ...

    def tip_deflection_matrix(self, q: Any = None) -> np.ndarray:
        """∂(V, W)/∂q at ``q``, shape (2, dof), m per coordinate unit (the same at every q when
        :attr:`tip_is_linear`; case 1: its linearization at q, default undeflected at r = 0)."""
        ...
