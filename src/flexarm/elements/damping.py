"""Structural damping of the flexible modes: modal (per-mode) viscous damping, a dissipative force element.

``arm.damping_ratio`` gives ζ_i for mode i (one value for all modes, or one per mode; the V and W modes i get
the same). At the current r the *clamped arm's* modes are those of the bending stiffness K(r) and the flexible
block of the mass matrix M_ff(r) (per direction), K φ_i = ω_i² M_ff φ_i with φ_iᵀ M_ff φ_j = δ_ij, and the
damping matrix

    C(r) = M_ff Φ diag(2 ζ_i ω_i) Φᵀ M_ff,     Q_f = −C(r) q̇_f

makes each of them decay with its own ζ_i: Φᵀ C Φ = diag(2 ζ_i ω_i). It dissipates, −q̇_fᵀ C q̇_f <= 0, and
stores no energy.

Why per-mode and not stiffness-proportional (C = βK): the loss factor of a metal beam's material damping is
nearly independent of frequency, i.e. about the same ζ in every mode, and ζ is what a user measures (a
logarithmic decrement) or finds in a table. C = βK gives ζ_i = βω_i/2: the second bending mode (6.2 times
the first at r = 2 m) would be six times as damped as the first, and every ζ would change with r (ω ∝ 1/r²
without payload) and with the number of modes kept. The per-mode form keeps each ζ_i where the user put it,
at every r, for every n.

The damping acts on the modal rates q̇_f; the part of the strain rate due to the sliding (ṙ) of the
stretching mode shapes is not damped (assumed-modes practice).
"""

from __future__ import annotations

import numpy as np

from .base import ForceElement


class ModalDamping(ForceElement):
    """Per-mode viscous damping of the flexible coordinates (a :class:`~.base.ForceElement` of
    :class:`flexarm.plant.FlexibleArm`).

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
        The arm (its structural model supplies ``flexible_groups`` and ``bending_stiffness``).
    ratios : sequence of float
        ζ_i of mode i = 1..n of each direction (0 <= ζ < 1).
    """

    name = "structural_damping"

    def __init__(self, plant, ratios):
        self.plant = plant
        self.model = plant.model
        self.ratios = np.asarray(ratios, dtype=float)
        groups = self.model.flexible_groups
        self.groups = [np.asarray(g) for g in (groups.values() if isinstance(groups, dict) else groups)]
        self._by_r = bool(self.model.flexible_matrices_depend_on_r_only)
        self._cache_key = None
        self._cache = None

    def modes(self, q) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per direction: (ω_i in rad/s ascending, mass-normalised Φ (columns), indices) of the clamped arm at q."""
        q = np.asarray(q, dtype=float)
        M = self.plant.mass_matrix(q)
        K = self.stiffness(q)
        from scipy import linalg  # the generalized symmetric eigenproblem; imported when damping is used

        out = []
        for g in self.groups:
            ix = np.ix_(g, g)
            w2, phi = linalg.eigh(K[ix], M[ix])
            out.append((np.sqrt(np.clip(w2, 0.0, None)), phi, g))
        return out

    def stiffness(self, q) -> np.ndarray:
        """The bending stiffness (dof × dof, N/m on the flexible coordinates) at q's configuration: the model's
        ``bending_stiffness(arm, r)`` where it has a closed form (case 2: EI ε_i⁴/r³), else (None: case 1) −∂f/∂q_f of
        the generated elastic force term, which is linear in the flexible coordinates (any model)."""
        dof = self.plant.dof
        flex = np.concatenate(self.groups)
        K = np.zeros((dof, dof))
        closed_form = self.model.bending_stiffness(self.plant.arm, float(q[0]))
        if closed_form is not None:
            flex2 = np.arange(3, dof)
            K[np.ix_(flex2, flex2)] = closed_form
            return K
        row = list(self.model.eom.FORCE_TERMS).index("elastic")
        base = np.array(q, dtype=float)
        base[flex] = 0.0
        zero = [0.0] * dof
        f0 = np.asarray(self.model.eom.generalized_forces(base.tolist(), zero, self.plant.param_values)[row])
        for j in flex:
            probe = base.copy()
            probe[j] = 1.0
            fj = np.asarray(self.model.eom.generalized_forces(probe.tolist(), zero, self.plant.param_values)[row])
            K[:, j] = f0 - fj
        K[np.ix_(flex, flex)] = 0.5 * (K[np.ix_(flex, flex)] + K[np.ix_(flex, flex)].T)
        return K

    def damping_blocks(self, q) -> list[tuple[np.ndarray, np.ndarray]]:
        """(indices, C block in N·s/m) per direction at q."""
        key = float(q[0]) if self._by_r else None
        if key is not None and key == self._cache_key:
            return self._cache
        blocks = []
        M = self.plant.mass_matrix(np.asarray(q, dtype=float))
        for omega, phi, g in self.modes(q):
            Mphi = M[np.ix_(g, g)] @ phi
            blocks.append((g, (Mphi * (2.0 * self.ratios[: len(omega)] * omega)) @ Mphi.T))
        if key is not None:
            self._cache_key, self._cache = key, blocks
        return blocks

    def damping_matrix(self, q) -> np.ndarray:
        """C (dof × dof, N·s/m on the flexible coordinates, zero elsewhere) at q."""
        C = np.zeros((self.plant.dof, self.plant.dof))
        for g, block in self.damping_blocks(q):
            C[np.ix_(g, g)] = block
        return C

    def generalized_force(self, t, q, qd) -> np.ndarray:
        """Q_f = −C(q) q̇_f on the flexible coordinates, shape (dof,), N (0 on r, θ, φ)."""
        f = np.zeros(self.plant.dof)
        qd = np.asarray(qd, dtype=float)
        for g, block in self.damping_blocks(q):
            f[g] = -block @ qd[g]
        return f

    def jacobians(self, t, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """The linear model of Q_f = −C(q) q̇_f at (t, q, q̇): (∂Q/∂q, ∂Q/∂q̇), dof × dof, N/m and N·s/m.

        ∂Q/∂q̇ = −C(q), exact.  ∂Q/∂q = −(∂C/∂q) q̇_f is exactly zero at q̇_f = 0 (every equilibrium, every
        point with the beam at rest relative to its base).  At a moving point it is a central difference of C
        over the coordinates C depends on (r alone for a model whose flexible block depends on r only, case
        2; every coordinate otherwise), step h = ε^(1/3)·max(1, |q_j|) ≈ 6e-6 in q_j's unit: truncation
        O(h²)·∂³C/∂q_j³ and rounding O(ε/h)·C, a relative accuracy of about 1e-10 of C's own size, far below
        what a linearization needs, and as robust as differentiating the generalized eigenvectors analytically
        (Nelson's method) with less code: C is smooth in q wherever the clamped modes of each direction are
        distinct.
        """
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        dof = self.plant.dof
        dQ_dqd = -self.damping_matrix(q)
        dQ_dq = np.zeros((dof, dof))
        flex = np.concatenate(self.groups)
        qd_f = np.zeros(dof)
        qd_f[flex] = qd[flex]
        if not qd_f.any():
            return dQ_dq, dQ_dqd
        depends_on = [0] if self._by_r else range(dof)
        step = np.finfo(float).eps ** (1.0 / 3.0)
        for j in depends_on:
            h = step * max(1.0, abs(q[j]))
            up, down = q.copy(), q.copy()
            up[j] += h
            down[j] -= h
            dQ_dq[:, j] = -(self.damping_matrix(up) - self.damping_matrix(down)) @ qd_f / (up[j] - down[j])
        return dQ_dq, dQ_dqd

    def energy(self, q, qd) -> float:
        """Dissipative: no potential energy."""
        return 0.0

    def energy_series(self, Q, Qd) -> np.ndarray:
        """:meth:`energy` of every row of ``Q``, ``Qd`` (samples × dof): zeros, J."""
        return np.zeros(len(Q))

    def describe(self) -> dict:
        return {"element": self.name, "model": "modal (per-mode viscous)", "damping_ratios": self.ratios.tolist()}
