"""``[solver]``: ODE integration, evaluation path and output sampling."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ParameterError, format_value
from ._spec import _POS, _normalise_fields, _real, _Spec

_SOLVER_METHODS = ("LSODA", "BDF", "Radau", "RK45", "DOP853")
#: Evaluation paths of solver.backend (flexarm.runner.run; flexarm.compiled).
_BACKENDS = ("auto", "compiled", "reference")


_SOLVER_SPECS: dict[str, _Spec] = {
    "method": _Spec("choice", "", "scipy.integrate.solve_ivp method", choices=_SOLVER_METHODS, case_insensitive=True),
    "rtol": _real("", "relative tolerance of the integrator", lo=0.0, lo_open=True, hi=1.0, hi_open=True),
    "atol": _real("state units (m, rad, m/s, rad/s)", "absolute tolerance of the integrator", **_POS),
    "t_end": _real("s", "end time of the simulation", **_POS),
    "output_step": _real("s", "output sampling interval", note=" and <= solver.t_end", **_POS),
    "max_step": _real("s", "largest integrator step", allow_inf=True, **_POS),
    "first_step": _real("s", "first integrator step ('auto': chosen by the integrator)", auto=True, **_POS),
    "strict_geometry": _Spec("bool", "", "stop when r leaves (0, arm.L2] instead of warning"),
    "validity": _Spec("choice", "", "validity monitor: 'warn' records when the run leaves the model's range "
                      "(small deflection, 0 < r <= L2) and carries on; 'strict' stops the run there",
                      choices=("warn", "strict")),
    "max_relative_deflection": _real("", "|tip deflection|/r above which the small-deflection beam model is "
                                     "flagged (a warning; 'strict': the run stops)", **_POS),
    "diverged_relative_deflection": _real("", "|tip deflection|/r at which the run stops as diverged "
                                          "(exit status 3)", note=" and >= solver.max_relative_deflection",
                                          allow_inf=True, **_POS),
    "backend": _Spec("choice", "", "evaluation path: 'compiled' = numba right-hand side (with method = "
                     "'DOP853' also a compiled integration loop), 'reference' = NumPy/SciPy, 'auto' = compiled "
                     "when numba is installed (see docs/performance.md)", choices=_BACKENDS),
}

#: Flat sections: TOML table -> field specs (``axes`` is nested, see _axis_specs).


@dataclass(frozen=True)
class SolverSettings:
    """ODE integration and output sampling (TOML table ``[solver]``).

    Parameters
    ----------
    method : {"LSODA", "BDF", "Radau", "RK45", "DOP853"}
        :func:`scipy.integrate.solve_ivp` method; given case-insensitively,
        stored in this spelling. Default "DOP853" (explicit Runge-Kutta of
        order 8; the undamped beam modes must be resolved anyway, so an
        implicit method takes more steps, see docs/errata.md C9). "LSODA"
        is the report's DGEAR analogue.
    rtol : float
        Relative tolerance (0 < rtol < 1). Default 1e-8.
    atol : float
        Absolute tolerance, in the units of each state (m, rad, m/s, rad/s);
        > 0. Default 3e-11: the modal coordinates are small (q12 peaks at
        ~3e-4 m in the base run), and this resolves each coordinate to
        1e-6 of its peak (docs/performance.md).
    t_end : float
        End time, s (> 0). Default 10.
    output_step : float
        Output sampling interval, s (0 < output_step <= t_end). Default 0.05.
    max_step : float
        Largest integrator step, s (> 0; ``inf``, also written ``"inf"``,
        means unlimited). Default inf.
    first_step : float or None
        First integrator step, s (> 0), or ``None`` (written ``"auto"`` in
        TOML, which has no null) to let the integrator choose. Default None.
    strict_geometry : bool
        Stop the run when r leaves (0, arm.L2] instead of warning.
        Default false.
    validity : {"warn", "strict"}
        Validity monitor (:mod:`flexarm.validity`): ``"warn"`` records, with time and state, when
        |tip deflection|/r exceeds ``max_relative_deflection`` and when r leaves (0, L2], and carries on;
        ``"strict"`` stops the run there. Default "warn" (the report's runs leave L2).
    max_relative_deflection : float
        |tip deflection|/r above which the small-deflection model is flagged (> 0). Default 0.1.
    diverged_relative_deflection : float
        |tip deflection|/r at which the run stops with status ``"diverged"`` (>= max_relative_deflection;
        ``inf`` disables it). A non-finite state always ends the run as diverged. Default 1.
    backend : {"auto", "compiled", "reference"}
        Evaluation path of :func:`flexarm.runner.run`: ``"compiled"`` evaluates
        plant and servo in numba-compiled code generated from the same
        equations (with ``method = "DOP853"`` the whole integration loop is
        compiled too); ``"reference"`` is the NumPy/SciPy path; ``"auto"``
        is ``"compiled"`` when numba can be imported. Inputs the compiled
        path cannot handle fall back to the reference path (recorded in
        ``solver_stats["fallback_reason"]``). Default "auto".
    """

    method: str = "DOP853"
    rtol: float = 1e-8
    atol: float = 3e-11
    t_end: float = 10.0
    output_step: float = 0.05
    max_step: float = math.inf
    first_step: float | None = None
    strict_geometry: bool = False
    validity: str = "warn"
    max_relative_deflection: float = 0.1
    diverged_relative_deflection: float = 1.0
    backend: str = "auto"

    def __post_init__(self) -> None:
        _normalise_fields(self, _SOLVER_SPECS, "solver")
        if self.output_step > self.t_end:
            spec = _SOLVER_SPECS["output_step"]
            raise ParameterError(
                f"solver.output_step = {format_value(self.output_step)} is out of range: must be > 0 and "
                f"<= solver.t_end = {self.t_end:g} ({spec.what})"
            )
        if self.diverged_relative_deflection < self.max_relative_deflection:
            spec = _SOLVER_SPECS["diverged_relative_deflection"]
            raise ParameterError(
                f"solver.diverged_relative_deflection = {format_value(self.diverged_relative_deflection)} is out "
                f"of range: must be >= solver.max_relative_deflection = {self.max_relative_deflection:g} "
                f"({spec.what})"
            )

