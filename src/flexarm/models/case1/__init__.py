"""Case 1 of the report: both beams flexible (``model.case = 1``).

Entry point: :class:`BothBeamsFlexible`, the structural model a :class:`flexarm.plant.FlexibleArm` runs
(generated equations, their Jacobians, constants, labels, tip kinematics); :func:`flexarm.models.model_for`
returns it for ``model.case = 1``.

Modules: :mod:`.derivation` (SymPy: kinematics → energies → Lagrange), :mod:`.codegen` (generated
``eom_c1_n{n1}_{n2}.py`` / ``lin_c1_…``), :mod:`.shapes` (beam 1's polynomial shapes), :mod:`.constants`
(the constant vector, the default EI1), :mod:`.kinematics` (tip and beam points), :mod:`.model`,
:mod:`.validation` (FEM and closed-form references), :mod:`.ritz` (the assumed-modes problem from the
shapes, any mode counts), :mod:`.study` (case 1 against case 2 for the reproduce report).
The model and its choices: ``docs/model.md`` ("Case 1"); checks: ``docs/validation.md``.
"""

from .model import BothBeamsFlexible, result_labels

__all__ = ["BothBeamsFlexible", "result_labels"]
