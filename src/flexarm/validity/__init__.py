"""The model's validity: where the arm's model stops describing an arm, and what a run says about it.

:mod:`.checks`
    the checks, as state events every arm run evaluates while it runs (r_min, the singular-matrix flag,
    r leaving (0, L2], the tip deflection's limits and divergence); their names are re-exported here.
:mod:`.sampling`
    the warnings of a ``solver.output_step`` or ``controller.sample_time`` too long for the design's fastest
    closed-loop pole (in range, but only a mistake crosses them).
:mod:`.record`
    what a run says after it ended: the validity record ``result.metadata["validity"]``, the "diverged"
    status, the lines the run summary prints first.
"""

from __future__ import annotations

from .checks import (DIVERGED, DIVERGED_RELATIVE_DEFLECTION, MAX_CONDITION, MAX_RELATIVE_DEFLECTION, R_MIN_DEPTHS,
                     BeyondL2, ConditionLimit, Divergence, GeometryPeak, MinimumLength, SmallDeflection,
                     default_r_min, relative_deflection, validity_events)

__all__ = ["DIVERGED", "DIVERGED_RELATIVE_DEFLECTION", "MAX_CONDITION", "MAX_RELATIVE_DEFLECTION", "R_MIN_DEPTHS",
           "BeyondL2", "ConditionLimit", "Divergence", "GeometryPeak", "MinimumLength", "SmallDeflection",
           "default_r_min", "relative_deflection", "validity_events"]
