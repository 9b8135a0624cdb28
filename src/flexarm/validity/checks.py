"""Where the arm's model stops describing an arm: the simulator's own state events (:mod:`flexarm.events`).

For a plant with the telescoping geometry (``checks_telescoping_geometry``, true for the arm):

``r_min``
    r falls to ``solver.r_min`` (default 10·sqrt(arm.A2), a protruding part ten cross-section depths long;
    below that it is no Euler–Bernoulli beam, and r → 0 is singular: the bending stiffness grows like
    1/r³, so the steps would shrink without end).  Stops the run.
``geometry_exit`` / ``geometry_return``
    r rises past L2 (the inside part of beam 2 would have a negative length: a warning, or a stop with
    ``solver.strict_geometry``) and comes back.

For a plant with ``free_block_condition(q)`` (the arm):

``singular_mass_matrix``
    the 1-norm condition number ‖M‖₁‖M⁻¹‖₁ of the free-coordinate block of M(q) passes ``solver.max_condition``
    (default 1e7): the report's singular-matrix flag, with the number.  Located like any crossing (on
    log κ), so the run stops at the instant the limit is passed, not after the solver has crawled towards
    the singularity (e.g. a free azimuth with the arm approaching the vertical).

For a plant with ``tip_deflection(q)`` and the telescoping geometry (the arm), the small-deflection checks
(docs/model.md, "The model's validity, monitored"), after those:

``small_deflection`` / ``small_deflection_return``
    |tip deflection|/r passes ``solver.max_relative_deflection`` (default 0.1; the Euler–Bernoulli beam of
    small deflections and the linear assumed-modes kinematics are then no longer accurate) and comes back:
    a warning with the time and state (``solver.validity = "strict"``: the run stops there).
``diverged``
    |tip deflection|/r reaches ``solver.diverged_relative_deflection`` (default 1: the tip has moved by as
    much as the beam is long): the run stops, and :func:`flexarm.validity.record.mark_diverged` gives it the status
    ``"diverged"`` (exit 3), everything up to then kept.
``geometry_peak``
    each local maximum of r while r > L2 (ṙ falling through 0): the excursion's peak, exactly (recorded
    only; it changes nothing in the integration).

``r_min``, ``singular_mass_matrix`` and ``diverged`` stop the run at the located crossing, with the state
there, like any event; the others record (and warn) and let the run go on.  What a run makes of these
findings after it ended (the status ``diverged``, the geometry excursions in full, the summary that lists
them first) is :mod:`flexarm.validity.record`.
"""

from __future__ import annotations

import math

import numpy as np

from ..events import EventAction, LinearEvent, StateEvent

#: Default ``solver.max_condition`` (see flexarm.parameters.SolverSettings).
MAX_CONDITION = 1e7
#: ``solver.r_min = "auto"``: this many cross-section depths (sqrt(A2)).
R_MIN_DEPTHS = 10.0
#: Defaults of ``solver.max_relative_deflection`` and ``solver.diverged_relative_deflection``.
MAX_RELATIVE_DEFLECTION = 0.1
DIVERGED_RELATIVE_DEFLECTION = 1.0
#: Stop kind of a run whose tip deflection ran away (and its status, :func:`flexarm.validity.record.mark_diverged`).
DIVERGED = "diverged"


def default_r_min(arm) -> float:
    """``solver.r_min = "auto"``: 10·sqrt(A2), m (a protruding part ten cross-section depths long)."""
    return R_MIN_DEPTHS * math.sqrt(arm.A2)


class MinimumLength(LinearEvent):
    """r reaches r_min (m): the run stops; r → 0 is outside the beam model."""

    def __init__(self, n_states: int, r_min: float):
        weights = np.zeros(n_states)
        weights[0] = 1.0
        super().__init__("r_min", weights, r_min, direction=-1)
        self.r_min = float(r_min)

    def _text(self, t, r):
        return (f"protruding length r reached solver.r_min = {self.r_min:.6g} m at t = {t:.6g} s (r = {r:.6g} m); "
                "r -> 0 is outside the beam model")

    def handle(self, t, x, context):
        return EventAction(stop=True, message=self._text(t, x[0]))

    def initialize(self, t, x, context):
        if not x[0] > self.r_min:
            return EventAction(stop=True, message=(f"initial protruding length r = {x[0]:.6g} m is not above "
                                                   f"solver.r_min = {self.r_min:.6g} m: outside the beam model"))
        return None


class ConditionLimit(StateEvent):
    """The free block of the mass matrix passes a condition number (the singular-matrix flag)."""

    kind = "singular_mass_matrix"
    direction = -1

    def __init__(self, loop, limit: float):
        self.loop, self.plant = loop, loop.plant
        self.limit = float(limit)
        self._log_limit = math.log(self.limit)
        self.dof = self.plant.dof

    def condition(self, t, x) -> float:
        """κ₁ of the free block the plant solves at (t, x) (its partition and added inertia follow the drives'
        equations under the controller's inputs there)."""
        d = self.dof
        try:
            u = self.loop.inputs(t, x)
        except (OverflowError, FloatingPointError, ValueError):
            return math.nan
        return float(self.plant.free_block_condition(t, x[:d], x[d : 2 * d], u))

    def witness(self, t, x):
        kappa = self.condition(t, x)
        if math.isnan(kappa):  # M itself is not finite: the right-hand-side check names that (it comes first)
            return 1.0
        # log κ: smooth for Brent's method; a matrix that is not positive definite counts as κ = 1e300.
        return self._log_limit - math.log(kappa if math.isfinite(kappa) else 1e300)

    def _action(self, t, x):
        kappa = self.condition(t, x)
        return EventAction(stop=True, data={"condition": kappa, "max_condition": self.limit},
                           message=(f"singular mass matrix: the condition number of the free block reached "
                                    f"{kappa:.3g} > solver.max_condition = {self.limit:.3g} at t = {t:.6g} s "
                                    f"(r = {x[0]:.6g} m, theta = {x[1]:.6g} rad)"))

    def handle(self, t, x, context):
        return self._action(t, x)

    def initialize(self, t, x, context):
        return self._action(t, x) if not self.witness(t, x) > 0 else None


class BeyondL2(LinearEvent):
    """r passes L2 (m) outwards (``geometry_exit``: warning, or stop if strict) or back (``geometry_return``)."""

    def __init__(self, n_states: int, L2: float, strict: bool):
        weights = np.zeros(n_states)
        weights[0] = 1.0
        super().__init__("geometry_exit", weights, L2, direction=0)
        self.L2, self.strict = float(L2), bool(strict)

    def handle(self, t, x, context):
        if context.crossing < 0:
            return EventAction(kind="geometry_return", message=f"r returned inside (0, L2] at t = {t:.6g} s")
        text = (f"protruding length r exceeded L2 = {self.L2:g} m at t = {t:.6g} s (the inside part of "
                f"beam 2 would have negative length)")
        if self.strict:
            return EventAction(message=text + "; stopped (solver.strict_geometry or solver.validity = 'strict')", warning=text, stop=True)
        return EventAction(message=text, warning=text)


def relative_deflection(V, W, r):
    """|tip deflection|/r: hypot(V, W)/r (floats or arrays; m/m)."""
    return np.hypot(V, W) / r


class _TipRatio:
    """|tip|/r of a state, computed once per (t, x) for the two deflection checks that read it."""

    def __init__(self, plant):
        self.plant, self.dof = plant, plant.dof
        self._key = None
        self._value = (0.0, 0.0, 1.0)

    def __call__(self, t, x) -> tuple[float, float, float]:
        """(V, W, |tip|/r) at state x (m, m, 1)."""
        q = x[: self.dof]
        key = (t, q.tobytes())
        if key != self._key:
            V, W = self.plant.tip_deflection(q)
            self._key, self._value = key, (float(V), float(W), float(relative_deflection(V, W, float(q[0]))))
        return self._value


class SmallDeflection(StateEvent):
    """|tip|/r passes ``limit`` (warning, or stop if strict) and comes back below it."""

    kind = "small_deflection"
    direction = 0

    def __init__(self, tip: _TipRatio, limit: float, strict: bool):
        self.tip, self.limit, self.strict = tip, float(limit), bool(strict)

    def witness(self, t, x):
        ratio = self.tip(t, x)[2]
        return self.limit - ratio if math.isfinite(ratio) else -1.0

    def handle(self, t, x, context):
        data = {"relative_deflection": self.tip(t, x)[2], "limit": self.limit, "r": float(x[0])}
        if context.crossing > 0:
            return EventAction(kind="small_deflection_return", data=data,
                               message=f"|tip deflection|/r fell back below {self.limit:g} at t = {t:.6g} s")
        text = (f"|tip deflection|/r exceeded solver.max_relative_deflection = {self.limit:g} at t = {t:.6g} s "
                f"(r = {x[0]:.6g} m): the small-deflection beam model is no longer accurate")
        # (a strict run's stop says so, as the geometry check's and the FMU's do)
        message = text + "; stopped (solver.validity = 'strict')" if self.strict else text
        return EventAction(data=data, message=message, warning=text, stop=self.strict)

    def initialize(self, t, x, context):
        if not self.witness(t, x) >= 0:
            ratio = self.tip(t, x)[2]
            text = f"|tip deflection|/r = {ratio:.3g} exceeds {self.limit:g} at the start"
            return EventAction(data={"relative_deflection": ratio, "limit": self.limit}, message=text,
                               warning=text, stop=self.strict)
        return None


class Divergence(StateEvent):
    """|tip|/r reaches the hard limit: the run stops as diverged."""

    kind = DIVERGED
    direction = -1

    def __init__(self, tip: _TipRatio, limit: float):
        self.tip, self.limit = tip, float(limit)

    def witness(self, t, x):
        ratio = self.tip(t, x)[2]
        return self.limit - ratio if math.isfinite(ratio) else -1.0

    def handle(self, t, x, context):
        V, W, ratio = self.tip(t, x)
        return EventAction(stop=True, data={"relative_deflection": ratio, "limit": self.limit, "tip_V": V, "tip_W": W},
                           message=(f"diverged: |tip deflection|/r reached solver.diverged_relative_deflection = "
                                    f"{self.limit:g} at t = {t:.6g} s (tip V = {V:.4g} m, W = {W:.4g} m, r = "
                                    f"{x[0]:.6g} m): the result no longer describes the arm"))

    def initialize(self, t, x, context):
        return self.handle(t, x, context) if not self.witness(t, x) > 0 else None


class GeometryPeak(LinearEvent):
    """A local maximum of r (ṙ falling through 0), recorded while r is beyond L2."""

    def __init__(self, n_states: int, dof: int, L2: float):
        weights = np.zeros(n_states)
        weights[dof] = 1.0
        super().__init__("geometry_peak", weights, 0.0, direction=-1, handler=self._peak)
        self.L2 = float(L2)

    def _peak(self, t, x, context):
        if not x[0] > self.L2:
            return EventAction(record=False)
        return EventAction(data={"r": float(x[0]), "beyond_L2": float(x[0]) - self.L2},
                           message=f"r peaks at {x[0]:.6g} m, {x[0] - self.L2:.4g} m beyond L2, at t = {t:.6g} s")


def validity_events(loop, n_states: int, *, strict_geometry: bool = False, r_min: float | None = None,
                    max_condition: float = MAX_CONDITION,
                    max_relative_deflection: float = MAX_RELATIVE_DEFLECTION,
                    diverged_relative_deflection: float = DIVERGED_RELATIVE_DEFLECTION,
                    strict_deflection: bool = False) -> list[StateEvent]:
    """The model-validity events of the closed loop's plant, in the order they are handled when simultaneous:
    r_min, singular_mass_matrix, geometry_exit/return (the simulator's stop criteria), then small_deflection,
    diverged and geometry_peak (``inf`` limits leave a deflection check out).

    ``loop`` is the closed loop (:class:`flexarm.simulator.ClosedLoop` or alike: ``plant``, ``inputs(t, x)``).
    """
    plant = loop.plant
    out: list[StateEvent] = []
    # an arm (flexarm.plant_protocol.ArmPlant: arm, free_block_condition, tip_deflection); the two masses have none
    telescoping = plant.checks_telescoping_geometry
    if telescoping:
        out.append(MinimumLength(n_states, default_r_min(plant.arm) if r_min is None else r_min))
    if telescoping and math.isfinite(max_condition):
        out.append(ConditionLimit(loop, max_condition))
    if telescoping:
        out.append(BeyondL2(n_states, plant.arm.L2, strict_geometry))
    if telescoping:
        tip = _TipRatio(plant)
        if math.isfinite(max_relative_deflection):
            out.append(SmallDeflection(tip, max_relative_deflection, strict_deflection))
        if math.isfinite(diverged_relative_deflection):
            out.append(Divergence(tip, diverged_relative_deflection))
        out.append(GeometryPeak(n_states, plant.dof, plant.arm.L2))
    return out
