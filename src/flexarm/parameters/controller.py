"""``[controller]``: which controller runs the arm, and how it is implemented (continuous or sampled)."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ParameterError, choice_hint, format_value
from ._spec import _normalise_fields, _real, _Spec

#: Controller names ``controller.type`` accepts: the built-in plug-ins of :mod:`flexarm.design.registry`
#: (which adds the names of plug-ins registered at run time here too).
CONTROLLER_TYPES: list[str] = ["servo", "servo+strain", "lqr", "lqg", "open-loop"]

#: Shortest sample time of a sampled controller, s (100 kHz): no digital servo of an arm samples faster
#: (position loops run at 1–10 kHz, current loops at 10–40 kHz); faster, the zero-order hold's phase lag ωT/2 is
#: below 0.04 rad at the fastest mode of the report's arm (case 1: 7e3 rad/s) and 'continuous' is that
#: controller. Each instant restarts the integration and updates the controller in Python (~0.2 ms): 1e-300
#: was accepted and never ended (before 2026-12-23).
MIN_SAMPLE_TIME = 1e-5

#: What ``controller.initial_state`` accepts: ``"zero"`` (the report's start) and ``"hold"``
#: (:func:`flexarm.runner.initial_controller_state`).
INITIAL_STATES = ("zero", "hold")

_CONTROLLER_SPECS: dict[str, _Spec] = {
    "type": _Spec("str", "", "the controller: 'servo' (the report's), 'servo+strain' (plus strain-rate feedback), "
                  "'lqr' (full state), 'lqg' (Kalman filter on encoders and strain gauges), 'open-loop' (no feedback: the "
                  "efforts of feedforward.table alone), or a registered plug-in"),
    "sample_time": _real("s", "sample time of a digital implementation (zero-order hold; 'continuous': none)",
                         lo=MIN_SAMPLE_TIME, auto=True, auto_word="continuous",
                         note=" (100 kHz: no servo samples faster) and >= solver.t_end/1e6 (at most a million "
                              "sample instants)", label="controller sample time"),
    "delay": _Spec("int", "", "computation delay of a sampled controller, samples (0 or 1)", lo=0, hi=1),
    "seed": _Spec("int", "", "seed of the measurement noise of a sampled controller", lo=0),
    "initial_state": _Spec("choice", "", "the controller's state at t = 0: 'zero' (the report's: the integrators "
                           "start at zero) or 'hold' (they start where the controller's output is the static holding "
                           "effort of the initial pose: the arm starts held)",
                           choices=INITIAL_STATES),
}


@dataclass(frozen=True)
class ControllerSettings:
    """The controller and its implementation (TOML table ``[controller]``).

    Parameters
    ----------
    type : str
        Registered controller name (:data:`CONTROLLER_TYPES`). Default "servo" (the report's servo).
    sample_time : float or None
        Sample time T of a digital controller, s (T >= :data:`MIN_SAMPLE_TIME` = 1e-5 s and at most a million
        instants t_end/T): sensors read and inputs held (zero-order hold) at t_k = k T; None ("continuous",
        default) for a continuous controller.
    delay : int
        0 (default) or 1: one sample of computation delay (sampled only).
    seed : int
        Seed of the seeded measurement noise (``[sensors]``), >= 0. Default 0.
    initial_state : {"zero", "hold"}
        The controller's state z(0). ``"zero"`` (default, the report's): the controller's own start (the servo's
        integrators at zero; an LQR's as ``lqr.proportional_on`` says), so an arm started at rest at its goal is
        not held (its proportional terms act at t = 0). ``"hold"``: the state at which the controller's output at
        t = 0 is the static holding effort of the initial pose (gravity on beam and payload, from the plant's
        drives; :func:`flexarm.runner.initial_controller_state`), e.g. for a ring-down from a held pose; refused
        where the controller has no state that gives it (no integrators, a sampled controller's held inputs).
    """

    type: str = "servo"
    sample_time: float | None = None
    delay: int = 0
    seed: int = 0
    initial_state: str = "zero"

    def __post_init__(self) -> None:
        _normalise_fields(self, _CONTROLLER_SPECS, "controller", skip_none=("sample_time",))
        if self.type not in CONTROLLER_TYPES:
            raise ParameterError(f"controller.type = {format_value(self.type)} is out of range: must be one of "
                                 f"{', '.join(repr(c) for c in CONTROLLER_TYPES)}"
                                 + choice_hint(self.type, CONTROLLER_TYPES))
        if self.delay and self.sample_time is None:
            raise ParameterError("controller.delay = 1 is invalid: a computation delay needs a sampled controller "
                                 "(give controller.sample_time > 0 s)")
