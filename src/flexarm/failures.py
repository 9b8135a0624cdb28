"""The failures of a run, and their messages: one class and one message for each, whichever path met it.

Both paths of a run, the reference path's right-hand side (:class:`flexarm.simulator.ClosedLoop`, the plant's
checks in :mod:`flexarm.plant`) and the compiled kernel's (:meth:`flexarm.compiled.loop.CompiledLoop.failure`),
raise these classes with the messages of :class:`failure_messages`, so a failure reads the same on both;
:func:`flexarm.integration.failure_kind` maps them to the run's stop reason.  (Bad input is
:class:`flexarm.errors.ParameterError`.)
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ModelStop", "NoBeamError", "NonFiniteStateError", "SingularMassMatrixError", "NonFiniteModelError",
           "failure_messages"]

# Both paths of a run (the reference path's flexarm.simulator.ClosedLoop and the compiled kernel's
# flexarm.compiled.loop.CompiledLoop.failure) raise these classes with these messages, so a failure reads the
# same whichever path met it.


class ModelStop(Exception):
    """Raised inside the closed loop's right-hand side to end the run cleanly (the run keeps what it computed)."""


class NoBeamError(ModelStop):
    """A solver stage reached r <= 0, where the beam model is singular."""


class NonFiniteStateError(ModelStop):
    """The state, the inputs or the state derivative became NaN or infinite."""


class SingularMassMatrixError(np.linalg.LinAlgError):
    """The free-coordinate block of the mass matrix is not positive definite (the report's S flag).

    ``condition`` is its 1-norm condition number (inf when it is not positive definite), if known.
    """

    def __init__(self, message: str, condition: float | None = None):
        super().__init__(message)
        self.condition = condition


class NonFiniteModelError(FloatingPointError):
    """The mass matrix or the generalized forces are not finite at a finite state (overflow, infinite mass)."""


class failure_messages:  # noqa: N801 - a namespace of message builders, named for what it holds
    """The messages of the failures above, one function each (t in s, r in m, θ in rad)."""

    non_finite_state = "the state became NaN or infinite"

    @staticmethod
    def no_beam(r: float) -> str:
        return f"protruding length r = {r:.6g} m <= 0: the beam model is singular there"

    @staticmethod
    def non_finite_inputs(t: float) -> str:
        return f"the controller's inputs u are not finite at t = {t:.6g} s"

    @staticmethod
    def non_finite_derivative(t: float) -> str:
        return f"the state derivative became NaN or infinite at t = {t:.6g} s"

    @staticmethod
    def non_finite_mass(t: float, r: float) -> str:
        return f"the mass matrix is not finite at t = {t:.6g} s (r = {r:.6g} m)"

    @staticmethod
    def non_finite_forces(t: float) -> str:
        return f"the generalized forces are not finite at t = {t:.6g} s"

    @staticmethod
    def singular_mass(kappa: float, t: float, coordinates) -> str:
        """``coordinates``: (label, value, unit) of the plant's first coordinates (the arm's r and theta)."""
        what = "not positive definite" if not math.isfinite(kappa) else f"condition number {kappa:.3g}"
        where = ", ".join(f"{label} = {value:.6g} {unit}" for label, value, unit in coordinates)
        return f"mass matrix of the free coordinates is singular ({what}) at t = {t:.6g} s, {where}"
