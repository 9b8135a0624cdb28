"""Plug-in ``lqr``: full-state linear-quadratic regulator with integral action, designed on flexarm's exact
linearization at the goal.

Design model: the design arm (``[design]``) linearized exactly at the goal held at rest
(:func:`flexarm.design.model.goal_linearization`), δẋ = A δx + B δu with x = (q, q̇) — joints *and* modal
coordinates — augmented with the integrators of the joint errors, ż = ref − x_joint (as the report's servo):

    A_a = [[A, 0], [−S, 0]],   B_a = [[B], [0]]        (S picks r, θ, φ from x)

and u = −K [δx; z] minimises ∫ (xᵀ Q x + zᵀ Q_z z + uᵀ R u) dt, K = python-control ``lqr(A_a, B_a, Q, R)``.
Weights by Bryson's rule from ``[lqr]``: the joint errors, joint rates, tip deflections (V and W at the tip,
C_tip q, and their rates), integrals and efforts are each divided by an acceptable size,
Q = diag(1/scale²) (the tip terms as C_tipᵀ C_tip / tip_scale²), R = diag(1/effort_scale²).  The integral
action makes the steady-state joint error zero on the nonlinear arm too (at rest ż = 0 forces x = ref).

Sampled (``controller.sample_time`` = T): the plant is discretised by zero-order hold (python-control
``sample_system``), the integrators are z_{k+1} = z_k + T (ref − x_joint), and K = ``dlqr`` with the same Q, R
(K → the continuous K as T → 0).  A one-sample delay is not part of the design.

Implementation (a :class:`~flexarm.controllers.linear.LinearController`): it reads the *full state* — an
idealised measurement of every coordinate and rate (no real sensor measures the modal coordinates; the
``lqg`` plug-in estimates them) — and computes

    u = −K_x [x_joint − ref, q_flex − q_flex,goal, ẋ_joint − ref_dot, q̇_flex] − K_z z + M_goal ref_ddot,

the last term (``lqr.feedforward``) the reference acceleration times the inertia each input sees at the goal
(zero for a step).  Anti-windup: back-calculation on z with the tracking time 1/|slowest design pole|.
Its ``loop_frequency`` (the output step's and sample time's warnings, :mod:`flexarm.validity.sampling`) is the
fastest of the design's closed-loop poles, eig(A_a − B_a K), the beam's included (sampled: the largest
``abs(ln z)/T``; :func:`fastest_pole`).

How the move starts (``lqr.proportional_on_<axis>``, by default as the report's servo: r "error", θ and φ
"state"): "error" applies the gains to the whole initial error at t = 0 (a set-point kick); "state" starts the
integrators at z0 with −K_z z0 = K_x[:, S] (x0 − goal)_S, which cancels the kick of those axes, so the
integral action drives their move — for a step exactly the report's servo structure
u = −k_p (x − x0) − k_d ẋ + K^I z rewritten about the goal.

On a planned move (``feedforward.states``, written by ``flexarm plan``): the flexible coordinates' errors are
taken about the plan's bending, q_flex − q_flex,plan(t) and q̇_flex − q̇_flex,plan(t), not about the goal's
equilibrium: the beam bends by design during a fast move, and regulating it to the goal's shape fights the plan
(the fast case: 11.7 mm residual left instead of 0.04 mm).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import control
import numpy as np

from ..errors import ParameterError
from ..linear.linearize import tip_output_matrix
from ..parameters import parameter_unit
from ..plant import INPUT_NAMES
from ..references.base import ReferenceSignal, StackedReference
from ..references.efforts import state_signal_from_config
from ..sensors import CoordinateSensor
from .implementation import implement
from ..controllers.linear import LinearController
from .model import (axis_inertias, design_config, design_linearization, design_plant, goal_linearization, goal_of,
                    initial_of)
from .riccati import solve_regulator, time_scale_spread

__all__ = ["LQRDesign", "lqr_design", "lqr_weights", "build", "full_state_sensors", "fastest_pole", "sampled_plant",
           "extreme_parameters", "design_time_scales", "EXTREME_RATIO"]

AXES = ("r", "theta", "phi")


@dataclass
class LQRDesign:
    """An LQR design on the goal linearization.

    Attributes
    ----------
    K : ndarray, shape (3, 2·dof + 3)
        Gains on [δq, δq̇, z] (u = −K x_a).
    A, B : ndarray
        The augmented design system (continuous, or discrete for a sample time).
    Q, R : ndarray
        Weights.
    poles : ndarray
        Closed-loop eigenvalues of A − B K (continuous) or of the discrete loop.
    sample_time : float or None
    goal_q : ndarray
        The operating point's coordinates (flexible ones at static equilibrium).
    inertias : ndarray
        Inertia each input sees at the goal (feedforward), kg, kg·m², kg·m².
    state_names : list of str
    """

    K: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    poles: np.ndarray
    sample_time: float | None
    goal_q: np.ndarray
    inertias: np.ndarray
    state_names: list = field(default_factory=list)
    plant_A: np.ndarray | None = None
    plant_B: np.ndarray | None = None

    def to_dict(self) -> dict:
        return {"K": self.K.tolist(), "Q_diag": np.diag(self.Q).tolist(), "R_diag": np.diag(self.R).tolist(),
                "poles": [[float(p.real), float(p.imag)] for p in self.poles], "sample_time_s": self.sample_time,
                "states": self.state_names}


def lqr_weights(plant, weights, q=None) -> tuple[np.ndarray, np.ndarray]:
    """(Q on [q, q̇, z], R) from the Bryson scales of ``weights`` (:class:`flexarm.parameters.LQRWeights`); the tip
    weight uses the tip linearized at the coordinates ``q`` (the same at every q in case 2)."""
    dof = plant.dof
    nx = 2 * dof + 3
    Q = np.zeros((nx, nx))

    def inv2(name, penalized_needed=False):
        # 1/scale² in float64: a scale of 1e300 (Python's OverflowError in scale**2) weighs 0, as inf does (not
        # penalized); one whose weight is infinite (1e-300), or an effort's that weighs 0 (R must be positive
        # definite), is refused by name (a ZeroDivisionError/OverflowError traceback before)
        scale = getattr(weights, name)
        if scale == float("inf") and not penalized_needed:
            return 0.0
        with np.errstate(over="ignore", divide="ignore"):
            w = float(1.0 / np.float64(scale) ** 2)
        if not math.isfinite(w) or (penalized_needed and not w > 0):
            raise ParameterError(f"lqr.{name} = {scale:g} is out of range: its weight 1/{name}² = {w:g} must be "
                                 f"{'finite and > 0' if penalized_needed else 'finite'} (a Bryson scale within "
                                 "about 1e-154 and 1e154 of its unit)")
        return w

    for k, a in enumerate(AXES):
        Q[k, k] = inv2(f"position_scale_{a}")
        Q[dof + k, dof + k] = inv2(f"rate_scale_{a}")
        Q[2 * dof + k, 2 * dof + k] = inv2(f"integral_scale_{a}")
    Ct = tip_output_matrix(plant, q)[:, :dof]  # the tip linearized at q (the goal; case 1's depends on r)
    Q[:dof, :dof] += Ct.T @ Ct * inv2("tip_scale")
    Q[dof : 2 * dof, dof : 2 * dof] += Ct.T @ Ct * inv2("tip_rate_scale")
    R = np.diag([inv2(f"effort_scale_{u}", penalized_needed=True) for u in ("F_c", "T_c_theta", "T_c_phi")])
    return Q, R


def sampled_plant(A, B, sample_time: float) -> tuple[np.ndarray, np.ndarray]:
    """The linear model x' = A x + B u held over one sample (zero-order hold, python-control's ``sample_system``).

    Parameters
    ----------
    A, B : ndarray
        The continuous model (1/s; its inputs' units per s).
    sample_time : float
        ``controller.sample_time`` T, s.

    Returns
    -------
    tuple of ndarray
        (A_d, B_d) of x[k+1] = A_d x[k] + B_d u[k].

    Raises
    ------
    ParameterError
        Naming ``controller.sample_time`` when A_d or B_d is not finite (e^(A T) beyond a double: T = 1e50 s
        was scipy's "array must not contain infs or NaNs" traceback from the Riccati solve).
    """
    nx = A.shape[0]
    with np.errstate(over="ignore", invalid="ignore"):
        d = control.sample_system(control.ss(A, B, np.eye(nx), np.zeros((nx, B.shape[1]))), sample_time, method="zoh")
    Ad, Bd = np.asarray(d.A), np.asarray(d.B)
    if not (np.isfinite(Ad).all() and np.isfinite(Bd).all()):
        raise ParameterError(f"controller.sample_time = {sample_time:g} s is out of range: the arm's linear model held "
                             "over one sample (zero-order hold, e^(A T)) overflows a double: must be a sample time of "
                             "the arm's dynamics")
    return Ad, Bd


def lqr_design(config, sample_time: float | None = None, plant=None, linearization=None) -> LQRDesign:
    """The LQR of ``config`` (``[lqr]`` weights, ``[design]`` arm, goal = ``config.reference``).

    ``linearization``: the design arm's :func:`~flexarm.design.model.goal_linearization` at the goal of
    ``design_config(config)``, when the caller has it (a controller built from several designs of one arm
    linearizes it once); ``plant``: the design arm, when only that is at hand."""
    config = design_config(config)
    gl = linearization if linearization is not None else goal_linearization(
        plant if plant is not None else design_plant(config), goal_of(config))
    plant = gl.plant
    dof = plant.dof
    nx = 2 * dof
    S = np.zeros((3, nx))
    S[:, :3] = np.eye(3)
    Q, R = lqr_weights(plant, config.lqr, gl.q)
    if sample_time is None:
        Aa = np.block([[gl.A, np.zeros((nx, 3))], [-S, np.zeros((3, 3))]])
        Ba = np.vstack([gl.B, np.zeros((3, 3))])
    else:
        Ad, Bd = sampled_plant(gl.A, gl.B, sample_time)
        Aa = np.block([[Ad, np.zeros((nx, 3))], [-sample_time * S, np.eye(3)]])
        Ba = np.vstack([Bd, np.zeros((3, 3))])
    names = gl.state_names + [f"z_{a}" for a in AXES]
    K, _, poles = solve_regulator(f"controller.type = {config.controller.type!r}: the LQR", Aa, Ba, Q, R, names,
                                  sample_time=sample_time, weights=_weights(config.lqr),
                                  hint=_idle_inputs(plant, gl.B), scaling=lambda: _time_scales(config, gl, Q, R))
    return LQRDesign(K=np.asarray(K), A=Aa, B=Ba, Q=Q, R=R, poles=np.asarray(poles), sample_time=sample_time,
                     goal_q=gl.q, inertias=axis_inertias(plant, gl.q), state_names=names, plant_A=gl.A,
                     plant_B=gl.B)


#: A parameter this many times its default (or its default this many times it) is named as extreme when a design's
#: time scales span beyond double precision: 1e6 moves a modal frequency (√EI, 1/√(ρ A2)) or an axis's bandwidth
#: (√(effort/position scale)) by 1e3, beyond any arm's variety.
EXTREME_RATIO = 1e6


def _beam_frequencies(A, dof: int) -> np.ndarray:
    """The beam's modal frequencies, rad/s, of x' = A x (x = (q, q̇)): √ of the eigenvalues of the modal block of
    −M⁻¹K (A's lower-left, the joints carry no stiffness); [inf] when that block is not finite."""
    stiffness = -np.asarray(A, dtype=float)[dof + 3 :, 3:dof]
    if not stiffness.size:
        return np.zeros(0)
    if not np.isfinite(stiffness).all():
        return np.array([np.inf])
    return np.sqrt(np.abs(np.linalg.eigvals(stiffness)))


def _axis_bandwidths(B, Q, R, dof: int) -> np.ndarray:
    """The rigid axes' closed-loop poles that the weights ask, |s| rad/s: each driven axis alone a rigid body
    (x'' = b u, b its entry of B) with its integrator, under its own entries of Q and R (a small, well-scaled LQR)."""
    out = []
    for k in range(3):
        b = float(B[dof + k, k])
        if not (np.isfinite(b) and b != 0.0):
            continue  # an axis the input does not move (its own message) or a gain beyond a float
        A3 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])  # (x, x', z), z' = −x
        Q3 = np.diag([Q[k, k], Q[dof + k, dof + k], Q[2 * dof + k, 2 * dof + k]])
        try:
            _, _, poles = control.lqr(A3, np.array([[0.0], [b], [0.0]]), Q3, np.array([[R[k, k]]]))
        except (np.linalg.LinAlgError, ValueError):
            continue
        out += list(np.abs(np.asarray(poles)))
    return np.asarray(out, dtype=float)


def extreme_parameters(section, prefix: str, replaced=()) -> list[str]:
    """The real fields of a parameter section at least :data:`EXTREME_RATIO` from their defaults, as text.

    Parameters
    ----------
    section : dataclass instance
        A configuration's section (``config.arm``, ``config.lqr``, ``config.sensors``, …).
    prefix : str
        Its name in a parameter's dotted name (``"arm"``).
    replaced : iterable of str
        Fields set by ``[design]`` (named ``design.arm_<field>``).

    Returns
    -------
    list of str
        ``"arm.EI = 1e+300 N·m² is 10^297 times the default 1121.9 N·m²"`` for each such field.
    """
    said = []
    for f in dataclasses.fields(section):
        value, default = getattr(section, f.name), f.default
        if not (isinstance(value, float) and isinstance(default, float)) or not (value > 0 and default > 0):
            continue
        if not (math.isfinite(value) and math.isfinite(default)):
            continue
        ratio = value / default
        if EXTREME_RATIO > ratio > 1.0 / EXTREME_RATIO:
            continue
        name = f"design.arm_{f.name}" if f.name in replaced else f"{prefix}.{f.name}"
        unit = parameter_unit(name)
        unit = f" {unit}" if unit else ""
        said.append(f"{name} = {value:g}{unit} is 10^{math.log10(ratio):.0f} times the default {default:g}{unit}")
    return said


def _time_scales(config, gl, Q, R) -> str | None:
    """What :func:`~flexarm.design.riccati.solve_regulator` says when the design's time scales — the beam's modal
    frequencies and the rigid axes' closed-loop poles — span more than double precision resolves, or None."""
    dof = gl.plant.dof
    with np.errstate(all="ignore"):
        axes = _axis_bandwidths(gl.B, Q, R, dof)
    return design_time_scales(config, gl.A, dof, {"the rigid axes' closed-loop poles that the weights ask": axes},
                              {"lqr": config.lqr})


def design_time_scales(config, A, dof: int, axes: dict, sections: dict) -> str | None:
    """What a Riccati design of the arm says when its time scales span more than double precision resolves.

    The beam's modal frequencies (of the design model ``A``) beside the rigid axes' poles that the design's
    weights ask (``axes``), through :func:`~flexarm.design.riccati.time_scale_spread`, with the parameters far
    from their defaults (:func:`extreme_parameters`) named as the culprits.

    Parameters
    ----------
    config : RunConfig
        The design's configuration (``[arm]``, ``[design]``).
    A : ndarray (2·dof, 2·dof)
        The design model x' = A x, 1/s.
    dof : int
        The arm's degrees of freedom (3 rigid axes and the modal coordinates).
    axes : dict
        What the rigid axes' poles are (e.g. ``"the rigid axes' closed-loop poles that the weights ask"``) -> their
        magnitudes, rad/s.
    sections : dict
        The weights' parameter sections as prefix -> section (``{"lqr": config.lqr}``), searched for extreme
        values beside ``config.arm``.

    Returns
    -------
    str or None
        The refusal's reason (the ranges, their span and the parameters behind it), or None within the span.
    """
    with np.errstate(all="ignore"):
        groups = {"the beam's modal frequencies": _beam_frequencies(A, dof), **axes}
    extreme = extreme_parameters(config.arm, "arm", replaced=tuple(config.design.given()))
    for prefix, section in sections.items():
        extreme += extreme_parameters(section, prefix)
    named = "; ".join(extreme)
    said = (f"; {named}: bring it within a few decades of that" if extreme
            else "; no parameter is that far from its default alone, their combination is")
    return time_scale_spread(groups, said)


def _weights(weights) -> dict:
    """The ``[lqr]`` scales as parameter name -> value (named when the Riccati solve is ill-conditioned)."""
    return {f"lqr.{k}": v for k, v in vars(weights).items() if isinstance(v, float)}


def _idle_inputs(plant, B) -> str:
    """What to say of inputs that move nothing in the design model (an axis driven by something else)."""
    idle = [k for k in range(B.shape[1]) if not np.any(B[:, k])]
    if not idle:
        return ""
    kinds = plant.drive_kinds  # the LQR's plant is the arm (plant_protocol.ArmPlant)
    said = ", ".join(f"{INPUT_NAMES[k]} (axes.{AXES[k]}.drive = {kinds[k]!r})" for k in idle)
    return (f"; {said} moves nothing in the design model, so the LQR cannot act on that axis: use a controller "
            "that leaves it alone (controller.type = 'servo') or drive it")


def full_state_sensors(plant) -> list:
    """The idealised full-state measurement: every coordinate and every rate (channels r, …, q22, r_dot, …)."""
    labels = list(plant.coordinate_labels)
    units = ["m", "rad", "rad"] + ["m"] * (plant.dof - 3)
    idx = np.arange(plant.dof)
    return [CoordinateSensor(idx, labels, units), CoordinateSensor(idx, labels, units, rates=True)]


def bumpless_integrators(K: np.ndarray, dof: int, offset, state_axes) -> np.ndarray:
    """Integrator values z0 that cancel the proportional term of the initial joint errors ``offset``
    (x0 − goal) of the 'state' axes: −K_z z0 = K_x[:, S] offset_S (least squares)."""
    Kx, Kz = K[:, : 2 * dof], K[:, 2 * dof :]
    mask = np.asarray(state_axes, dtype=bool)
    kick = Kx[:, :3][:, mask] @ np.asarray(offset, dtype=float)[mask]
    return -np.linalg.lstsq(Kz, kick, rcond=None)[0]


def lqr_block(design: LQRDesign, plant, reference: ReferenceSignal, feedforward: bool, name="lqr",
              z0=None, planned=((), None)) -> LinearController:
    """The LQR as a LinearController (see the module docstring); discrete matrices for a sampled design.

    ``planned``: (names, signal) of the planned motion of flexible coordinates
    (:func:`flexarm.references.efforts.state_signal_from_config`): their errors (and their rates') are taken
    about it, not about the goal's equilibrium."""
    dof = plant.dof
    labels = list(plant.coordinate_labels)
    planned_names, planned_signal = planned
    axes = AXES + tuple(planned_names)
    if planned_signal is not None:
        reference = StackedReference([reference, planned_signal])

    def setpoint(i, rate=""):
        if labels[i] in planned_names:
            return f"ref_{labels[i]}{rate}"
        return 0.0 if rate else float(design.goal_q[i])

    inputs = [(labels[k], f"ref_{a}") for k, a in enumerate(AXES)]
    inputs += [(labels[i], setpoint(i)) for i in range(3, dof)]
    inputs += [(f"{labels[k]}_dot", f"ref_{a}_dot") for k, a in enumerate(AXES)]
    inputs += [(f"{labels[i]}_dot", setpoint(i, "_dot")) for i in range(3, dof)]
    inputs += [(f"ref_{a}_ddot", 0.0) for a in AXES]
    Kx, Kz = design.K[:, : 2 * dof], design.K[:, 2 * dof :]
    ff = np.diag(design.inertias) if feedforward else np.zeros((3, 3))
    D = np.hstack([-Kx, ff])
    C = -Kz
    T = design.sample_time
    A = np.eye(3) if T is not None else np.zeros((3, 3))
    B = np.zeros((3, len(inputs)))
    B[:, :3] = -(T if T is not None else 1.0) * np.eye(3)
    return LinearController(reference, full_state_sensors(plant), inputs, A, B, C, D, axes=axes,
                            state_names=[f"z_{a}" for a in AXES], state_units=["m*s", "rad*s", "rad*s"],
                            name=name, z0=z0, loop_frequency=fastest_pole(design.poles, T),
                            description={"lqr": design.to_dict(), "feedforward": bool(feedforward),
                                         "initial_integrators": None if z0 is None else list(z0)})


def fastest_pole(poles, sample_time: float | None = None) -> float | None:
    """The fastest of a design's closed-loop poles, ``abs(s)`` in rad/s (:attr:`~flexarm.controllers.Controller.loop_frequency`).

    Parameters
    ----------
    poles : array_like of complex
        The closed-loop eigenvalues the design formed: s (continuous) or z (sampled).
    sample_time : float, optional
        T, s, of a sampled design: each z counts as its continuous equivalent ``abs(ln z)/T`` (the principal
        logarithm: a pole above the Nyquist frequency π/T aliases below it, as the sampled loop sees it).

    Returns
    -------
    float or None
        The largest magnitude, rad/s; None when there is no pole or one is not finite (z = 0: a deadbeat pole
        has no continuous equivalent).
    """
    p = np.asarray(poles, dtype=complex).ravel()
    if not p.size:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        s = p if sample_time is None else np.log(p) / sample_time
    w = float(np.max(np.abs(s)))
    return w if np.all(np.isfinite(s)) else None


def tracking_time(design: LQRDesign) -> float:
    """Anti-windup tracking time: 1/|slowest closed-loop design pole| (continuous equivalent), s."""
    p = design.poles
    if design.sample_time is not None:
        p = np.log(p.astype(complex)) / design.sample_time
    return float(1.0 / np.min(np.abs(p)))


def build(config, plant, reference):
    """The ``lqr`` plug-in (see the module docstring)."""
    T = config.controller.sample_time
    arm = design_linearization(config)  # one linearization for the continuous and the sampled design
    continuous = lqr_design(config, linearization=arm)
    state_axes = config.lqr.state_axes(config.servo)
    offset = initial_of(config) - goal_of(config)
    z0 = bumpless_integrators(continuous.K, plant.dof, offset, state_axes)
    # a planned motion's bending (flexarm plan): the flexible coordinates regulated about it, not about the goal's
    # equilibrium (which the feedback would otherwise pull the bent beam to during the move, fighting the plan)
    planned = state_signal_from_config(config, tuple(plant.coordinate_labels[3:]))
    block = lqr_block(continuous, plant, reference, config.lqr.feedforward, z0=z0, planned=planned)
    discrete = None
    if T is not None:
        d = lqr_design(config, sample_time=T, linearization=arm)
        db = lqr_block(d, plant, reference, config.lqr.feedforward,
                       z0=bumpless_integrators(d.K, plant.dof, offset, state_axes), planned=planned)
        discrete = (db.A, db.B, db.C, db.D, np.zeros((3, 3)))
        block = db
    return implement(block, config, integrators=[0, 1, 2], tracking_times=tracking_time(continuous),
                     discrete=discrete)
