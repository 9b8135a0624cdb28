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

Each stops the run at the located crossing, with the state there, like any event.
"""

from __future__ import annotations

import math

import numpy as np

from .events import EventAction, LinearEvent, StateEvent

#: Default ``solver.max_condition`` (see flexarm.parameters.SolverSettings).
MAX_CONDITION = 1e7
#: ``solver.r_min = "auto"``: this many cross-section depths (sqrt(A2)).
R_MIN_DEPTHS = 10.0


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
            return EventAction(message=text + "; stopped (solver.strict_geometry)", warning=text, stop=True)
        return EventAction(message=text, warning=text)


def validity_events(loop, n_states: int, *, strict_geometry: bool = False, r_min: float | None = None,
                    max_condition: float = MAX_CONDITION) -> list[StateEvent]:
    """The model-validity events of the closed loop's plant, in the order they are handled when simultaneous.

    ``loop`` is the closed loop (:class:`flexarm.simulator.ClosedLoop` or alike: ``plant``, ``inputs(t, x)``).
    """
    plant = loop.plant
    out: list[StateEvent] = []
    if getattr(plant, "checks_telescoping_geometry", True) and hasattr(plant, "arm"):
        out.append(MinimumLength(n_states, default_r_min(plant.arm) if r_min is None else r_min))
    if hasattr(plant, "free_block_condition") and math.isfinite(max_condition):
        out.append(ConditionLimit(loop, max_condition))
    if getattr(plant, "checks_telescoping_geometry", True) and hasattr(plant, "arm"):
        out.append(BeyondL2(n_states, plant.arm.L2, strict_geometry))
    return out
