"""References of the rigid axes: what the controller asks r [m], θ [rad] and φ [rad] to do over time.

- :mod:`.base`: the interface (:class:`ReferenceSignal`: position, velocity, acceleration and an exact
  piecewise-polynomial form) and the report's step (:class:`StepReference`);
- :mod:`.profiles`: motion profiles that are not steps (trapezoid, S-curve, minimum jerk, tables), each a
  :class:`PPolyReference`, and :func:`reference_from_config` for the ``[reference]`` table;
- :mod:`.shaping`: input shapers (ZV, ZVD, ZVDD, EI; several modes by convolution) and the shaped reference
  Σ A_i ref(t − t_i), again a :class:`PPolyReference`.
"""

from .base import ReferenceSignal, StackedReference, StepReference
from .profiles import PPolyReference, reference_from_config
from .shaping import Shaper, ShapedReference, design_shaper, residual_vibration

__all__ = ["ReferenceSignal", "StackedReference", "StepReference", "PPolyReference", "reference_from_config", "Shaper",
           "ShapedReference", "design_shaper", "residual_vibration"]
