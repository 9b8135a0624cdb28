"""Input shaping: impulse sequences that cancel the vibration a reference excites in lightly damped modes.

A shaper is a sequence of impulses (t_i s, A_i), Σ A_i = 1, t_0 = 0.  The shaped reference is the convolution

    ref_s(t) = Σ_i A_i ref(t − t_i),

again a piecewise polynomial (:class:`ShapedReference`), so the compiled path runs it like any profile.  For a
mode of natural frequency ω (rad/s) and damping ratio ζ, the residual vibration after the last impulse, as a
fraction of the vibration an unshaped impulse leaves (Singer & Seering 1990), is

    V(ω, ζ) = e^{−ζ ω t_N} √(C² + S²),  C = Σ A_i e^{ζ ω t_i} cos(ω_d t_i),  S = Σ A_i e^{ζ ω t_i} sin(ω_d t_i),

ω_d = ω √(1 − ζ²) (:func:`residual_vibration`).  The shapers (K = exp(−ζπ/√(1 − ζ²)), T_d = 2π/ω_d):

``zv``     A = [1, K]/(1 + K) at [0, T_d/2]: V = 0 at the design frequency.
``zvd``    A = [1, 2K, K²]/(1 + K)² at [0, T_d/2, T_d]: also dV/dω = 0 there (more robust, half a period longer).
``zvdd``   A = [1, 3K, 3K², K³]/(1 + K)³ at [0, T_d/2, T_d, 3T_d/2]: also d²V/dω² = 0.
``ei``     extra-insensitive (Singhose, Seering & Singer 1994): three impulses with V = V_tol (not 0) at the
           design frequency, dV/dω = 0 there and V = 0 at two frequencies either side, which widens the band
           where V ≤ V_tol.  Undamped: A = [(1 + V_tol)/4, (1 − V_tol)/2, (1 + V_tol)/4] at [0, T/2, T]; with
           damping the same conditions are solved numerically (:func:`ei_shaper`).

Several modes: the shapers of each are convolved (:meth:`Shaper.convolve`), which cancels each mode's
vibration (the product of the V's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, choice_hint
from .base import ReferenceSignal
from .profiles import PPolyReference, scipy_interpolate

__all__ = ["Shaper", "ShapedReference", "SHAPER_TYPES", "zv_shaper", "zvd_shaper", "zvdd_shaper", "ei_shaper",
           "design_shaper", "residual_vibration", "insensitivity_width", "shape_ppoly"]

SHAPER_TYPES = ("zv", "zvd", "zvdd", "ei")


@dataclass
class Shaper:
    """An impulse sequence: times (s, ascending, first 0) and amplitudes (dimensionless, sum 1).

    Attributes
    ----------
    times, amplitudes : ndarray
    modes : list of dict
        The modes it was designed for: ``omega`` (rad/s), ``zeta``, ``type`` and any notes.
    """

    times: np.ndarray
    amplitudes: np.ndarray
    modes: list = field(default_factory=list)

    def __post_init__(self):
        self.times = np.asarray(self.times, dtype=float)
        self.amplitudes = np.asarray(self.amplitudes, dtype=float)

    @classmethod
    def identity(cls) -> "Shaper":
        """One unit impulse at 0 (no shaping)."""
        return cls(np.array([0.0]), np.array([1.0]), [])

    @property
    def duration(self) -> float:
        """Time of the last impulse, s: the delay shaping adds to a move."""
        return float(self.times[-1])

    def convolve(self, other: "Shaper") -> "Shaper":
        """The shaper of both in series: impulses at t_i + t_j with amplitudes A_i A_j (coincident times merged)."""
        t = (self.times[:, None] + other.times[None, :]).ravel()
        a = (self.amplitudes[:, None] * other.amplitudes[None, :]).ravel()
        order = np.argsort(t, kind="stable")
        t, a = t[order], a[order]
        merged_t, merged_a = [t[0]], [a[0]]
        tol = 1e-12 * max(1.0, float(t[-1]))
        for ti, ai in zip(t[1:], a[1:]):
            if ti - merged_t[-1] <= tol:
                merged_a[-1] += ai
            else:
                merged_t.append(ti)
                merged_a.append(ai)
        return Shaper(np.array(merged_t), np.array(merged_a), self.modes + other.modes)

    def to_dict(self) -> dict:
        return {"times_s": self.times.tolist(), "amplitudes": self.amplitudes.tolist(), "duration_s": self.duration,
                "modes": [dict(m) for m in self.modes]}

    @classmethod
    def from_dict(cls, data: dict) -> "Shaper":
        """The shaper :meth:`to_dict` described (as a run records it in run.json)."""
        return cls(np.asarray(data["times_s"], dtype=float), np.asarray(data["amplitudes"], dtype=float),
                   [dict(m) for m in data.get("modes", [])])


def _damped(omega: float, zeta: float) -> tuple[float, float]:
    if not (omega > 0 and math.isfinite(omega)):
        raise ParameterError(f"shaper frequency = {omega!r} rad/s is out of range: must be > 0")
    if not (0.0 <= zeta < 1.0):
        raise ParameterError(f"shaper damping ratio = {zeta!r} is out of range: must be >= 0 and < 1")
    wd = omega * math.sqrt(1.0 - zeta * zeta)
    K = math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    return wd, K


def _binomial_shaper(order: int, omega: float, zeta: float, kind: str) -> Shaper:
    wd, K = _damped(omega, zeta)
    half = math.pi / wd
    coeff = np.array([math.comb(order, i) * K**i for i in range(order + 1)])
    return Shaper(half * np.arange(order + 1), coeff / coeff.sum(), [{"type": kind, "omega": omega, "zeta": zeta}])


def zv_shaper(omega: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration shaper (two impulses) for a mode of ``omega`` rad/s and damping ratio ``zeta``."""
    return _binomial_shaper(1, omega, zeta, "zv")


def zvd_shaper(omega: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration-and-derivative shaper (three impulses)."""
    return _binomial_shaper(2, omega, zeta, "zvd")


def zvdd_shaper(omega: float, zeta: float = 0.0) -> Shaper:
    """ZVDD shaper (four impulses): zero vibration and its first two frequency derivatives."""
    return _binomial_shaper(3, omega, zeta, "zvdd")


def _vibration_parts(times, amps, omega, zeta):
    wd = omega * math.sqrt(1.0 - zeta * zeta)
    w = amps * np.exp(zeta * omega * (times - times[-1]))  # e^{−ζωt_N} folded in (no overflow)
    return float(w @ np.cos(wd * times)), float(w @ np.sin(wd * times))


def residual_vibration(shaper: Shaper, omega, zeta: float = 0.0):
    """V(ω, ζ): residual vibration of a mode (ω rad/s, ζ) after the shaper, as a fraction of an unshaped
    impulse's (1 = no reduction).  ``omega`` may be an array."""
    omegas = np.atleast_1d(np.asarray(omega, dtype=float))
    out = np.empty(omegas.shape)
    for k, w in enumerate(omegas):
        c, s = _vibration_parts(shaper.times, shaper.amplitudes, w, zeta)
        out[k] = math.hypot(c, s)
    return out if np.ndim(omega) else float(out[0])


def ei_shaper(omega: float, zeta: float = 0.0, v_tol: float = 0.05) -> Shaper:
    """Extra-insensitive shaper: V = v_tol and dV/dω = 0 at ``omega``, V = 0 at two frequencies either side.

    Undamped it is the closed form [(1 + V)/4, (1 − V)/2, (1 + V)/4] at [0, T/2, T]; with damping the seven
    conditions (Σ A = 1, V(ω) = V_tol, V'(ω) = 0, C = S = 0 at ω_low and ω_high) are solved by Newton's
    method from the undamped solution corrected for damping like the ZVD (A_i ∝ A_i⁰ K^i).
    """
    if not (0.0 < v_tol < 1.0):
        raise ParameterError(f"shaper.ei_vtol = {v_tol!r} is out of range: must be > 0 and < 1")
    wd, K = _damped(omega, zeta)
    T = 2 * math.pi / wd
    a0 = np.array([(1 + v_tol) / 4, (1 - v_tol) / 2, (1 + v_tol) / 4])
    mode = {"type": "ei", "omega": omega, "zeta": zeta, "v_tol": v_tol}
    if zeta == 0.0:
        return Shaper(np.array([0.0, T / 2, T]), a0, [mode])
    guess_a = a0 * K ** np.arange(3)
    guess_a /= guess_a.sum()
    ratio = math.acos(-a0[1] / (2 * a0[0])) / math.pi  # zeros of 2a cos(πw) + b, w = ω/ω_design
    x0 = np.array([*guess_a, T / 2, T, ratio, 2 - ratio])

    def vib(x, w):
        a, t = x[:3], np.array([0.0, x[3], x[4]])
        return _vibration_parts(t, a, w * omega, zeta)

    def equations(x):
        c0, s0 = vib(x, 1.0)
        h = 1e-6
        vp = math.hypot(*vib(x, 1.0 + h))
        vm = math.hypot(*vib(x, 1.0 - h))
        cl, sl = vib(x, x[5])
        ch, sh = vib(x, x[6])
        return [x[0] + x[1] + x[2] - 1.0, math.hypot(c0, s0) - v_tol, (vp - vm) / (2 * h), cl, sl, ch, sh]

    from scipy import optimize  # imported when an EI shaper is designed (scipy.optimize: ~0.4 s)

    sol = optimize.root(equations, x0, method="hybr", options={"xtol": 1e-13})
    if not sol.success or np.max(np.abs(equations(sol.x))) > 1e-8:
        raise ParameterError(f"shaper.type = 'ei': no extra-insensitive shaper found for omega = {omega:g} rad/s, "
                             f"zeta = {zeta:g} ({sol.message}); use 'zvd'")
    x = sol.x
    return Shaper(np.array([0.0, x[3], x[4]]), x[:3], [mode])


def design_shaper(kind: str, modes, v_tol: float = 0.05) -> Shaper:
    """The shaper of type ``kind`` for every mode in ``modes`` ((ω rad/s, ζ) pairs), convolved.

    ``kind = "none"`` or no modes gives the identity (one unit impulse at 0).
    """
    if kind == "none" or not len(modes):
        return Shaper.identity()
    makers = {"zv": zv_shaper, "zvd": zvd_shaper, "zvdd": zvdd_shaper,
              "ei": lambda w, z: ei_shaper(w, z, v_tol)}
    if kind not in makers:
        raise ParameterError(f"shaper.type = {kind!r} is out of range: must be one of none, {', '.join(SHAPER_TYPES)}"
                             + choice_hint(kind, ("none", *SHAPER_TYPES)))
    out = None
    for omega, zeta in modes:
        s = makers[kind](float(omega), float(zeta))
        out = s if out is None else out.convolve(s)
    return out


def insensitivity_width(shaper: Shaper, omega: float, zeta: float = 0.0, level: float = 0.05,
                        span: float = 0.8, points: int = 4001) -> float:
    """Width of the band of ω/ω_design about 1 where V ≤ ``level`` (dimensionless; e.g. 0.29 = ±14.5 %).

    Measured on a grid of ``points`` ratios over [1 − span, 1 + span], refined by root finding at the edges.
    """
    ratios = np.linspace(1.0 - span, 1.0 + span, points)
    level = level * (1 + 1e-9)  # an EI shaper sits at exactly V_tol at the design frequency
    v = residual_vibration(shaper, ratios * omega, zeta) - level
    centre = int(np.argmin(np.abs(ratios - 1.0)))
    if v[centre] > 0:
        return 0.0
    lo = centre
    while lo > 0 and v[lo - 1] <= 0:
        lo -= 1
    hi = centre
    while hi < points - 1 and v[hi + 1] <= 0:
        hi += 1

    def f(x):
        return residual_vibration(shaper, x * omega, zeta) - level

    from ..roots import brentq  # flexarm's port of SciPy's brentq (no scipy.optimize import)

    left = brentq(f, ratios[lo - 1], ratios[lo]) if lo > 0 else ratios[0]
    right = brentq(f, ratios[hi], ratios[hi + 1]) if hi < points - 1 else ratios[-1]
    return float(right - left)


# --------------------------------------------------------------------------- the shaped reference


def _local_coefficients(pp: PPoly, at: float, probe: float) -> np.ndarray:
    """Coefficients (highest power first, degree of ``pp``) of ``pp`` expanded about ``at``, using the piece
    that contains ``probe`` (so a breakpoint shifted by rounding cannot select the neighbouring piece)."""
    i = int(np.clip(np.searchsorted(pp.x, probe, side="right") - 1, 0, pp.c.shape[1] - 1))
    c = pp.c[:, i]
    delta = at - pp.x[i]
    k = c.size - 1
    out = np.empty(k + 1)
    poly = c.copy()
    fact = 1.0
    for m in range(k + 1):  # coefficient of τ^m: p^{(m)}(δ)/m!
        out[k - m] = np.polyval(poly, delta) / fact
        poly = np.polyder(poly) if poly.size > 1 else np.array([0.0])
        fact *= m + 1
    return out


def shape_ppoly(pp: PPoly, shaper: Shaper) -> PPoly:
    """Σ_i A_i pp(t − t_i) as one PPoly (breakpoints: the union of the shifted ones; end pieces constant)."""
    if shaper.times.size == 1 and shaper.times[0] == 0.0 and shaper.amplitudes[0] == 1.0:
        return pp
    breaks = np.unique(np.concatenate([pp.x + t for t in shaper.times]))
    scale = max(1.0, float(np.max(np.abs(breaks))))
    gaps = np.diff(np.unique(shaper.times))
    if gaps.size and not gaps.min() > 1e-12 * scale:  # (reference.start = 1e300: every breakpoint merged, IndexError)
        raise ParameterError(f"the shaped move reaches t = {scale:g} s, where the shaper's impulses {gaps.min():.3g} s "
                             f"apart are not resolved in double precision (breakpoints closer than 1e-12 of it merge): "
                             "the reference's times (reference.start) must be of the run's time scale")
    keep = np.concatenate([[True], np.diff(breaks) > 1e-12 * scale])
    breaks = breaks[keep]
    deg = pp.c.shape[0] - 1
    c = np.zeros((deg + 1, breaks.size - 1))
    for j in range(breaks.size - 1):
        mid = 0.5 * (breaks[j] + breaks[j + 1])
        for ti, ai in zip(shaper.times, shaper.amplitudes):
            c[:, j] += ai * _local_coefficients(pp, breaks[j] - ti, mid - ti)
    # Σ A_i = 1 up to rounding: the rests before and after the move are the unshaped ones exactly, so a shaped
    # move ends exactly at its goal
    for piece, source in ((0, 0), (-1, -1)):
        if not np.any(c[:-1, piece]) and not np.any(pp.c[:-1, source]):
            c[-1, piece] = pp.c[-1, source]
    return _merge_constant_pieces(scipy_interpolate().PPoly(c, breaks, extrapolate=True))


def _merge_constant_pieces(pp: PPoly) -> PPoly:
    """Drop breakpoints between consecutive identical constant pieces (the rests before and after a move)."""
    c, x = pp.c, pp.x
    keep = [0]
    for j in range(1, c.shape[1]):
        prev = keep[-1]
        same_const = not np.any(c[:-1, j]) and not np.any(c[:-1, prev]) and c[-1, j] == c[-1, prev]
        if not same_const:
            keep.append(j)
    if len(keep) == c.shape[1]:
        return pp
    xs = np.append(x[keep], x[-1])
    return scipy_interpolate().PPoly(c[:, keep], xs, extrapolate=True)


class ShapedReference(PPolyReference):
    """A reference shaped per axis: ref_s,k(t) = Σ_i A_ik ref_k(t − t_ik) (one shaper per axis).

    Parameters
    ----------
    reference : ReferenceSignal
        The unshaped reference (any profile, with an exact ``to_ppoly()``).
    shapers : sequence of Shaper
        One per axis (:meth:`Shaper.identity` leaves an axis as it is).
    """

    def __init__(self, reference: ReferenceSignal, shapers):
        self.unshaped = reference
        self.shapers = list(shapers)
        if len(self.shapers) != reference.n_axes:
            raise ParameterError(f"{len(self.shapers)} shapers for a reference of {reference.n_axes} axes")
        ppolys = [shape_ppoly(pp, s) for pp, s in zip(reference.to_ppoly(), self.shapers)]
        super().__init__(ppolys, {"type": "shaped", "unshaped": reference.describe(),
                                  "shapers": [s.to_dict() for s in self.shapers]})

    def unshaped_sum(self, t: float) -> np.ndarray:
        """Σ_i A_i ref(t − t_i) evaluated from the unshaped reference directly (the definition)."""
        out = np.zeros(self.n_axes)
        for k, s in enumerate(self.shapers):
            out[k] = sum(a * self.unshaped.position(t - ti)[k] for ti, a in zip(s.times, s.amplitudes))
        return out
