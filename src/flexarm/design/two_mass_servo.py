"""The servo of the two-mass model (the report's Figure 19): integral plus state feedback on x1 alone."""

from __future__ import annotations

import numpy as np

from ..controllers import IntegralStateFeedback, Reference, breakaway_integral_gain
from ..errors import ParameterError
from ..references.efforts import state_signal_from_config
from ..references.base import ReferenceSignal
from ..references.profiles import PPolyReference

__all__ = ["two_mass_servo", "build"]


def two_mass_servo(config) -> IntegralStateFeedback:
    """The report's servo on x1 only: u = (F1, 0), F1 = −m ω²(x1 − x_ref) − 2ζωm ẋ1 + K^I z, ż = x_ref − x1.

    Designed on the rigid-body model (mass m = m1 + m2); K^I is the root-locus breakaway gain 4mω³/27 (for
    ζ = 1) unless ``two_mass.gain_rule = "given"``.

    On a planned move (``feedforward.states`` with an ``x1`` column, written by ``flexarm plan``): the servo
    tracks the planned x1(t) instead of the step, its position and rate errors about it (the feedback then acts
    only on what the plan's efforts do not achieve).
    """
    p = config.two_mass
    m = p.m_rigid + p.m_flexible
    names, planned = state_signal_from_config(config, ("x1", "x2"))
    reference: ReferenceSignal = Reference((p.reference_x1,))
    rate_on = ("state",)
    if planned is not None and "x1" in names:
        reference = PPolyReference([planned.ppolys[names.index("x1")]], {"type": "planned x1",
                                                                         "table": config.feedforward.states})
        rate_on = ("error",)
    # in float64 under errstate: an overflowing gain (two_mass.zeta = 1e300 was Python's OverflowError, a
    # traceback) is refused below, by name, as the arm's servo refuses its own
    with np.errstate(over="ignore", invalid="ignore"):
        ki = (breakaway_integral_gain(np.float64(p.omega), np.float64(p.zeta), m) if p.gain_rule == "breakaway"
              else p.ki)
        servo = IntegralStateFeedback(
            omega=(p.omega,), zeta=(p.zeta,), ki=(ki,), nominal_inertia=(m,),
            reference=reference, linearization_point=(0.0,), proportional_on=("error",),
            axes=("x1",), coordinates=(0,), n_inputs=2, state_units=("m*s",), rate_on=rate_on,
        )
    gains = {"k_p = m ω²": servo.kp[0], "k_d = 2 ζ ω m": servo.kd[0], "k_I": servo.ki[0]}
    bad = {name: g for name, g in gains.items() if not np.isfinite(g)}
    if bad:
        said = ", ".join(f"{name} = {g:g}" for name, g in bad.items())
        raise ParameterError(f"the two-mass servo's gains overflow ({said}) with two_mass.omega = {p.omega:g} rad/s, "
                             f"two_mass.zeta = {p.zeta:g} and m = m_rigid + m_flexible = {m:g} kg: must give "
                             "finite gains")
    return servo


def build(config, plant, reference=None) -> IntegralStateFeedback:
    """The controller plug-in of the two-mass plant (:meth:`flexarm.models.two_mass.TwoMassSystem.controller_type`):
    :func:`two_mass_servo` (it follows its own step, not ``[reference]``)."""
    return two_mass_servo(config)
