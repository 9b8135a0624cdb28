"""The report's integral-plus-state-feedback servo (Section 3, eq. 46, Figure 8, Appendix IV).

Each rigid axis k ∈ (r, θ, φ) has its own loop, designed on the rigid-body model linearized at
(r, θ, φ) = (r_lin, 0, 0) with the nominal inertia m_k (m2 + mp for r; α = D(r_lin) of eq. 42 for θ and φ)::

    u_k = −m_k ω_k² (x_k − s_k) − 2 ζ_k ω_k m_k (ẋ_k − v_k) + K^I_k z_k,      ż_k = ref_k − x_k

The state-feedback gains (eq. 46) place the inner-loop poles at s² + 2ζω s + ω²; the integral gain K^I
is chosen on the root locus of K^I/(m_k s (s² + 2ζω s + ω²)) (eq. 4-17).  ``s_k`` is the point the
proportional term acts about: the reference (``"error"``, as the report's listing does for r) or the
linearization point (``"state"``, as the listing does for θ and φ; eq. 46 acting on the state); ``v_k`` the
rate the rate term acts about: 0 (``"state"``, the report's) or the reference's rate (``"error"``, tracking a
moving reference, e.g. a planned motion whose feed-forward efforts do the work).
Only the rigid coordinates are measured: the flexible motion is not fed back.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..references.base import ReferenceSignal
from .base import Controller, ControllerJacobians, Reference

AXES = ("r", "theta", "phi")


def breakaway_integral_gain(omega: float, zeta: float, nominal_inertia: float) -> float:
    """Integral gain at the real-axis breakaway point of the root locus of eq. 4-17.

    The closed-loop characteristic polynomial is m s³ + 2ζω m s² + ω² m s + K^I; the breakaway point is the
    root of d/ds[s(s² + 2ζωs + ω²)] = 3s² + 4ζωs + ω² nearest the origin, and K^I = −m s(s² + 2ζωs + ω²)
    there.  For ζ = 1 this is K^I = 4 m ω³/27.

    Raises
    ------
    ValueError
        if ζ < √3/2, where the locus leaves the origin without a real breakaway point.
    """
    disc = 16 * zeta**2 * omega**2 - 12 * omega**2
    if disc < 0:
        raise ValueError(
            f"zeta = {zeta!r} (a servo axis's damping ratio, servo.zeta_r, zeta_theta or zeta_phi): the root locus "
            "has no real breakaway point for zeta < sqrt(3)/2 (use servo.ki_rule = 'given')"
        )
    s = (-4 * zeta * omega + np.sqrt(disc)) / 6  # the breakaway nearer the origin
    return float(-nominal_inertia * s * (s**2 + 2 * zeta * omega * s + omega**2))


class IntegralStateFeedback(Controller):
    """The report's servo: decoupled integral-plus-state-feedback loops on r, θ and φ.

    Parameters
    ----------
    omega : sequence of 3 floats
        Servo natural frequencies ω_r, ω_θ, ω_φ (rad/s).
    zeta : sequence of 3 floats
        Damping ratios ζ (dimensionless).
    ki : sequence of 3 floats or None
        Integral gains K^I (N/(m·s), N·m/(rad·s), N·m/(rad·s)); None means the breakaway gains.
    nominal_inertia : sequence of 3 floats
        m_k: (m2 + mp) in kg, α in kg·m², α in kg·m².
    reference : flexarm.references.ReferenceSignal
        References of the loops (r m, θ rad, φ rad): the step :class:`Reference`, or any reference signal (a
        profile, a table, a planned motion).
    linearization_point : sequence of 3 floats
        (r_lin m, 0, 0): the equilibrium the design linearizes about.
    proportional_on : sequence of 3 str
        ``"error"`` or ``"state"`` per axis (see module docstring).
    rate_on : sequence of str, optional
        ``"state"`` (default, the report's) or ``"error"`` per axis: the rate term on ẋ or on ẋ − ẋ_ref.
    axes : sequence of str, optional
        Names of the controlled coordinates (default ``("r", "theta", "phi")``); the integrator states are
        ``z_<axis>``.  Any number of loops may be given, all sequences above then have that length.
    coordinates : sequence of int, optional
        Index in q of each loop's measured coordinate (default 0, 1, 2, …).
    n_inputs : int, optional
        Length of the plant's input vector u (default: the number of loops); loop k drives
        u[coordinates[k]], the other inputs are zero (e.g. the two-mass model's F2).
    state_units : sequence of str, optional
        Units of the integrator states (default m·s, rad·s, rad·s).

    Attributes
    ----------
    kp, kd, ki : ndarray
        Proportional, rate and integral gains per loop.
    uses_reference : ndarray of bool
        Per loop, whether the proportional term acts on the error to the reference (``"error"``) rather
        than on the state about the linearization point (``"state"``).
    """

    state_names: tuple[str, ...] = ("z_r", "z_theta", "z_phi")
    state_units: tuple[str, ...] = ("m*s", "rad*s", "rad*s")

    def __init__(self, omega, zeta, ki, nominal_inertia, reference: ReferenceSignal, linearization_point,
                 proportional_on=("error", "state", "state"), axes=AXES, coordinates=None, n_inputs=None,
                 state_units=None, rate_on=None):
        self.omega = np.asarray(omega, dtype=float)
        self.zeta = np.asarray(zeta, dtype=float)
        self.nominal_inertia = np.asarray(nominal_inertia, dtype=float)
        if ki is None:
            ki = [breakaway_integral_gain(w, z, m) for w, z, m in zip(self.omega, self.zeta, self.nominal_inertia)]
        self.ki = np.asarray(ki, dtype=float)
        self.kp = self.nominal_inertia * self.omega**2  # eq. 46, position gains
        self.kd = 2 * self.zeta * self.omega * self.nominal_inertia  # eq. 46, rate gains
        self.reference = reference
        self.linearization_point = np.asarray(linearization_point, dtype=float)
        self.axes = tuple(axes)
        self.coordinates = np.arange(len(self.axes)) if coordinates is None else np.asarray(coordinates, dtype=int)
        # the default (loop k measures q[k]) is a plain slice: cheaper than fancy indexing in the RHS
        self._measured = slice(0, len(self.axes)) if coordinates is None else self.coordinates
        self.n_inputs = len(self.axes) if n_inputs is None else int(n_inputs)
        if tuple(self.axes) != AXES:
            self.state_names = tuple(f"z_{a}" for a in self.axes)
            self.state_units = tuple(state_units) if state_units is not None else ("",) * len(self.axes)
        for k, mode in enumerate(proportional_on):
            if mode not in ("error", "state"):
                raise ValueError(f"servo.proportional_on_{self.axes[k]} = {mode!r}: must be 'error' or 'state'")
        self.proportional_on = tuple(proportional_on)
        self.uses_reference = np.array([m == "error" for m in self.proportional_on])
        self.rate_on = tuple(rate_on) if rate_on is not None else ("state",) * len(self.axes)
        for k, mode in enumerate(self.rate_on):
            if mode not in ("error", "state"):
                raise ValueError(f"servo.rate_on_{self.axes[k]} = {mode!r}: must be 'error' or 'state'")
        self.uses_reference_rate = np.array([m == "error" for m in self.rate_on])
        self.loop_frequency = self._fastest_pole()

    @classmethod
    def from_config(cls, config) -> "IntegralStateFeedback":
        """The report's servo from a :class:`flexarm.parameters.RunConfig`."""
        s, a = config.servo, config.arm
        r_lin = s.linearization_r
        try:
            alpha = a.pivot_inertia(r_lin)  # nominal inertia at the linearization point (r_lin, 0, 0)
        except OverflowError:  # (Python floats: servo.linearization_r = 1e300 was a traceback)
            alpha = math.inf
        if not math.isfinite(alpha):
            raise ParameterError(f"servo.linearization_r = {r_lin:g} m gives no finite nominal inertia α = D(r_lin) "
                                 f"of the servo design: must give a finite one (the protruding length r is at most "
                                 f"arm.L2 = {a.L2:g} m)")
        ref = config.reference
        with np.errstate(over="ignore", invalid="ignore"):  # an overflowing gain is refused below, by name
            servo = cls(
                omega=(s.omega_r, s.omega_theta, s.omega_phi),
                zeta=(s.zeta_r, s.zeta_theta, s.zeta_phi),
                ki=None if s.ki_rule == "breakaway" else (s.ki_r, s.ki_theta, s.ki_phi),
                nominal_inertia=(a.m2 + a.mp, alpha, alpha),
                reference=Reference((ref.r, ref.theta, ref.phi)),
                linearization_point=(r_lin, 0.0, 0.0),
                proportional_on=(s.proportional_on_r, s.proportional_on_theta, s.proportional_on_phi),
                rate_on=(s.rate_on_r, s.rate_on_theta, s.rate_on_phi),
            )
        for k, axis in enumerate(AXES):
            gains = {"k_p = α ω²": servo.kp[k], "k_d = 2 ζ ω α": servo.kd[k], "k_I": servo.ki[k]}
            bad = {name: g for name, g in gains.items() if not np.isfinite(g)}
            if bad:  # a finite parameter whose gain overflows: the run would fail at t = 0 with u not finite
                said = ", ".join(f"{name} = {g:g}" for name, g in bad.items())
                unit = "kg" if axis == "r" else "kg·m²"
                raise ParameterError(f"the {axis} servo's gains overflow ({said}) with servo.omega_{axis} = "
                                     f"{s.for_axis(axis)['omega']:g} rad/s, servo.zeta_{axis} = "
                                     f"{s.for_axis(axis)['zeta']:g} and the arm's nominal inertia α = "
                                     f"{servo.nominal_inertia[k]:g} {unit} (its masses at servo.linearization_r): "
                                     "must give finite gains")
        return servo

    def output(self, t, q, qd, z):
        ref = self.reference(t)
        x, xd = q[self._measured], qd[self._measured]
        setpoint = np.where(self.uses_reference, ref, self.linearization_point)
        if self.uses_reference_rate.any():
            xd = xd - np.where(self.uses_reference_rate, self.reference.velocity(t), 0.0)
        loops = -self.kp * (x - setpoint) - self.kd * xd + self.ki * z
        if self.n_inputs == len(self.axes):
            return loops
        u = np.zeros(self.n_inputs)
        u[self.coordinates] = loops
        return u

    def state_derivative(self, t, q, qd, z):
        return self.reference(t) - q[self._measured]

    def holding_state(self, q, qd, u_hold):
        """The integrators z that give the holding input ``u_hold`` (N, N·m) at (q, q̇) with the reference at
        its goal: ki z = u_hold + kp (x − s) + kd ẋ per loop (m·s, rad·s; zero for a loop without integral
        gain), so that :meth:`output` returns exactly ``u_hold`` there."""
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        hold = np.asarray(u_hold, dtype=float)
        if self.n_inputs != len(self.axes):
            hold = hold[self.coordinates]
        setpoint = np.where(self.uses_reference, self.reference(np.inf), self.linearization_point)
        return (hold + self.kp * (q[self._measured] - setpoint) + self.kd * qd[self._measured]) / np.where(
            self.ki != 0, self.ki, np.inf)

    def linear_jacobians(self, t, q, qd, z) -> ControllerJacobians:
        """The servo's exact Jacobians (eq. 46): ∂u/∂(r, θ, φ) = −diag(kp), ∂u/∂(ṙ, θ̇, φ̇) = −diag(kd),
        ∂u/∂z = diag(ki), ∂u/∂ref = diag(kp) on the loops whose proportional term acts on the error; ż = ref − x.
        Shapes as :meth:`Controller.linear_jacobians`; ``exact`` True.  A subclass that computes u or ż otherwise
        gets the central differences of its own (as :meth:`linear_form` gives it no block form)."""
        if not self._keeps_dynamics_of(IntegralStateFeedback):
            return super().linear_jacobians(t, q, qd, z)
        dof = len(q)
        Kx = np.zeros((3, 2 * dof))
        Kx[:, :3] = -np.diag(self.kp)
        Kx[:, dof : dof + 3] = -np.diag(self.kd)
        Kz = np.diag(self.ki)
        Kr = np.diag(np.where(self.uses_reference, self.kp, 0.0))
        Zx = np.zeros((3, 2 * dof))
        Zx[:, :3] = -np.eye(3)
        return ControllerJacobians(Kx, Kz, Kr, Zx, np.zeros((3, 3)), np.eye(3), True)

    def linear_form(self):
        """:meth:`to_linear`, unless a subclass computes u or ż otherwise (then None)."""
        return self.to_linear() if self._keeps_dynamics_of(IntegralStateFeedback) else None

    def to_linear(self, input_names=None, coordinate_labels=None, coordinate_units=None):
        """The same servo as a :class:`~flexarm.controllers.linear.LinearController` (the form the compiled
        path runs): sensors = the measured coordinates and their rates, block inputs
        w = [x − s (per loop), ẋ − v (per loop), x − ref (per loop)], z = the integrators, and

            u = D w + C z with D = [−diag(kp), −diag(kd), 0], C = diag(ki);   ż = B w with B = [0, 0, −I],

        which evaluates −kp (x − s) − kd ẋ + ki z and ref − x in the same order as :meth:`output` and
        :meth:`state_derivative`, so both give the same numbers.

        Parameters
        ----------
        input_names : sequence of str, optional
            Names of the plant inputs (default F_c, T_c_theta, T_c_phi; its length is ``n_inputs``).
        coordinate_labels, coordinate_units : sequence of str, optional
            Column names and units of the measured coordinates (default: the loop axes, m and rad).
        """
        from ..sensors import CoordinateSensor
        from .linear import LinearController

        n, m = len(self.axes), self.n_inputs
        names = tuple(input_names) if input_names is not None else (
            ("F_c", "T_c_theta", "T_c_phi") if m == 3 else tuple(f"u{k + 1}" for k in range(m)))
        labels = list(coordinate_labels) if coordinate_labels is not None else list(self.axes)
        units = list(coordinate_units) if coordinate_units is not None else (
            ["m", "rad", "rad"] if tuple(self.axes) == AXES else ["m"] * n)
        sensors = [CoordinateSensor(self.coordinates, labels, units),
                   CoordinateSensor(self.coordinates, labels, units, rates=True)]
        inputs = []
        for k, axis in enumerate(self.axes):
            inputs.append((labels[k], f"ref_{axis}" if self.uses_reference[k] else float(self.linearization_point[k])))
        inputs += [(f"{label}_dot", f"ref_{axis}_dot" if self.uses_reference_rate[k] else 0.0)
                   for k, (label, axis) in enumerate(zip(labels, self.axes))]
        inputs += [(labels[k], f"ref_{axis}") for k, axis in enumerate(self.axes)]
        D = np.zeros((m, 3 * n))
        C = np.zeros((m, n))
        for k, i in enumerate(self.coordinates):
            D[i, k] = -self.kp[k]
            D[i, n + k] = -self.kd[k]
            C[i, k] = self.ki[k]
        B = np.hstack([np.zeros((n, 2 * n)), -np.eye(n)])
        return LinearController(
            self.reference, sensors, inputs, np.zeros((n, n)), B, C, D, state_names=self.state_names,
            state_units=self.state_units, axes=self.axes, input_names=names, name="servo",
            description={"servo": self.describe()}, loop_frequency=self.loop_frequency)

    def _fastest_pole(self) -> float | None:
        """The fastest closed-loop pole of the axes on their nominal rigid models, ``|s|`` in rad/s
        (:attr:`Controller.loop_frequency`); None if a gain is not finite (refused by name in
        :meth:`from_config`).  The roots of the monic s³ + 2ζω s² + ω² s + k_I/m: m ω² may overflow."""
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            monic = [np.array([1.0, 2 * zt * w, w**2, k / m]) for m, zt, w, k in
                     zip(self.nominal_inertia, self.zeta, self.omega, self.ki)]
        if not monic or not all(np.all(np.isfinite(p)) for p in monic):
            return None
        return float(max(np.max(np.abs(np.roots(p))) for p in monic))

    def closed_loop_polynomials(self) -> list[np.ndarray]:
        """Characteristic polynomial (highest power first) of each axis loop on its nominal rigid model."""
        return [np.array([m, m * 2 * zt * w, m * w**2, k]) for m, zt, w, k in
                zip(self.nominal_inertia, self.zeta, self.omega, self.ki)]

    def describe(self) -> dict:
        return {
            "type": "IntegralStateFeedback",
            "axes": list(self.axes),
            "omega": self.omega.tolist(),
            "zeta": self.zeta.tolist(),
            "nominal_inertia": self.nominal_inertia.tolist(),
            "kp": self.kp.tolist(),
            "kd": self.kd.tolist(),
            "ki": self.ki.tolist(),
            "proportional_on": list(self.proportional_on),
            "rate_on": list(self.rate_on),
            "linearization_point": self.linearization_point.tolist(),
            # the report's step as its values; any other reference as it describes itself
            "reference": self.reference.servo_record(),
        }
