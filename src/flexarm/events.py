"""State events of the closed loop: a witness g(t, x), the direction of its zero crossing, and a handler.

This is how a plant or a controller adds discontinuous physics without touching the simulator: end stops
with impacts (a velocity jump), friction that sticks and slips (a discrete mode that changes the plant's
equations), validity limits (stop or warn).  Declare them with a method ``events()`` on the plant or the
controller returning a sequence of :class:`StateEvent`; :func:`flexarm.simulator.simulate` also takes
``events=[...]``.  The simulator's own model-validity checks (:mod:`flexarm.validity`) are events too.

What the simulator does (see :mod:`flexarm.simulator` for the whole order of checks)::

    after every accepted step [t_a, t_b]:
        g_i(t_b, x_b) for every event i; a change of the sign s_i = (g_i > 0) in the event's direction
        (+1: s goes False -> True, g rises through 0; -1: True -> False; 0: either) is a crossing;
        each crossing is located on the step's dense output by Brent's method (time tolerance
        CROSSING_XTOL); the earliest crossing t*, and every crossing within SIMULTANEOUS_TOL of it,
        are handled at t* in a fixed order (the simulator's validity events, then the plant's, then
        the controller's, each in declaration order), each handler seeing the state left by the
        previous one; the samples up to t* come from the step before the event;
        if a handler changed the state or a mode (or stopped the run), the rest of the step is
        discarded and the integrator restarts at t* from the new state; otherwise the step is kept
        and later crossings in it are handled in turn.

A handler returns an :class:`EventAction` (or None: record the event and go on).  It may

- return a new state ``state`` (the whole x = [q, q̇, z]; e.g. q̇_r ← −e q̇_r at an impact);
- switch a discrete mode: the plant (or controller) keeps its modes in a dict attribute
  ``discrete_modes`` (``modes`` is the arm's vibration modes), the handler sets
  ``context.plant.discrete_modes["r_stop"] = "contact"`` and returns ``restart=True``; the plant's
  equations read the mode.  Every run records the modes at t = 0 and after each event
  (``result.metadata["modes"]``: a list of ``{"time", "plant", "controller"}``);
- record the event (default) with extra numbers in ``data`` (e.g. ``{"impact_speed": 0.3}``), kind
  ``kind`` (default: the event's), ``message``;
- warn (``warning``), or stop the run (``stop=True``: status "failed", exit 3, outputs kept).

Rules that keep a hybrid run finite and honest:

- Re-arming: after a handler restarted the integration at t*, every witness's sign is re-read from the new
  state, except those of the events that just reset the state (``EventAction.rearm`` overrides): a reset
  leaves the state on the surface g = 0, so their sign is set to the side the next crossing must start
  from (direction −1: g > 0; +1: g ≤ 0; 0: the side before the crossing).  A witness that only makes sense
  in some modes should return a constant of the inactive side in the others (e.g. "slip velocity reaches
  0" is +1 while stuck).  A crossing out of a re-armed event's surface is located from the first
  point of the step's dense output where g is on that side (probed at t_a + h/2^j, j = 1…40, and at
  ``REARM_PROBES`` = 16 evenly spaced points): a ball that bounces and lands again within one step is seen.  A sign change caused by a jump itself (a reset,
  a controller update at a sample instant) is not a crossing.
- Jumps: after every jump that holds an input — a sampled controller's update at t_k, a stepped arm's held
  efforts, a self-locking screw's stop where a held input becomes exactly 0 (a continuous controller's held
  zero included) — every event's ``after_jump(t_k, x, context)`` may act (return an :class:`EventAction`) where
  the jump itself invalidated a mode: a held input is constant between the instants, so a witness of it can
  only change sign by a jump (and the lock's stop changes the rates an input may feed back).
- Chattering: ``StateEvent.min_interval`` (s, default 0): a crossing of an event less than min_interval
  after its previous handled crossing is not handled (its sign is tracked; the count is in
  ``solver_stats["suppressed_events"]``).
- Zeno: when the last ``ZENO_COUNT`` = 100 crossings of one kind lie within ``ZENO_SPAN_RATIO`` × t_end
  (1e-9 t_end), the run stops with kind ``"zeno"`` (events accumulating at one instant, e.g. a bouncing
  ball coming to rest; such a handler should switch to a contact mode when the rebound speed is small).
- A witness changing sign twice inside one step (other than out of a re-armed surface) is not seen: keep
  ``solver.max_step`` below the shortest time between two such crossings.

Example: a rigid end stop at r = r_stop with restitution e, on a plant whose state is x = [q, q̇, z]::

    class EndStop(StateEvent):
        kind = "end_stop"
        direction = +1                     # r rises through r_stop

        def __init__(self, r_stop, e, dof):
            self.r_stop, self.e, self.dof = r_stop, e, dof

        def witness(self, t, x):
            return x[0] - self.r_stop

        def handle(self, t, x, context):
            x = x.copy()
            speed = x[self.dof]
            x[self.dof] = -self.e * speed  # velocity jump on r
            return EventAction(state=x, data={"impact_speed": abs(speed)},
                               message=f"impact on the end stop at {speed:.3g} m/s")

    class MyArm(FlexibleArm):
        def events(self):
            return [EndStop(1.9, 0.5, self.dof)]

A witness linear in the state (``g = w·x − c``) is best declared as a :class:`LinearEvent`, the form the
compiled path evaluates in machine code.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "CROSSING_XTOL",
    "REARM_PROBES",
    "SIMULTANEOUS_TOL",
    "ZENO_COUNT",
    "ZENO_SPAN_RATIO",
    "EventAction",
    "EventContext",
    "LinearEvent",
    "StateEvent",
    "linear_form",
    "modes_of",
]

#: Crossings of one kind that, lying within ZENO_SPAN_RATIO·t_end, stop the run as Zeno behaviour.
ZENO_COUNT = 100
ZENO_SPAN_RATIO = 1e-9
#: Absolute time tolerance of the crossing location (Brent's method), s.
CROSSING_XTOL = 1e-12
#: Crossings closer than this to the earliest one (s) are simultaneous: handled together at the earliest.
SIMULTANEOUS_TOL = 10 * CROSSING_XTOL
#: Points of the dense output probed for a crossing out of a re-armed event's surface.
REARM_PROBES = 16


@dataclass
class EventAction:
    """What an event handler asks the simulator to do at the crossing time t*.

    Attributes
    ----------
    state : ndarray or None
        The state x = [q, q̇, z] to restart from (a jump, e.g. of a velocity); None keeps the state.
    restart : bool
        Restart the integration at t* although the state is unchanged (the handler switched a mode that
        changes the equations).  Implied by ``state`` and ``stop``.
    record : bool
        Append the event to ``result.events`` (default True).
    kind : str or None
        Kind recorded (default: the event's ``kind``).
    message : str
        What happened, for the record, the warning or the stop.
    data : dict
        Extra numbers for the record (e.g. ``impact_speed`` in m/s), SI units.
    warning : str or None
        A warning for ``result.warnings``.
    stop : bool
        End the run at t* with status "failed" and ``message`` (exit 3; everything up to t* is kept).
    rearm : bool or None
        Re-arm this event after the restart (see the module docstring); None (default): re-arm when the
        handler returned a new ``state`` (a reset leaves x on the surface), re-read the sign otherwise.
    """

    state: np.ndarray | None = None
    restart: bool = False
    record: bool = True
    kind: str | None = None
    message: str = ""
    data: dict = field(default_factory=dict)
    warning: str | None = None
    stop: bool = False
    rearm: bool | None = None


class StateEvent:
    """An event: the zero crossing of a witness g(t, x) in a direction, and what to do then.

    Subclass it (or give ``witness`` and ``handler`` callables to :class:`LinearEvent`).

    Attributes
    ----------
    kind : str
        Name of the event in the run's record (``result.events[i]["kind"]``).
    direction : {-1, 0, +1}
        +1: only crossings where g rises through 0 count; −1: falling; 0: both.
    min_interval : float
        Chattering protection, s: crossings closer than this after the previous handled one are ignored.
    """

    kind: str = "event"
    direction: int = 0
    min_interval: float = 0.0

    def witness(self, t: float, x: np.ndarray) -> float:
        """g(t, x): a continuous function of time (s) and the closed-loop state x = [q, q̇, z]."""
        raise NotImplementedError

    def handle(self, t: float, x: np.ndarray, context: EventContext) -> EventAction | None:
        """Called at the located crossing time t (s) with the state x there; None records the event."""
        return None

    def initialize(self, t: float, x: np.ndarray, context: EventContext) -> EventAction | None:
        """Called once before the integration starts (t = 0): e.g. set the initial mode from x, or stop a run
        that starts outside the model.  None: nothing to do."""
        return None

    def after_jump(self, t: float, x: np.ndarray, context: EventContext) -> EventAction | None:
        """Called after a jump of the state to x at t (which is no crossing): a sampled controller's update, a
        stepped arm's held efforts, or a self-locking screw's stop where a held input becomes 0 (a continuous
        controller's held zero included); an event whose mode the jump made invalid acts here (e.g. a held input,
        or the rate feedback of a stopped axis, past a screw's breakaway force).  None: nothing to do."""
        return None

    def describe(self) -> dict:
        return {"kind": self.kind, "direction": self.direction, "type": type(self).__name__}


class LinearEvent(StateEvent):
    """An event whose witness is linear in the state: g = Σ_i weights[i]·x[i] − offset.

    Parameters
    ----------
    kind : str
    weights : array_like, shape (n_states,)
    offset : float
    direction : {-1, 0, +1}
    handler : callable, optional
        ``handler(t, x, context) -> EventAction | None`` (default: record only).
    min_interval : float
    """

    def __init__(self, kind: str, weights, offset: float, direction: int = 0, handler=None,
                 min_interval: float = 0.0):
        if direction not in (-1, 0, 1):
            raise ValueError(f"event direction must be -1, 0 or +1, got {direction!r}")
        self.kind = kind
        self.weights = np.asarray(weights, dtype=float)
        self.offset = float(offset)
        self.direction = int(direction)
        self.min_interval = float(min_interval)
        self._handler = handler
        self._nonzero = np.flatnonzero(self.weights)

    def witness(self, t, x):
        x = np.asarray(x, dtype=float)
        return float(sum(self.weights[i] * x[i] for i in self._nonzero) - self.offset)

    def handle(self, t, x, context):
        return None if self._handler is None else self._handler(t, x, context)


@dataclass
class EventContext:
    """What a handler may use: the plant and controller (to read or set their modes), the state layout and
    the closed-loop derivative (e.g. to compute the force a stop or a screw must carry)."""

    plant: object
    controller: object
    loop: object
    t_end: float
    #: Direction of the crossing being handled: +1 (g rose through 0), -1 (fell), 0 (initialize).
    crossing: int = 0

    @property
    def dof(self) -> int:
        return self.plant.dof

    def split(self, x):
        """(q, q̇, z) views of a state x."""
        d = self.plant.dof
        return x[:d], x[d : 2 * d], x[2 * d :]

    def derivative(self, t: float, x) -> np.ndarray:
        """ẋ = F(t, x) of the closed loop in its current modes."""
        return self.loop.derivative(t, np.asarray(x, dtype=float))


def linear_form(event) -> tuple[np.ndarray, float] | None:
    """(weights, offset) if ``event``'s witness is the linear one of :class:`LinearEvent` (not overridden by a
    subclass or on the instance): the form the compiled path evaluates in machine code; else None."""
    if (isinstance(event, LinearEvent) and type(event).witness is LinearEvent.witness
            and "witness" not in vars(event)):
        return event.weights, event.offset
    return None


def modes_of(obj) -> dict:
    """The discrete modes a plant or a controller keeps (the ``discrete_modes`` both interfaces declare), copied."""
    return dict(obj.discrete_modes)
