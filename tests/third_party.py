"""Plug-ins as a third party writes them: only what the interfaces require, for the tests of those interfaces."""

import numpy as np

from flexarm.elements.base import ForceElement


class RadialSpring(ForceElement):
    """A linear spring k (N/m) pulling r towards r0 (m): conservative, potential ½ k (r − r0)². It implements only
    the force element's abstract members (the base class gives it no events and its energies of many samples
    from ``energy``)."""

    name = "spring"

    def __init__(self, dof, k=40.0, r0=1.2):
        self.dof, self.k, self.r0 = dof, k, r0

    def generalized_force(self, t, q, qd):
        f = np.zeros(self.dof)
        f[0] = -self.k * (q[0] - self.r0)
        return f

    def jacobians(self, t, q, qd):
        """Its linear model (∂Q/∂q, ∂Q/∂q̇), the force-element protocol's for the linearization."""
        dQ_dq = np.zeros((self.dof, self.dof))
        dQ_dq[0, 0] = -self.k
        return dQ_dq, np.zeros((self.dof, self.dof))

    def energy(self, q, qd):
        return 0.5 * self.k * (q[0] - self.r0) ** 2
