"""A planned move as a feedback controller sees it: what its sensors should read along the plan.

``flexarm plan`` writes the planned joints (``reference.csv``, the reference table), the planned bending
(``states.csv``, ``feedforward.states``: :func:`flexarm.references.efforts.state_signal_from_config`) and the
efforts that drive the arm along them (``feedforward.table``).  A controller that feeds back more than the joints
takes its error about the plan, not about the goal's equilibrium (which the feedback would otherwise pull the
bent beam to during the move, fighting the plan's efforts): the LQR on the planned bending itself, the LQG and
strain-rate feedback on their sensors' planned reading, :func:`planned_measurements`.
"""

from __future__ import annotations

import numpy as np

from ..references.base import ReferenceSignal
from ..references.profiles import PPolyReference, table_ppolys

__all__ = ["planned_measurements", "PLANNED_PREFIX"]

#: Axis-name prefix of a planned reading on the controller's bus: ``ref_plan_strain_V``, ``ref_plan_strain_V_dot``.
PLANNED_PREFIX = "plan_"


def planned_measurements(plant, sensors, reference: ReferenceSignal, planned) -> PPolyReference:
    """What ``sensors`` (position channels) read along the planned motion: the rigid axes at ``reference``, the
    flexible coordinates at ``planned`` = (names, signal) (:func:`flexarm.references.efforts.
    state_signal_from_config`), any other at 0, every rate 0.  One axis per channel, a not-a-knot cubic spline
    through the readings at the planned signal's rows, held at the first and last outside; its velocity is the
    planned reading's rate (a strain gauge's ε̇ along the plan).  The axes are the channels in the sensors'
    order (name them :data:`PLANNED_PREFIX` + channel on a bus)."""
    names, signal = planned
    labels = list(plant.coordinate_labels)
    # the table's rows: the breakpoints inside the hold pieces (one second before the first row, after the last)
    t = np.unique(np.concatenate([pp.x[1:-1] for pp in signal.to_ppoly()]))
    q = np.zeros((plant.dof, t.size))
    q[:3] = np.array([reference.position(tk)[:3] for tk in t]).T
    q[[labels.index(n) for n in names]] = np.array([signal.position(tk) for tk in t]).T
    channels = [c for sensor in sensors for c in sensor.channels]
    values = np.vstack([sensor.measure(0.0, q, np.zeros_like(q)) for sensor in sensors])
    ppolys = [table_ppolys(t, values[k], "cubic", axis=f"planned {c}", cubic_ends="not-a-knot")
              for k, c in enumerate(channels)]
    return PPolyReference(ppolys, {"type": "planned measurements", "channels": channels, "points": int(t.size)})
