"""The arm of a run as it is drawn: the run's samples, the arm's lengths and mode shapes, the goal, and the
deflection scale that makes the bending visible.

Both viewers (:mod:`flexarm.viz.animate`, :mod:`flexarm.viz.html_viewer`) read a run through
:class:`ArmGeometry`; every drawn point comes from :mod:`flexarm.kinematics`, so the picture is the model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from .. import kinematics
from ..errors import ParameterError
from ..modes import ClampedFreeModes

__all__ = ["ArmGeometry", "DRAW_XI", "nice_scale", "parse_scale", "scale_text"]

#: Positions ξ along the protruding part at which beam 2 is drawn (25 points: smooth for up to 4 modes).
DRAW_XI = np.linspace(0.0, 1.0, 25)
#: The automatic deflection scale makes the largest tip deflection this fraction of the arm's reach.
AUTO_TARGET_FRACTION = 0.15


def nice_scale(value: float) -> float:
    """The largest 1-2-5 number (1, 2, 5, 10, 20, …) not above ``value``; at least 1."""
    if not math.isfinite(value) or value <= 1.0:
        return 1.0
    exponent = math.floor(math.log10(value))
    for mantissa in (5.0, 2.0, 1.0):
        if mantissa * 10.0**exponent <= value * (1 + 1e-12):
            return mantissa * 10.0**exponent
    return 10.0**exponent  # pragma: no cover - unreachable


def parse_scale(text) -> float | None:
    """``"auto"`` -> None; a number > 0 (as text or number) -> float; else :class:`ParameterError`."""
    if text is None or (isinstance(text, str) and text.strip().lower() == "auto"):
        return None
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(f"--scale = {text!r} is invalid: must be 'auto' or a number > 0 (deflection scale factor, 1)")
    return value


@dataclass
class ArmGeometry:
    """One run of the arm, ready to draw.

    Attributes
    ----------
    name, description : str
        The run's scenario name and description.
    t : numpy.ndarray, shape (T,)
        Sample times, s.
    q : numpy.ndarray, shape (T, 3 + 2n)
        Generalized coordinates at the samples (m, rad, rad, m …).
    L1, L2 : float
        Lengths of beam 1 and beam 2, m.
    n : int
        Assumed modes per direction.
    goal : tuple of float or None
        Reference (r m, θ rad, φ rad) of the run, or None if it has none that is a fixed point.
    result : flexarm.results.SimulationResult
        The run itself (units, status, the other columns).
    """

    name: str
    description: str
    t: np.ndarray
    q: np.ndarray
    L1: float
    L2: float
    n: int
    goal: tuple | None
    result: object

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_result(cls, result, label: str = "run") -> "ArmGeometry":
        """The geometry of a :class:`~flexarm.results.SimulationResult` of the arm.

        Raises
        ------
        ParameterError
            For the two-mass model (nothing of an arm to draw) or a result without the arm's configuration.
        """
        config = result.metadata.get("config") or {}
        plant = config.get("plant", "arm")
        if plant != "arm":
            raise ParameterError(f"{label}: the {plant} model has no arm to draw (plant = {plant!r}); the viewers "
                                 "draw runs of the arm (its figures show the two-mass model)")
        case = (config.get("model") or {}).get("case", 2)
        if case != 2:
            raise ParameterError(f"{label}: model.case = {case!r}: the viewers draw case 2 (beam 1 and the inside "
                                 "part of beam 2 rigid, the protruding part bending), which this run is not")
        try:
            L1, L2 = float(config["arm"]["L1"]), float(config["arm"]["L2"])
            n = int(config["modes"]["n"])
        except (KeyError, TypeError, ValueError):
            raise ParameterError(f"{label}: run.json has no arm configuration (config.arm.L1, L2, config.modes.n); "
                                 "was it written by `flexarm run`?") from None
        names = list(result.metadata.get("coordinates") or [])
        if len(names) != 3 + 2 * n or any(c not in result.data for c in names):
            raise ParameterError(f"{label}: expected the {3 + 2 * n} coordinates of the arm with n = {n} modes in "
                                 f"the samples, found {names}")
        q = np.column_stack([np.asarray(result.data[c], dtype=float) for c in names])
        return cls(name=str(result.metadata.get("name", label)), description=str(result.metadata.get("description", "")),
                   t=np.asarray(result.t, dtype=float), q=q, L1=L1, L2=L2, n=n, goal=_goal(config), result=result)

    @classmethod
    def from_run(cls, directory) -> "ArmGeometry":
        """Read a run folder (:func:`flexarm.results.load_run`) and take its geometry."""
        from ..results import load_run

        result = load_run(directory)
        if not len(result.t):
            raise ParameterError(f"run folder {str(directory)!r} holds no samples ({result.status}: {result.message})")
        return cls.from_result(result, label=str(Path(directory)))

    # ------------------------------------------------------------------ shapes and samples
    @cached_property
    def modes(self) -> ClampedFreeModes:
        """The clamped–free mode shapes of the run (``n`` per direction)."""
        return ClampedFreeModes(self.n)

    def shapes(self, xi=DRAW_XI) -> np.ndarray:
        """Φ_i(ξ) at ``xi``, shape ``(n, K)``."""
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        return self.modes.shape(xi) if self.n else np.zeros((0, xi.size))

    def at(self, times) -> np.ndarray:
        """Coordinates at ``times`` (s), linearly interpolated between samples, held at the ends; ``(..., dof)``."""
        times = np.asarray(times, dtype=float)
        return np.stack([np.interp(times, self.t, self.q[:, c]) for c in range(self.q.shape[1])], axis=-1)

    # ------------------------------------------------------------------ what is drawn
    def parts(self, q, scale: float = 1.0, xi=DRAW_XI) -> dict:
        """The drawn parts at coordinates ``q`` (``(dof,)`` or ``(T, dof)``), m, inertial frame (I, J, K).

        ``beam1`` and ``inside`` are (…, 2, 3) segments, ``beam2`` the deflected protruding part (…, K, 3)
        with the deflection times ``scale``, ``undeflected`` the same without deflection, ``tip`` (…, 3).
        """
        shapes = self.shapes(xi)
        beam2 = kinematics.beam2_points(q, self.L1, xi, shapes, scale)
        return {
            "beam1": kinematics.beam1_ends(q, self.L1),
            "inside": kinematics.inside_part_ends(q, self.L1, self.L2),
            "beam2": beam2,
            "undeflected": kinematics.beam2_points(q, self.L1, xi, shapes, 0.0),
            "tip": beam2[..., -1, :],
        }

    def tip_path(self, scale: float = 1.0) -> np.ndarray:
        """Tip position at every sample with the deflection times ``scale``, shape (T, 3), m."""
        return kinematics.tip_position(self.q, self.L1, self.modes.tip_values(), scale)

    def goal_position(self) -> np.ndarray | None:
        """Where the undeflected tip is at the reference, (L1 + r_ref) i(θ_ref, φ_ref), m; None without a goal."""
        if self.goal is None:
            return None
        q = np.zeros(3 + 2 * self.n)
        q[:3] = self.goal
        return kinematics.tip_position(q, self.L1, np.zeros(self.n))

    def bounds(self, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Smallest and largest inertial coordinates (I, J, K) of everything drawn over the run (pivot, both
        beams with the deflection times ``scale``, tip path, goal), each shape (3,), m."""
        q = self.q[:: max(1, len(self.t) // 400)]
        parts = self.parts(q, scale)
        pts = [np.zeros((1, 3)), parts["beam1"].reshape(-1, 3), parts["inside"].reshape(-1, 3),
               parts["beam2"].reshape(-1, 3), self.tip_path(scale)]
        goal = self.goal_position()
        if goal is not None:
            pts.append(goal[None, :])
        pts = np.concatenate(pts)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        return pts.min(axis=0), pts.max(axis=0)

    def peak_tip_deflection(self) -> float:
        """Largest |V(1) j + W(1) k| over the run, m."""
        tip = self.modes.tip_values()
        V, W = self.q[:, 3 : 3 + self.n] @ tip, self.q[:, 3 + self.n :] @ tip
        peak = np.hypot(V, W)
        peak = peak[np.isfinite(peak)]
        return float(peak.max()) if peak.size else 0.0

    def reach(self) -> float:
        """Largest distance of any drawn point from the pivot over the run (undeflected), m."""
        r = self.q[:, 0][np.isfinite(self.q[:, 0])]
        return float(self.L1 + max(float(r.max()) if r.size else 0.0, 0.0, self.L2 - self.L1))

    def auto_scale(self) -> float:
        """A 1-2-5 deflection scale (>= 1) that makes the largest tip deflection about 15 % of the reach (6–15 %: a 1-2-5 number)."""
        peak = self.peak_tip_deflection()
        return nice_scale(AUTO_TARGET_FRACTION * self.reach() / peak) if peak > 0 else 1.0


def _goal(config: dict):
    """(r, θ, φ) of a fixed reference in ``config["reference"]``, else None."""
    ref = config.get("reference") or {}
    try:
        values = tuple(float(ref[k]) for k in ("r", "theta", "phi"))
    except (KeyError, TypeError, ValueError):
        return None
    return values if all(math.isfinite(v) for v in values) else None


def scale_text(scale: float, auto: bool) -> str:
    """How the scale is shown on a frame: ``deflection × 50 (auto)``."""
    return f"deflection × {scale:g}" + (" (auto)" if auto else "")
