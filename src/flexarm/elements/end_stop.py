"""End stops of the telescoping axis r at the ends of its stroke [r_min, r_max].

``axes.r.end_stop = "elastic"``: a stiff spring–damper at each end, a force element on r. With the
penetration δ = r − r_max (upper stop) or r_min − r (lower stop), while δ > 0

    F = −n·max(0, k δ + c δ̇),      n = +1 (upper), −1 (lower),   δ̇ = n ṙ,

(k = ``stop_stiffness``, c = ``stop_damping``; the max keeps the damper from pulling the arm back at the end
of the rebound) and the stop's potential ½ k δ² enters the energy total (the damper dissipates). It acts on
a free r through its Lagrange row and on a leadscrew r through the drive's mobility (the report's screw takes
up the arm's reactions, not a stop: (m2 + mp) r̈ = F_c + F). Without damping the contact is elastic and
conservative: energy is kept through it.

``axes.r.end_stop = "impact"``: a rigid stop with coefficient of restitution e, an event
(:mod:`flexarm.elements.contact`).

A prescribed r is kinematic: no stop acts on it (:attr:`flexarm.parameters.RunConfig.end_stops_active`).
"""

from __future__ import annotations

import numpy as np

from .base import ForceElement

UPPER, LOWER = "upper", "lower"


class ElasticEndStops(ForceElement):
    """Spring–damper stops at r_min and r_max (a :class:`~.base.ForceElement`; potential ½ k δ²).

    Parameters
    ----------
    dof : int
        Number of coordinates (r is coordinate 0).
    r_min, r_max : float
        The stroke, m.
    stiffness : float
        k, N/m.
    damping : float
        c, N·s/m.
    """

    name = "end_stop"

    def __init__(self, dof: int, r_min: float, r_max: float, stiffness: float, damping: float):
        self.dof = int(dof)
        self.r_min, self.r_max = float(r_min), float(r_max)
        self.stiffness, self.damping = float(stiffness), float(damping)

    def clear_stroke(self) -> tuple[float, float]:
        """(r_min, r_max), m: where this element exerts no force (a planner that keeps r inside may leave it out)."""
        return self.r_min, self.r_max

    def penetration(self, q) -> tuple[float, float]:
        """(δ_upper, δ_lower), m: how far r is beyond r_max and below r_min (negative: clear of the stop)."""
        r = float(q[0])
        return r - self.r_max, self.r_min - r

    def stop_force(self, q, qd) -> float:
        """The stops' force on r, N (negative: the upper stop pushes r back)."""
        up, low = self.penetration(q)
        rate = float(qd[0])
        if up > 0.0:
            return -max(0.0, self.stiffness * up + self.damping * rate)
        if low > 0.0:
            return max(0.0, self.stiffness * low - self.damping * rate)
        return 0.0

    def generalized_force(self, t, q, qd) -> np.ndarray:
        """The stops' force on r as a generalized force, shape (dof,): :meth:`stop_force` (N) on r, 0 elsewhere."""
        f = np.zeros(self.dof)
        f[0] = self.stop_force(q, qd)
        return f

    def jacobians(self, t, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """The linear model of the stop force at (t, q, q̇): (∂Q/∂q, ∂Q/∂q̇), dof × dof (N/m, N·s/m).

        Piecewise linear: ∂F/∂r = −k and ∂F/∂ṙ = −c (both stops: F = −k(r − r_max) − c ṙ above r_max,
        k(r_min − r) − c ṙ below r_min) where a stop is engaged and pushes (δ > 0 and k δ + c δ̇ > 0); zero
        where r is clear of the stops or the damper would pull.  At a boundary (δ = 0, or k δ + c δ̇ = 0)
        the one-sided derivative of the branch :meth:`stop_force` evaluates there: the clear (zero) one, so a
        linearization resting exactly on a stop's surface does not see the stop.
        """
        dQ_dq = np.zeros((self.dof, self.dof))
        dQ_dqd = np.zeros((self.dof, self.dof))
        if self.stop_force(q, qd) != 0.0:
            dQ_dq[0, 0] = -self.stiffness
            dQ_dqd[0, 0] = -self.damping
        return dQ_dq, dQ_dqd

    def energy(self, q, qd) -> float:
        """½ k δ² of the compressed stop, J."""
        depth = max(self.penetration(q))
        return 0.5 * self.stiffness * depth * depth if depth > 0.0 else 0.0

    def describe(self) -> dict:
        return {"element": self.name, "model": "elastic", "stroke_m": [self.r_min, self.r_max],
                "stiffness_N_per_m": self.stiffness, "damping_N_s_per_m": self.damping}
