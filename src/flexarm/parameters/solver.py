"""``[solver]``: ODE integration, evaluation path and output sampling."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ParameterError, format_value
from ._spec import _POS, _normalise_fields, _real, _Spec

#: ``solver.method = "auto"``: the compiled Radau IIA or DOP853 by the rule of flexarm.compiled.method_choice.
AUTO_METHOD = "auto"
#: The implicit Radau IIA of order 5 (SciPy's, or the compiled kernel's: flexarm.compiled._radau).
RADAU = "Radau"
_SOLVER_METHODS = ("LSODA", "BDF", RADAU, "RK45", "DOP853", AUTO_METHOD)
#: Evaluation paths of solver.backend (flexarm.runner.run; flexarm.compiled).
_BACKENDS = ("auto", "compiled", "reference")


#: Most output samples of one run (t_end/output_step + 1): the samples of every column are held in memory
#: and written to timeseries.csv (1e6 samples of the n = 2 arm: ~0.3 GB in memory, ~0.7 GB of CSV).
MAX_OUTPUT_SAMPLES = 1_000_000
#: Most integrator steps that solver.max_step may force on one run (t_end/max_step) and most sample instants of a
#: sampled controller (t_end/controller.sample_time): as many as output samples. A forced step costs ~12 µs on
#: the compiled path and ~2.5 ms on the reference path (12 evaluations), a sample instant ~0.2 ms (the
#: controller's update in Python); 1e6 of them are minutes, beyond that a run is no longer bounded by its
#: horizon (solver.max_step = 1e-8 on 0.2 s: 2e7 steps; controller.sample_time = 1e-300 was accepted before 2026-12-23).
MAX_FORCED_STEPS = 1_000_000
#: The smallest relative tolerance: a round number above 100 machine epsilons (2.2e-14), the floor
#: scipy.integrate.solve_ivp puts under rtol; a smaller one asks for digits a double does not hold.
RTOL_FLOOR = 1e-13

_SOLVER_SPECS: dict[str, _Spec] = {
    "method": _Spec("choice", "", "integration method, named as scipy.integrate.solve_ivp names them: DOP853 runs on "
                    "the compiled kernel, Radau too with a continuous controller (flexarm.compiled._radau); otherwise "
                    "SciPy's solver; 'auto': the compiled Radau where its estimated cost is lower than DOP853's, "
                    "DOP853 otherwise (docs/performance.md)", choices=_SOLVER_METHODS, case_insensitive=True),
    # (the floor: SciPy raises a smaller rtol to it, so the reference path ran another rtol than the compiled one)
    "rtol": _real("", "relative tolerance of the integrator (its floor lies above SciPy's, 100 machine epsilons)",
                  lo=RTOL_FLOOR, hi=1.0, hi_open=True),
    "atol": _real("state units (m, rad, m/s, rad/s)", "absolute tolerance of the integrator", **_POS),
    "t_end": _real("s", "end time of the simulation", **_POS),
    "output_step": _real("s", "output sampling interval", note=f" and <= solver.t_end, at most "
                         f"{MAX_OUTPUT_SAMPLES:,} samples (t_end/output_step + 1)", **_POS),
    "max_step": _real("s", "largest integrator step", note=f" and >= solver.t_end/{MAX_FORCED_STEPS:.0e} (at most "
                      f"{MAX_FORCED_STEPS:,} forced steps)", allow_inf=True, **_POS),
    "first_step": _real("s", "first integrator step ('auto': chosen by the integrator)", auto=True,
                        note=" and >= solver.min_step_ratio·solver.t_end (a shorter step counts towards a "
                             "step-size collapse) and <= solver.t_end", **_POS),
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
    # Stop criteria of a run that would not end (flexarm.simulator; docs/model.md "Stop criteria").
    "r_min": _real("m", "smallest protruding length r of the beam model: the run stops when r reaches it "
                   "('auto': 10·sqrt(arm.A2), a protruding part ten cross-section depths long)", auto=True, **_POS),
    "max_condition": _real("", "largest condition number of the free block of the mass matrix: beyond it the "
                           "run stops with the singular-matrix flag", lo=1.0, lo_open=True, allow_inf=True),
    "min_step_ratio": _real("", "step-size collapse: the run stops after 100 consecutive accepted steps "
                            "shorter than min_step_ratio·solver.t_end", lo=0.0, hi=1.0, hi_open=True),
    "max_wall_time": _real("s", "wall-clock limit of one run ('auto': ten times what its horizon should cost, "
                           "at least 20 s; inf: none)", auto=True, allow_inf=True, **_POS),
}



@dataclass(frozen=True)
class SolverSettings:
    """ODE integration and output sampling (TOML table ``[solver]``).

    Parameters
    ----------
    method : {"LSODA", "BDF", "Radau", "RK45", "DOP853", "auto"}
        :func:`scipy.integrate.solve_ivp` method; given case-insensitively,
        stored in this spelling. Default "DOP853" (explicit Runge-Kutta of
        order 8; the undamped beam modes must be resolved anyway, so an
        implicit method takes more steps, see docs/errata.md C9). "LSODA"
        is the report's DGEAR analogue. "auto": the compiled Radau IIA where
        the rule of :mod:`flexarm.compiled.method_choice` estimates it cheaper
        than DOP853 (a stiff loop the stiffness stop would end at t = 0, a
        smooth motion whose DOP853 step is held by its stability), DOP853
        otherwise and off the compiled kernel; the choice and its numbers are
        ``solver_stats["method_choice"]`` (docs/performance.md).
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
        Output sampling interval, s (0 < output_step <= t_end, and at most
        :data:`MAX_OUTPUT_SAMPLES` samples t_end/output_step + 1). Default 0.05.
    max_step : float
        Largest integrator step, s (> 0 and >= t_end/:data:`MAX_FORCED_STEPS`: at most a million forced steps;
        ``inf``, also written ``"inf"``, means unlimited). Default inf.
    first_step : float or None
        First integrator step, s (min_step_ratio·t_end <= first_step <= t_end, and > 0), or ``None`` (written ``"auto"`` in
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
    r_min : float or None
        Smallest protruding length of beam 2, m (> 0), or ``None`` (written
        ``"auto"``): 10·sqrt(arm.A2), the length at which the protruding
        part is ten cross-section depths long, below which it is no beam
        (0.132 m for the report's arm). The run stops (exit 3) when r
        reaches it; r -> 0 is outside the beam model, whose stiffness grows
        like 1/r³ there so that the steps would shrink without end.
        Default "auto".
    max_condition : float
        Largest 1-norm condition number ‖M‖₁‖M⁻¹‖₁ of the free-coordinate block of the
        mass matrix (> 1; inf: only a matrix that is not positive definite
        stops). Beyond it the run stops with the report's singular-matrix
        flag and the number. Default 1e7: the accelerations then keep a
        relative accuracy of about 1e7·2.2e-16 = 2e-9, better than the
        default rtol; the report's runs stay below 250.
    min_step_ratio : float
        Step-size collapse: the run stops when 100 consecutive accepted
        steps are each shorter than min_step_ratio·t_end (0 <= ratio < 1;
        0 disables). Default 1e-9: at that step the run would need 1e9
        more steps (hours even on the compiled path) to finish, while the
        stiffest physical arm flexarm models (n = 6 modes at r = r_min)
        steps at ~1e-5 s. It ends runs whose steps shrink towards a
        finite-time singularity that no other check names (e.g. a single
        free rigid coordinate whose inertia vanishes: a 1×1 free block has
        condition number 1).
    max_wall_time : float or None
        Wall-clock limit of one run, s (> 0; ``inf`` for none), or None (written ``"auto"``): the limit that
        follows from the horizon, ten times the run's expected cost and at least 20 s — the steps t_end needs
        at the closed loop's fastest eigenvalue (and at max_step, and per sample instant) times the cost per
        evaluation the run has shown (:meth:`flexarm.integration.HybridIntegration.auto_wall_limit`). The run
        stops with what it computed when it is reached (status failed, exit 3, saying why). Default "auto"
        (until 2026-12-23: 3600 s whatever the horizon).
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
    r_min: float | None = None
    max_condition: float = 1e7
    min_step_ratio: float = 1e-9
    max_wall_time: float | None = None

    def __post_init__(self) -> None:
        _normalise_fields(self, _SOLVER_SPECS, "solver")
        if self.output_step > self.t_end:
            spec = _SOLVER_SPECS["output_step"]
            raise ParameterError(
                f"solver.output_step = {format_value(self.output_step)} is out of range: must be > 0 and "
                f"<= solver.t_end = {self.t_end:g} ({spec.what})"
            )
        samples = self.t_end / self.output_step  # inf when it overflows
        if not samples < MAX_OUTPUT_SAMPLES:
            raise ParameterError(
                f"solver.output_step = {format_value(self.output_step)} is out of range: solver.t_end = "
                f"{self.t_end:g} s would need {samples + 1:.3g} output samples, at most {MAX_OUTPUT_SAMPLES:,} "
                f"are allowed: must be >= {self.t_end / (MAX_OUTPUT_SAMPLES - 1):.3g} s "
                "(output sampling interval, s)"
            )
        if not self.max_step * MAX_FORCED_STEPS >= self.t_end:
            raise ParameterError(
                f"solver.max_step = {format_value(self.max_step)} is out of range: solver.t_end = {self.t_end:g} s "
                f"would need {self.t_end / self.max_step:.3g} steps, at most {MAX_FORCED_STEPS:,} are allowed: must "
                f"be >= {self.t_end / MAX_FORCED_STEPS:.3g} s (largest integrator step, s; the step the error "
                "control chooses needs no such limit: rtol and atol set the accuracy)"
            )
        # A first step below the collapse threshold starts the run with steps the stop criterion counts as
        # collapsed: the integrator grows its step at most ~10 times per step, so from 1e-300 s the run ended as a
        # "step-size collapse" blamed on solver.min_step_ratio, not on the first step the user gave.
        floor = self.min_step_ratio * self.t_end
        if self.first_step is not None and not floor * (1 - 1e-12) <= self.first_step <= self.t_end:  # (the floor as printed)
            raise ParameterError(
                f"solver.first_step = {format_value(self.first_step)} is out of range: must be >= "
                f"solver.min_step_ratio·solver.t_end = {floor:g} s (a shorter step counts towards a step-size "
                f"collapse) and <= solver.t_end = {self.t_end:g} s, or 'auto' (first integrator step, s)"
            )
        if self.diverged_relative_deflection < self.max_relative_deflection:
            spec = _SOLVER_SPECS["diverged_relative_deflection"]
            raise ParameterError(
                f"solver.diverged_relative_deflection = {format_value(self.diverged_relative_deflection)} is out "
                f"of range: must be >= solver.max_relative_deflection = {self.max_relative_deflection:g} "
                f"({spec.what})"
            )

