"""Plug-in ``lqg``: the LQR gains on the estimate of a steady-state Kalman filter that sees only joint encoders
and root strain gauges.

Design model: the goal linearization of the design arm (as :mod:`.lqr`), δẋ = A δx + B δu + G w,
y = C_y δx + v with

- w: white input disturbances on F_c, T_c_theta, T_c_phi and generalized forces on every modal coordinate
  (the beam's unmodelled loads), G = [B, G_modal], spectral density QN = diag(``lqg.disturbance_*``²,
  ``lqg.modal_disturbance``²);
- y: the encoders r, θ, φ and (``lqg.sensors = "encoders+strain"``, default) the root strains ε_V, ε_W
  (:class:`~flexarm.sensors.RootStrainGauges`, linearized exactly at the goal); v white with
  RN = diag(``lqg.encoder_intensity_*``², ``lqg.strain_intensity``²).

L = python-control ``lqe(A, G, C_y, QN, RN)`` (sampled: ``dlqe`` on the zero-order-hold plant with QN/T,
RN/T).  Before the design every mode of A is tested (Popov–Belevitch–Hautus): μ_i = ‖C̃ v_i‖/‖C̃‖ with v_i the
unit eigenvector and C̃ = RN^{-½} C_y; a mode with μ_i < 1e-9 is unobservable, < 1e-4 weakly observable.  An
unobservable mode that does not decay by itself (the undamped in-plane modes behind the leadscrew θ axis,
with encoders alone) makes the filter impossible: :class:`~flexarm.errors.ParameterError` says which modes
and what to measure.  μ judges the channels together, so a channel read in far larger numbers than the others
(``sensors.strain_half_depth`` = 1e300 beside the φ encoder) hides from it what they see: such a mode is judged
again channel by channel (:func:`channel_observability`), and one that a channel sees is refused as swamped,
naming the channels that swamp it and the parameter behind them, not as unseen.  The controller (a :class:`~flexarm.controllers.linear.LinearController` with states
x̂ and the integrators z) is

    x̂̇ = A x̂ + B sat(u) + L (y − y_goal − C_y x̂),   ż = ref − y_joint,
    u = −K_x (x̂ − δx_ref) − K_z z + M_goal ref_ddot,       δx_ref = (ref − goal, 0, ref_dot, 0),

K = the LQR's gains (``[lqr]``), the estimator fed the *saturated* input (its K_aw rows are B), the
integrators with back-calculation anti-windup.  Its ``loop_frequency`` (the output step's and sample time's
warnings) is the fastest pole of the loop, the regulator's eig(A_a − B_a K) and the estimator's eig(A − L C_y)
together (sampled: the largest ``abs(ln z)/T``, :func:`flexarm.design.lqr.fastest_pole`).  The estimate starts
at the encoders' reading with the beam
undeflected and at rest (its error then decays with the filter's poles); the integrators start as the LQR's
(``lqr.proportional_on_*``).

On a planned move (``flexarm plan``: ``feedforward.table`` and ``feedforward.states``) the filter estimates the
error about the plan instead, x̂ ≈ x − x_plan(t) with x_plan = (the planned joints, the planned bending, their
rates): x̂̇ = A x̂ + B (sat(u) − u_ff) + L (y − y_plan(t) − C_y x̂), u = −K_x x̂ − K_z z + u_ff, y_plan the sensors'
reading along the plan (:func:`flexarm.design.planned.planned_measurements`).  The plan's efforts u_ff are the
input that moves the arm
along x_plan, so the filter's prediction is x_plan + x̂ and its linear model, the goal's, acts on the small error
only.  About the goal — the beam regulated to the goal's shape, and the big move predicted by the goal's linear
model from sat(u) without the efforts that bend the beam — the LQG fought the plan (the fast case, n = 1 on 24
intervals: 9.8 mm of residual tip vibration; docs/planning.md).
"""

from __future__ import annotations

import math

import control
import numpy as np
from scipy import linalg

from ..errors import DesignError, ParameterError
from ..references.base import ReferenceSignal, StackedReference
from ..references.efforts import state_signal_from_config
from ..sensors import JointEncoders, RootStrainGauges
from .implementation import implement
from ..controllers.linear import LinearController
from .lqr import (bumpless_integrators, design_time_scales, extreme_parameters, fastest_pole, lqr_design,
                  sampled_plant, tracking_time)
from .planned import PLANNED_PREFIX, planned_measurements
from .model import design_config, design_linearization, design_plant, goal_linearization, goal_of, initial_of
from .riccati import solve_estimator

__all__ = ["KalmanDesign", "kalman_design", "observability", "channel_observability", "build", "UNOBSERVABLE", "WEAK",
           "MAX_INTENSITY_SPREAD"]

AXES = ("r", "theta", "phi")
#: μ below which a mode counts as unobservable, and weakly observable.
UNOBSERVABLE, WEAK = 1e-9, 1e-4
#: The widest span (largest / smallest) of the ``[lqg]`` intensities that the filter's design solves.  The
#: Riccati equation carries their squares (W = G QN Gᵀ, RN): SciPy's solve refused a span of 1e18 on AVX2
#: machines by its own precision test (reciprocal condition against the machine epsilon) and solved it on an
#: AVX-512 one (refusing 1e19), a verdict of the round-off; a span beyond this bound, three decades below, is
#: refused before the solve, the same on any machine.  The defaults span 1e6.
MAX_INTENSITY_SPREAD = 1e15
#: Largest entry of RN^{-½} C_y that :func:`observability` uses as it is (a larger one, which no sensor of an arm
#: gives, is scaled down first).
_LARGEST_UNSCALED = 1e150


def lqg_sensors(config, plant, ideal: bool = False) -> list:
    """The filter's sensors: the joint encoders and (``lqg.sensors = "encoders+strain"``) the root strain gauges,
    with the ``[sensors]`` resolution and noise, or without them (``ideal``: the design block, which is a
    continuous system; the implemented controller reads the real ones at its sample instants)."""
    s = config.sensors
    if ideal:
        sensors = [JointEncoders()]
        if config.lqg.sensors == "encoders+strain":
            sensors.append(RootStrainGauges(plant.modes, s.strain_half_depth))
        return sensors
    sensors = [JointEncoders(resolution=s.encoder_resolution(), noise_std=s.encoder_noise()).with_noise_keys(
        s.encoder_noise_keys())]
    if config.lqg.sensors == "encoders+strain":
        sensors.append(RootStrainGauges(plant.modes, s.strain_half_depth, resolution=s.strain_resolution,
                                        noise_std=s.strain_noise).with_noise_keys("sensors.strain_noise"))
    return sensors


def measurement(config, plant, q_goal):
    """(sensors, C_y (ny, 2·dof), y_goal, names, RN) of the filter's measurements at the goal point (the sensors
    ideal: resolution and noise change neither C_y nor y_goal)."""
    from ..linear.linearize import sensor_jacobian

    sensors = lqg_sensors(config, plant, ideal=True)
    qd = np.zeros(plant.dof)
    rows, goal, names = [], [], []
    for sensor in sensors:
        Jq, Jqd = sensor_jacobian(sensor, 0.0, q_goal, qd)
        rows.append(np.hstack([Jq, Jqd]))
        goal.append(sensor.measure(0.0, q_goal, qd))
        names += list(sensor.channels)
    k = config.lqg
    rn = [_density(k, f"encoder_intensity_{a}", positive=True) for a in ("r", "theta", "phi")]
    if len(sensors) > 1:
        rn += [_density(k, "strain_intensity", positive=True)] * 2
    return sensors, np.vstack(rows), np.concatenate(goal), names, np.diag(rn)


def _density(lqg, name: str, positive: bool = False) -> float:
    """The spectral density ``lqg.<name>²`` in float64 (the same bits as Python's square), refused by name where it
    is not usable: infinite (an intensity of 1e300: Python's OverflowError traceback), or 0 for a measurement's,
    whose RN must be positive definite (1e-300: numpy's "SVD did not converge" traceback)."""
    value = getattr(lqg, name)
    with np.errstate(over="ignore", under="ignore"):
        density = float(np.float64(value) ** 2)
    if not np.isfinite(density) or (positive and not density > 0):
        raise ParameterError(f"lqg.{name} = {value:g} is out of range: its spectral density lqg.{name}² = "
                             f"{density:g} must be {'finite and > 0' if positive else 'finite'} (an intensity within "
                             "about 1e-154 and 1e154 of its unit)")
    return density


def observability(A, C, RN, state_names) -> list[dict]:
    """PBH observability of every mode of A from y = C x (rows scaled by RN^{-½}); one entry per eigenvalue
    pair: ``omega`` (|λ|, rad/s), ``hz``, ``real`` (Re λ, 1/s), ``dominant_state``, ``mu`` and ``verdict``."""
    Cs = np.diag(1.0 / np.sqrt(np.diag(RN))) @ C
    big = float(np.max(np.abs(Cs), initial=0.0))
    if big > _LARGEST_UNSCALED:
        # μ is a ratio: Cs scaled by a power of two, exactly, so that C̃ v cannot overflow (sensors.strain_half_depth =
        # 1e300 was numpy's "overflow encountered in dot", and an infinite norm that made every mode unobservable)
        Cs = np.ldexp(Cs, -int(np.frexp(big)[1]))
    lam, V = linalg.eig(A)
    norm = np.linalg.norm(Cs, 2)
    out = []
    for i, l in enumerate(lam):
        if l.imag < -1e-12 * max(1.0, abs(l)):
            continue
        v = V[:, i] / np.linalg.norm(V[:, i])
        mu = float(np.linalg.norm(Cs @ v) / norm)
        verdict = "unobservable" if mu < UNOBSERVABLE else ("weakly observable" if mu < WEAK else "observable")
        out.append({"omega": float(abs(l)), "hz": float(abs(l) / (2 * np.pi)), "real": float(l.real),
                    "dominant_state": state_names[int(np.argmax(np.abs(v)))], "mu": mu, "verdict": verdict})
    return sorted(out, key=lambda m: m["omega"])


def channel_observability(A, C, RN, state_names, channels) -> list[dict]:
    """The modes of A as :func:`observability` gives them, each with what every measured channel sees of it.

    Each channel is judged alone, its row of RN^{-½} C scaled to unit norm: a channel read in large numbers (a
    gauge of huge gain) cannot hide a mode from another, as it does from μ, where it swamps the other rows.

    Parameters
    ----------
    A : ndarray (2·dof, 2·dof)
        The design model, 1/s.
    C : ndarray (ny, 2·dof)
        The measurements' rows, y = C x.
    RN : ndarray (ny, ny)
        The measurements' noise intensities (diagonal).
    state_names, channels : list of str
        Names of x's entries and of y's.

    Returns
    -------
    list of dict
        :func:`observability`'s entries (the same order), each with ``channel_mu`` (channel -> |ĉ v|, ĉ the
        channel's unit row, v the mode's unit eigenvector), ``seen_by`` (the channels with ``channel_mu`` >=
        UNOBSERVABLE) and ``scale`` (channel -> the largest entry of its row of RN^{-½} C: what it reads per unit
        of the state, in its noise intensities).
    """
    Cs = np.diag(1.0 / np.sqrt(np.diag(RN))) @ C
    scale = np.max(np.abs(Cs), axis=1, initial=0.0)
    # each row divided by its largest entry first (a row of 1e306 has no finite norm), then to unit norm
    rows = np.divide(Cs, scale[:, None], out=np.zeros_like(Cs), where=scale[:, None] > 0)
    size = np.linalg.norm(rows, axis=1)
    rows = np.divide(rows, size[:, None], out=np.zeros_like(rows), where=size[:, None] > 0)
    out = observability(A, C, RN, state_names)
    lam, V = linalg.eig(A)
    vectors = [(complex(lam[i]), V[:, i] / np.linalg.norm(V[:, i])) for i in range(len(lam))
               if not lam[i].imag < -1e-12 * max(1.0, abs(lam[i]))]
    vectors.sort(key=lambda pair: abs(pair[0]))  # observability's order (a stable sort on the same key)
    for entry, (_, v) in zip(out, vectors):
        mu = np.abs(rows @ v)
        entry["channel_mu"] = {c: float(m) for c, m in zip(channels, mu)}
        entry["seen_by"] = [c for c, m in zip(channels, mu) if m >= UNOBSERVABLE]
        entry["scale"] = {c: float(x) for c, x in zip(channels, scale)}
    return out


def _channel_parameters(config, channels) -> dict:
    """channel -> the parameters that set its row of RN^{-½} C (as :func:`measurement` builds it: the encoders
    first, then the root strain gauges), and what to say of an extreme one's sensible range."""
    out = {c: [f"lqg.encoder_intensity_{c}"] for c in channels[:3]}
    out.update({c: ["sensors.strain_half_depth", "lqg.strain_intensity"] for c in channels[3:]})
    return out


#: A mode that μ calls unobservable although some channel sees it is *swamped* when the channels that see it read,
#: per unit of the state over their noise, less than this fraction of the largest channel's (μ < UNOBSERVABLE then
#: comes from the other channels' scale, not from the mode); otherwise it counts as unseen.
SWAMPED = 1e-3


def _mode_list(modes) -> list[str]:
    """``ω rad/s (f Hz, state)`` of each mode, a repeated one (a double integrator's two) once."""
    said: list[str] = []
    for m in modes:
        text = f"{m['omega']:.4g} rad/s ({m['hz']:.4g} Hz, {m['dominant_state']})"
        if text not in said:
            said.append(text)
    return said


def _is_swamped(mode) -> bool:
    scale = mode["scale"]
    largest = max(scale.values(), default=0.0)
    return bool(mode["seen_by"]) and max(scale[c] for c in mode["seen_by"]) <= SWAMPED * largest


def _swamped(modes, names, config) -> str:
    """What to say of undecaying modes that μ calls unobservable though a channel sees them (swamped, SWAMPED): the
    channels that swamp the ones that see them, by how much, and the parameters behind them ("" for none)."""
    if not modes:
        return ""
    scale = modes[0]["scale"]
    largest = max(scale.values())
    seeing = sorted({c for m in modes for c in m["seen_by"]}, key=names.index)
    big = [c for c in names if scale[c] >= largest / 10.0]
    decades = math.log10(largest / max(scale[c] for c in seeing))
    texts = _mode_list(modes) if len(seeing) == 1 else list(dict.fromkeys(
        f"{text} by {', '.join(m['seen_by'])}" for m in modes for text in _mode_list([m])))
    listed = f"{', '.join(seeing)}, {'the channel that alone sees' if len(seeing) == 1 else 'which alone see'} " \
             f"{'; '.join(texts)}"
    parameters = _channel_parameters(config, names)
    behind = list(dict.fromkeys(p for c in big for p in parameters.get(c, [])))
    sections = {"lqg": config.lqg, "sensors": config.sensors}
    extreme = [t for prefix in dict.fromkeys(p.split(".")[0] for p in behind)
               for t in extreme_parameters(sections[prefix], prefix) if t.split(" = ")[0] in behind]
    named = "; ".join(extreme) if extreme else "no parameter of theirs is extreme alone: " + ", ".join(
        f"{p} = {getattr(sections[p.split('.')[0]], p.split('.')[1]):g}" for p in behind)
    hint = ""
    if any(t.startswith("sensors.strain_half_depth") for t in extreme):
        rod = float(np.sqrt(config.arm.A2 / np.pi))
        hint = (f" (the gauges sit on the beam's surface, a distance of the size of its cross-section: "
                f"√(arm.A2/π) = {rod:.2g} m is a solid rod's radius, the default the outer radius of the report's "
                "tube)")
    return (f"the measurements' scales differ too much for one filter: {', '.join(big)} "
            f"{'reads' if len(big) == 1 else 'read'} 10^{decades:.0f} times "
            f"more per unit of the state (over their noise intensities) than {listed}; the "
            f"filter weighs the channels by their squares, 10^{2 * decades:.0f} apart, beyond the "
            f"{1.0 / np.finfo(float).eps:.1e} (1/eps) of double precision, so it would see nothing but "
            f"{', '.join(big)}: {named}{hint}")


class KalmanDesign:
    """A steady-state Kalman filter on the goal linearization (see the module docstring).

    Attributes
    ----------
    L : ndarray (2·dof, ny)
    poles : ndarray
        Eigenvalues of the estimator error dynamics A − L C_y (discrete: of A_d − L C_y).
    C : ndarray (ny, 2·dof)
    y_goal : ndarray
    sensors : list of Sensor
    names : list of str
        Measurement channels.
    modes : list of dict
        :func:`observability` of every plant mode.
    A, B : ndarray
        The (continuous or discrete) plant of the design.
    """

    def __init__(self, L, poles, C, y_goal, sensors, names, modes, A, B, sample_time):
        self.L, self.poles, self.C, self.y_goal = L, poles, C, y_goal
        self.sensors, self.names, self.modes, self.A, self.B = sensors, names, modes, A, B
        self.sample_time = sample_time

    def to_dict(self) -> dict:
        return {"measurements": self.names, "L": self.L.tolist(),
                "estimator_poles": [[float(p.real), float(p.imag)] for p in self.poles],
                "observability": self.modes, "sample_time_s": self.sample_time}


def kalman_design(config, sample_time: float | None = None, plant=None, linearization=None) -> KalmanDesign:
    """The Kalman filter of ``config`` (``[lqg]``, ``[sensors]``, ``[design]``); ``plant``, ``linearization``
    as in :func:`~flexarm.design.lqr.lqr_design`.

    Raises
    ------
    ParameterError
        If a mode that does not decay by itself is unobservable from the chosen sensors.
    """
    config = design_config(config)
    gl = linearization if linearization is not None else goal_linearization(
        plant if plant is not None else design_plant(config), goal_of(config))
    plant = gl.plant
    sensors, C, y_goal, names, RN = measurement(config, plant, gl.q)
    what = f"controller.type = {config.controller.type!r}: the Kalman filter"

    def scaling() -> str | None:
        return _time_scales(config, gl, RN)

    modes = observability(gl.A, C, RN, gl.state_names)
    blind = [m for m in modes if m["verdict"] == "unobservable" and m["real"] >= -1e-9 * max(1.0, m["omega"])]
    if blind:
        # the observability test suffers the rounding of a problem whose time scales span beyond a double (EI =
        # 1e300: modes at 1e150 rad/s beside the axes' few, the beam's "seen" at 1e-15 rad/s): that is said instead
        badly_scaled = scaling()
        if badly_scaled:
            raise DesignError(f"{what} cannot be solved in double precision: {badly_scaled}")
        # μ judges the channels together: a channel read in huge numbers swamps the others (sensors.strain_half_depth
        # = 1e300: the φ encoder's rigid mode "unseen"); judged channel by channel, a mode is blind only when no
        # channel sees it, and one that some channel sees is swamped, which the message says
        per_channel = channel_observability(gl.A, C, RN, gl.state_names, names)
        undecaying = [m for m in per_channel if m["verdict"] == "unobservable"
                      and m["real"] >= -1e-9 * max(1.0, m["omega"])]
        blind = [m for m in undecaying if not _is_swamped(m)]
        swamped = _swamped([m for m in undecaying if _is_swamped(m)], names, config)
        if not blind:
            raise ParameterError(f"lqg.sensors = {config.lqg.sensors!r}: {swamped}")
        listed = "; ".join(_mode_list(blind))
        hint = (" — the leadscrew θ axis does not feel the in-plane bending, so the joint encoders cannot see it; "
                "use lqg.sensors = 'encoders+strain'") if config.lqg.sensors == "encoders" else ""
        weak = [m for m in modes if m["verdict"] == "weakly observable"]
        weak_text = ("; weakly observable: " + ", ".join(
            f"{m['omega']:.4g} rad/s ({m['hz']:.4g} Hz, {m['dominant_state']})" for m in weak)) if weak else ""
        raise ParameterError(f"lqg.sensors = {config.lqg.sensors!r} leaves modes unobservable: {listed} cannot be "
                             f"seen in {', '.join(names)} and do not decay by themselves, so no Kalman filter can "
                             f"estimate them{weak_text}{hint}{'; besides, ' + swamped if swamped else ''}")
    k = config.lqg
    n_modal = plant.dof - 3
    G = np.hstack([gl.B, gl.G_modal])
    QN = np.diag([_density(k, f"disturbance_{u}") for u in ("F_c", "T_c_theta", "T_c_phi")]
                 + [_density(k, "modal_disturbance")] * n_modal)
    intensities = {f"lqg.{name}": getattr(k, name) for name in (
        "disturbance_F_c", "disturbance_T_c_theta", "disturbance_T_c_phi", "modal_disturbance", "encoder_intensity_r",
        "encoder_intensity_theta", "encoder_intensity_phi", "strain_intensity")}
    hi, lo = max(intensities, key=intensities.get), min(intensities, key=intensities.get)
    if intensities[hi] > MAX_INTENSITY_SPREAD * intensities[lo]:
        raise DesignError(f"{what} could not be solved to working precision: the intensities span "
                          f"{intensities[hi] / intensities[lo]:.1e}, more than {MAX_INTENSITY_SPREAD:.0e} (the "
                          f"largest {hi} = {intensities[hi]:.4g}, the smallest {lo} = {intensities[lo]:.4g}): narrow "
                          "that spread")
    if sample_time is None:
        W = G @ QN @ G.T
        Ws = 0.5 * (W + W.T)  # symmetric to the last bit
        L, _, poles = solve_estimator(what, gl.A, C, Ws, RN, gl.state_names, weights=intensities,
                                      disturbance_input=G @ np.sqrt(QN), scaling=scaling)
        A, B = gl.A, gl.B
    else:
        A, Bfull = sampled_plant(gl.A, np.hstack([gl.B, G]), sample_time)
        B, Gd = Bfull[:, :3], Bfull[:, 3:]
        W = Gd @ (QN / sample_time) @ Gd.T
        Ws, RNd = 0.5 * (W + W.T), RN / sample_time
        L, _, poles = solve_estimator(what, A, C, Ws, RNd, gl.state_names, sample_time=sample_time,
                                      weights=intensities, disturbance_input=Gd @ np.sqrt(QN / sample_time),
                                      scaling=scaling)
    return KalmanDesign(np.asarray(L), np.asarray(poles), C, y_goal, sensors, names, modes, A, B, sample_time)


def _time_scales(config, gl, RN) -> str | None:
    """What the Kalman filter's design says when its time scales — the beam's modal frequencies and the rigid
    axes' filter poles — span more than double precision resolves, or None
    (:func:`~flexarm.design.lqr.design_time_scales`).

    Each rigid axis alone is a double integrator x'' = b (u + w), b its entry of B, seen by its encoder,
    y = x + v: its steady-state filter's error poles are the roots of s² + √2 ω s + ω², ω = (b² q / ρ)^¼ (the
    dual of a double integrator's LQR), q = ``lqg.disturbance_<input>``² and ρ = ``lqg.encoder_intensity_<axis>``²
    (their units cancel with b's to 1/s⁴), so |s| = ω (rad/s)."""
    dof = gl.plant.dof
    k = config.lqg
    poles = []
    with np.errstate(all="ignore"):
        for i, (u, axis) in enumerate(zip(("F_c", "T_c_theta", "T_c_phi"), AXES)):
            b = np.float64(gl.B[dof + i, i])
            if not (np.isfinite(b) and b != 0.0):
                continue  # an axis the input does not move (its own message) or a gain beyond a float
            q = np.float64(getattr(k, f"disturbance_{u}")) ** 2
            poles.append(float(np.sqrt(abs(b)) * np.sqrt(np.sqrt(q / RN[i, i]))))
    return design_time_scales(config, gl.A, dof, {"the rigid axes' filter poles that the intensities ask": poles},
                              {"lqg": config.lqg, "sensors": config.sensors})


def lqg_block(config, plant, reference: ReferenceSignal, sample_time=None,
              planned=((), None), linearization=None) -> tuple[LinearController, object]:
    """(the LQG as a LinearController, its LQR design) for ``reference`` (discrete for a sample time).

    ``planned``: (names, signal) of the planned motion of flexible coordinates
    (:func:`flexarm.references.efforts.state_signal_from_config`): the filter then estimates the error about the
    plan (module docstring), not the state about the goal."""
    arm = linearization if linearization is not None else design_linearization(config)
    reg = lqr_design(config, sample_time=sample_time, linearization=arm)
    kal = kalman_design(config, sample_time=sample_time, linearization=arm)
    dof = plant.dof
    nx, ny = 2 * dof, kal.C.shape[0]
    goal = goal_of(config)
    labels = list(plant.coordinate_labels)
    names_planned, signal_planned = planned
    about_plan = signal_planned is not None
    axes = AXES
    if about_plan:
        # the measurements along the plan (a bus signal with one axis per channel): δy = y − y_plan(t)
        expected = planned_measurements(plant, kal.sensors, reference, planned)
        channels = [c for sensor in kal.sensors for c in sensor.channels]
        axes = AXES + tuple(PLANNED_PREFIX + c for c in channels)
        reference = StackedReference([reference, expected])
        inputs = [(c, f"ref_{PLANNED_PREFIX}{c}") for c in channels]
    else:
        inputs = [(name, float(v)) for name, v in zip(kal.names, kal.y_goal)]  # δy
    inputs += [(labels[k], f"ref_{a}") for k, a in enumerate(AXES)]         # y_joint − ref (integrators)
    inputs += [(f"ref_{a}", float(goal[k])) for k, a in enumerate(AXES)]    # ref − goal
    inputs += [(f"ref_{a}_dot", 0.0) for a in AXES]
    inputs += [(f"ref_{a}_ddot", 0.0) for a in AXES]
    i_err, i_ref, i_dot, i_ff = ny, ny + 3, ny + 6, ny + 9
    Kx, Kz = reg.K[:, :nx], reg.K[:, nx:]
    Cb = np.hstack([-Kx, -Kz])
    D = np.zeros((3, len(inputs)))
    if not about_plan:  # x̂ about the goal: u = −K_x (x̂ − δx_ref) …; about the plan x̂ is the error itself
        D[:, i_ref : i_ref + 3] = Kx[:, :3]
        D[:, i_dot : i_dot + 3] = Kx[:, dof : dof + 3]
    if config.lqr.feedforward:
        D[:, i_ff : i_ff + 3] = np.diag(reg.inertias)
    nb = nx + 3
    Ab = np.zeros((nb, nb))
    Bb = np.zeros((nb, len(inputs)))
    Kaw = np.zeros((nb, 3))
    A, B, L = kal.A, kal.B, kal.L
    Ab[:nx, :nx] = A - L @ kal.C + B @ Cb[:, :nx]
    Ab[:nx, nx:] = B @ Cb[:, nx:]
    Bb[:nx, :ny] = L
    Bb[:nx, ny:] = B @ D[:, ny:]
    Kaw[:nx] = B
    T = sample_time
    if T is None:
        Bb[nx:, i_err : i_err + 3] = -np.eye(3)
    else:
        Ab[nx:, nx:] = np.eye(3)
        Bb[nx:, i_err : i_err + 3] = -T * np.eye(3)
    names = [f"xhat_{s}" for s in reg.state_names[:nx]] + [f"z_{a}" for a in AXES]
    units = (["m", "rad", "rad"] + ["m"] * (dof - 3) + ["m/s", "rad/s", "rad/s"] + ["m/s"] * (dof - 3)
             + ["m*s", "rad*s", "rad*s"])
    x0 = np.zeros(nb)
    if about_plan:  # the error about the plan's start (the beam assumed undeflected)
        x0[:3] = initial_of(config) - reference.position(0.0)[:3]
        x0[[labels.index(n) for n in names_planned]] = -np.asarray(signal_planned.position(0.0))
    else:
        x0[:3] = initial_of(config) - reg.goal_q[:3]
        x0[3:dof] = -reg.goal_q[3:dof]  # the beam assumed undeflected at the start
    x0[nx:] = bumpless_integrators(reg.K, dof, x0[:3], config.lqr.state_axes(config.servo))
    # the loop's poles are the regulator's and the estimator's (the separation principle), the fastest of them its
    # loop_frequency (flexarm.validity.sampling)
    fastest = [w for w in (fastest_pole(reg.poles, T), fastest_pole(kal.poles, T)) if w is not None]
    block = LinearController(reference, kal.sensors, inputs, Ab, Bb, Cb, D, K_aw=Kaw, state_names=names,
                             state_units=units, name="lqg", z0=x0, axes=axes,
                             loop_frequency=max(fastest) if len(fastest) == 2 else None,
                             description={"lqr": reg.to_dict(), "kalman": kal.to_dict(),
                                          "feedforward": bool(config.lqr.feedforward),
                                          "goal_state": reg.goal_q.tolist(),
                                          **({"estimates": "the error about the plan"} if about_plan else {})})
    return block, reg


def build(config, plant, reference):
    """The ``lqg`` plug-in (see the module docstring)."""
    T = config.controller.sample_time
    # a planned motion's bending (flexarm plan): the filter estimates the error about the plan
    planned = state_signal_from_config(config, tuple(plant.coordinate_labels[3:]))
    if T is None:
        block, reg = lqg_block(config, plant, reference, planned=planned)
        return implement(block, config, integrators=list(range(block.n_block_states - 3, block.n_block_states)),
                         tracking_times=tracking_time(reg), K_aw_extra=block.K_aw,
                         sensors=lqg_sensors(config, plant))
    # sampled: the anti-windup tracking time from the continuous LQR alone (a continuous LQG block would read the
    # sensors continuously, which noise and quantization forbid)
    arm = design_linearization(config)  # one linearization for the continuous LQR and the sampled LQG
    tt = tracking_time(lqr_design(config, linearization=arm))
    db, _ = lqg_block(config, plant, reference, sample_time=T, planned=planned, linearization=arm)
    nb = db.n_block_states
    return implement(db, config, integrators=list(range(nb - 3, nb)), tracking_times=tt,
                     K_aw_extra=db.K_aw, discrete=(db.A, db.B, db.C, db.D, db.K_aw), sensors=lqg_sensors(config, plant))
