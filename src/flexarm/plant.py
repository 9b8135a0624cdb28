"""The arm as a dynamical system: M(q) q̈ = f(q, q̇, u), with the axis drives of the report.

Coordinates (SI; angles in radians), in this order::

    r [m], theta [rad], phi [rad], q1_1..q1_n [m], q2_1..q2_n [m]

and the three control inputs ``u = (F_c [N], T_c_theta [N·m], T_c_phi [N·m])`` act on r, θ and φ.

Each rigid axis has a drive (see :class:`flexarm.parameters.AxisDrive`):

``leadscrew``
    self-locking (report eqs. 39–42 and the listing's ``sgn|u|`` logic): while ``|u| > lock_threshold``
    the axis obeys the decoupled equation (m2 + mp) r̈ = F_c, or D(r) θ̈ = T_c_theta with the rigid
    inertia D of eq. 42; the leadscrew reaction cancels gravity, inertial coupling and flexibility.
    When the input is (numerically) zero the axis is locked: both its rate and acceleration are zero.
``free``
    back-drivable: the axis obeys its full Lagrange equation, coupled to all others.
``prescribed``
    follows a given function of time (a constant clamps it).

The free coordinates (always including the flexible ones) solve M_FF q̈_F = f_F − M_FC q̈_C, where C
are the driven (leadscrew or prescribed) coordinates with their accelerations already known.
"""

from __future__ import annotations

import numpy as np

from .generated import load_equations
from .modes import ClampedFreeModes

#: Rigid axes in coordinate order.
RIGID_AXES = ("r", "theta", "phi")
INPUT_NAMES = ("F_c", "T_c_theta", "T_c_phi")
INPUT_UNITS = ("N", "N*m", "N*m")
#: Smallest ratio of Cholesky pivots of the free mass-matrix block accepted as non-singular (cond <= 1e14).
SINGULAR_PIVOT_RATIO = 1e-7


class SingularMassMatrixError(np.linalg.LinAlgError):
    """The free-coordinate block of the mass matrix is not positive definite (the report's S flag).

    ``condition`` is its 2-norm condition number (inf when it is not positive definite), if known.
    """

    def __init__(self, message: str, condition: float | None = None):
        super().__init__(message)
        self.condition = condition


class NonFiniteModelError(FloatingPointError):
    """The mass matrix or the generalized forces are not finite at a finite state (overflow, infinite mass)."""


def condition_number(M) -> float:
    """2-norm condition number λmax/λmin of a symmetric matrix; inf if it is not positive definite."""
    if M.shape[0] == 0:
        return 1.0
    with np.errstate(all="ignore"):
        try:
            ev = np.linalg.eigvalsh(M)
        except np.linalg.LinAlgError:
            return np.inf
    return float(ev[-1] / ev[0]) if ev[0] > 0 and np.isfinite(ev[-1]) else np.inf


class FlexibleArm:
    """The report's spherical-coordinate arm with a flexible telescoping link (case 2).

    Parameters
    ----------
    arm : flexarm.parameters.ArmParameters
        Masses (kg), lengths (m), density (kg/m³), area (m²), EI (N·m²) and g (m/s²).
    modes : flexarm.parameters.ModeSettings
        Number of assumed modes per transverse direction and quadrature points.
    options : flexarm.parameters.ModelOptions
        Which of the report's extra terms are included.
    axes : flexarm.parameters.AxesSettings
        Drive of each rigid axis (leadscrew, free or prescribed).
    motions : dict, optional
        Prescribed motion (:mod:`flexarm.motion`) per axis name, overriding the one in ``axes``.

    Attributes
    ----------
    eom : module
        The generated equations for ``n`` modes (:func:`flexarm.generated.load_equations`).
    p, param_values : ndarray, tuple of float
        The constant vector of the generated code (order ``eom.PARAMETERS``), as an array and as floats.
    force_weights : ndarray
        Weight (0 or 1) of each row of ``eom.generalized_forces`` (``eom.FORCE_TERMS``), from the options.
    drives, drive_kinds, motions : tuple
        Per rigid axis r, θ, φ: its :class:`~flexarm.parameters.AxisDrive`, the drive name, the prescribed
        motion (or None).
    free_coordinates, driven_coordinates : ndarray of int
        Indices of q whose Lagrange equation is solved, and of the axes driven by leadscrews or motions
        (their accelerations are given). The analyses and the compiled path read these, so the drive logic
        is defined here once.
    """

    def __init__(self, arm, modes, options, axes, motions=None):
        self.arm = arm
        self.options = options
        self.axes = axes
        self.n = int(modes.n)
        self.modes = ClampedFreeModes(self.n, modes.quadrature_points)
        self.eom = load_equations(self.n)
        self.dof = self.eom.DOF
        self.coordinates = tuple(self.eom.COORDINATES)
        self.p = self._constant_vector()
        # Python floats: the generated straight-line code runs ~3x faster on them than on numpy scalars.
        self.param_values = tuple(self.p.tolist())
        self.force_weights = self._weights()
        self.drives = tuple(getattr(axes, name) for name in RIGID_AXES)
        self.drive_kinds = tuple(d.drive for d in self.drives)
        # Prescribed motions (m or rad against s); a prescribed axis without one is held still.
        motions = motions or {}
        self.motions = tuple(motions.get(name, d.motion) for name, d in zip(RIGID_AXES, self.drives))
        self._driven_mask = np.zeros(self.dof, dtype=bool)
        for k, kind in enumerate(self.drive_kinds):
            self._driven_mask[k] = kind in ("leadscrew", "prescribed")
        self.free_coordinates = np.flatnonzero(~self._driven_mask)
        self.driven_coordinates = np.flatnonzero(self._driven_mask)
        self._ix_ff = np.ix_(self.free_coordinates, self.free_coordinates)
        self._ix_fc = np.ix_(self.free_coordinates, self.driven_coordinates)

    @classmethod
    def from_config(cls, config) -> "FlexibleArm":
        """Build the plant from a :class:`flexarm.parameters.RunConfig`."""
        motions = {a: config.motion_for(a) for a in RIGID_AXES if getattr(config.axes, a).drive == "prescribed"}
        return cls(config.arm, config.modes, config.model, config.axes, motions)

    # ------------------------------------------------------------------ constants
    def _constant_vector(self) -> np.ndarray:
        a = self.arm
        values = {
            "m1": a.m1,
            "mp": a.mp,
            "L1": a.L1,
            "L2": a.L2,
            "mu": a.mass_per_length,
            "EI": a.EI,
            "g": a.g,
        }
        tip = self.modes.tip_values()
        mid = self.modes.midpoint_values()
        for i in range(self.n):
            values[f"Pt{i + 1}"] = tip[i]
            values[f"Pm{i + 1}"] = mid[i]
        for name, (power, factors) in self.eom.INTEGRALS.items():
            values[name] = self.modes.integral(power, tuple(tuple(f) for f in factors))
        return np.array([values[name] for name in self.eom.PARAMETERS], dtype=float)

    def _weights(self) -> np.ndarray:
        o = self.options
        w = {
            "gravity_distributed": 1.0 if o.gravity_on_beam == "distributed" else 0.0,
            "gravity_lumped": 1.0 if o.gravity_on_beam == "lumped" else 0.0,
            "elastic": 1.0,
            "axial_centripetal": 1.0 if o.axial_stiffening else 0.0,
            # The report's eq. 31 counts the gravity part of the axial force as tension when the arm is
            # raised; the physical sign is compression (the outer part hangs on the inner part).
            "axial_gravity": (1.0 if o.axial_gravity_sign == "report" else -1.0) if o.axial_stiffening else 0.0,
            "distributed_load": 1.0 if o.distributed_load else 0.0,
        }
        return np.array([w[t] for t in self.eom.FORCE_TERMS])

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Generalized mass matrix M(q), shape (dof, dof) (kg, kg·m, kg·m² blocks)."""
        return self.eom.mass_matrix(_floats(q), self.param_values)

    def force_terms(self, q, qd) -> dict:
        """Each generalized-force contribution by name (before option weights), shape (dof,) each."""
        q, qd = _floats(q), _floats(qd)
        F = self.eom.generalized_forces(q, qd, self.param_values)
        out = {name: F[i] for i, name in enumerate(self.eom.FORCE_TERMS)}
        out["inertial"] = self.eom.inertial_forces(q, qd, self.param_values)
        return out

    def forces(self, q, qd, u=None) -> np.ndarray:
        """Right-hand side f(q, q̇, u) of M q̈ = f for the full (unconstrained) equations."""
        q, qd = _floats(q), _floats(qd)
        f = self.eom.inertial_forces(q, qd, self.param_values) + self.force_weights @ self.eom.generalized_forces(q, qd, self.param_values)
        if u is not None:
            f[:3] += u
        return f

    def rigid_inertia_theta(self, r: float) -> float:
        """D(r) of eq. 42: rigid moment of inertia of the arm about the pivot (kg·m²)."""
        return self.arm.pivot_inertia(r)

    def axis_locked(self, u) -> np.ndarray:
        """Boolean per rigid axis: a leadscrew axis whose input is within its lock threshold."""
        return np.array(
            [kind == "leadscrew" and abs(u[k]) <= self.drives[k].lock_threshold for k, kind in enumerate(self.drive_kinds)]
        )

    def state_derivative(self, t: float, q, qd, u):
        """(q̇, q̈) for the plant with its axis drives, given inputs ``u`` (3,).

        Raises
        ------
        SingularMassMatrixError
            if the free block of the mass matrix is not positive definite.
        """
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        q_rate = qd.copy()
        qdd = np.zeros(self.dof)
        locked = self.axis_locked(u)
        for k, kind in enumerate(self.drive_kinds):
            if kind == "leadscrew":
                if locked[k]:
                    q_rate[k] = 0.0  # self-locking: the screw does not turn without input
                else:
                    inertia = self.arm.m2 + self.arm.mp if k == 0 else self.rigid_inertia_theta(q[0])
                    qdd[k] = u[k] / inertia
            elif kind == "prescribed":
                motion = self.motions[k]
                qdd[k] = motion.acceleration(t) if motion is not None else 0.0
        # Checks in the simulator's documented order (flexarm.simulator): M finite, f finite, then the
        # positive-definiteness test.  The generated code runs on Python floats, whose ** raises
        # OverflowError where NumPy would give inf: both are the same non-finite model.
        try:
            M = self.mass_matrix(q)
        except OverflowError:
            M = None
        if M is None or not np.all(np.isfinite(M)):
            raise NonFiniteModelError(f"the mass matrix is not finite at t = {t:.6g} s (r = {q[0]:.6g} m)")
        try:
            f = self.forces(q, qd, u)
        except OverflowError:
            f = None
        if f is None or not np.all(np.isfinite(f)):
            raise NonFiniteModelError(f"the generalized forces are not finite at t = {t:.6g} s")
        F, C = self.free_coordinates, self.driven_coordinates
        rhs = f[F] - M[self._ix_fc] @ qdd[C]
        M_ff = M[self._ix_ff]
        try:
            # Cholesky only as the positive-definiteness test (the report's S flag): it is cheap at this
            # size, and cond(M_ff) >= (max/min of its diagonal)²; beyond 1e14 a solve would be noise.
            diag = np.abs(np.diag(np.linalg.cholesky(M_ff)))
            singular = diag.size and diag.min() <= SINGULAR_PIVOT_RATIO * diag.max()
        except np.linalg.LinAlgError:
            singular = True
        if singular:
            kappa = condition_number(M_ff)
            what = "not positive definite" if not np.isfinite(kappa) else f"condition number {kappa:.3g}"
            raise SingularMassMatrixError(
                f"mass matrix of the free coordinates is singular ({what}) at t = {t:.6g} s, "
                f"r = {q[0]:.6g} m, theta = {q[1]:.6g} rad", kappa)
        qdd[F] = np.linalg.solve(M_ff, rhs)
        return q_rate, qdd

    def free_block_condition(self, q) -> float:
        """2-norm condition number of the free-coordinate block of M(q) (inf: not positive definite; NaN: M
        is not finite, which the simulator names as such before it asks for the condition).

        The simulator stops a run when it passes ``solver.max_condition`` (the report's singular-matrix flag).
        """
        try:
            M = self.mass_matrix(q)
        except OverflowError:
            return np.nan
        if not np.all(np.isfinite(M)):
            return np.nan
        return condition_number(M[self._ix_ff])

    # ------------------------------------------------------------------ invariants
    def energies(self, q, qd) -> dict:
        """Energies (J): kinetic, gravity (the selected model), strain, axial, and their total.

        ``axial`` is ½ qᵀ K_g q of the axial-force stiffening with the current tension; it is a potential only
        when the rigid motion is steady (e.g. axes locked), as used by the energy tests.
        """
        return self.combine_energies(self.eom.energies(_floats(q), _floats(qd), self.param_values))

    def combine_energies(self, terms) -> dict:
        """The energies of :meth:`energies` from the generated terms (``eom.ENERGY_TERMS`` order; floats, or
        arrays over time with the terms along the first axis), combined as the model options select."""
        e = dict(zip(self.eom.ENERGY_TERMS, terms))
        w = dict(zip(self.eom.FORCE_TERMS, self.force_weights))
        gravity = e["gravity_distributed"] if self.options.gravity_on_beam == "distributed" else e["gravity_lumped"]
        axial = w["axial_centripetal"] * e["axial_centripetal"] + w["axial_gravity"] * e["axial_gravity"]
        out = {"kinetic": e["kinetic"], "gravity": gravity, "strain": e["strain"], "axial": axial}
        out["total"] = out["kinetic"] + gravity + out["strain"] + axial
        return out

    def angular_momentum_vertical(self, q, qd) -> float:
        """∂T/∂φ̇: angular momentum about the vertical axis through O (kg·m²/s)."""
        return float(self.mass_matrix(q)[2] @ np.asarray(qd, dtype=float))

    def tip_deflection(self, q) -> tuple[float, float]:
        """Tip deflections (V, W) at the payload, m: Σ Φ_i(1) q1_i and Σ Φ_i(1) q2_i."""
        tip = self.modes.tip_values()
        q = np.asarray(q, dtype=float)
        return float(tip @ q[3 : 3 + self.n]), float(tip @ q[3 + self.n :])

    def tip_position(self, q) -> np.ndarray:
        """Payload position in the inertial frame (I horizontal, J vertical up, K), m."""
        r, th, ph = q[0], q[1], q[2]
        V, W = self.tip_deflection(q)
        x = self.arm.L1 + r
        # body frame: i = cosθ(cosφ I − sinφ K) + sinθ J ... rotation about J by φ then about K by θ
        i_vec = np.array([np.cos(th) * np.cos(ph), np.sin(th), -np.cos(th) * np.sin(ph)])
        j_vec = np.array([-np.sin(th) * np.cos(ph), np.cos(th), np.sin(th) * np.sin(ph)])
        k_vec = np.array([np.sin(ph), 0.0, np.cos(ph)])
        return x * i_vec + V * j_vec + W * k_vec


def _floats(v):
    """A sequence of Python floats (the generated code is fastest on them)."""
    return v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]
