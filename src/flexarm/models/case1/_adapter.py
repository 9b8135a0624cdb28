"""TEMPORARY adapter: the flexible arm running the case-1 model, until plant.FlexibleArm has its model seam.

Isolated on purpose (nothing else imports it but case-1 code and tests): when the seam lands, this file goes
and ``FlexibleArm(..., model=BothBeamsFlexible(...))`` replaces :class:`Case1Arm`.
"""

from __future__ import annotations

import numpy as np

from ...plant import RIGID_AXES, FlexibleArm
from .model import BothBeamsFlexible


class Case1Arm(FlexibleArm):
    """:class:`flexarm.plant.FlexibleArm` with the equations, constants and tip of :class:`BothBeamsFlexible`."""

    def __init__(self, arm, modes, options, axes, motions=None):
        self.model = BothBeamsFlexible(arm, modes)
        self.arm = arm
        self.options = options
        self.axes = axes
        self.n = self.model.n
        self.n1 = self.model.n1
        self.modes = self.model.modes
        self.eom = self.model.eom
        self.dof = self.eom.DOF
        self.coordinates = tuple(self.eom.COORDINATES)
        self.coordinate_labels = self.model.labels
        self.p = self.model.p
        self.param_values = tuple(self.p.tolist())
        self.force_weights = self._weights()
        self.drives = tuple(getattr(axes, name) for name in RIGID_AXES)
        self.drive_kinds = tuple(d.drive for d in self.drives)
        motions = motions or {}
        self.motions = tuple(motions.get(name, d.motion) for name, d in zip(RIGID_AXES, self.drives))
        self._driven_mask = np.zeros(self.dof, dtype=bool)
        for k, kind in enumerate(self.drive_kinds):
            self._driven_mask[k] = kind in ("leadscrew", "prescribed")
        self.free_coordinates = np.flatnonzero(~self._driven_mask)
        self.driven_coordinates = np.flatnonzero(self._driven_mask)
        self._ix_ff = np.ix_(self.free_coordinates, self.free_coordinates)
        self._ix_fc = np.ix_(self.free_coordinates, self.driven_coordinates)

    def tip_deflection(self, q):
        return self.model.tip_deflection(q)

    def tip_position(self, q):
        return self.model.tip_position(q)
