"""Controllers: a small :class:`Controller` interface, the report's servo first."""

from .base import Controller, Reference, ZeroInput
from .integral_state_feedback import IntegralStateFeedback, breakaway_integral_gain

__all__ = ["Controller", "Reference", "ZeroInput", "IntegralStateFeedback", "breakaway_integral_gain"]
