"""References of the rigid axes: what the controller asks r [m], θ [rad] and φ [rad] to do over time.

A reference is a :class:`ReferenceSignal`: position, velocity and acceleration of each axis as functions of
time (s), so that feedforward can use all three.  Every reference also has an exact piecewise-polynomial form
(:meth:`ReferenceSignal.to_ppoly`, one :class:`scipy.interpolate.PPoly` per axis): that is what the compiled
path evaluates, so a new profile needs no kernel code.

This module holds the interface and the report's step (:class:`StepReference`); the motion profiles
(trapezoid, S-curve, minimum jerk, tables) and input shaping build on the same interface.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

__all__ = ["ReferenceSignal", "StepReference"]


class ReferenceSignal(ABC):
    """Reference positions, velocities and accelerations of ``n_axes`` axes as functions of time.

    Units are those of the axes: m, m/s, m/s² for r; rad, rad/s, rad/s² for θ and φ; time in s.
    """

    #: Number of axes (3 for the arm: r, θ, φ).
    n_axes: int = 3

    @abstractmethod
    def position(self, t: float) -> np.ndarray:
        """Reference positions at time ``t`` (s), shape (n_axes,)."""

    def velocity(self, t: float) -> np.ndarray:
        """Reference velocities at time ``t`` (s), shape (n_axes,); zero unless overridden."""
        return np.zeros(self.n_axes)

    def acceleration(self, t: float) -> np.ndarray:
        """Reference accelerations at time ``t`` (s), shape (n_axes,); zero unless overridden."""
        return np.zeros(self.n_axes)

    def __call__(self, t: float) -> np.ndarray:
        return self.position(t)

    @abstractmethod
    def to_ppoly(self) -> list:
        """The reference as one :class:`scipy.interpolate.PPoly` per axis (position; exact, extrapolating).

        The compiled path evaluates these (position and its first two derivatives), so ``to_ppoly()[k](t)``
        must equal ``position(t)[k]`` for every t, including before the first and after the last breakpoint.
        """

    def pieces(self) -> list:
        """``(c, x)`` per axis: the coefficient and breakpoint arrays of :meth:`to_ppoly` (PPoly semantics,
        extrapolating), which the compiled path evaluates.

        Taken from :meth:`to_ppoly`, which must give extrapolating :class:`scipy.interpolate.PPoly` objects
        (TypeError or ValueError otherwise); a reference that knows its pieces without SciPy overrides this
        (the step, so that the report's runs do not import scipy.interpolate, ~0.2-0.4 s).
        """
        from scipy.interpolate import PPoly

        out = []
        for pp in self.to_ppoly():
            if type(pp) is not PPoly:
                raise TypeError(f"to_ppoly() gave a {type(pp).__name__}, not a scipy.interpolate.PPoly")
            if pp.extrapolate is not True:
                raise ValueError(f"PPoly extrapolate={pp.extrapolate!r} (the compiled path extrapolates)")
            out.append((pp.c, pp.x))
        return out

    def describe(self) -> dict:
        """JSON-ready description recorded in run.json."""
        return {"type": type(self).__name__}

    def servo_record(self) -> dict | list:
        """JSON-ready record of this reference kept in a servo's description (run.json's ``"reference"`` entry
        of the integral-plus-state-feedback servo): :meth:`describe` (the default); the step overrides it with
        its values alone (m, rad), the report's form that run.json has always had."""
        return self.describe()

    def set_point(self) -> tuple[np.ndarray, float] | None:
        """``(values, start)`` when this reference is a set-point: constant ``values`` per axis (m, rad) from
        ``start`` (s) on, nothing prescribed before it (the report's step: the servo takes the arm there from
        wherever it starts); None (the default) for any other reference."""
        return None

    def constant_from(self) -> float:
        """A time (s) from which the reference is known to stay constant; inf (the default) if none is known."""
        return float("inf")


class StepReference(ReferenceSignal):
    """Step references applied at ``t >= start`` (before: ``initial``) — the report's reference.

    Parameters
    ----------
    values : sequence of float
        Reference after the step, per axis (m or rad).
    initial : sequence of float, optional
        Reference before the step (default: ``values``, i.e. no step).
    start : float
        Time of the step, s (default 0).
    """

    def __init__(self, values, initial=None, start: float = 0.0):
        self.values = np.asarray(values, dtype=float)
        self.initial = self.values if initial is None else np.asarray(initial, dtype=float)
        self.start = float(start)
        self.n_axes = int(self.values.size)

    def position(self, t: float) -> np.ndarray:
        return self.values if t >= self.start else self.initial

    def pieces(self) -> list:
        # Two constant pieces meeting at ``start`` (PPoly's intervals are closed on the left, like ``t >= start``);
        # extrapolation continues the first piece before and the last after.
        breaks = np.array([self.start - 1.0, self.start, self.start + 1.0])
        return [(np.array([[a, b]]), breaks) for a, b in zip(self.initial, self.values)]

    def to_ppoly(self) -> list:
        from scipy.interpolate import PPoly

        return [PPoly(c, x, extrapolate=True) for c, x in self.pieces()]

    def describe(self) -> dict:
        return {"type": "step", "values": self.values.tolist(), "initial": self.initial.tolist(),
                "start": self.start}

    def servo_record(self) -> list:
        """The step's values after the step (m, rad) as a list: what the report's servo records of it (its
        ``initial`` and ``start`` are in :meth:`describe`)."""
        return self.values.tolist()

    def set_point(self) -> tuple[np.ndarray, float] | None:
        return (self.values, self.start) if np.array_equal(self.initial, self.values) else None

    def constant_from(self) -> float:
        return self.start


class StackedReference(ReferenceSignal):
    """Several references side by side, as one: the axes of the first, then those of the next, … (e.g. the
    rigid axes' reference and the planned motion of the flexible coordinates, :mod:`flexarm.references.efforts`).

    Parameters
    ----------
    parts : sequence of ReferenceSignal
    """

    def __init__(self, parts):
        self.parts = list(parts)
        self.n_axes = sum(p.n_axes for p in self.parts)

    def position(self, t: float) -> np.ndarray:
        return np.concatenate([p.position(t) for p in self.parts])

    def velocity(self, t: float) -> np.ndarray:
        return np.concatenate([p.velocity(t) for p in self.parts])

    def acceleration(self, t: float) -> np.ndarray:
        return np.concatenate([p.acceleration(t) for p in self.parts])

    def to_ppoly(self) -> list:
        return [pp for p in self.parts for pp in p.to_ppoly()]

    def pieces(self) -> list:
        return [piece for p in self.parts for piece in p.pieces()]

    def describe(self) -> dict:
        return {"type": "stacked", "parts": [p.describe() for p in self.parts]}

    def constant_from(self) -> float:
        """The latest of its parts' (inf if one of them is not known to come to rest)."""
        return max([p.constant_from() for p in self.parts] + [0.0])
