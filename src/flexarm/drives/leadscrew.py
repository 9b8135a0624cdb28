"""``drive = "leadscrew"``: the report's idealised self-locking leadscrew (eqs. 39–42, the listing's sgn|u|).

While the screw turns, the axis obeys the decoupled equation (m2 + mp) r̈ = F_c (eq. 40) or D(r) θ̈ = T_c with
the rigid inertia D of eq. 42: the screw's reaction cancels gravity, inertial coupling and flexibility; a force
element acting on the axis (an end stop) adds to F_c. A locked screw holds the axis: rate and acceleration zero.

When it locks depends on ``lock_threshold`` F_b (N or N·m):

* F_b = 0 (default): the listing's test on sgn|u| — locked exactly when u = 0. The servo's output passes
  through zero only at instants, so the report's runs never lock. A held input (a stepped arm's efforts, a
  sampled controller's output) that jumps to u = 0 locks the screw over an interval: a moving axis stops there
  impulsively (:meth:`LeadscrewDrive.stops_held`; the run records ``screw_locks``) and starts from rest.
* F_b > 0: a breakaway force, with the stick–slip switching of Karnopp's friction model (D. Karnopp, "Computer
  simulation of stick-slip friction in mechanical dynamic systems", J. Dyn. Sys. Meas. Control 107, 1985),
  its zero-velocity band shrunk to the located instant: the screw *sticks* when the axis comes to rest
  (its rate reaches zero) while |u| < F_b, and *breaks away* when |u| reaches F_b; between the two it turns
  with the equation above, whatever |u| is. Both conditions read the motor's force u alone: the screw is
  self-locking, so the load (an end stop included) never turns it. The switches are state events
  (:mod:`.lock_events`), so the integration never chatters. The rule until 2026-12-23, "locked whenever |u| <= F_b",
  evaluated at every instant, froze a moving axis with its rate kept in the state and released it as soon
  as the servo's rate feedback lifted |u| past F_b: the input slid along |u| = F_b, switching the equation
  at every step, and a screw stopped at speed with no impact.
"""

from __future__ import annotations

from .base import AxisEquation, Drive
from .lock_events import LOCKED, lock_events


class LeadscrewDrive(Drive):
    """The report's self-locking leadscrew (module docstring): driven, (m2 + mp) r̈ = F_c or D(r) θ̈ = T_c while
    it turns, held while it is locked.

    Attributes
    ----------
    stick_slip : bool
        Whether ``lock_threshold > 0``: the screw then has a mode, switched by events (:meth:`events`).
    mode : {"locked", "turning"} or None
        The mode during a run (stick–slip screws only); None before a run's first event initialisation, when
        :meth:`equation` applies the stick test of an axis at rest (rate exactly zero and |u| < F_b).
    direction : float
        While turning: the sign of the axis rate (+1 or −1), the way the motion goes since it began or passed
        through zero.
    """

    kind = "leadscrew"
    always_driven = True
    can_lock = True

    def __init__(self, axis, index, settings, arm, motion=None):
        super().__init__(axis, index, settings, arm, motion)
        self.breakaway = float(settings.lock_threshold)
        self.stick_slip = self.breakaway > 0.0
        self.mode: str | None = None
        self.direction = 1.0
        self.plant = None

    @property
    def has_mode(self) -> bool:
        """A stick–slip screw (``lock_threshold > 0``) is locked or turning; the report's screw has no mode."""
        return self.stick_slip

    def attach(self, plant) -> None:
        """Give the drive its plant (the events read the state layout from it)."""
        self.plant = plant

    def reset(self) -> None:
        """Forget the mode: a new run selects it from its initial state."""
        self.mode = None
        self.direction = 1.0

    def events(self) -> list:
        """The stick and breakaway events (:mod:`.lock_events`) of a screw with a breakaway force; none for the
        listing's test (``lock_threshold = 0``)."""
        if not self.stick_slip:
            return []
        return lock_events(self)

    def locked(self, qd, u: float) -> bool:
        """Whether the screw holds the axis at rate ``qd`` (the state's rates) and input ``u`` (N or N·m)."""
        if not self.stick_slip:
            return abs(u) <= self.breakaway
        if self.mode is not None:
            return self.mode == LOCKED
        return self.sticks(qd[self.index], u)

    def holds(self, u: float) -> bool:
        """Whether the screw holds its axis at rest with input ``u``: u = 0 (the listing), |u| < F_b (F_b > 0)."""
        return abs(u) < self.breakaway if self.stick_slip else abs(u) <= self.breakaway

    @property
    def can_stop_held(self) -> bool:
        """The listing's screw (F_b = 0) locks where a held input jumps to u = 0 (:meth:`stops_held`); a screw
        with a breakaway force locks only where its axis comes to rest (:mod:`.lock_events`)."""
        return not self.stick_slip

    def stops_held(self, rate: float, u: float) -> bool:
        """The listing's screw (F_b = 0) locks where its held input jumps to u = 0: a moving axis stops there (the
        screw takes its momentum) and starts from rest when it turns again. A continuous u passes through 0 only at
        instants, where the lock lasts no time: nothing stops. A screw with a breakaway force locks only when the
        axis comes to rest (:mod:`.lock_events`): False."""
        return self.can_stop_held and rate != 0.0 and self.holds(u)

    def sticks(self, rate: float, u: float) -> bool:
        """The stick test of the axis at ``rate`` (m/s or rad/s) with input ``u``: at rest and held."""
        return rate == 0.0 and self.holds(u)

    def equation(self, t, q, qd, u):
        if self.locked(qd, u):
            return AxisEquation(driven=True, acceleration=0.0, held=True)
        return self.smooth_equation(q, qd, u)

    def smooth_equation(self, q, qd, u):
        """The screw turning (|u| above the lock threshold): q̈ = u / inertia(r)."""
        inertia = self.inertia(q[0])
        # An end stop (a force element) pushes on the nut like the input does: mobility 1/inertia.
        return AxisEquation(driven=True, acceleration=u / inertia, mobility=1.0 / inertia)

    def inertia(self, r: float) -> float:
        """Inertia the screw drives: m2 + mp (kg) for r, D(r) (kg·m², eq. 42) for θ and φ."""
        arm = self.arm
        return arm.m2 + arm.mp if self.index == 0 else arm.pivot_inertia(r)

    def input_inertia(self, q, M_kk: float) -> float:
        """The inertia the screw drives (:meth:`inertia`): the nut moves beam 2 alone, the θ screw the pivot."""
        return self.inertia(q[0])

    def linear_model(self, t, q, u, locked):
        """Locked: the axis is held (rate gain 0). Turning: q̈_k = u / m (r) or u / D(r) (θ, φ; eq. 42), with
        dq̈_k/dr = −u D'(r) / D² and dq̈_k/du = 1/D."""
        if locked:
            return 0.0, 0.0, 0.0, 0.0
        m = self.inertia(q[0])
        if self.index == 0:
            return u / m, 0.0, 1.0 / m, 1.0
        return u / m, -u * self.inertia_slope(q[0]) / m**2, 1.0 / m, 1.0

    def linear_mobility(self, t, q, u, locked):
        """Locked: (0, 0), the screw holds the axis. Turning: 1/(m2 + mp) (r) or 1/D(r) and −D'(r)/D² (θ, φ), as
        :meth:`smooth_equation`'s mobility."""
        if locked:
            return 0.0, 0.0
        m = self.inertia(q[0])
        return 1.0 / m, (0.0 if self.index == 0 else -self.inertia_slope(q[0]) / m**2)

    def inertia_slope(self, r: float) -> float:
        """d inertia/dr: 0 (kg/m) for r, D'(r) (kg·m) for θ and φ."""
        if self.index == 0:
            return 0.0
        arm = self.arm
        return 2 * arm.m2 * (arm.L1 + r - arm.L2 / 2) + 2 * arm.mp * (arm.L1 + r)

    def describe(self) -> dict:
        out = super().describe()
        if self.stick_slip:
            out.update(breakaway=self.breakaway, lock="stick-slip (Karnopp): sticks at rest with |u| < breakaway, "
                                                     "breaks away when |u| reaches it")
        return out
