"""The arm's structural models: which parts bend, with which shape functions, from which generated equations.

A model supplies the plant (:class:`flexarm.plant.FlexibleArm`) with everything that depends on the choice of
flexible bodies and shape functions: the generated equations of motion (a module with ``mass_matrix``,
``inertial_forces``, ``generalized_forces``, ``energies`` and the constants ``DOF``, ``COORDINATES``,
``PARAMETERS``, ``FORCE_TERMS``, ``ENERGY_TERMS``), their exact Jacobians (``jacobians()``), the constant
vector those equations take, the result names of the coordinates and the tip deflection.  The plant's drives,
forces, energies and solve are the same for every model; the compiled path compiles any model's generated
module.

==========  ==========================================================================
model       the arm
==========  ==========================================================================
case 2      :class:`~.case2.Case2Model`: the report's runs; only the protruding part of beam 2 bends
case 1      :class:`~.case1.BothBeamsFlexible`: both beams bend (beam 1 clamped at the pivot, beam 2
            bending with it over the overlap); subpackage :mod:`flexarm.models.case1`
==========  ==========================================================================
"""

from __future__ import annotations

from .case2 import Case2Model

__all__ = ["Case2Model", "model_for"]


def model_for(config):
    """The structural model a :class:`~flexarm.parameters.RunConfig` selects (``model.case``; default 2)."""
    case = config.model.case
    if case == 2:
        return Case2Model(config.modes.n, config.modes.quadrature_points)
    if case == 1:
        from .case1 import BothBeamsFlexible

        return BothBeamsFlexible(config.arm, config.modes)
    raise ValueError(f"model.case = {case!r} has no model")  # pragma: no cover - validated by parameters
