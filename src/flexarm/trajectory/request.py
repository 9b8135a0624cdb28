"""What a plan is asked for: the goal, the objective, the limits, the rest condition (:class:`PlanRequest`).

Every value is checked where it is given, with its name as the caller gave it (the keyword, ``duration``,
``goal['r']``; ``flexarm plan``'s option, ``--duration``, ``--to r``: :attr:`PlanRequest.names`), the value and
the allowed range in the message (a :class:`~flexarm.errors.ParameterError`: exit 2 on the command line)::

    PlanRequest(goal={"r": 2.0, "theta": 0.5, "phi": 0.5}, objective="time", residual=1e-4,
                limits={"F_c": 20.0, "T_c_theta": 15.0, "T_c_phi": 15.0})

Units: m and rad for goals and bounds, N and N·m for effort limits, N/s and N·m/s for effort rates, m/s and
rad/s for joint velocity limits, s for durations, m for the residual tip vibration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

from ..errors import ParameterError, as_given, check_real, choice_hint, entry_name, format_value, read_float

__all__ = ["PlanRequest", "OBJECTIVES", "EFFORT_FORMS", "parse_assignments", "parse_bounds"]

#: What the plan minimises: the move's duration, ∫|u/u_max|² dt, or ∫|u̇/u_max|² dt (both at a given duration).
OBJECTIVES = ("time", "effort", "jerk")
#: How the planned efforts vary over an interval (see :class:`PlanRequest`).
EFFORT_FORMS = ("auto", "steps", "ramps")
#: The collocation intervals a request may ask for (least, most) and the collocation points per interval.
INTERVALS_RANGE = (4, 2000)
DEGREE_RANGE = (1, 6)


@dataclass(frozen=True)
class PlanRequest:
    """A rest-to-rest move to plan.

    Parameters
    ----------
    goal : dict
        Goal of each controlled coordinate (``r`` m, ``theta``, ``phi`` rad; two-mass ``x1`` m); a coordinate
        not named keeps the scenario's reference (``[reference]``; two-mass: ``two_mass.reference_x1``).
    objective : {"time", "effort", "jerk"}
        "time": the shortest move within the limits; "effort" and "jerk": ∫ Σ (u/u_max)² dt or ∫ Σ (u̇/u_max)² dt
        over a move of ``duration``.
    duration : float, optional
        Duration of an effort or jerk move, s (> 0; required for them); for "time", an upper bound.
    residual : float, optional
        Bound on the residual tip vibration after the move, m (> 0): the tip's free vibration about the goal,
        bounded through the vibration energy left at the end of the move.  None (default): exact rest, every
        flexible coordinate at its static equilibrium and every rate zero at the end.
    limits : dict
        Largest |effort| per input (N, N·m, > 0), overriding the scenario's ``[limits]``.
    rate_limits : dict
        Largest |du/dt| per input (N/s, N·m/s, > 0): the efforts become continuous, piecewise linear.
    velocity_limits : dict
        Largest |rate| per controlled coordinate (m/s, rad/s, > 0).
    bounds : dict
        Coordinate -> (low, high) the coordinate must stay within throughout the move (m, rad): keep-out bounds
        on θ and φ; r always stays within its stroke.
    intervals : int
        Collocation intervals of the move (>= 4; default None: 40 for the arm and the two-mass model,
        :data:`flexarm.trajectory.plan.DEFAULT_INTERVALS`).
    degree : int or None
        Collocation points per interval (Radau IIA, 1..6; default None: 5 for a flexible arm, whose free joint
        couples to bending modes the grid cannot resolve (degree 3 on the fast case left 3x the residual bound
        in the simulation, degree 5 on fewer intervals met it: docs/planning.md), 3 otherwise).
    efforts : {"auto", "steps", "ramps"}
        "steps": constant over each interval (bang-bang exactly where its switches fall on the grid); "ramps":
        continuous, linear between the grid points, from the resting effort to the holding effort (no jump rings
        a bending mode too fast for the grid); "auto" (default): ramps when the grid does not resolve the fastest
        flexible mode of the move (ω h > 1), steps otherwise (rigid and two-mass models).
    regularization : float
        Weight of ∫ Σ (u/u_max)² dt / T beside the duration in a time-optimal plan (>= 0): picks the least effort
        among the controls of the axes that are not the slowest (default 1e-3; the duration grows by at most about
        this fraction).
    smoothing : float
        Weight of Σ (Δu/u_max)² over the interval boundaries beside the objective (>= 0; default 'auto': 1e-2 with
        ramps, 0 with steps): smooth ramps neither chatter from interval to interval nor ring the bending modes
        too fast for the grid (the discretisation damps those, so it would not see what it excites); steps on a
        grid that resolves every mode stay free to switch (bang-bang).
    max_iterations : int
        IPOPT iterations (default 3000).
    names : mapping, optional
        How the caller gave the fields, for the messages (of this check and of
        :func:`~flexarm.trajectory.plan_motion`'s): field -> its name.  None (default): the keywords
        (``duration = -1.0 is out of range``, ``goal['r'] = 9 is unreachable``); ``flexarm plan`` passes its
        options (``--duration``, ``--to``: ``--to r=9 is unreachable``).  Not part of the request: not
        compared, not in :meth:`to_dict`.
    """

    goal: dict = field(default_factory=dict)
    objective: str = "time"
    duration: float | None = None
    residual: float | None = None
    limits: dict = field(default_factory=dict)
    rate_limits: dict = field(default_factory=dict)
    velocity_limits: dict = field(default_factory=dict)
    bounds: dict = field(default_factory=dict)
    intervals: int | None = None
    degree: int | None = None
    efforts: str = "auto"
    regularization: float = 1e-3
    smoothing: float | None = None
    max_iterations: int = 3000
    coarse: bool = False
    names: Mapping[str, str] | None = field(default=None, compare=False, repr=False)

    def named(self, key: str, item: str | None = None) -> str:
        """Field ``key`` (its entry ``item``) as the caller gave it, for a message: the keyword (``duration``,
        ``goal['r']``) or the name :attr:`names` gives it (``--duration``; an option's entry: ``--to r``)."""
        name = dict(self.names or {}).get(key, key)
        return name if item is None else entry_name(name, item)

    def entries(self, key: str, items) -> str:
        """Entries ``items`` of field ``key`` as the caller gave them: ``--to q, z`` or ``goal['q'], goal['z']``."""
        if self.option(key):
            return f"{self.named(key)} {', '.join(map(str, items))}"
        return ", ".join(self.named(key, item) for item in items)

    def given(self, key: str, text: str, item: str | None = None) -> str:
        """Field ``key`` (its entry ``item``) with its value ``text``, as the messages show it
        (:func:`~flexarm.errors.as_given`): ``--duration 0.1``, ``--to r=9`` for an option, ``duration = 0.1``,
        ``goal['r'] = 9`` for a keyword."""
        return as_given(self.named(key, item), None, shown=text)

    def bound_text(self, name: str) -> str:
        """The bound ``bounds[name]`` as the caller wrote it: ``-0.1:0.6`` (``--bound``) or ``(-0.1, 0.6)``."""
        lo, hi = self.bounds[name]
        return f"{lo:g}:{hi:g}" if self.option("bounds") else format_value((lo, hi))

    def option(self, key: str) -> bool:
        """Whether the caller gave field ``key`` as a command-line option (:attr:`names` names it ``--...``)."""
        return self.named(key).startswith("--")

    def choice(self, key: str, *values: str) -> str:
        """Field ``key`` set to one of the words ``values``, as the caller would write it: ``--efforts ramps or
        auto`` or ``efforts='ramps' or 'auto'``."""
        if self.option(key):
            return f"{self.named(key)} " + " or ".join(values)
        return f"{self.named(key)}=" + " or ".join(repr(v) for v in values)

    def __post_init__(self) -> None:
        named = self.named
        for attr, example in (("goal", "{'r': 2.0, 'theta': 0.5}"), ("limits", "{'F_c': 20.0, 'T_c_theta': 15.0}"),
                              ("rate_limits", "{'F_c': 200.0}"), ("velocity_limits", "{'r': 0.5, 'theta': 1.0}"),
                              ("bounds", "{'theta': (-0.1, 0.6)}")):
            value = getattr(self, attr)
            if not isinstance(value, Mapping):  # (a list was "cannot convert dictionary update sequence ...")
                raise ParameterError(f"{named(attr)} = {format_value(value)} is invalid: must be a dict of "
                                     f"coordinate or input name -> value, e.g. {example} (SI units: m, rad, N, N·m)")
        if self.efforts not in EFFORT_FORMS:
            raise ParameterError(f"{as_given(named('efforts'), self.efforts)} is out of range: must be one of "
                                 f"{', '.join(repr(o) for o in EFFORT_FORMS)}"
                                 + choice_hint(self.efforts, EFFORT_FORMS))
        if self.objective not in OBJECTIVES:
            raise ParameterError(f"{as_given(named('objective'), self.objective)} is out of range: must be "
                                 f"one of {', '.join(repr(o) for o in OBJECTIVES)}"
                                 + choice_hint(self.objective, OBJECTIVES))
        if self.duration is not None:
            object.__setattr__(self, "duration", check_real(named("duration"), self.duration, lo=0.0, lo_open=True,
                                                            what="duration of the move, s"))
        if self.efforts == "steps" and (self.objective == "jerk" or any(
                math.isfinite(float(v)) for v in dict(self.rate_limits).values() if isinstance(v, (int, float)))):
            why = self.choice("objective", "jerk") if self.objective == "jerk" else named("rate_limits")
            raise ParameterError(f"{as_given(named('efforts'), 'steps', quoted=False)} is invalid with {why}: {why} makes the efforts "
                                 f"continuous (linear between the grid points); give "
                                 f"{self.choice('efforts', 'ramps', 'auto')}")
        if self.objective != "time" and self.duration is None:
            raise ParameterError(f"{self.choice('objective', self.objective)} minimises over a move of given length: "
                                 f"give {named('duration')} (s)")
        if self.residual is not None:
            object.__setattr__(self, "residual", check_real(named("residual"), self.residual, lo=0.0, lo_open=True,
                                                            what="residual tip vibration after the move, m"))
        checked = {}
        for name, value in dict(self.goal).items():
            checked[str(name)] = check_real(named("goal", name), value, what="goal, m or rad")
        object.__setattr__(self, "goal", checked)
        for attr, what in (("limits", "largest |effort|, N or N·m"),
                           ("rate_limits", "largest |effort rate|, N/s or N·m/s"),
                           ("velocity_limits", "largest |rate|, m/s or rad/s")):
            values = {str(k): check_real(named(attr, k), v, lo=0.0, lo_open=True, allow_inf=True, what=what)
                      for k, v in dict(getattr(self, attr)).items()}
            object.__setattr__(self, attr, values)
        bounds = {}
        for name, pair in dict(self.bounds).items():
            try:
                lo, hi = (float(v) for v in pair)
            except (TypeError, ValueError):
                form = "LOW:HIGH" if self.option("bounds") else "a pair (low, high) of numbers"
                raise ParameterError(f"{as_given(named('bounds', name), pair)} is invalid: must be {form} "
                                     "(m or rad)") from None
            if not (math.isfinite(lo) or math.isfinite(hi)) or not lo < hi:
                shown, rule = (f"{lo:g}:{hi:g}", "LOW:HIGH with LOW < HIGH") if self.option("bounds") else \
                    (format_value(pair), "(low, high) with low < high")
                raise ParameterError(f"{self.given('bounds', shown, name)} is out of range: must be {rule} (m or rad)")
            bounds[str(name)] = (lo, hi)
        object.__setattr__(self, "bounds", bounds)
        if self.intervals is not None:
            object.__setattr__(self, "intervals", int(check_real(
                named("intervals"), self.intervals, lo=INTERVALS_RANGE[0], hi=INTERVALS_RANGE[1], integer=True,
                what="collocation intervals")))
        if self.degree is not None:
            object.__setattr__(self, "degree", int(check_real(named("degree"), self.degree, lo=DEGREE_RANGE[0], hi=DEGREE_RANGE[1], integer=True,
                                                              what="collocation points per interval")))
        object.__setattr__(self, "regularization", check_real(
            named("regularization"), self.regularization, lo=0.0, hi=1.0, what="weight of the effort beside the "
            "duration of a time-optimal plan"))
        if self.smoothing is not None:
            object.__setattr__(self, "smoothing", check_real(
                named("smoothing"), self.smoothing, lo=0.0,
                what="weight of the squared effort changes between intervals"))
        object.__setattr__(self, "max_iterations", int(check_real(
            named("max_iterations"), self.max_iterations, lo=1, integer=True, what="IPOPT iterations")))

    def to_dict(self) -> dict:
        """JSON-ready form (plan.json)."""
        return {"goal": dict(self.goal), "objective": self.objective, "duration_s": self.duration,
                "residual_m": self.residual, "limits": dict(self.limits), "rate_limits": dict(self.rate_limits),
                "velocity_limits": dict(self.velocity_limits),
                "bounds": {k: list(v) for k, v in self.bounds.items()}, "intervals": self.intervals,
                "degree": self.degree, "efforts": self.efforts, "regularization": self.regularization, "smoothing": self.smoothing,
                "max_iterations": self.max_iterations}

    def with_changes(self, **changes) -> "PlanRequest":
        """A copy with some fields replaced (validated again)."""
        values = {k: getattr(self, k) for k in self.__dataclass_fields__}  # (names too: worded as this one)
        values.update(changes)
        return PlanRequest(**values)


def parse_assignments(text: str, option: str) -> dict:
    """``"r=2,theta=0.5"`` -> {"r": 2.0, "theta": 0.5} (values in SI units).

    Raises
    ------
    ParameterError
        For a part that is not NAME=NUMBER.
    """
    out = {}
    for part in str(text).split(","):
        if not part.strip():
            continue
        name, sep, value = part.partition("=")
        if not sep or not name.strip():
            raise ParameterError(f"{option} {text!r} is invalid: give NAME=VALUE[,NAME=VALUE...], e.g. r=2,theta=0.5")
        if name.strip() in out:  # (the last would win silently)
            raise ParameterError(f"{option} {text!r} is invalid: {name.strip()} is given twice")
        try:
            out[name.strip()] = read_float(value)  # (1e309 shown as typed in the messages)
        except ValueError:
            raise ParameterError(f"{option} {name.strip()}: {value.strip()!r} is not a number") from None
    if not out:
        raise ParameterError(f"{option} {text!r} is empty: give NAME=VALUE[,NAME=VALUE...]")
    return out


def parse_bounds(text: str, option: str = "--bound",
                 example: str = "AXIS=LOW:HIGH (m or rad), e.g. theta=-0.1:0.6") -> dict:
    """Named ranges: ``"theta=-0.1:0.6,phi=0:0.5"`` -> {"theta": (-0.1, 0.6), "phi": (0.0, 0.5)}.

    Parameters
    ----------
    text : str
        ``NAME=LOW:HIGH`` pairs, comma-separated.
    option : str
        The option that gave them, for the messages.
    example : str
        What a pair looks like, for the message of one that is not (the plan's axes by default;
        ``flexarm tune`` gives its parameters').

    Returns
    -------
    dict
        Each name's ``(LOW, HIGH)``, floats.
    """
    out = {}
    for part in str(text).split(","):
        if not part.strip():
            continue
        name, sep, value = part.partition("=")
        lo, colon, hi = value.partition(":")
        try:
            if not (sep and colon and name.strip()):
                raise ValueError
            pair = (read_float(lo), read_float(hi))  # (1e309 shown as typed in the messages)
        except ValueError:
            raise ParameterError(f"{option} {part.strip()!r} is invalid: give {example}") from None
        if name.strip() in out:  # (the last would win silently)
            raise ParameterError(f"{option} {text!r} is invalid: {name.strip()} is given twice")
        out[name.strip()] = pair
    return out
