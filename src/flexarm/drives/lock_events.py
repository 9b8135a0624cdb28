"""The events that lock and release a leadscrew with a breakaway force (``lock_threshold`` F_b > 0,
:mod:`.leadscrew`).

=====================  =========  ==========================================  ===============================
event                  mode       witness g (crossing: g falls through 0)     then
=====================  =========  ==========================================  ===============================
``screw_stop``         turning    ẋ · d (d: the way the axis moves)           ẋ ← 0; locked if |u| < F_b, else
                                                                              turning on through rest
``screw_breakaway``    locked     F_b − |u|                                   turning, the way it accelerates
=====================  =========  ==========================================  ===============================

Each witness is +1 (its inactive side) in the other mode. Between the sample instants of a sampled controller
u is held, so |u| passes F_b only when it jumps at an update: :meth:`ScrewBreaksAway.after_jump` then releases
the screw at that instant (as after any jump of the state: another screw axis stopped where its held input became
0, whose rate u may feed back). The conditions are complementary (locked iff at rest with |u| < F_b), so an event
never re-fires at the instant it was handled: after a breakaway |u| >= F_b, and the axis moves off rest; after
a stop |u| < F_b.
"""

from __future__ import annotations

import numpy as np

from ..events import EventAction
from .base import DriveEvent

#: Modes of a leadscrew with a breakaway force (``lock_threshold > 0``).
LOCKED, TURNING = "locked", "turning"

_INACTIVE = 1.0
_WORD = {"r": "r", "theta": "θ", "phi": "φ"}


class _LockEvent(DriveEvent):
    direction = -1

    def input(self, t, x) -> float:
        """u of the drive's axis at (t, x), N or N·m."""
        return float(np.asarray(self.loop.inputs(t, x), dtype=float)[self.drive.index])

    def release(self, t, x, context) -> None:
        """Set the screw turning from rest at (t, x): the way the axis accelerates while it turns (the way of u
        where that acceleration is zero)."""
        drive = self.drive
        drive.mode = TURNING
        acceleration = float(context.derivative(t, x)[self.d + drive.index])
        way = acceleration if acceleration != 0.0 else self.input(t, x)
        drive.direction = 1.0 if way >= 0.0 else -1.0

    def describe(self) -> dict:
        return {**super().describe(), "axis": self.drive.axis, "breakaway": self.drive.breakaway}


class ScrewStops(_LockEvent):
    """Turning: the axis rate reaches zero — the screw locks (|u| < F_b) or the axis moves on through rest."""

    kind = "screw_stop"

    def initialize(self, t, x, context):
        """The mode of the initial state: locked if at rest with |u| < F_b, else turning."""
        super().initialize(t, x, context)
        drive = self.drive
        drive.reset()
        rate, u = float(x[self.d + drive.index]), self.input(t, x)
        if drive.sticks(rate, u):
            drive.mode = LOCKED
        elif rate != 0.0:
            drive.mode, drive.direction = TURNING, (1.0 if rate > 0.0 else -1.0)
        else:
            self.release(t, np.asarray(x, dtype=float), context)
        return None

    def witness(self, t, x):
        drive = self.drive
        if drive.mode != TURNING:
            return _INACTIVE
        return float(x[self.d + drive.index]) * drive.direction

    def handle(self, t, x, context):
        drive = self.drive
        x = np.array(x, dtype=float)
        x[self.d + drive.index] = 0.0  # the crossing: at rest exactly
        u = self.input(t, x)
        data = {"axis": drive.axis, "input_force": u, "breakaway": drive.breakaway}
        if drive.sticks(0.0, u):
            drive.mode = LOCKED
            return EventAction(state=x, kind="screw_locks", data=data,
                               message=f"the {_WORD[drive.axis]} screw locks at t = {t:.6g} s (at rest, |u| = "
                                       f"{abs(u):.6g} < breakaway {drive.breakaway:g})")
        before = drive.direction
        self.release(t, x, context)
        # through rest without locking (|u| >= F_b): not a mode change worth a record, but the motion's way
        return EventAction(state=x, record=False, kind="screw_reverses",
                           data={**data, "from": before, "to": drive.direction})


class ScrewBreaksAway(_LockEvent):
    """Locked: |u| reaches the breakaway force F_b."""

    kind = "screw_breakaway"

    def witness(self, t, x):
        drive = self.drive
        if drive.mode != LOCKED or self.loop is None:
            return _INACTIVE
        return drive.breakaway - abs(self.input(t, x))

    def handle(self, t, x, context):
        return self._break_away(t, np.array(x, dtype=float), context)

    def after_jump(self, t, x, context):
        """A jump at t (a sampled controller's update, or another axis's screw stopping where its held input
        became 0, which changes the rates u may feed back) made |u| jump to F_b or beyond while the screw is
        locked: it breaks away at that instant (no crossing of the witness marks it: the witness jumped)."""
        drive = self.drive
        if drive.mode != LOCKED or drive.breakaway - abs(self.input(t, x)) > 0.0:
            return None
        return self._break_away(t, np.array(x, dtype=float), context)

    def _break_away(self, t, x, context):
        drive = self.drive
        u = self.input(t, x)
        self.release(t, x, context)
        return EventAction(restart=True, kind="screw_breakaway",
                           data={"axis": drive.axis, "input_force": u, "breakaway": drive.breakaway,
                                 "direction": drive.direction},
                           message=f"the {_WORD[drive.axis]} screw breaks away at t = {t:.6g} s (|u| = {abs(u):.6g} "
                                   f">= {drive.breakaway:g}), turning {'+' if drive.direction > 0 else '−'}")


def lock_events(drive) -> list:
    """The stick and breakaway events of ``drive`` (a :class:`~.leadscrew.LeadscrewDrive` with F_b > 0)."""
    return [ScrewStops(drive), ScrewBreaksAway(drive)]
