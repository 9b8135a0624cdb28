"""The arm of a run as it is drawn: the run's samples, the arm's lengths and shape functions, the goal and the
moving reference, and the deflection scale that makes the bending visible.

Both viewers (:mod:`flexarm.viz.animate`, :mod:`flexarm.viz.html_viewer`) read a run through
:class:`ArmGeometry`.  Every drawn point is a body-frame point x i + V j + W k placed by
:func:`flexarm.kinematics.body_point`, with the deflections (V, W) of the run's structural model:

* case 2 (``model.case = 2``, the report's): beam 1 and the inside part of beam 2 straight, the protruding
  part bent by Σ Φ_i(ξ) q1_i, Σ Φ_i(ξ) q2_i (:func:`flexarm.kinematics.deflection`);
* case 1 (``model.case = 1``, both beams flexible): beam 1 and the overlap bent by its polynomial shapes
  (v1_k, w1_k), the rigid tail behind the pivot straight, and the protruding part rooted at beam 1's deflected
  end with its slope (:func:`flexarm.models.case1.kinematics.deflection_along`, the model's own kinematics,
  whose tip is the run's ``tip_x/y/z`` columns).

So the picture is the model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from .. import kinematics
from ..errors import ParameterError, as_given
from ..modes import ClampedFreeModes

__all__ = ["ArmGeometry", "DRAW_XI", "DRAW_Z", "MAX_SCALE", "nice_scale", "parse_scale", "scale_text"]

#: Positions ξ along the protruding part at which beam 2 is drawn (25 points: smooth for up to 4 modes).
DRAW_XI = np.linspace(0.0, 1.0, 25)
#: Positions z = x/L1 along beam 1 at which it is drawn (it bends in case 1: polynomials of low degree).
DRAW_Z = np.linspace(0.0, 1.0, 13)
#: Models the viewers draw (``model.case``).
DRAWN_CASES = (1, 2)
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


#: The largest deflection scale: a nanometre drawn as a metre.  Beyond it the picture shows the integrator's
#: rounding, not the bending, and the drawn coordinates overflow Matplotlib's projection (1e300: a LinAlgError).
MAX_SCALE = 1e9


def parse_scale(text, name: str = "scale") -> float | None:
    """``"auto"`` -> None; a number > 0 (as text or number) -> float; else :class:`ParameterError` naming ``name``
    (as the caller gave it: the keyword, or ``flexarm animate``'s ``"--scale"``)."""
    if text is None or (isinstance(text, str) and text.strip().lower() == "auto"):
        return None
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(f"{as_given(name, text)} is invalid: must be 'auto' or a number > 0 (deflection scale "
                             "factor, 1)")
    if value > MAX_SCALE:
        raise ParameterError(f"{as_given(name, text)} is out of range: must be 'auto' or a number > 0 and <= "
                             f"{MAX_SCALE:g} (deflection scale factor, 1: a nanometre drawn as a metre at most)")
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
        Assumed modes of beam 2 (its protruding part) per direction.
    goal : tuple of float or None
        Final value (r m, θ rad, φ rad) of the run's reference, or None if the run has none.  Every profile
        (step, trapezoid, scurve, minimum_jerk, table) and every shaped reference ends at
        ``config.reference`` (r, θ, φ): the profiles run to it, a table must end there, a shaper's
        amplitudes sum to 1.
    result : flexarm.results.SimulationResult
        The run itself (units, status, the other columns).
    case : int
        ``model.case`` of the run: 2 (only the protruding part bends) or 1 (both beams bend).
    n1 : int
        Modes of beam 1 per direction (case 1; 0 in case 2).
    reference : flexarm.references.ReferenceSignal or None
        The run's reference (r, θ, φ) over time, rebuilt from its configuration (and the shapers it
        recorded), or None where it cannot be (a table file no longer there).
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
    case: int = 2
    n1: int = 0
    reference: object = None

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
        if case not in DRAWN_CASES:
            raise ParameterError(f"{label}: model.case = {case!r} is not a model the viewers draw: they draw "
                                 "case 2 (the protruding part of beam 2 bending) and case 1 (both beams bending)")
        try:
            L1, L2 = float(config["arm"]["L1"]), float(config["arm"]["L2"])
            n = int(config["modes"]["n"])
            n1 = int(config["modes"]["n1"]) if case == 1 else 0
        except (KeyError, TypeError, ValueError):
            raise ParameterError(f"{label}: run.json has no arm configuration (config.arm.L1, L2, config.modes.n"
                                 f"{', n1' if case == 1 else ''}); was it written by `flexarm run`?") from None
        dof = 3 + 2 * n + 2 * n1
        names = list(result.metadata.get("coordinates") or [])
        if len(names) != dof or any(c not in result.data for c in names):
            modes = f"n = {n}" + (f", n1 = {n1}" if case == 1 else "")
            raise ParameterError(f"{label}: expected the {dof} coordinates of the arm (model.case = {case}, "
                                 f"{modes} modes) in the samples, found {names}")
        q = np.column_stack([np.asarray(result.data[c], dtype=float) for c in names])
        return cls(name=str(result.metadata.get("name", label)), description=str(result.metadata.get("description", "")),
                   t=np.asarray(result.t, dtype=float), q=q, L1=L1, L2=L2, n=n, goal=_goal(config), result=result,
                   case=int(case), n1=n1, reference=_reference(result))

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

    # ------------------------------------------------------------------ the model's deflections
    def deflection_along(self, q, x) -> np.ndarray:
        """Deflections (V along j, W along k), m, of the arm at distances ``x`` (m, 1-D) from the pivot along
        the undeformed axis, for one sample ``q`` (dof,); shape (2, len(x)).

        Case 2: zero up to L1 (beam 1 and the inside part rigid), Σ Φ_i(ξ) q_i on the protruding part,
        ξ = (x − L1)/r.  Case 1: the model's :func:`flexarm.models.case1.kinematics.deflection_along`.
        """
        q = np.asarray(q, dtype=float)
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if self.case == 1:
            from ..models.case1.kinematics import deflection_along

            return deflection_along(q, x, self.n1, self.n, self.L1, self.modes)
        out = np.zeros((2, x.size))
        protruding = x > self.L1
        if self.n and protruding.any():
            V, W = kinematics.deflection(q, self.shapes((x[protruding] - self.L1) / q[0]))
            out[0, protruding], out[1, protruding] = V, W
        return out

    def tip_deflections(self, q) -> np.ndarray:
        """Tip deflections (V, W), m, of the payload at x = L1 + r for the samples ``q`` ((dof,) or (T, dof));
        shape (..., 2): the run's ``tip_V``, ``tip_W`` (case 1: the model's ``tip_deflections``)."""
        q = np.asarray(q, dtype=float)
        if self.case == 1:
            from ..models.case1.kinematics import tip_deflections

            VW = tip_deflections(q.reshape(-1, q.shape[-1]), self.n1, self.n, self.L1, self.modes.tip_values())
            return VW.reshape(q.shape[:-1] + (2,))
        V, W = kinematics.deflection(q, self.modes.tip_values()[:, None] if self.n else np.zeros((0, 1)))
        return np.stack([V[..., 0], W[..., 0]], axis=-1)

    # ------------------------------------------------------------------ what is drawn
    def stations(self, r, xi=DRAW_XI) -> dict:
        """Distances x from the pivot (m) at which each part is drawn at protruding length ``r`` (m).

        ``beam1`` at L1·:data:`DRAW_Z`; ``inside`` (beam 2 inside beam 1) from L1 − (L2 − r) to L1, through
        the pivot when it starts behind it (its tail behind the pivot is straight: no beam 1 there);
        ``beam2`` at L1 + r ξ.
        """
        start = self.L1 - max(self.L2 - float(r), 0.0)
        inside = np.linspace(start, self.L1, 10)
        if start < 0.0:  # a vertex at the pivot, where the straight tail meets the bending overlap
            inside = np.concatenate([[start], np.linspace(0.0, self.L1, 9)])
        return {"beam1": self.L1 * DRAW_Z, "inside": inside, "beam2": self.L1 + float(r) * np.asarray(xi, float)}

    def parts(self, q, scale: float = 1.0, xi=DRAW_XI) -> dict:
        """The drawn parts at coordinates ``q`` (``(dof,)`` or ``(T, dof)``), m, inertial frame (I, J, K).

        ``beam1`` (…, len(DRAW_Z), 3), ``inside`` (…, 10, 3) and ``beam2`` (…, K, 3) with the deflection
        times ``scale``; ``undeflected`` the protruding part without deflection; ``tip`` (…, 3) the end of
        ``beam2``.  In case 2 ``beam1`` and ``inside`` come out straight (no deflection there).
        """
        q = np.asarray(q, dtype=float)
        if q.ndim == 2:
            each = [self.parts(row, scale, xi) for row in q]
            return {key: np.stack([p[key] for p in each]) for key in each[0]}
        where = self.stations(q[0], xi)
        names = list(where)
        x = np.concatenate([where[k] for k in names])
        V, W = self.deflection_along(q, x)
        points = kinematics.body_point(q, x, scale * V, scale * W)
        out, k0 = {}, 0
        for key in names:
            out[key] = points[k0 : k0 + where[key].size]
            k0 += where[key].size
        out["undeflected"] = kinematics.body_point(q, where["beam2"])
        out["tip"] = out["beam2"][-1]
        return out

    def deflection_table(self, xi=DRAW_XI) -> dict:
        """The deflection at fixed drawn stations as the page computes it, from :meth:`deflection_along`.

        Stations: beam 1 at x = L1 z (z in :data:`DRAW_Z`), the protruding part at x = L1 + r ξ; in general
        x_s = ``x0[s]`` + r ``x1[s]``.  At a station the deflections are linear in the flexible coordinates
        q_c (c = 3 … dof − 1) with coefficients affine in r (case 2: Φ_i(ξ); case 1 adds beam 1's end value
        and slope × r ξ):  V_s = Σ_c (``A[0][c][s]`` + r ``B[0][c][s]``) q_c, W likewise with index 1.
        A and B are read off the model's deflection at unit coordinates at two lengths r and checked at a
        third and at a random configuration, so the page draws what :meth:`deflection_along` says.

        Returns
        -------
        dict
            ``x0``, ``x1`` (m, –) per station, ``beam1`` and ``beam2`` ([first, end) station indices), ``A``
            (m per coordinate unit) and ``B`` (per m), each (2, dof − 3, stations).
        """
        K1 = DRAW_Z.size
        x0 = np.concatenate([self.L1 * DRAW_Z, np.full(len(xi), self.L1)])
        x1 = np.concatenate([np.zeros(K1), np.asarray(xi, dtype=float)])
        dof = self.q.shape[1]

        def at(r, coordinates):
            q = np.zeros(dof)
            q[0], q[3:] = r, coordinates
            return self.deflection_along(q, x0 + x1 * r)

        ra, rb = 0.5 * self.L2, self.L2
        unit = np.eye(dof - 3)
        shape = (2, dof - 3, x0.size)  # (direction, coordinate, station); no coordinate for a rigid arm (n = 0)
        fa = np.stack([at(ra, e) for e in unit], axis=1).reshape(shape) if dof > 3 else np.zeros(shape)
        fb = np.stack([at(rb, e) for e in unit], axis=1).reshape(shape) if dof > 3 else np.zeros(shape)
        B = (fb - fa) / (rb - ra)
        A = fa - ra * B
        rc, qc = 0.8 * self.L2, np.random.default_rng(0).standard_normal(dof - 3)
        expected = at(rc, qc)
        if not np.allclose(np.einsum("dcs,c->ds", A + rc * B, qc), expected, rtol=1e-9,
                           atol=1e-12 * max(1.0, float(np.abs(expected).max()))):
            raise RuntimeError(f"model.case = {self.case}: the deflection at the drawn stations is not linear in "
                               "the flexible coordinates with coefficients affine in r; the page cannot draw it")
        return {"x0": x0, "x1": x1, "beam1": [0, K1], "beam2": [K1, K1 + len(xi)], "A": A, "B": B}

    def tip_path(self, scale: float = 1.0) -> np.ndarray:
        """Tip position at every sample with the deflection times ``scale``, shape (T, 3), m."""
        VW = self.tip_deflections(self.q)
        return kinematics.body_point(self.q, self.L1 + self.q[:, 0], scale * VW[:, 0], scale * VW[:, 1])

    def goal_position(self) -> np.ndarray | None:
        """Where the undeflected tip is at the reference's final value, (L1 + r_ref) i(θ_ref, φ_ref), m; None
        without a goal."""
        if self.goal is None:
            return None
        r, theta, phi = self.goal
        return kinematics.body_point(np.array([r, theta, phi]), self.L1 + r)

    def reference_tip_path(self, times=None) -> np.ndarray | None:
        """The undeflected tip at the reference's value at ``times`` (s; default the sample times), shape
        (T, 3), m: where the reference asks the tip to be while it moves; None without a reference."""
        if self.reference is None:
            return None
        times = self.t if times is None else np.atleast_1d(np.asarray(times, dtype=float))
        ref = np.array([self.reference.position(t)[:3] for t in times]).reshape(-1, 3)
        return kinematics.body_point(ref, self.L1 + ref[:, 0])

    def reference_moves(self) -> bool:
        """Whether the reference is not a step at t = 0 (a profile or a shaped reference: worth drawing)."""
        return self.reference is not None and not self.reference.constant_from() <= float(self.t[0])

    def reference_plan_times(self, count: int = 400) -> np.ndarray:
        """Times (s) at which to draw the moving reference's whole tip path: from the run's start to the later of
        its end and the reference's (a run shorter than its reference still shows where the plan goes)."""
        end = float(self.t[-1])
        ref_end = self.reference.constant_from()  # (inf for a reference not known to come to rest)
        if np.isfinite(ref_end):
            end = max(end, float(ref_end))
        return np.linspace(float(self.t[0]), end, count)

    def bounds(self, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Smallest and largest inertial coordinates (I, J, K) of everything drawn over the run (pivot, both
        beams with the deflection times ``scale``, tip path, goal, the moving reference's whole path), each
        shape (3,), m."""
        q = self.q[:: max(1, len(self.t) // 400)]
        parts = self.parts(q, scale)
        pts = [np.zeros((1, 3)), parts["beam1"].reshape(-1, 3), parts["inside"].reshape(-1, 3),
               parts["beam2"].reshape(-1, 3), self.tip_path(scale)]
        goal = self.goal_position()
        if goal is not None:
            pts.append(goal[None, :])
        if self.reference_moves():
            pts.append(self.reference_tip_path(self.reference_plan_times()))
        pts = np.concatenate(pts)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        return pts.min(axis=0), pts.max(axis=0)

    def peak_tip_deflection(self) -> float:
        """Largest |V(1) j + W(1) k| of the payload over the run, m."""
        peak = np.hypot(*self.tip_deflections(self.q).T)
        peak = peak[np.isfinite(peak)]
        return float(peak.max()) if peak.size else 0.0

    def reach(self) -> float:
        """Largest distance of any drawn point from the pivot over the run (undeflected), m."""
        r = self.q[:, 0][np.isfinite(self.q[:, 0])]
        return float(self.L1 + max(float(r.max()) if r.size else 0.0, 0.0, self.L2 - self.L1))

    def auto_scale(self) -> float:
        """A 1-2-5 deflection scale (>= 1) that makes the largest tip deflection about 15 % of the reach (6–15 %:
        a 1-2-5 number), at most :data:`MAX_SCALE`."""
        peak = self.peak_tip_deflection()
        return min(nice_scale(AUTO_TARGET_FRACTION * self.reach() / peak), MAX_SCALE) if peak > 0 else 1.0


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


def _reference(result):
    """The reference signal a run of the arm followed, rebuilt from ``run.json``, or None.

    The profile comes from the configuration (:func:`flexarm.references.reference_from_config`; a relative
    table path is looked for in the current folder, as the run did); a shaped reference is shaped with the
    shapers the run recorded (``controller.reference.shapers``), not designed again.  None when the
    configuration cannot be read back or a table file is gone: the viewers then draw the goal only.
    """
    from ..parameters import config_from_dict
    from ..references.profiles import reference_from_config

    meta = result.metadata
    try:
        config = config_from_dict(meta["config"])
        reference = reference_from_config(config)
        recorded = ((meta.get("controller") or {}).get("reference") or {})
        if config.shaper.type != "none" and recorded.get("type") == "shaped":
            from ..design.shaping import shaped_reference
            from ..references.shaping import Shaper

            shapers = [Shaper.from_dict(d) for d in recorded["shapers"]]
            reference = shaped_reference(config, reference, shapers=shapers)
    except (ParameterError, KeyError, TypeError, ValueError, OSError):
        return None
    return reference
