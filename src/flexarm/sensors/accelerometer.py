"""A tip accelerometer: the payload's specific force along the arm's transverse axes j and k.

An accelerometer at the tip reads f = a_tip − g (inertial acceleration minus gravity, m/s²), resolved on the
arm's body axes j (in the plane of θ) and k (normal to it): channels ``accel_V`` and ``accel_W``.  (The
rotation of the tip's cross-section by the beam's slope is neglected: its effect is the slope, a few
milliradians, times the axial specific force.)

The tip's acceleration is d²/dt² of :meth:`flexarm.plant.FlexibleArm.tip_position` along the motion,
a = J(q) q̈ + q̇ᵀ H(q) q̇, computed from that one kinematics function by central differences along q̈ and q̇
(relative accuracy ~1e-8; no second copy of the kinematics).  Because it needs q̈, which depends on the
inputs, only a sampled controller can read it (the simulator passes q̈ at the sample instants).
"""

from __future__ import annotations

import numpy as np

from .base import Sensor

__all__ = ["TipAccelerometer"]

_EPS = np.finfo(float).eps


class TipAccelerometer(Sensor):
    """Specific force at the tip along j and k (m/s²); needs q̈ (sampled controllers only).

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
        The arm (its ``tip_position``, mode tip values and gravity g).
    resolution, noise_std : float or sequence, optional
        Quantization step and noise standard deviation per channel, m/s².
    """

    channels = ("accel_V", "accel_W")
    units = ("m/s^2", "m/s^2")
    needs_acceleration = True

    def __init__(self, plant, resolution=None, noise_std=None):
        self.plant = plant
        self.n = int(plant.n)
        if self.n < 1:
            raise ValueError("a tip accelerometer needs a flexible arm (modes.n >= 1)")
        self.g = float(plant.arm.g)
        super().__init__(resolution, noise_std)

    def _tip(self, q):
        return np.asarray(self.plant.tip_position(q), dtype=float)

    def axes(self, q) -> tuple[np.ndarray, np.ndarray]:
        """The body axes j and k (inertial components) at q (:func:`flexarm.kinematics.body_frame`)."""
        from ..kinematics import body_frame

        frame = body_frame(float(q[1]), float(q[2]))
        return frame[1], frame[2]

    def tip_acceleration(self, q, qd, qdd) -> np.ndarray:
        """a = J q̈ + q̇ᵀ H q̇ of the payload (inertial components, m/s²)."""
        q, qd, qdd = (np.asarray(v, dtype=float) for v in (q, qd, qdd))
        p0 = self._tip(q)
        out = np.zeros(3)
        na = np.linalg.norm(qdd)
        if na > 0:
            h = _EPS ** (1 / 3) * max(1.0, np.linalg.norm(q)) / na
            out += (self._tip(q + h * qdd) - self._tip(q - h * qdd)) / (2 * h)
        nv = np.linalg.norm(qd)
        if nv > 0:
            h = _EPS ** (1 / 4) * max(1.0, np.linalg.norm(q)) / nv
            out += (self._tip(q + h * qd) - 2 * p0 + self._tip(q - h * qd)) / (h * h)
        return out

    def measure(self, t, q, qd, qdd=None):
        """The two channels at one state (q, q̇, q̈ of shape (dof,): shape (2,)) or along a record (shape
        (dof, N), one column per sample: shape (2, N), the same formula evaluated for all samples at once)."""
        if qdd is None:
            raise ValueError("TipAccelerometer.measure needs q̈ (only a sampled controller can read it)")
        if np.ndim(q) == 2:
            return self._measure_record(np.asarray(q, float).T, np.asarray(qd, float).T, np.asarray(qdd, float).T)
        f = self.tip_acceleration(q, qd, qdd) - np.array([0.0, -self.g, 0.0])  # J is vertical, up
        j, k = self.axes(q)
        return np.array([f @ j, f @ k])

    def _tips(self, Q) -> np.ndarray:
        """tip_position of every row of Q (N, dof): (N, 3)."""
        model = self.plant.model
        # case 2: the deflection is linear in q, the same rows at every q (case 1's tip_deflection_matrix() is its
        # linearization at r = 0, not the tip: its tip goes through tip_position row by row)
        if model.tip_is_linear:
            from ..kinematics import body_point

            C = np.asarray(model.tip_deflection_matrix(), dtype=float)
            VW = Q @ C.T
            return body_point(Q, self.plant.arm.L1 + Q[:, 0], VW[:, 0], VW[:, 1])
        return np.array([self._tip(q) for q in Q])

    def _measure_record(self, Q, QD, QDD) -> np.ndarray:
        """:meth:`measure` for rows of states (N, dof): the central differences of :meth:`tip_acceleration`
        with each row's own steps."""
        scale = np.maximum(1.0, np.linalg.norm(Q, axis=1))
        a = np.zeros((Q.shape[0], 3))
        p0 = self._tips(Q)
        na = np.linalg.norm(QDD, axis=1)
        ha = np.where(na > 0, _EPS ** (1 / 3) * scale / np.where(na > 0, na, 1.0), 0.0)[:, None]
        a += np.where(na[:, None] > 0, (self._tips(Q + ha * QDD) - self._tips(Q - ha * QDD)) /
                      np.where(ha > 0, 2 * ha, 1.0), 0.0)
        nv = np.linalg.norm(QD, axis=1)
        hv = np.where(nv > 0, _EPS ** (1 / 4) * scale / np.where(nv > 0, nv, 1.0), 0.0)[:, None]
        a += np.where(nv[:, None] > 0, (self._tips(Q + hv * QD) - 2 * p0 + self._tips(Q - hv * QD)) /
                      np.where(hv > 0, hv * hv, 1.0), 0.0)
        f = a - np.array([0.0, -self.g, 0.0])
        from ..kinematics import body_frame

        frame = body_frame(Q[:, 1], Q[:, 2])
        return np.array([np.einsum("ij,ij->i", f, frame[:, 1, :]), np.einsum("ij,ij->i", f, frame[:, 2, :])])
