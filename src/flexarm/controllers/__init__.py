"""Controllers: a small :class:`Controller` interface, the report's servo, and the linear-block form
(:class:`LinearController`) that every shipped controller takes and the compiled path runs."""

from .base import Controller, Reference, ZeroInput
from .integral_state_feedback import IntegralStateFeedback, breakaway_integral_gain
from .linear import LinearController

__all__ = ["Controller", "Reference", "ZeroInput", "IntegralStateFeedback", "LinearController",
           "breakaway_integral_gain"]
