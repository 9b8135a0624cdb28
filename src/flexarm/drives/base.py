"""The drive interface: what a drive tells the plant about its axis at one instant."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

from ..events import StateEvent


@dataclass(frozen=True)
class AxisEquation:
    """How an axis moves at one instant, as its drive decides.

    Attributes
    ----------
    driven : bool
        True: the axis' acceleration is given (``acceleration``), the axis takes whatever reaction that needs;
        False: the axis obeys its Lagrange row, coupled to the arm, with the drive's ``force``.
    acceleration : float
        Driven axes: q̈_k, m/s² (r) or rad/s² (θ, φ).
    held : bool
        Driven axes: the axis is held still (its rate is zero in the state derivative), e.g. a locked screw.
    added_inertia : float
        Free axes: inertia the drive adds to M_kk, kg (r) or kg·m² (θ, φ), e.g. a screw's reflected inertia.
        It may be negative (a self-locking screw driven backwards, :mod:`.leadscrew_friction`); the plant then
        checks the arm's own free block for singularity and solves the whole block by LU.
    force : float
        Free axes: generalized force of the drive on the axis, N (r) or N·m (θ, φ).
    mobility : float
        Driven, not held axes: acceleration per unit generalized force that the force elements
        (:attr:`flexarm.plant.FlexibleArm.force_elements`, e.g. an end stop) apply to the axis, 1/kg or
        1/(kg·m²). 0 (default): the drive takes such forces up (a prescribed motion); the report's leadscrew
        cancels the arm's own reactions but not an end stop, so it moves with 1/(m2 + mp) (or 1/D(r)).
    """

    driven: bool
    acceleration: float = 0.0
    held: bool = False
    added_inertia: float = 0.0
    force: float = 0.0
    mobility: float = 0.0


class Drive(ABC):
    """Actuation of one rigid axis.

    Parameters
    ----------
    axis : str
        ``"r"``, ``"theta"`` or ``"phi"``.
    index : int
        The axis' coordinate index in q (0, 1, 2).
    settings : flexarm.parameters.AxisDrive
        The axis' ``[axes.<axis>]`` table.
    arm : flexarm.parameters.ArmParameters
        Masses and lengths (kg, m), for drives whose equation needs them.
    motion : flexarm.motion.MotionProfile, optional
        The prescribed motion (prescribed drives).
    """

    #: The ``axes.<axis>.drive`` name.
    kind: ClassVar[str] = ""
    #: Whether the axis is always driven (its acceleration given), whatever the input: the plant's partition of
    #: the coordinates into free and driven ones is then fixed. A drive that switches (e.g. stick and slip)
    #: sets this False and the plant asks :meth:`equation` at every instant.
    always_driven: ClassVar[bool] = False
    #: Whether the drive's equation switches at state events of its own (stick and slip of a friction screw),
    #: which a closed loop must evaluate with it: the coordinates' partition into free and driven ones then
    #: follows the drive's mode (the compiled kernel reads the mode from its axis record, CompiledLoop.sync_modes).
    switches_by_events: ClassVar[bool] = False
    #: The drive's discrete mode during a run (a screw's ``"locked"``/``"turning"``, a friction screw's stick or
    #: slide branch), which :attr:`flexarm.plant.FlexibleArm.discrete_modes` reports; None: no mode (the default,
    #: and a switching drive before its run's first event initialisation).
    mode: str | None = None
    #: The sign of the axis rate in the drive's moving mode (+1 or −1; the compiled kernel's axis record keeps it):
    #: +1 for a drive without one.
    direction: float = 1.0

    @property
    def has_mode(self) -> bool:
        """Whether the drive has a discrete mode switched by its own events during a run (stick and slip: a
        friction screw, or a leadscrew with ``lock_threshold > 0``), which the compiled kernel reads from its axis
        record (CompiledLoop.sync_modes) and an FMU cannot represent."""
        return self.switches_by_events

    def __init__(self, axis: str, index: int, settings, arm, motion=None):
        self.axis = axis
        self.index = int(index)
        self.settings = settings
        self.arm = arm
        self.motion = motion

    @abstractmethod
    def equation(self, t: float, q, qd, u: float) -> AxisEquation:
        """The axis' equation at time t (s), state (q, q̇) and input u (N or N·m)."""

    def attach(self, plant) -> None:
        """Give the drive the plant it drives, once the plant is built (a holding force, a response, the state
        layout of its events need it); the default keeps nothing.

        Parameters
        ----------
        plant : flexarm.plant.FlexibleArm
            The arm whose axis this drive actuates.
        """

    def events(self) -> list:
        """The drive's own state events (:mod:`flexarm.events`), e.g. a friction screw's stick and slip, which join
        the plant's (:meth:`flexarm.plant.FlexibleArm.events`); none by default.

        Returns
        -------
        list of flexarm.events.StateEvent
            The drive's events; empty (the default) for a drive whose equation does not switch.
        """
        return []

    #: Whether the drive can hold its axis by locking (a self-locking screw): the linearization may treat the
    #: axis as locked or turning (``leadscrew = "locked"``/``"driven"``); other drives cannot lock.
    can_lock: ClassVar[bool] = False

    def holds(self, u: float) -> bool:
        """Whether the drive holds its axis at rest with the input u (a locked screw); False unless it can lock."""
        return False

    @property
    def can_stop_held(self) -> bool:
        """Whether the drive can stop its moving axis where its input jumps to a value held over an interval.

        A necessary condition of :meth:`stops_held`, known before a run: an integration asks it once and looks
        for such jumps (a sampled controller's updates, a stepped arm's held efforts, a continuous controller's
        held zeros, :meth:`flexarm.controllers.Controller.held_zeros`) on these axes only.

        Returns
        -------
        bool
            True for a drive whose :meth:`stops_held` can be True (the listing's self-locking leadscrew);
            False, the default: no held input stops the axis.
        """
        return False

    def stops_held(self, rate: float, u: float) -> bool:
        """Whether the drive stops its moving axis where its input jumps to ``u``, held over an interval.

        Parameters
        ----------
        rate : float
            The axis rate at the jump, m/s (r) or rad/s (θ, φ).
        u : float
            The input held from the jump on, N or N·m.

        Returns
        -------
        bool
            True: the axis stops impulsively there (its rate drops to zero: a screw that locks takes its momentum);
            False, the default: the jump leaves the rate as it is.
        """
        return False

    def holding_input(self, force: float) -> float:
        """The input (N or N·m) that keeps the axis at rest against the generalized force ``force`` (N or N·m) the
        rest of the arm puts on its coordinate: 0 for an axis whose drive holds it by itself (the default)."""
        return 0.0

    def input_inertia(self, q, M_kk: float) -> float:
        """The inertia (kg or kg·m²) the input sees at q: by default the diagonal entry ``M_kk`` of the mass
        matrix (the axis moves with the rest of the arm)."""
        return M_kk

    def linear_model(self, t: float, q, u: float, locked: bool):
        """The drive's part of the linearized axis equation at (t, q, u), as ``(a, da_dr, da_du, rate_gain)``:
        the acceleration it imposes on a driven axis (m/s² or rad/s²) and its derivatives with respect to r and
        to the input, and the gain of the axis rate in q̇ (0 for a locked axis).  ``None``: the drive imposes no
        acceleration (a free axis, or one whose equation the plant's partition gives), rate gain 1."""
        return None

    def linear_mobility(self, t: float, q, u: float, locked: bool) -> tuple[float, float]:
        """The linearization's :attr:`AxisEquation.mobility` of a driven axis at (t, q, u), as ``(mobility,
        d mobility/dr)`` (1/kg or 1/(kg·m²), and per m): how the force elements' generalized force on the axis
        moves it.  (0, 0), the default: the drive takes such forces up (a prescribed motion, a locked screw)."""
        return 0.0, 0.0

    @property
    def prescribed_motion(self):
        """The motion profile (:mod:`flexarm.motion`) the drive imposes on its axis, or None: only a prescribed
        drive with a motion imposes one."""
        return None

    def smooth_equation(self, q, qd, u) -> AxisEquation | None:
        """The axis' equation while it moves, as smooth expressions of (q, q̇, u) with no branch on their values,
        so that they may be symbols (CasADi's, for the trajectory planner :mod:`flexarm.trajectory`); None (the
        default) for a drive without such a form (a prescribed motion is not controlled; stick and slip switch)."""
        return None

    def describe(self) -> dict:
        """JSON-ready description recorded in run.json."""
        return {"axis": self.axis, "drive": self.kind}


class DriveEvent(StateEvent):
    """A state event that switches one drive's mode: it keeps the drive, the plant's coordinate count ``d`` and the
    closed loop (``loop``, for the inputs u at a state), which it gets when the run initializes it."""

    def __init__(self, drive):
        self.drive = drive
        self.loop = None
        self.d = drive.plant.dof

    def initialize(self, t, x, context):
        self.loop = context.loop
        return None
