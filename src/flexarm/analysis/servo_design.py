"""The servo design of the report, computed: Table 2, eq. 46 (K_s), Table 3, the root loci of Figures 37–39.

The report designs one loop per rigid axis k ∈ (r, θ, φ) on the rigid-body model linearized at
(r, θ, φ) = (r_lin, 0, 0) (Section 3, Appendix IV).  There every axis is a double integrator
``m_k ẍ_k = u_k`` (the leadscrews carry the weight; gravity has no moment about the vertical φ axis), with
``m_k`` = m2 + mp (r, kg) or α = D(r_lin) (θ, φ, kg·m²).  This module

- linearizes flexarm's own rigid plant (:class:`flexarm.plant.FlexibleArm` with n = 0, leadscrews moving,
  i.e. sgn|u| = 1 as the report's linearization) to get A and B, and computes the state-feedback gain of
  Appendix IV literally, K_s = B⁺ (A − A_d) (eq. 4-8, B⁺ the pseudo-inverse), for the desired poles
  s² + 2ζω_n s + ω_n² of each axis;
- gives Table 2: the settling time by the report's rule (N = 4 time constants of τ = 1/(ζω_n), the 2 %
  criterion of an exponential envelope, e⁻⁴ = 1.8 %), and the exact 2 % settling times of the inner loop
  and of the whole loop with its integral gain;
- gives Table 3: the inner-loop transfer function G_k(s) = 1/(m_k (s² + 2ζω_n s + ω_n²)) and the
  open-loop transfer function of the integral-gain root locus G'_k(s) = K^I/(m_k s (s² + 2ζω_n s + ω_n²))
  (eq. 4-17), as python-control transfer functions;
- finds the integral gain at the locus's breakaway point numerically, as the stationary point
  dK/ds = 0 of K(s) = −1/G'(s)|_{K^I=1} on the locus's real-axis branch nearest the origin (a local
  maximum of K along the axis, where the branches from the origin and from the inner-loop poles meet).
  This is independent of the closed form
  :func:`flexarm.controllers.integral_state_feedback.breakaway_integral_gain`; the tests compare them.

The printed K^I (the scenario's ``servo.ki_*``) are shown beside the computed ones.  No gain is typed in here.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import control
import numpy as np
from scipy import linalg, optimize

from ..controllers.integral_state_feedback import AXES, IntegralStateFeedback, breakaway_integral_gain
from ..errors import ParameterError
from ..json_values import jsonable


#: Settling criterion of Table 2: the response stays within 2 % of its final value.
SETTLING_THRESHOLD = 0.02
#: Table 2's "number of time constants" (e⁻⁴ ≈ 1.8 % ≤ 2 %).
TIME_CONSTANTS_TO_SETTLE = 4
#: Report figure number of each axis's root locus.
ROOT_LOCUS_FIGURES = {"r": 37, "theta": 38, "phi": 39}
AXIS_SYMBOLS = {"r": "r", "theta": "θ", "phi": "φ"}
INERTIA_UNITS = {"r": "kg", "theta": "kg·m²", "phi": "kg·m²"}
KI_UNITS = {"r": "N/(m·s)", "theta": "N·m/(rad·s)", "phi": "N·m/(rad·s)"}
KP_UNITS = {"r": "N/m", "theta": "N·m/rad", "phi": "N·m/rad"}
KD_UNITS = {"r": "N·s/m", "theta": "N·m·s/rad", "phi": "N·m·s/rad"}


# ---------------------------------------------------------------------------------------------- numerics
def _step_response_exact(A, B, C, D):
    """Closure y(t) of the unit step response of (A, B, C, D) by the matrix exponential (SISO)."""
    A = np.asarray(A, float)
    B = np.asarray(B, float).reshape(-1)
    C = np.asarray(C, float).reshape(-1)
    d = float(np.asarray(D, float).reshape(-1)[0])
    Ainv_B = np.linalg.solve(A, B)

    def y(t: float) -> float:
        return float(C @ (linalg.expm(A * t) @ Ainv_B - Ainv_B) + d)

    final = float(-C @ Ainv_B + d)
    return y, final


def settling_time(tf, threshold: float = SETTLING_THRESHOLD) -> float:
    """Exact settling time (s) of the unit step response of a stable SISO transfer function.

    The last time the response is outside ``threshold`` × |final value| of its final value, found on a
    fine grid of the exact (matrix-exponential) response and refined by Brent's method.

    Parameters
    ----------
    tf : control.TransferFunction
        Stable, with a non-zero DC gain.
    threshold : float
        Relative band (0.02: the 2 % criterion).
    """
    ss = control.tf2ss(tf)
    y, final = _step_response_exact(ss.A, ss.B, ss.C, ss.D)
    slowest = np.min(np.abs(np.real(control.poles(tf))))
    t_max = 30.0 / slowest
    grid = np.linspace(0.0, t_max, 1501)
    Phi = linalg.expm(np.asarray(ss.A, float) * (grid[1] - grid[0]))
    B = np.asarray(ss.B, float).reshape(-1)
    C = np.asarray(ss.C, float).reshape(-1)
    d = float(np.asarray(ss.D, float).reshape(-1)[0])
    Ainv_B = np.linalg.solve(np.asarray(ss.A, float), B)
    E = np.eye(len(B))
    errors = np.empty(grid.size)
    for k in range(grid.size):
        errors[k] = abs(float(C @ (E @ Ainv_B - Ainv_B) + d) - final)
        E = Phi @ E
    band = threshold * abs(final)
    outside = np.flatnonzero(errors > band)
    if outside.size == 0:
        return 0.0
    k = outside[-1]
    if k == grid.size - 1:
        raise ValueError("the step response does not settle within 30 slowest time constants")
    return float(optimize.brentq(lambda t: abs(y(t) - final) - band, grid[k], grid[k + 1], xtol=1e-12))


def _settling_or_nan(tf) -> float:
    """:func:`settling_time`, or NaN where it cannot be computed: a response that does not settle within its
    grid (servo.zeta = 1e300), or a state matrix that is singular to working precision (servo.omega = 1e-300)."""
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return settling_time(tf)
    except (ValueError, np.linalg.LinAlgError, OverflowError):
        return math.nan


def locus_breakaway(open_loop) -> tuple[float, float]:
    """Breakaway point (1/s) and gain of the root locus of 1 + K·open_loop(s) = 0 nearest the origin.

    On the real axis the locus gain is K(σ) = −1/G(σ); the branches meet (and leave the axis) where K has a
    local maximum, dK/dσ = 0.  dK/dσ is evaluated by the complex-step derivative of −1/G (exact to rounding),
    with G evaluated by python-control; the stationary points are bracketed on a grid left of the origin and
    refined by Brent's method.  Returns the one nearest the origin with K > 0 that is a maximum.

    Raises
    ------
    ValueError
        if the locus has no real breakaway point (e.g. ζ < √3/2 for eq. 4-17).
    """
    poles = np.asarray(control.poles(open_loop))
    scale = float(np.max(np.abs(poles))) or 1.0

    def gain(s: float) -> float:
        return float(np.real(-1.0 / open_loop(complex(s))))

    h = 1e-20 * scale

    def dgain(s):
        """dK/dσ by the complex step: Im(−1/G(σ + ih))/h (vectorized over σ)."""
        return np.imag(-1.0 / open_loop(np.asarray(s, float) + 1j * h)) / h

    # stay clear of the real open-loop poles (the gain is zero there, its slope infinite)
    grid = -np.linspace(1e-6, 3.0, 30001) * scale
    real_poles = poles[np.abs(poles.imag) < 1e-9 * scale].real
    keep = np.all(np.abs(grid[:, None] - real_poles[None, :]) > 1e-6 * scale, axis=1)
    grid = grid[keep]
    slope = np.asarray(dgain(grid), float)
    # walking left from the origin K rises (dK/dσ < 0) up to a maximum, where dK/dσ changes sign to > 0
    for k in np.flatnonzero((slope[:-1] < 0) & (slope[1:] >= 0)):
        if abs(grid[k + 1] - grid[k]) < 1e-3 * scale:
            s_b = float(optimize.brentq(lambda s: float(dgain(s)), grid[k + 1], grid[k], xtol=1e-14 * scale))
            if gain(s_b) > 0:
                return s_b, gain(s_b)
    raise ValueError("the root locus has no real breakaway point left of the origin")


# ---------------------------------------------------------------------------------------------- design
@dataclass
class AxisDesign:
    """Design of one axis loop (SI units; see :data:`INERTIA_UNITS`, :data:`KI_UNITS`).

    Attributes
    ----------
    axis : {"r", "theta", "phi"}
    inertia : float
        Nominal inertia m_k of the linearized rigid plant 1/(m_k s²): kg (r) or kg·m² (θ, φ).
    zeta, omega_n : float
        Damping ratio and natural frequency (rad/s) of the inner-loop poles.
    time_constant : float
        τ = 1/(ζ ω_n), s.
    settling_time_rule : float
        Table 2's settling time: N τ with N = 4 (2 % criterion of the envelope), s.
    settling_time_inner, settling_time_loop : float
        Exact 2 % settling times (s) of the inner loop (reference force → position, eq. 4-16) and of the
        whole loop with the integral gain ``ki`` (reference → position, proportional term as configured).
    kp, kd : float
        State-feedback gains of eq. 46 from K_s (N/m, N·s/m for r; N·m/rad, N·m·s/rad for θ, φ).
    inner_loop, open_loop : control.TransferFunction
        Table 3: G_k = 1/(m_k (s² + 2ζω_n s + ω_n²)) and G'_k/K^I = 1/(m_k s (s² + 2ζω_n s + ω_n²)).
    breakaway_point : float
        s_b (1/s) where the real-axis branches of the locus of G'_k meet.
    breakaway_gain : float
        K^I at s_b, found numerically from the locus (dK/ds = 0).
    breakaway_gain_closed_form : float
        The same from :func:`breakaway_integral_gain` (for comparison).
    ki_report : float
        The printed (configured ``servo.ki_*``) integral gain.
    ki : float
        The gain the servo uses (``ki_report`` or the breakaway gain, per ``servo.ki_rule``).
    proportional_on : {"error", "state"}
    closed_loop_poles : numpy.ndarray
        Roots of m s³ + 2ζω_n m s² + ω_n² m s + K^I with K^I = ``ki`` (1/s).
    """

    axis: str
    inertia: float
    zeta: float
    omega_n: float
    time_constant: float
    settling_time_rule: float
    settling_time_inner: float
    settling_time_loop: float
    kp: float
    kd: float
    inner_loop: object
    open_loop: object
    breakaway_point: float
    breakaway_gain: float
    breakaway_gain_closed_form: float
    ki_report: float
    ki: float
    proportional_on: str
    closed_loop_poles: np.ndarray

    def loop_transfer_function(self, ki: float | None = None):
        """Reference → position of the whole loop (integral + state feedback) on the rigid plant."""
        ki = self.ki if ki is None else ki
        m = self.inertia
        den = [m, self.kd, self.kp, ki]
        num = [self.kp, ki] if self.proportional_on == "error" else [ki]
        return control.tf(num, den)

    def to_dict(self) -> dict:
        """JSON-ready (strict JSON: a quantity that does not exist, e.g. no breakaway point, is None)."""
        return jsonable({
            "axis": self.axis,
            "inertia": self.inertia,
            "inertia_unit": INERTIA_UNITS[self.axis],
            "zeta": self.zeta,
            "omega_n": self.omega_n,
            "omega_n_hz": self.omega_n / (2 * math.pi),  # f_n = ω_n/2π (Hz) beside ω_n (rad/s)
            "time_constant": self.time_constant,
            "time_constants_to_settle": TIME_CONSTANTS_TO_SETTLE,
            "settling_threshold": SETTLING_THRESHOLD,
            "settling_time_rule": self.settling_time_rule,
            "settling_time_inner": self.settling_time_inner,
            "settling_time_loop": self.settling_time_loop,
            "kp": self.kp,
            "kd": self.kd,
            "inner_loop": _tf_dict(self.inner_loop),
            "open_loop_per_unit_ki": _tf_dict(self.open_loop),
            "breakaway_point": self.breakaway_point,
            "breakaway_gain": self.breakaway_gain,
            "breakaway_gain_closed_form": self.breakaway_gain_closed_form,
            "ki_report": self.ki_report,
            "ki": self.ki,
            "ki_unit": KI_UNITS[self.axis],
            "proportional_on": self.proportional_on,
            "closed_loop_poles": [[float(p.real), float(p.imag)] for p in self.closed_loop_poles],
        }, nonfinite="null")


@dataclass
class ServoDesign:
    """The report's servo design for one configuration: one :class:`AxisDesign` per axis and K_s.

    Attributes
    ----------
    name : str
        The configuration's name (e.g. "base", "fast").
    linearization_point : tuple
        (r_lin m, θ = 0, φ = 0).
    A, B : numpy.ndarray
        Linearized rigid plant (6×6, 6×3), states (r, θ, φ, ṙ, θ̇, φ̇), inputs (F_c, T_c_theta, T_c_phi).
    A_desired : numpy.ndarray
        A_d of eq. 4-11 (6×6).
    K_s : numpy.ndarray
        State-feedback gain matrix of eq. 46 (3×6): B⁺ (A − A_d).
    axes : dict[str, AxisDesign]
    """

    name: str
    linearization_point: tuple
    A: np.ndarray
    B: np.ndarray
    A_desired: np.ndarray
    K_s: np.ndarray
    axes: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "linearization_point": list(self.linearization_point),
            "states": ["r", "theta", "phi", "r_dot", "theta_dot", "phi_dot"],
            "inputs": ["F_c", "T_c_theta", "T_c_phi"],
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "A_desired": self.A_desired.tolist(),
            "K_s": self.K_s.tolist(),
            "axes": {k: v.to_dict() for k, v in self.axes.items()},
        }


def _tf_dict(tf) -> dict:
    num, den = control.tfdata(tf)
    return {"num": np.asarray(num[0][0], float).tolist(), "den": np.asarray(den[0][0], float).tolist()}


def linearized_rigid_plant(config) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of flexarm's rigid plant (n = 0) at (r_lin, 0, 0) at rest, leadscrews moving (sgn|u| = 1).

    The design model is the report's (Appendix III): r and θ on leadscrews, φ free, whatever drives
    ``config.axes`` gives the simulated arm (the servo's gains do not depend on them either).
    Central differences of :meth:`FlexibleArm.state_derivative` (exact to rounding: the model is smooth
    there).  A leadscrew axis is locked when its input is exactly zero; the report linearizes the moving
    screw (sgn|u| = 1), so the inputs are offset by 1e-9 (N, N·m), far below any term that matters.
    """
    from dataclasses import replace

    from ..parameters import AxesSettings
    from ..plant import FlexibleArm

    plant = FlexibleArm(config.arm, replace(config.modes, n=0), config.model, AxesSettings())
    r_lin = config.servo.linearization_r
    x0 = np.array([r_lin, 0.0, 0.0, 0.0, 0.0, 0.0])
    u0 = np.full(3, 1e-9)

    def f(x, u):
        rate, acc = plant.state_derivative(0.0, x[:3], x[3:], u)
        return np.concatenate([rate, acc])

    h = 1e-6
    A = np.column_stack([(f(x0 + h * e, u0) - f(x0 - h * e, u0)) / (2 * h) for e in np.eye(6)])
    hu = 1e-3
    B = np.column_stack([(f(x0, u0 + hu * e) - f(x0, u0 - hu * e)) / (2 * hu) for e in np.eye(3)])
    A[np.abs(A) < 1e-9] = 0.0
    B[np.abs(B) < 1e-9] = 0.0
    return A, B


def servo_design(config) -> ServoDesign:
    """The report's servo design (Section 3, Appendix IV, Tables 2–3) for a configuration.

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        Uses ``arm``, ``axes``, ``model`` and ``servo`` (ω_n, ζ, printed K^I, ``ki_rule``,
        ``linearization_r``, ``proportional_on_*``).
    """
    s = config.servo
    IntegralStateFeedback.from_config(config)  # gains that overflow are refused by name (they were tracebacks here)
    with np.errstate(over="ignore", invalid="ignore"):
        A, B = linearized_rigid_plant(config)
    with np.errstate(divide="ignore"):
        inertias = 1.0 / np.diag(B[3:, :3])
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and np.all(np.isfinite(inertias))):
        # (arm.mp = 1e300: the inertia 1/B is inf, numpy's LinAlgError in the closed loop's roots)
        a = config.arm
        raise ParameterError(f"the servo design's linearized rigid arm at servo.linearization_r = "
                             f"{s.linearization_r:g} m is not finite with arm.m1 = {a.m1:g}, arm.m2 = {a.m2:g}, "
                             f"arm.mp = {a.mp:g} kg, arm.L1 = {a.L1:g}, arm.L2 = {a.L2:g} m: these values are out of "
                             "any physical range")
    omega = np.array([s.omega_r, s.omega_theta, s.omega_phi])
    zeta = np.array([s.zeta_r, s.zeta_theta, s.zeta_phi])
    A_d = np.zeros((6, 6))
    A_d[:3, 3:] = np.eye(3)
    A_d[3:, :3] = -np.diag(omega**2)
    A_d[3:, 3:] = -np.diag(2 * zeta * omega)
    K_s = np.linalg.pinv(B) @ (A - A_d)  # eq. 4-8 with the pseudo-inverse of Appendix IV
    K_s[np.abs(K_s) < 1e-9 * np.max(np.abs(K_s))] = 0.0
    axes = {}
    # (an absurd but finite value, servo.zeta = 1e300 or servo.omega = 1e-300, overflows on the way: its numbers
    # come out inf or NaN, without NumPy's warnings, python-control's polynomials' included)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for k, axis in enumerate(AXES):
            m = float(inertias[k])
            w, z = float(omega[k]), float(zeta[k])
            inner = control.tf([1.0], [m, 2 * z * w * m, w**2 * m])
            open_loop = control.tf([1.0], [m, 2 * z * w * m, w**2 * m, 0.0])
            try:
                s_b, k_b = locus_breakaway(open_loop)
            except ValueError:
                s_b, k_b = math.nan, math.nan
            try:
                k_closed = breakaway_integral_gain(w, z, m)
            except (ValueError, OverflowError):  # (none; or servo.zeta = 1e300: ζ²ω² beyond a float)
                k_closed = math.nan
            ki_report = float(getattr(s, f"ki_{axis}"))
            ki = k_b if s.ki_rule == "breakaway" else ki_report
            design = AxisDesign(
                axis=axis, inertia=float(m), zeta=z, omega_n=w,
                time_constant=1.0 / (z * w) if z > 0 else math.inf,
                settling_time_rule=TIME_CONSTANTS_TO_SETTLE / (z * w) if z > 0 else math.inf,
                settling_time_inner=math.nan, settling_time_loop=math.nan,
                kp=float(K_s[k, k]), kd=float(K_s[k, 3 + k]),
                inner_loop=inner, open_loop=open_loop, breakaway_point=s_b, breakaway_gain=k_b,
                breakaway_gain_closed_form=k_closed, ki_report=ki_report, ki=float(ki),
                proportional_on=getattr(s, f"proportional_on_{axis}"),
                closed_loop_poles=np.sort_complex(np.roots([m, 2 * z * w * m, w**2 * m, ki])),
            )
            if z > 0:
                design.settling_time_inner = _settling_or_nan(inner)
                if np.all(design.closed_loop_poles.real < 0) and ki > 0:
                    design.settling_time_loop = _settling_or_nan(design.loop_transfer_function())
            axes[axis] = design
    return ServoDesign(name=config.name, linearization_point=(s.linearization_r, 0.0, 0.0), A=A, B=B,
                       A_desired=A_d, K_s=K_s, axes=axes)
