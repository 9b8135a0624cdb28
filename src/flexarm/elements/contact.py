"""Contacts with the end stops of r as events (:mod:`flexarm.events`): what every contact records, and the rigid
(impact) stop itself.

**Elastic stops** (:class:`ElasticContactEvents`, for :class:`~.end_stop.ElasticEndStops`): the force element
does the physics; the events locate the contact (δ rising through 0: the integration restarts there, since the
damper's force jumps to c·v), the peaks of the stop force (dF/dt = k δ̇ + c δ̈ falling through 0) and the release
(δ falling through 0). Each contact records ``end_stop_contact`` (time, impact speed, the servo's input and
integrator state) and ``end_stop_release`` (duration, peak force, rebound speed, how far the r integrator wound up
meanwhile); a contact still on at the end of the run is closed by :func:`finish_contacts` with
``"ongoing": true``.

**Rigid stops** (:class:`ImpactEndStops`, ``axes.r.end_stop = "impact"``): r reaching a stop with speed v is an
impact with coefficient of restitution e. For a driven r (the report's leadscrew, a stuck friction screw) only
ṙ jumps, ṙ⁺ = −e ṙ⁻, and the free coordinates follow with Δq̇_F = −M_FF⁻¹ M_FC Δq̇_C (their generalized
momentum is unchanged: no impulse acts on them). For a free r the impulse P acts along r through the inverse
mass matrix: Δq̇_F = M_FF⁻¹ e_r P with P = −(1 + e) ṙ⁻ / (M_FF⁻¹)_rr, so again ṙ⁺ = −e ṙ⁻: the kinetic energy of
r changes by the factor e². When the rebound speed e|ṙ⁻| falls below :data:`REST_SPEED` (or e = 0) the axis comes to
rest on the stop (``resting``: r held, a driven held axis) for as long as its drive pushes it into the stop; it
leaves (``end_stop_release``) when the acceleration it would have without the stop turns away from it. This ends
the infinite sequence of ever smaller bounces (Zeno) after a few dozen impacts.
"""

from __future__ import annotations

import numpy as np

from ..drives import AxisEquation
from ..drives.friction_events import stop_axis
from ..events import EventAction, StateEvent
from .base import EventSource
from .end_stop import LOWER, UPPER

#: Rebound speed below which a rigid stop holds r at rest instead of bouncing, m/s (a bounce of 1e-6 m/s
#: rises by v²/2a ~ 1e-13 m).
REST_SPEED = 1e-6
_SIDE = {UPPER: 1.0, LOWER: -1.0}
#: The clear side's witness value on the surface of a rigid stop just left, m.
_SURFACE = 1e-15


def _servo_state(context, x, name="z_r"):
    names = list(context.controller.state_names)
    if name in names:
        return float(x[2 * context.dof + names.index(name)])
    return None


class _Contact:
    """What one side's contact has recorded so far."""

    def __init__(self):
        self.active = False
        self.start = self.speed = self.peak = 0.0
        self.z0 = self.u0 = None


class ElasticContactEvents(EventSource):
    """Contact, force-peak and release events of elastic end stops (an :class:`~.base.EventSource`; see the
    module docstring)."""

    #: The events only record: the force element does the physics, and no event changes the state or a mode.
    records_only = True

    def __init__(self, stops):
        self.stops = stops
        #: The element whose contacts these are (``"end_stop"``), named by a fallback reason.
        self.name = stops.name
        self.contacts = {UPPER: _Contact(), LOWER: _Contact()}
        self.loop = None

    def clear_stroke(self) -> tuple[float, float]:
        """(r_min, r_max), m: where no contact event can occur (the stops' own stroke)."""
        return self.stops.clear_stroke()

    def penetration(self, side, x) -> float:
        up, low = self.stops.penetration(x)
        return up if side == UPPER else low

    def force(self, x, dof) -> float:
        """|stop force| (N) at state x."""
        return abs(self.stops.stop_force(x[:dof], x[dof : 2 * dof]))

    def events(self) -> list:
        """Per stop (upper, lower): its contact, force-peak and release events."""
        return [e for side in (UPPER, LOWER) for e in (_ElasticTouch(self, side), _ElasticPeak(self, side),
                                                       _ElasticRelease(self, side))]

    def finish(self, t, x, context) -> list[dict]:
        """Records closing the contacts still on at the end of the run (``"ongoing": true``)."""
        out = []
        for side in (UPPER, LOWER):
            if self.contacts[side].active:
                data = self.close(side, t, x, context, ongoing=True)
                out.append({"kind": "end_stop_release", "time": float(t), **data,
                            "message": f"r still on the {side} end stop at the end of the run (t = {t:.6g} s), "
                                       f"{data['duration']:.4g} s after the contact began"})
        return out

    def close(self, side, t, x, context, ongoing=False) -> dict:
        c = self.contacts[side]
        d = context.dof
        c.peak = max(c.peak, self.force(x, d))
        z1 = _servo_state(context, x)
        data = {"stop": side, "start_time": c.start, "duration": t - c.start, "impact_speed": c.speed,
                "peak_force": c.peak, "rebound_speed": abs(float(x[d])), "ongoing": ongoing}
        u1 = float(context.loop.inputs(t, x)[0]) if context.loop is not None else None
        if c.z0 is not None and z1 is not None:
            data.update(z_r_start=c.z0, z_r_end=z1, F_c_start=c.u0, F_c_end=u1)
        c.active = False
        return data


class _ElasticEvent(StateEvent):
    def __init__(self, owner, side):
        self.owner, self.side = owner, side
        self.n = _SIDE[side]

    def initialize(self, t, x, context):
        self.owner.loop = context.loop
        c = self.owner.contacts[self.side]
        c.active = self.owner.penetration(self.side, x) > 0.0
        if c.active:
            c.start, c.speed, c.peak = t, 0.0, self.owner.force(x, context.dof)
        return None


def recording_event(event) -> bool:
    """Whether ``event`` only records (an elastic stop's contact, force peak or release): its handler changes
    neither the state nor anything the closed loop's right-hand side reads."""
    return isinstance(event, _ElasticEvent)


class _ElasticTouch(_ElasticEvent):
    kind = "end_stop_contact"
    direction = +1

    def witness(self, t, x):
        # gated by the contact's state (the handlers switch it), so that a restart on the surface δ = 0
        # cannot count the same contact twice
        return 1.0 if self.owner.contacts[self.side].active else self.owner.penetration(self.side, x)

    def handle(self, t, x, context):
        c = self.owner.contacts[self.side]
        d = context.dof
        c.active, c.start, c.speed = True, t, abs(float(x[d]))
        c.peak = self.owner.force(x, d)
        c.z0 = _servo_state(context, x)
        c.u0 = float(context.loop.inputs(t, x)[0])
        return EventAction(restart=True, data={"stop": self.side, "impact_speed": c.speed, "z_r": c.z0, "F_c": c.u0},
                           message=f"r reaches the {self.side} end stop at t = {t:.6g} s at {c.speed:.4g} m/s")


class _ElasticPeak(_ElasticEvent):
    kind = "end_stop_force_peak"
    direction = -1

    def witness(self, t, x):
        c = self.owner.contacts[self.side]
        if not c.active or self.owner.loop is None:
            return 1.0
        d = self.owner.stops.dof
        xd = self.owner.loop.derivative(t, np.asarray(x, dtype=float))
        stops = self.owner.stops
        return self.n * (stops.stiffness * x[d] + stops.damping * xd[d])

    def handle(self, t, x, context):
        c = self.owner.contacts[self.side]
        c.peak = max(c.peak, self.owner.force(x, context.dof))
        return EventAction(record=False)


class _ElasticRelease(_ElasticEvent):
    kind = "end_stop_release"
    direction = -1

    def witness(self, t, x):
        return self.owner.penetration(self.side, x) if self.owner.contacts[self.side].active else -1.0

    def handle(self, t, x, context):
        data = self.owner.close(self.side, t, x, context)
        return EventAction(restart=True, data=data,
                           message=(f"r leaves the {self.side} end stop at t = {t:.6g} s after {data['duration']:.4g} s "
                                    f"(peak force {data['peak_force']:.4g} N)"))


class _HoldOnStop:
    """The r drive, wrapped: held still while r rests on a rigid stop, its own equation otherwise."""

    def __init__(self, inner, stops):
        self.inner, self.stops = inner, stops

    always_driven = False

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def equation(self, t, q, qd, u):
        if self.stops.resting is not None:
            return AxisEquation(driven=True, acceleration=0.0, held=True)
        return self.inner.equation(t, q, qd, u)


class ImpactEndStops(EventSource):
    """Rigid end stops of r with restitution e (an :class:`~.base.EventSource`; see the module docstring).

    Attributes
    ----------
    resting : {"upper", "lower"} or None
        The stop r rests on, if any.
    """

    name = "impact_end_stop"
    #: The impacts reset the state and the rests hold r (a mode of their own): not a recording.
    records_only = False

    def __init__(self, plant, r_min: float, r_max: float, restitution: float):
        self.plant = plant
        self.r_min, self.r_max, self.restitution = float(r_min), float(r_max), float(restitution)
        self.resting: str | None = None
        self.rest_start = 0.0
        self.rest_force = 0.0
        self.loop = None
        drives = list(plant.axis_drives)
        drives[0] = _HoldOnStop(drives[0], self)
        plant.axis_drives = tuple(drives)

    def clear_stroke(self) -> tuple[float, float]:
        """(r_min, r_max), m: where no impact can occur."""
        return self.r_min, self.r_max

    def gap(self, side, x) -> float:
        """Penetration beyond the stop (m; negative: clear of it)."""
        return float(x[0]) - self.r_max if side == UPPER else self.r_min - float(x[0])

    def events(self) -> list:
        """Per stop (upper, lower): its impact and its rest-release event."""
        return [e for side in (UPPER, LOWER) for e in (_Impact(self, side), _Rest(self, side))]

    @property
    def discrete_modes(self) -> dict:
        """``{"r_stop": "upper" | "lower" | "free"}``: the stop r rests on, if any."""
        return {"r_stop": self.resting or "free"}

    def free_acceleration(self, t, x) -> float:
        """r̈ the arm would have at x without the stop holding it (m/s²)."""
        saved, self.resting = self.resting, None
        try:
            return float(self.loop.derivative(t, np.asarray(x, dtype=float))[self.plant.dof])
        finally:
            self.resting = saved

    def finish(self, t, x, context) -> list[dict]:
        """A record closing a rest still on at the end of the run (``"ongoing": true``)."""
        if self.resting is None:
            return []
        self.loop = context.loop
        force = max(self.rest_force, _rest_force(self, t, x))
        return [{"kind": "end_stop_release", "time": float(t), "stop": self.resting, "start_time": self.rest_start,
                 "duration": float(t) - self.rest_start, "peak_force": force, "ongoing": True,
                 "message": f"r still resting on the {self.resting} end stop at the end of the run (t = {t:.6g} s)"}]

    def describe(self) -> dict:
        return {"element": self.name, "model": "rigid, coefficient of restitution", "stroke_m": [self.r_min, self.r_max],
                "restitution": self.restitution, "rest_speed_m_per_s": REST_SPEED}


class _Impact(StateEvent):
    kind = "end_stop_impact"
    direction = +1

    def __init__(self, stops, side):
        self.stops, self.side, self.n = stops, side, _SIDE[side]

    def initialize(self, t, x, context):
        self.stops.loop = context.loop
        self.stops.resting = None
        return None

    def witness(self, t, x):
        if self.stops.resting == self.side:
            return -1.0
        gap = self.stops.gap(self.side, x)
        # Moving away from the stop (just after a rebound, which leaves r on the surface) the witness is kept
        # strictly on the clear side, so the next landing is located as a crossing from below even when the
        # rebound is so small that r lands again within the integrator's next step.
        if self.n * float(x[self.stops.plant.dof]) <= 0.0:
            return min(gap, -_SURFACE)
        return gap

    def handle(self, t, x, context):
        stops, plant, d = self.stops, self.stops.plant, context.dof
        x = np.array(x, dtype=float)
        q, qd = x[:d].copy(), x[d : 2 * d].copy()
        v = float(qd[0])
        if self.n * v <= 0.0:  # touched without approaching (e.g. at the end of a rest): nothing to do
            return EventAction(record=False)
        u = np.asarray(context.loop.inputs(t, x), dtype=float)
        e = stops.restitution if stops.restitution * abs(v) >= REST_SPEED else 0.0
        driven = plant.axis_equations(t, q, qd, u)[0].driven
        data = {"stop": self.side, "impact_speed": abs(v), "restitution": e, "axis": "driven" if driven else "free"}
        if driven:
            x = stop_axis(plant, t, x, 0, u, e)
        else:
            _, c = plant.axis_response(t, q, qd, u, 0)
            impulse = -(1.0 + e) * v / c
            equations = list(plant.axis_equations(t, q, qd, u))
            F, _, ix_ff, _ = plant._partition(tuple(eq.driven for eq in equations))
            M = plant.mass_matrix(q)
            for i, eq in enumerate(equations):
                if not eq.driven and eq.added_inertia:
                    M[i, i] += eq.added_inertia
            unit = (F == 0).astype(float)
            x[d + F] += np.linalg.solve(M[ix_ff], unit) * impulse
            x[d] = -e * v  # exactly
            data["impulse"] = impulse
        data["rebound_speed"] = abs(float(x[d]))
        message = f"r hits the {self.side} end stop at t = {t:.6g} s at {abs(v):.4g} m/s"
        if e == 0.0 and self.n * stops.free_acceleration(t, x) > 0.0:
            stops.resting, stops.rest_start = self.side, t
            stops.rest_force = _rest_force(stops, t, x)
            message += "; it comes to rest on the stop"
            data["rest"] = True
        return EventAction(state=x, data=data, message=message)


def _rest_force(stops, t, x) -> float:
    """|Force| the stop carries at rest, ≈ the axis' effective inertia times its free acceleration (N)."""
    plant, d = stops.plant, stops.plant.dof
    q, qd = x[:d], x[d : 2 * d]
    u = np.asarray(stops.loop.inputs(t, x), dtype=float)
    saved, stops.resting = stops.resting, None
    try:
        _, c = plant.axis_response(t, q, qd, u, 0)
    finally:
        stops.resting = saved
    return abs(stops.free_acceleration(t, x)) / c


class _Rest(StateEvent):
    kind = "end_stop_release"
    direction = -1

    def __init__(self, stops, side):
        self.stops, self.side, self.n = stops, side, _SIDE[side]

    def witness(self, t, x):
        if self.stops.resting != self.side or self.stops.loop is None:
            return 1.0
        return self.n * self.stops.free_acceleration(t, x)

    def handle(self, t, x, context):
        stops = self.stops
        stops.rest_force = max(stops.rest_force, _rest_force(stops, t, x))
        data = {"stop": self.side, "start_time": stops.rest_start, "duration": t - stops.rest_start,
                "peak_force": stops.rest_force, "ongoing": False}
        stops.resting = None
        return EventAction(restart=True, data=data,
                           message=f"r leaves the {self.side} end stop at t = {t:.6g} s after resting "
                                   f"{data['duration']:.4g} s")
