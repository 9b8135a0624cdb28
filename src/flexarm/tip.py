"""The payload (tip) as an output of every run: where it is in the inertial frame, deflected and rigid.

Columns added to every arm run (m; inertial frame at the pivot O: x along I, horizontal in the plane φ = 0;
y along J, vertical up; z along K, horizontal)::

    tip_x, tip_y, tip_z                     the payload, deflection included
    tip_rigid_x, tip_rigid_y, tip_rigid_z   where the payload would be if the beam were rigid
                                            (the same joints, modal coordinates zero)

so that tip = rigid tip + V j + W k with (V, W) = (tip_V, tip_W) the tip deflections along the arm's body axes
j and k (tests/test_tip.py checks it).  Both come from :func:`flexarm.kinematics.tip_position` (the one
kinematics of the arm, which :meth:`flexarm.plant.FlexibleArm.tip_position` uses too), vectorised over time.  The *goal* of the tip is the rigid tip at the references (``config.reference``),
recorded in ``run.json`` as ``tip_goal``: the tip error is the distance of ``tip_x, tip_y, tip_z`` from it
(see :mod:`flexarm.analysis.metrics`).  With gravity the beam sags, so even at rest the tip is not at the rigid
goal; that sag is part of the tip error.
"""

from __future__ import annotations

import numpy as np

__all__ = ["TIP_COLUMNS", "RIGID_TIP_COLUMNS", "tip_positions", "goal_tip", "add_tip_columns"]

TIP_COLUMNS = ("tip_x", "tip_y", "tip_z")
RIGID_TIP_COLUMNS = ("tip_rigid_x", "tip_rigid_y", "tip_rigid_z")


def tip_positions(plant, Q) -> tuple[np.ndarray, np.ndarray]:
    """(deflected, rigid) tip positions, each shape (m, 3) in m, of the coordinates ``Q`` (shape (m, dof)) of an
    arm (:class:`flexarm.plant_protocol.ArmPlant`)."""
    from .kinematics import tip_position

    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    model = plant.model
    if not model.tip_is_linear:  # a model whose tip is not Σ Φ_i(1) q_i (case 1: beam 1 bends too)
        from .kinematics import body_point

        x = plant.arm.L1 + Q[:, 0]
        VW = np.asarray(model.tip_deflections(Q), dtype=np.float64).reshape(len(Q), 2)
        return body_point(Q, x, VW[:, 0], VW[:, 1]).reshape(len(Q), 3), body_point(Q, x).reshape(len(Q), 3)
    tips = plant.modes.tip_values()
    deflected = tip_position(Q, plant.arm.L1, tips).reshape(len(Q), 3)
    rigid = tip_position(Q, plant.arm.L1, tips, scale=0.0).reshape(len(Q), 3)
    return deflected, rigid


def goal_tip(plant, goal) -> np.ndarray:
    """The rigid tip at the joint goal (r m, θ rad, φ rad), m, shape (3,)."""
    q = np.zeros(plant.dof)
    q[:3] = np.asarray(goal, dtype=float)
    return np.asarray(plant.tip_position(q), dtype=float)


def add_tip_columns(result, plant, goal=None) -> None:
    """Add the tip columns (and ``metadata["tip_goal"]`` for the joint ``goal``) to ``result`` in place.

    A plant that is not an arm (``checks_telescoping_geometry`` False: the two-mass model, which has no tip) is
    left alone.
    """
    if not plant.checks_telescoping_geometry:
        return
    labels = list(result.metadata.get("coordinates") or [])
    if len(labels) != plant.dof or any(name not in result.data for name in labels):
        return
    Q = np.column_stack([np.asarray(result[name], dtype=float) for name in labels]) if len(result.t) else \
        np.zeros((0, plant.dof))
    if len(Q):
        deflected, rigid = tip_positions(plant, Q)
    else:
        deflected = rigid = np.zeros((0, 3))
    for k, name in enumerate(TIP_COLUMNS):
        result.data[name] = deflected[:, k]
        result.units[name] = "m"
    for k, name in enumerate(RIGID_TIP_COLUMNS):
        result.data[name] = rigid[:, k]
        result.units[name] = "m"
    if goal is not None:
        result.metadata["tip_goal"] = goal_tip(plant, goal).tolist()
