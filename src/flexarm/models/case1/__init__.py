"""Case 1 of the report: both beams flexible (``model.case = 1``).

Entry point: :func:`plant_from_config` (what :func:`flexarm.runner.build_plant` calls for case 1), and
:class:`BothBeamsFlexible`, the model a plant runs (generated equations, constants, labels, tip kinematics).

Modules: :mod:`.derivation` (SymPy: kinematics → energies → Lagrange), :mod:`.codegen` (generated
``eom_c1_n{n1}_{n2}.py`` / ``lin_c1_…``), :mod:`.shapes` (beam 1's polynomial shapes), :mod:`.constants`
(the constant vector, the default EI1), :mod:`.kinematics` (tip and beam points), :mod:`.model`,
:mod:`.validation` (FEM and closed-form references), :mod:`.ritz` (the assumed-modes problem from the
shapes, any mode counts), :mod:`.study` (case 1 against case 2 for the reproduce report).
The model and its choices: ``docs/model.md`` ("Case 1"); checks: ``docs/validation.md``.
"""

from .model import BothBeamsFlexible, result_labels


def plant_from_config(config):
    """The flexible arm of ``config`` (:class:`flexarm.parameters.RunConfig`, ``model.case = 1``) running the
    case-1 model."""
    from ...plant import RIGID_AXES
    from ._adapter import Case1Arm

    motions = {a: config.motion_for(a) for a in RIGID_AXES if getattr(config.axes, a).drive == "prescribed"}
    return Case1Arm(config.arm, config.modes, config.model, config.axes, motions)


__all__ = ["BothBeamsFlexible", "plant_from_config", "result_labels"]
