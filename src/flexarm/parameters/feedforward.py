"""``[feedforward]``: efforts given against time, added to any controller's output (or replayed open loop)."""

from __future__ import annotations

from dataclasses import dataclass

from ._spec import _NONNEG, _normalise_fields, _real, _Spec

#: How a feed-forward table is interpolated between its rows.
FEEDFORWARD_INTERPOLATIONS = ("previous", "linear", "pchip", "cubic")

_FEEDFORWARD_SPECS: dict[str, _Spec] = {
    "table": _Spec("str", "", "CSV file of efforts added to the controller's output before the actuator limits "
                   "(controller.type = 'open-loop': the efforts alone): header t and any of the inputs F_c, "
                   "T_c_theta, T_c_phi (two-mass: F1, F2; N or N·m, a missing input 0), one row per time (s, "
                   "strictly increasing), held at the first and last rows outside; '' : none; relative to the "
                   "working folder"),
    "interpolation": _Spec("choice", "", "between the rows of feedforward.table: 'previous' (each row's efforts "
                           "until the next row: a zero-order hold, as a digital controller or a planner applies "
                           "them), 'linear', 'pchip' (monotone cubic) or 'cubic' (spline)",
                           choices=FEEDFORWARD_INTERPOLATIONS),
    "start": _real("s", "run time at which the table's t = 0 falls", **_NONNEG),
    "states": _Spec("str", "", "CSV file of the planned motion of the coordinates the reference does not give "
                    "(the flexible ones: header t and any of q11, q21, …, m; a cubic spline, its derivative the "
                    "rates, held at the first and last rows outside), the bending the efforts of "
                    "feedforward.table drive the arm along: a controller that feeds back those coordinates "
                    "(controller.type = 'lqr') takes its error about it rather than about the goal's "
                    "equilibrium; '' : none (flexarm plan writes it); relative to the working folder"),
}


@dataclass(frozen=True)
class FeedforwardSettings:
    """Feed-forward efforts (TOML table ``[feedforward]``); see :mod:`flexarm.references.efforts`.

    The efforts u_ff(t) of the table enter every controller as u = sat(u_fb + u_ff): on top of the feedback
    (a planned motion's efforts under the user's controller, :mod:`flexarm.trajectory`), or alone with
    ``controller.type = "open-loop"`` (a replay of recorded or planned efforts with no feedback).

    Parameters
    ----------
    table : str
        CSV file: header ``t`` and input names (``F_c``, ``T_c_theta``, ``T_c_phi``), N and N·m against s.
        Default "" (no feed-forward).
    interpolation : {"previous", "linear", "pchip", "cubic"}
        Default "previous" (zero-order hold).
    start : float
        Run time of the table's t = 0, s (>= 0). Default 0.
    states : str
        CSV file: header ``t`` and flexible coordinates (``q11``, …, m), the planned motion the efforts drive;
        a full-state controller (``lqr``) regulates about it instead of the goal's equilibrium. Default "".
    """

    table: str = ""
    interpolation: str = "previous"
    start: float = 0.0
    states: str = ""

    def __post_init__(self) -> None:
        _normalise_fields(self, _FEEDFORWARD_SPECS, "feedforward")

    @property
    def active(self) -> bool:
        """Whether a feed-forward table is given."""
        return bool(self.table)
