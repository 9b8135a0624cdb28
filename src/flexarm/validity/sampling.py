"""Sampling intervals that a run accepts but cannot be trusted with: a one-line warning each, kept with the run.

Both bounds are set by the fastest closed-loop pole the design placed, ω = ``|s|`` in rad/s
(:attr:`flexarm.controllers.Controller.loop_frequency`; the report's servo: the largest root of its axes'
s³ + 2ζω s² + ω² s + k_I/m on the nominal rigid model).  Only a mistake
crosses them (seconds typed where milliseconds were meant); the run goes on, its numbers unchanged, and the
warning is in ``result.warnings`` (``run.json``, the run summary's ``warning:`` lines), of kind ``output_step``
or ``sample_time`` (:class:`flexarm.run_warnings.RunWarning`):

``solver.output_step`` > 2π/ω
    one sample or fewer per period of the fastest closed-loop pole: the samples cannot show that part of the
    response, and a settling time read from them (:mod:`flexarm.analysis.metrics`) is known only to within one
    output step.  (The report's 0.05 s is well inside it for the fast servo: tests/test_sampling_warnings.py.)
``controller.sample_time`` > 1/ω (a continuous design run sampled, the servo's; not one made in discrete time, dlqr/dlqe)
    ω·T > 1: the zero-order hold delays the loop by about T/2, a phase lag ωT/2 > 0.5 rad (29°) at ω, and the
    continuous design no longer describes the sampled loop (a digital servo samples ten or more times faster);
    the sampled loop may be unstable.
"""

from __future__ import annotations

import math

from ..labels import frequency_text
from ..run_warnings import RunWarning

__all__ = ["sampling_warnings", "SAMPLING_KINDS", "OUTPUT_STEP_PERIODS", "SAMPLE_TIME_PRODUCT"]

#: The output step's bound as a fraction of the period 2π/ω of the fastest closed-loop pole (one sample per period).
OUTPUT_STEP_PERIODS = 1.0
#: The sample time's bound on ω·T (rad): the hold's phase lag at ω is about ωT/2.
SAMPLE_TIME_PRODUCT = 1.0

#: The kinds of :func:`sampling_warnings`' records.
SAMPLING_KINDS = ("output_step", "sample_time")


def sampling_warnings(output_step: float, sample_time: float | None,
                      loop_frequency: float | None, sampled_design: bool = False) -> list[RunWarning]:
    """The warnings of an output step or a sample time too long for the loop's fastest closed-loop pole.

    Parameters
    ----------
    output_step : float
        ``solver.output_step``, s.
    sample_time : float or None
        ``controller.sample_time``, s (None: a continuous controller).
    loop_frequency : float or None
        The fastest closed-loop pole of the design, rad/s (None: not stated; no warning).
    sampled_design : bool
        The design was made in discrete time at ``sample_time`` (dlqr/dlqe,
        :attr:`flexarm.controllers.Controller.sampled_design`): the hold is in its model, and the sample time's
        bound (an emulated continuous design's) does not apply.

    Returns
    -------
    list of flexarm.run_warnings.RunWarning
        One each (empty when both are well inside their bounds), of kind ``"output_step"`` or
        ``"sample_time"``, its sentence naming the parameter, its value, the bound and why; the quantities
        ``output_step`` or ``sample_time`` (s) and ``loop_frequency`` (rad/s).
    """
    w = loop_frequency
    if w is None or not (math.isfinite(w) and w > 0):
        return []

    def ms_hint(value: float, bound: float) -> str:
        # a whole number of seconds that would be within the bound as milliseconds reads as milliseconds typed
        # for seconds; a fraction of a second beyond the bound (a scenario's 0.05 s) is no such slip
        return " (seconds for milliseconds?)" if value >= 1 and value * 1e-3 <= bound else ""

    pole = f"the fastest closed-loop pole of the controller's design, ω = {frequency_text(w)}"
    out: list[RunWarning] = []
    period = OUTPUT_STEP_PERIODS * 2 * math.pi / w
    if output_step > period:
        out.append(RunWarning(
            "output_step",
            f"solver.output_step = {output_step:g} s is longer than the period 2π/ω = {period:.4g} s of "
            f"{pole}: the samples cannot show that part of the response, and a settling time read from "
            f"them is known only to within {output_step:g} s{ms_hint(output_step, period)}",
            {"output_step": float(output_step), "loop_frequency": float(w)}))
    if sample_time is not None and not sampled_design and sample_time * w > SAMPLE_TIME_PRODUCT:
        out.append(RunWarning(
            "sample_time",
            f"controller.sample_time = {sample_time:g} s is longer than 1/ω = {SAMPLE_TIME_PRODUCT / w:.4g} s "
            f"of {pole}: ω·T = {sample_time * w:.4g} > {SAMPLE_TIME_PRODUCT:g}, so the zero-order hold "
            "(a delay of about T/2, a phase lag of ω·T/2 at ω) leaves the continuous design no longer "
            f"describing the sampled loop, which may be unstable{ms_hint(sample_time, SAMPLE_TIME_PRODUCT / w)}",
            {"sample_time": float(sample_time), "loop_frequency": float(w)}))
    return out

