"""Plug-in ``servo+strain``: the report's servo plus strain-rate feedback from root strain gauges.

The classic way to damp a flexible arm's first mode with the joint torques (e.g. Book, *Recursive Lagrangian
dynamics of flexible manipulator arms*, 1984; Sakawa et al. 1985): feed the rate of the bending strain at the
beam's root back to the joint that bends it,

    T_c_theta = servo_theta + g_θ ε̇_V,        T_c_phi = servo_phi + g_φ ε̇_W,

(ε̇ from :class:`~flexarm.sensors.RootStrainGauges`, 1/s; g in N·m·s).  Behind the report's leadscrew θ axis
the in-plane modes are otherwise undamped (the servo neither sees nor feels them): the added torque moves the
beam's root with the bending rate, which takes energy out of the mode (for a base-excited mode
m q̈ + k q = −b θ̈ with θ̈ = T/D and ε̇ = c q̇ it adds the damping b g c/D; with the strain sign of
:mod:`flexarm.sensors.strain` the damping gain of the in-plane modes is positive).

Gains: ``strain_feedback.gain_theta`` / ``gain_phi``, or "auto": each is chosen on the design model's closed
loop, linearized with the joints held at three configurations from the initial values to the goal (the
strain per unit modal coordinate grows as 1/r², and the modes stiffen as the beam retracts, so a gain that
suits the goal alone can destabilise the short beam).  The measure is the smallest damping ratio ζ_min(g) of
all oscillatory closed-loop modes over those configurations, every pole stable at each; the automatic gain is
**the smallest |g| whose ζ_min is within** :data:`DAMPING_SHORTFALL` **(1 %) of the best ζ_min any gain
reaches** (both signs searched on a logarithmic grid of |g| in :data:`GAIN_RANGE`; the best refined by
Brent's method, the smallest gain by bisection; θ first, then φ with it; a gain that raises ζ_min by less
than :data:`MIN_GAIN_BENEFIT` is left at 0).  Maximising ζ_min alone is ill-posed here: the least-damped mode
is often one the gain cannot move (an out-of-plane mode for the θ gain), so ζ_min is flat over a wide range of
gains (fast case: 1.7e3 … 5e3 N·m·s) and the maximiser picks a point of the plateau by rounding.  The smallest
gain that reaches the plateau (within 1 %) is unique and moves with the inputs only as fast as the crossing of
a rising damping curve with that level, i.e. continuously; beyond it a larger gain only slows the servo
modes it couples to (docs/controllers.md, "servo+strain").  The servo part is the report's (``[servo]``), as
in the ``servo`` plug-in.

On a planned move (``flexarm plan``, ``feedforward.states``) the strain rates are fed back about the planned
bending's, ε̇ − ε̇_plan(t) (:func:`flexarm.design.planned.planned_measurements`): the feedback damps the bending
the plan did not ask for, not the bending its efforts make by design.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import optimize

from ..references.base import StackedReference, StepReference
from ..references.efforts import state_signal_from_config
from ..sensors import RootStrainGauges
from .design_cache import cached_design, design_inputs
from .implementation import implement, rebuild
from .planned import PLANNED_PREFIX, planned_measurements
from .model import design_config, design_plant, goal_linearization, goal_of, initial_of
from .servo import measured_encoders, servo_block

__all__ = ["build", "strain_block", "auto_gains", "move_loops", "move_damping", "smallest_best_gain", "GAIN_RANGE",
           "DAMPING_SHORTFALL", "MIN_GAIN_BENEFIT"]

#: Range of the automatic gain search, N·m·s.
GAIN_RANGE = (1e-3, 1e7)
#: Points per decade of |g| of the search's logarithmic grid.
GRID_PER_DECADE = 4
#: The automatic gain is the smallest |g| whose smallest damping ratio is at least (1 − this) times the best.
DAMPING_SHORTFALL = 0.01
#: An automatic gain that raises the smallest damping ratio by less than this is set to 0 (it does not help).
MIN_GAIN_BENEFIT = 0.005
#: Bisection steps for the smallest gain (log10 |g| to 2^-34 of a grid cell: ~3e-11 relative).
_BISECTIONS = 34
#: What the refinement of the best gain minimises at an unstable loop (ζ_min = −inf) instead of +inf: a cost above
#: that of any stable loop (−ζ ≤ 1), finite because Brent's parabolic step turns an infinite value into NaN
#: (a peak beside an unstable gain, servo+strain on base-g0: SciPy's "invalid value encountered in scalar
#: multiply", and a refinement that stopped after two points).
_UNSTABLE_COST = 2.0


def _refinement_cost(zeta: float) -> float:
    """What the refinement of the best gain minimises: −ζ_min, or :data:`_UNSTABLE_COST` for an unstable loop."""
    return -zeta if math.isfinite(zeta) else _UNSTABLE_COST


def strain_block(config, plant, reference, gains, planned=((), None)):
    """(continuous LinearController: servo + strain-rate feedback, the servo) with gains (g_θ, g_φ) N·m·s.

    ``planned``: (names, signal) of the planned bending (:func:`flexarm.references.efforts.
    state_signal_from_config`): the strain rates are then fed back about their planned values."""
    block, servo = servo_block(config, reference)
    gauges = RootStrainGauges(plant.modes, config.sensors.strain_half_depth, rates=True)
    sensors = list(block.sensors) + [gauges]
    setpoints: list = [0.0, 0.0]
    changes = {}
    if planned[1] is not None:
        strains = RootStrainGauges(plant.modes, config.sensors.strain_half_depth)
        expected = planned_measurements(plant, [strains], reference, planned)
        changes = {"reference": StackedReference([block.reference, expected]),
                   "axes": tuple(block.axes) + tuple(PLANNED_PREFIX + c for c in strains.channels)}
        # the planned strain's velocity channel is the planned strain rate
        setpoints = [f"ref_{PLANNED_PREFIX}{c}_dot" for c in strains.channels]
    inputs = list(block.inputs) + [("strain_V_dot", setpoints[0]), ("strain_W_dot", setpoints[1])]
    D = np.hstack([block.D, np.zeros((3, 2))])
    B = np.hstack([block.B, np.zeros((block.B.shape[0], 2))])
    D[1, -2] = float(gains[0])
    D[2, -1] = float(gains[1])
    desc = dict(block._description)
    desc["strain_rate_feedback"] = {"gain_theta_N_m_s": float(gains[0]), "gain_phi_N_m_s": float(gains[1]),
                                    "half_depth_m": config.sensors.strain_half_depth}
    return rebuild(block, sensors=sensors, inputs=inputs, B=B, D=D, name="servo+strain", description=desc,
                   **changes), servo


def _closed_loop(config, plant, gains, point, gl=None):
    """The closed loop linearized with the joints held at ``point`` (the reference there too); ``gl``: the
    plant's ``goal_linearization`` there, if already computed (it does not depend on the gains)."""
    from ..linear.linearize import closed_loop_jacobians
    from ..linear.operating_point import holding_controller_state

    gl = goal_linearization(plant, point) if gl is None else gl
    block, _ = strain_block(config, plant, StepReference(point), gains)
    z = holding_controller_state(block, plant, gl.q, gl.u_hold)
    return closed_loop_jacobians(plant, block, gl.q, np.zeros(plant.dof), z, reference=point)


class _GainFamily:
    """The closed loops at one held configuration for every pair of gains, from one linearization.

    The gains enter only two entries of the controller's D (the strain rates, which are zero at rest, so the
    operating point, the holding state and the plant's Jacobians do not depend on them): the loop's
    state matrix is the one at zero gains with its plant block replaced by A_p + B_p (D(g) W S), computed
    by the same expression as :func:`~flexarm.linear.linearize.closed_loop_jacobians` — the same
    floating-point result as a new linearization at those gains, at the cost of two small products.
    """

    def __init__(self, config, plant, point, gl):
        from ..linear.linearize import linear_controller_bus, plant_jacobians

        zero = _closed_loop(config, plant, (0.0, 0.0), point, gl)
        block, _ = strain_block(config, plant, StepReference(point), (0.0, 0.0))
        qd = np.zeros(plant.dof)
        self._plant = plant_jacobians(plant, gl.q, qd, zero.u, 0.0, "driven")
        W, self._S, _ = linear_controller_bus(block, 0.0, gl.q, qd)
        self._D, self._W = block.D, W
        self._A = zero.A
        self._nx = 2 * plant.dof
        self.state_names = list(zero.state_names)
        self.point = np.asarray(point, dtype=float)

    def state_matrix(self, gains) -> np.ndarray:
        D = self._D.copy()
        D[1, -2], D[2, -1] = float(gains[0]), float(gains[1])
        A = self._A.copy()
        with np.errstate(over="ignore", invalid="ignore"):  # (a loop that overflows is no candidate: _min_damping)
            A[: self._nx, : self._nx] = self._plant.A + self._plant.B @ (D @ self._W @ self._S)
        return A


def _min_damping(A) -> float:
    """Smallest damping ratio of the oscillatory modes of the state matrix A; −inf if any pole is unstable, or if A
    is not finite (gains whose loop overflows a double are no candidates: sensors.strain_half_depth = 1e300 was
    numpy's "Array must not contain infs or NaNs" traceback from the gain search)."""
    if not np.isfinite(A).all():
        return -math.inf
    lam = np.linalg.eigvals(A)
    scale = max(1.0, float(np.max(np.abs(lam))))
    if np.max(lam.real) > 1e-9 * scale:
        return -math.inf
    osc = lam[lam.imag > 1e-9 * scale]
    return float(np.min(-osc.real / np.abs(osc))) if osc.size else 1.0


def path_points(config, points: int = 3) -> list:
    """Joint configurations from the initial values to the goal (the move the gains must suit)."""
    x0, x1 = initial_of(config), goal_of(config)
    return [x0 + s * (x1 - x0) for s in np.linspace(0.0, 1.0, points)]


#: Sections of the configuration the gain search does not read (the rest keys its design cache).
UNREAD_SECTIONS = ("name", "description", "solver", "report", "controller", "shaper", "limits", "lqr", "lqg")


def auto_gains(config, plant=None, points: int = 3) -> tuple[float, float, dict]:
    """(g_θ, g_φ, report): each automatic gain maximises the smallest damping ratio of all oscillatory
    closed-loop modes over ``points`` configurations from the initial joints to the goal, every pole stable
    at every one of them (the θ gain first, then the φ gain with it).

    On the design arm (``plant`` None) the result is cached (:mod:`.design_cache`): equal design inputs
    (every section but :data:`UNREAD_SECTIONS`) and equal code give the same gains without a new search."""
    config = design_config(config)
    if plant is not None:
        return _search_gains(config, plant, points)
    inputs = {"config": design_inputs(config, UNREAD_SECTIONS), "points": points}
    g_theta, g_phi, report = cached_design("strain_feedback_gains", inputs,
                                           lambda: list(_search_gains(config, design_plant(config), points)))
    return g_theta, g_phi, report


def move_loops(config, plant=None, points: int = 3) -> list:
    """The closed loops the automatic gains are designed on: one per configuration of :func:`path_points`, each
    with ``state_matrix(gains)`` (the loop's A at gains (g_θ, g_φ)), ``state_names`` and ``point`` (r, θ, φ)."""
    config = design_config(config)
    plant = plant if plant is not None else design_plant(config)
    return [_GainFamily(config, plant, pt, goal_linearization(plant, pt)) for pt in path_points(config, points)]


def move_damping(loops, gains) -> float:
    """ζ_min at ``gains``: the smallest damping ratio over ``loops`` (:func:`move_loops`); −inf if unstable."""
    return min(_min_damping(loop.state_matrix(gains)) for loop in loops)


def _search_gains(config, plant, points: int) -> tuple[float, float, dict]:
    """:func:`auto_gains` on ``plant`` (no cache)."""
    # linearized once per configuration: the search changes only the gains (see _GainFamily)
    loops = move_loops(config, plant, points)
    given = (config.strain_feedback.gain_theta, config.strain_feedback.gain_phi)
    found, report = [float(given[0] or 0.0), float(given[1] or 0.0)], {}
    for k, axis in enumerate(("theta", "phi")):
        if given[k] is not None:
            continue

        def damping(x, k=k):
            gains = list(found)
            gains[k] = x
            return move_damping(loops, gains)

        gain, zeta, best, zeta0 = smallest_best_gain(damping)
        if gain != 0.0 and zeta < zeta0 + MIN_GAIN_BENEFIT:
            gain, zeta = 0.0, zeta0
        found[k] = float(gain)
        report[axis] = {"gain_N_m_s": found[k], "min_zeta_along_move": float(zeta),
                        "best_min_zeta": float(best), "min_zeta_without": float(zeta0),
                        "criterion": f"smallest |gain| with min zeta >= (1 - {DAMPING_SHORTFALL:g}) x the best",
                        "note": "" if gain != 0.0 else "no gain damps clearly more than none: gain 0"}
    return found[0], found[1], report


def smallest_best_gain(damping, gain_range=GAIN_RANGE) -> tuple[float, float, float, float]:
    """(g, ζ_min(g), best ζ_min, ζ_min(0)): the smallest |g| in ``gain_range`` (either sign) whose
    ``damping(g)`` is at least (1 − :data:`DAMPING_SHORTFALL`) times the best value any gain there reaches
    (0 if ``damping(0)`` already is, or if no gain keeps every pole stable).

    ``damping`` is ζ_min of the closed loop at gain g (−inf: unstable).  The best value is the maximum over
    a logarithmic grid (:data:`GRID_PER_DECADE` per decade), refined by Brent's method between the grid
    neighbours of the best point; the smallest gain is bisected between the last grid point below the
    level and the first at or above it (or the refined best point, when it alone reaches the level: a peak
    narrower than a grid cell, such as a kink where two modes trade the least damping).  The level is a fixed fraction of the best, so a best value on a
    plateau (a least-damped mode the gain cannot move) defines it as well as an isolated peak does, and the
    answer moves continuously with the inputs: a last-bit change moves it by about its own relative size.
    """
    zeta0 = damping(0.0)
    decades = math.log10(gain_range[1]) - math.log10(gain_range[0])
    logs = np.linspace(math.log10(gain_range[0]), math.log10(gain_range[1]), int(round(decades * GRID_PER_DECADE)) + 1)
    curves, peaks, best = {}, {}, zeta0
    for sign in (1.0, -1.0):
        values = np.array([damping(sign * 10.0**x) for x in logs])
        curves[sign] = values
        i = int(np.argmax(values))
        if not np.isfinite(values[i]):
            continue
        best = max(best, float(values[i]))
        peaks[sign] = (float(values[i]), float(logs[i]))
        lo, hi = logs[max(i - 1, 0)], logs[min(i + 1, logs.size - 1)]
        res = optimize.minimize_scalar(lambda x, s=sign: _refinement_cost(damping(s * 10.0**x)), bounds=(lo, hi),
                                       method="bounded", options={"xatol": 1e-9})
        if np.isfinite(res.fun):
            best = max(best, float(-res.fun))
            if -res.fun > peaks[sign][0]:
                peaks[sign] = (float(-res.fun), float(res.x))
    if not math.isfinite(best) or best <= 0.0:
        return 0.0, zeta0, best, zeta0
    level = (1.0 - DAMPING_SHORTFALL) * best
    if zeta0 >= level:
        return 0.0, zeta0, best, zeta0
    candidates = []
    for sign, values in curves.items():
        reached = np.flatnonzero(values >= level)
        if reached.size:
            j = int(reached[0])
            if j == 0:
                candidates.append((logs[0], sign))
                continue
            lo, hi = logs[j - 1], logs[j]  # damping(lo) < level <= damping(hi)
        elif sign in peaks and peaks[sign][0] >= level:
            # a peak narrower than a grid cell (two modes trading the least damping at a kink): only the
            # refined best reaches the level, so the smallest gain lies between the grid point below it and it
            x_peak = peaks[sign][1]
            below = logs[logs < x_peak]
            if not below.size:
                candidates.append((x_peak, sign))
                continue
            lo, hi = float(below[-1]), x_peak
        else:
            continue
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if damping(sign * 10.0**mid) >= level:
                hi = mid
            else:
                lo = mid
        candidates.append((hi, sign))
    if not candidates:
        return 0.0, zeta0, best, zeta0
    x, sign = min(candidates)
    gain = sign * 10.0**x
    return gain, damping(gain), best, zeta0


def build(config, plant, reference):
    """The ``servo+strain`` plug-in (see the module docstring)."""
    # the gains are designed on the continuous loop, which reads ideal sensors (noise acts at sample instants)
    g_theta, g_phi, report = auto_gains(dataclasses.replace(
        config, controller=dataclasses.replace(config.controller, sample_time=None, delay=0),
        sensors=type(config.sensors)(strain_half_depth=config.sensors.strain_half_depth)))
    # a planned move (flexarm plan): the strain rates about the planned bending's, not about zero
    planned = state_signal_from_config(config, tuple(plant.coordinate_labels[3:]))
    block, servo = strain_block(config, plant, reference, (g_theta, g_phi), planned=planned)
    desc = dict(block._description)
    desc["strain_rate_feedback"]["design"] = report or "given gains"
    block = rebuild(block, description=desc)
    s = config.sensors
    gauges = RootStrainGauges(plant.modes, s.strain_half_depth, rates=True, resolution=s.strain_resolution,
                              noise_std=s.strain_noise).with_noise_keys("sensors.strain_noise")
    return implement(block, config, integrators=[0, 1, 2], tracking_times=1.0 / servo.omega,
                     sensors=measured_encoders(config) + [gauges])
