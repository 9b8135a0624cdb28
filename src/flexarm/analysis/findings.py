"""The report's Section 5 findings, measured on flexarm's runs.

Every quantitative or qualitative statement of Section 5 is one :class:`Finding`: the report's words, the
figures it cites, the scenarios it needs, and a function that computes flexarm's number from the runs
(amplitudes, means, dominant frequencies, envelope growth rates: :mod:`flexarm.analysis.signals`) and gives
a verdict, ``"agree"``, ``"disagree"`` or ``"not comparable"`` (the statement cannot be tested as written,
or the runs needed are missing or too short), with the reason.

    from flexarm.analysis.findings import evaluate_findings, findings_section
    outcomes = evaluate_findings(runs)        # runs: scenario name -> SimulationResult
    section = findings_section(outcomes)      # a flexarm.presentation.section.Section

The runs should be sampled finely (:data:`FINDINGS_OUTPUT_STEP` = 0.002 s, i.e. ``solver.output_step``):
the report's 0.05 s grid (Nyquist frequency 10 Hz) aliases the second bending mode (about 39 Hz at
r = 2 m), so the spectral findings say "not comparable" on a coarser grid.  The grid changes only the
sampling of the solver's dense output, not the solution.

Time windows are absolute (s): the references are steps at t = 0 and the motion is over by about 4 s (the
report's "after 4 seconds"); a run shorter than a finding's window makes that finding "not comparable".
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np

from ..labels import frequency_text, hz
from . import signals as S

if TYPE_CHECKING:  # pragma: no cover
    from ..presentation.section import Section

__all__ = ["FINDINGS_OUTPUT_STEP", "SPECTRAL_MAX_STEP", "Finding", "Outcome", "FINDINGS", "evaluate_findings",
           "findings_section", "NotComparable"]

FINDINGS_OUTPUT_STEP = 0.002
"""Output grid (s) of the runs the findings are measured on (Nyquist frequency 250 Hz)."""

SPECTRAL_MAX_STEP = 0.005
"""Coarsest output grid (s) on which the spectral findings are measured (Nyquist 100 Hz, above every
bending frequency at r >= 1.5 m)."""

MOTION_END = 4.0
"""The report's "after 4 seconds": the rigid motion has (nearly) stopped, s."""

REPORT_GRID = 0.05
"""The report's output interval (s), used to show what its plots could resolve."""


class NotComparable(Exception):
    """A finding cannot be measured on the given runs (missing scenario, short horizon, coarse grid)."""


@dataclass
class Outcome:
    """One finding, measured.

    Attributes
    ----------
    key : str
        Short identifier, e.g. ``"soft-q12-unstable"``.
    figures : str
        The report's figures the statement refers to (e.g. ``"Figure 26"``).
    report_says : str
        The report's words (quoted from Section 5).
    measured : str
        What flexarm measures, with numbers and units.
    verdict : {"agree", "disagree", "not comparable"}
    explanation : str
        Why, and where the errata discuss a disagreement.
    values : dict
        The numbers behind ``measured`` (SI units; rates 1/s, frequencies rad/s unless named ``*_hz``).
    """

    key: str
    figures: str
    report_says: str
    measured: str
    verdict: str
    explanation: str
    values: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Finding:
    """A statement of the report's Section 5 and how to measure it.

    ``measure(runs)`` returns ``(measured_text, verdict, explanation, values)`` or raises
    :class:`NotComparable`.  Every run it uses must reach ``min_t_end`` (s; the report's 10 s horizon by
    default: its statements are about the whole runs), else the finding is "not comparable".
    """

    key: str
    figures: str
    report_says: str
    scenarios: tuple[str, ...]
    measure: Callable[[dict], tuple[str, str, str, dict]]
    min_t_end: float = 10.0

    def evaluate(self, runs: dict) -> Outcome:
        try:
            for name in self.scenarios:
                if name not in runs:
                    raise NotComparable(f"scenario {name!r} was not run")
                if not runs[name].ok:
                    raise NotComparable(f"scenario {name!r} did not complete: {runs[name].message}")
                _need_time(runs[name], self.min_t_end, name)
            measured, verdict, explanation, values = self.measure(runs)
        except NotComparable as exc:
            return Outcome(self.key, self.figures, self.report_says, "—", "not comparable", str(exc))
        return Outcome(self.key, self.figures, self.report_says, measured, verdict, explanation,
                       _plain(values))


# --------------------------------------------------------------------------- helpers


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj


def _need_time(res, t: float, name: str) -> None:
    if res.t[-1] < t - 1e-9:
        raise NotComparable(f"needs {name} up to t = {t:g} s; the run ends at {res.t[-1]:g} s "
                            "(horizon shortened)")


def _step(res) -> float:
    return float(np.median(np.diff(res.t)))


def _need_fine(res, name: str) -> None:
    if _step(res) > SPECTRAL_MAX_STEP * (1 + 1e-9):
        raise NotComparable(f"{name} is sampled every {_step(res):g} s; the spectral measure needs "
                            f"solver.output_step <= {SPECTRAL_MAX_STEP:g} s (bending frequencies up to ~50 Hz)")


def _config(res):
    from ..parameters import config_from_dict

    return config_from_dict(res.metadata["config"])


def _static(res, rigid) -> np.ndarray:
    from ..plant import FlexibleArm
    from .static import static_deflection

    return static_deflection(FlexibleArm.from_config(_config(res)), rigid)


def _order(x: float) -> int:
    """Decimal order of magnitude: round(log10 |x|)."""
    return int(round(math.log10(abs(x)))) if x != 0 else -999


def _e(x: float) -> str:
    return f"{x:.2e}"


def _max_diff(a, b, name: str) -> float:
    n = min(len(a.t), len(b.t))
    if not np.allclose(a.t[:n], b.t[:n]):
        raise NotComparable("the runs are sampled on different grids")
    return float(np.max(np.abs(a[name][:n] - b[name][:n])))


def _final_rigid(res) -> list[float]:
    ref = res.metadata["config"]["reference"]
    return [float(ref["r"]), float(ref["theta"]), float(ref["phi"])]


def _growth(res, name: str, t0: float, t1: float, f_min: float | None = None) -> S.GrowthRate:
    """Envelope growth rate with the segment length set by the dominant frequency above ``f_min`` Hz."""
    t1 = min(t1, float(res.t[-1]))
    duration = t1 - t0
    f_min = f_min if f_min is not None else 2.0 / duration
    peak = S.dominant_frequency(res.t, res[name], t0, t1, f_min=f_min)
    seg = min(2.0 / peak.hz, duration / 4)
    return S.growth_rate(res.t, res[name], t0, t1, segment_length=seg)


def _rate_text(g: S.GrowthRate) -> str:
    return f"σ = {g.rate:+.3f} ± {g.stderr:.3f} 1/s (amplitude × {g.amplitude_ratio:.3g} over {g.t_start:g}–{g.t_end:g} s)"


# --------------------------------------------------------------------------- the findings


def _rigid_vs_flexible(runs):
    rig, base = runs["rigid"], runs["base"]
    d = {c: _max_diff(base, rig, c) for c in ("r", "theta", "phi")}
    steps = {c: abs(_final_rigid(base)[k] - base[c][0]) for k, c in enumerate(("r", "theta", "phi"))}
    rel = {c: d[c] / steps[c] for c in d}
    invisible = all(v < 1e-2 for v in rel.values())
    text = (f"max |base − rigid|: r {_e(d['r'])} m, θ {_e(d['theta'])} rad, φ {_e(d['phi'])} rad "
            f"({100 * rel['phi']:.2f} % of the φ step)")
    verdict = "agree" if invisible else "disagree"
    expl = ("The leadscrews make r and θ insensitive to the flexible motion (equal to the solver tolerance); "
            "φ differs by less than 1 % of its step, invisible on the plots.")
    return text, verdict, expl, {"max_abs_difference": d, "relative_to_step": rel}


def _phi_difference_order(runs):
    rig, base = runs["rigid"], runs["base"]
    n = min(len(rig.t), len(base.t))
    diff = np.abs(base["phi"][:n] - rig["phi"][:n])
    t = base.t[:n]
    peak = float(diff.max())
    t_peak = float(t[np.argmax(diff)])
    late = float(diff[t >= 8.0].max()) if t[-1] >= 8.0 else float("nan")
    text = (f"max |Δφ| = {_e(peak)} rad at t = {t_peak:.2f} s (order 10^{_order(peak)}); "
            + (f"after 8 s ≤ {_e(late)} rad" if math.isfinite(late) else "run shorter than 8 s"))
    verdict = "disagree" if _order(peak) > -5 else "agree"
    expl = ("The report gives the difference of an angle in metres; read as radians, 10⁻⁶ is what remains "
            "once the motion has settled (t ≥ 8 s), while during the motion the flexible arm's φ lags the "
            "rigid one by up to ~5e-4 rad (errata C10, E1).")
    return text, verdict, expl, {"max_abs_dphi": peak, "t_of_max": t_peak, "max_abs_dphi_after_8s": late}


def _whip(runs):
    base = runs["base"]
    vals, parts, ok = {}, [], True
    for c in ("q11", "q21", "q22"):
        during = S.amplitude(base.t, base[c], 0.0, MOTION_END)
        after = S.amplitude(base.t, base[c], 6.0, 10.0)
        vals[c] = {"amplitude_0_4": during, "amplitude_6_10": after, "ratio": during / after}
        parts.append(f"{c}: half-range {_e(during)} m during the motion (0–4 s), {_e(after)} m over 6–10 s "
                     f"(× {during / after:.3g})")
        ok &= during > 2 * after
    expl = "The accelerations of the rigid motion load the beam; the largest deflections come while it moves."
    return "; ".join(parts), "agree" if ok else "disagree", expl, vals


def _q11_about_static(runs):
    base = runs["base"]
    _need_time(base, 10.0, "base")
    q_static = _static(base, _final_rigid(base))
    q11_s = float(q_static[3])
    m = S.mean(base.t, base["q11"], 6.0, 10.0)
    a = S.amplitude(base.t, base["q11"], 6.0, 10.0)
    g = _growth(base, "q11", 4.0, 10.0)
    kind = S.classify_growth(g)
    text = (f"mean q11 over 6–10 s = {_e(m)} m; static deflection at (r, θ, φ) = (2, 0.5, 0.5): "
            f"{_e(q11_s)} m; oscillation amplitude {_e(a)} m; envelope {kind}: {_rate_text(g)}")
    ok = m < 0 and abs(m - q11_s) < 0.1 * abs(q11_s) and kind == "bounded" and a > 0.01 * abs(q11_s)
    expl = ("An undamped oscillation of constant amplitude about the gravity sag, as the report says."
            if ok else "See values.")
    return text, "agree" if ok else "disagree", expl, {"mean_6_10": m, "static_q11": q11_s, "amplitude_6_10": a,
                                                       "growth": g.as_dict(), "class": kind}


def _magnitudes(runs):
    base = runs["base"]
    a11 = S.amplitude(base.t, base["q11"])
    a12 = S.amplitude(base.t, base["q12"])
    p11 = S.peak_magnitude(base.t, base["q11"])
    p12 = S.peak_magnitude(base.t, base["q12"])
    text = (f"q11: max |q11| = {_e(p11)} m, vibration half-range {_e(a11)} m (order 10^{_order(a11)}); "
            f"q12: max |q12| = {_e(p12)} m, half-range {_e(a12)} m (order 10^{_order(a12)}); "
            f"ratio {a11 / a12:.0f}")
    ok = _order(a11) == -1 and _order(a12) == -3
    expl = ("With the printed masses and EI the extended arm sags 9.8 mm statically (Euler–Bernoulli, tip mass "
            "included); a q11 of order 10⁻¹ m would be a 0.2 m tip deflection. The ordering q11 ≫ q12 holds, "
            "the magnitudes do not (errata C11).")
    return text, "agree" if ok else "disagree", expl, {"amplitude_q11": a11, "amplitude_q12": a12,
                                                       "peak_q11": p11, "peak_q12": p12}


def _q12_frequency_drop(runs):
    base = runs["base"]
    _need_time(base, 10.0, "base")
    _need_fine(base, "base")
    before = S.dominant_frequency(base.t, base["q12"], 1.0, MOTION_END, f_min=20.0)
    after = S.dominant_frequency(base.t, base["q12"], MOTION_END, 10.0, f_min=20.0)
    stride = max(1, int(round(REPORT_GRID / _step(base))))
    tc, xc = base.t[::stride], base["q12"][::stride]
    before_c = S.dominant_frequency(tc, xc, 1.0, MOTION_END, f_min=0.5)
    after_c = S.dominant_frequency(tc, xc, MOTION_END, 10.0, f_min=0.5)
    r_max = float(np.max(base["r"]))
    text = (f"dominant frequency of q12: {before.omega:.1f} rad/s ({before.hz:.2f} Hz) over 1–4 s, "
            f"{after.omega:.1f} rad/s ({after.hz:.2f} Hz) over 4–10 s: it rises by "
            f"{after.omega - before.omega:.1f} rad/s. Sampled on the report's {REPORT_GRID:g} s grid the "
            f"apparent frequency falls from {before_c.hz:.2f} Hz to {after_c.hz:.2f} Hz (aliasing)")
    verdict = "agree" if after.omega < before.omega - 2 * 2 * np.pi * before.resolution_hz else "disagree"
    expl = (f"The second mode's frequency follows the protruding length: r overshoots to {r_max:.2f} m during "
            "the motion (longer beam, lower frequency) and returns to 2 m; the centrifugal stiffening the report "
            "invokes is negligible (φ̇ ≲ 0.3 rad/s against ~240 rad/s). The report's 0.05 s output grid "
            "(Nyquist 10 Hz) aliases the ~35–39 Hz vibration to a few Hz, and the apparent frequency of the "
            "aliased curve does drop after 4 s: the report's statement describes its plot, not the arm "
            "(errata E2).")
    return text, verdict, expl, {"omega_1_4": before.omega, "omega_4_10": after.omega,
                                 "resolution_hz": before.resolution_hz,
                                 "report_grid_hz_1_4": before_c.hz, "report_grid_hz_4_10": after_c.hz,
                                 "r_max": r_max}


def _q2_die_out(runs):
    base = runs["base"]
    _need_time(base, 10.0, "base")
    out, classes = {}, {}
    parts = []
    for c in ("q21", "q22", "q11", "q12"):
        g = S.growth_rate(base.t, base[c], 1.0, 10.0, segment_length=1.0) if c in ("q21", "q22") else \
            _growth(base, c, MOTION_END, 10.0)
        out[c] = g.as_dict()
        classes[c] = S.classify_growth(g)
        parts.append(f"{c}: {classes[c]}, σ = {g.rate:+.3f} ± {g.stderr:.3f} 1/s")
    ok = classes["q21"] == classes["q22"] == "decaying" and classes["q11"] == classes["q12"] == "bounded"
    ratio = S.amplitude(base.t, base["q21"], 8, 10) / S.amplitude(base.t, base["q21"], 0, MOTION_END)
    text = "; ".join(parts) + f"; q21 half-range 8–10 s / 0–4 s = {ratio:.1e}"
    expl = ("The horizontal (q2, W) vibration drives the unconstrained φ axis, whose servo absorbs its energy; "
            "the vertical (q1, V) vibration acts on the self-locking θ leadscrew, which takes no energy out.")
    return text, "agree" if ok else "disagree", expl, {"growth": out, "class": classes,
                                                       "q21_late_over_early": ratio}


def _two_mass(runs):
    res = runs["two-mass"]
    t_end = float(res.t[-1])
    x1, x2 = res["x1"], res["x2"]
    x2_0 = float(abs(x2[0]))
    if x2_0 == 0:
        raise NotComparable("the two-mass run starts with x2 = 0; the report's test gives x2 an initial value")
    peak1 = S.peak_magnitude(res.t, x1)
    late = (0.8 * t_end, t_end)
    x2_late = S.amplitude(res.t, x2, *late)
    x1_late = S.peak_magnitude(res.t, x1, *late)
    g = _growth(res, "x2", 0.0, t_end, f_min=0.5)
    kind = S.classify_growth(g)
    ok = kind == "decaying" and x2_late < 0.05 * x2_0 and peak1 > 0.05 * x2_0 and x1_late < 0.1 * peak1
    text = (f"x2: {_e(x2_0)} m at t = 0, half-range {_e(x2_late)} m over the last fifth; envelope {kind}, "
            f"{_rate_text(g)}; x1 is excited to {_e(peak1)} m and back to ≤ {_e(x1_late)} m")
    expl = ("The flexible coordinate is not fed back, yet its energy leaves through the spring into x1, whose "
            "servo's rate feedback dissipates it; the servo brings x1 back to its reference.")
    return text, "agree" if ok else "disagree", expl, {"x2_initial": x2_0, "x2_late_amplitude": x2_late,
                                                       "x1_peak": peak1, "x1_late_peak": x1_late,
                                                       "growth_x2": g.as_dict(), "class": kind}


def _g0_same_rigid(runs):
    g0, base = runs["base-g0"], runs["base"]
    d = {c: _max_diff(g0, base, c) for c in ("r", "theta", "phi", "q21", "q22")}
    peak = {c: float(np.max(np.abs(base[c]))) for c in ("q21", "q22")}
    rel_q2 = max(d[c] / peak[c] for c in ("q21", "q22"))
    steps = {c: abs(_final_rigid(base)[k] - base[c][0]) for k, c in enumerate(("r", "theta", "phi"))}
    rel_rigid = max(d[c] / steps[c] for c in steps)
    ok = rel_rigid < 1e-2 and rel_q2 < 0.1
    text = (f"max |g=0 − base|: r {_e(d['r'])} m, θ {_e(d['theta'])} rad, φ {_e(d['phi'])} rad, "
            f"q21 {_e(d['q21'])} m, q22 {_e(d['q22'])} m ({100 * rel_q2:.1f} % of their peaks)")
    expl = "Gravity acts on the vertical (q1) modes and the leadscrew-held θ only."
    return text, "agree" if ok else "disagree", expl, {"max_abs_difference": d, "relative_q2": rel_q2,
                                                       "relative_rigid": rel_rigid}


def _g0_about_zero(runs):
    g0, base = runs["base-g0"], runs["base"]
    _need_time(g0, 10.0, "base-g0")
    q_static = _static(base, _final_rigid(base))
    vals, parts, ok = {}, [], True
    for k, c in enumerate(("q11", "q12")):
        m = S.mean(g0.t, g0[c], 6.0, 10.0)
        a = S.amplitude(g0.t, g0[c], 6.0, 10.0)
        s = float(q_static[3 + k])
        vals[c] = {"mean_6_10": m, "amplitude_6_10": a, "static_with_gravity": s}
        parts.append(f"{c}: mean 6–10 s {_e(m)} m (static sag with gravity {_e(s)} m), amplitude {_e(a)} m")
        ok &= abs(m) < 0.01 * abs(s) and abs(m) <= a
    expl = "Without gravity there is no static deflection; the vibration is centred on zero."
    return "; ".join(parts), "agree" if ok else "disagree", expl, vals


def _soft_r_theta(runs):
    soft, base = runs["soft"], runs["base"]
    d = {c: _max_diff(soft, base, c) for c in ("r", "theta")}
    ok = d["r"] < 1e-4 and d["theta"] < 1e-4
    text = f"max |soft − base|: r {_e(d['r'])} m, θ {_e(d['theta'])} rad"
    return text, "agree" if ok else "disagree", "The leadscrews hold r and θ whatever EI and g are.", d


def _soft_phi(runs):
    soft, base = runs["soft"], runs["base"]
    _need_time(soft, 10.0, "soft")
    a_soft = S.amplitude(soft.t, soft["phi"], MOTION_END, 10.0)
    a_base = S.amplitude(base.t, base["phi"], MOTION_END, 10.0)
    peak = S.dominant_frequency(soft.t, soft["phi"], 2.0, 10.0, f_min=0.25)
    ratio = a_soft / a_base
    text = (f"φ half-range over 4–10 s: soft {_e(a_soft)} rad, base {_e(a_base)} rad (× {ratio:.0f}); "
            f"soft φ oscillates at {peak.omega:.2f} rad/s ({hz(peak.omega):.3f} Hz)")
    return text, "agree" if ratio > 2 else "disagree", \
        (f"The first bending frequency of the soft beam ({frequency_text(4.6, 2)} at r = 2 m) is near the φ servo's "
         f"{frequency_text(8.0, 2)}."), \
        {"amplitude_soft": a_soft, "amplitude_base": a_base, "ratio": ratio, "omega_phi": peak.omega}


def _linear_omega1(res) -> float:
    """First bending frequency (rad/s) of the run's arm at rest at its final reference (linear analysis)."""
    from ..plant import FlexibleArm
    from .frequencies import natural_frequencies

    return float(natural_frequencies(FlexibleArm.from_config(_config(res)), _final_rigid(res))[0])


def _soft_q11(runs):
    soft, g0 = runs["soft"], runs["base-g0"]
    _need_time(soft, 10.0, "soft")
    _need_fine(g0, "base-g0")
    # the beam's vibration: for the stiff beam above the servo band (the servo-driven quasi-static response of
    # q11 lies below 8 rad/s = 1.3 Hz), for the soft beam the line near its first bending frequency
    w_lin_soft, w_lin_g0 = _linear_omega1(soft), _linear_omega1(g0)
    f_soft = S.dominant_frequency(soft.t, soft["q11"], MOTION_END, 10.0, f_min=0.25)
    f_g0 = S.dominant_frequency(g0.t, g0["q11"], 1.0, 10.0, f_min=1.5)
    a_soft = S.amplitude(soft.t, soft["q11"])
    a_g0 = S.amplitude(g0.t, g0["q11"])
    ok = f_soft.omega < 0.5 * f_g0.omega and a_soft > 2 * a_g0
    text = (f"q11 vibration frequency: soft {f_soft.omega:.2f} rad/s ({hz(f_soft.omega):.3f} Hz; linear first "
            f"bending frequency at r = 2 m: {w_lin_soft:.2f}), g = 0 base {f_g0.omega:.2f} rad/s "
            f"({hz(f_g0.omega):.2f} Hz; linear {w_lin_g0:.2f}); ratio "
            f"{f_soft.omega / f_g0.omega:.3f} (√(17.04/1121.9) = {math.sqrt(17.04 / 1121.9):.3f}); "
            f"half-range soft {_e(a_soft)} m, base {_e(a_g0)} m (× {a_soft / a_g0:.0f})")
    return text, "agree" if ok else "disagree", "The frequency scales with √EI; a softer beam deflects more.", \
        {"omega_soft": f_soft.omega, "omega_base_g0": f_g0.omega, "omega_linear_soft": w_lin_soft,
         "omega_linear_base_g0": w_lin_g0, "amplitude_soft": a_soft, "amplitude_base_g0": a_g0}


def _soft_unstable(runs):
    soft = runs["soft"]
    _need_time(soft, 10.0, "soft")
    grow, parts = {}, []
    for c in ("q12", "q11", "phi", "q21", "q22"):
        g = _growth(soft, c, 2.0, float(soft.t[-1]), f_min=0.25)
        grow[c] = {**g.as_dict(), "class": S.classify_growth(g)}
        parts.append(f"{c}: {grow[c]['class']}, σ = {g.rate:+.3f} ± {g.stderr:.3f} 1/s")
    unstable = grow["q12"]["class"] == "growing"
    early = S.amplitude(soft.t, soft["q12"], 0.0, 1.0)
    settled = S.amplitude(soft.t, soft["q12"], 2.0, float(soft.t[-1]))
    grow["q12_half_range_0_1"], grow["q12_half_range_after_2"] = early, settled
    text = ("envelope growth rates over 2 s – end: " + "; ".join(parts)
            + f". q12's half-range grows from {_e(early)} m (0–1 s) to {_e(settled)} m while the arm moves, "
            "then stays constant")
    expl = ("flexarm's soft run is bounded: no coordinate's envelope grows (the growth-rate measure does detect "
            "a genuinely unstable loop, see tests/test_findings.py). The derived model does not reproduce the "
            "report's instability; see errata C13 and E3 for the reasoning." if not unstable else
            "q12's envelope grows exponentially.")
    return text, "agree" if unstable else "disagree", expl, grow


def _soft_report_integrator(runs):
    gear, soft = runs["soft-gear"], runs["soft"]
    _need_time(gear, 10.0, "soft-gear")
    vals, parts = {}, []
    for name, res in (("soft-gear", gear), ("soft", soft)):
        g = _growth(res, "q12", 2.0, float(res.t[-1]), f_min=0.25)
        vals[name] = {**g.as_dict(), "class": S.classify_growth(g),
                      "half_range_0_2": S.amplitude(res.t, res["q12"], 0.0, 2.0),
                      "half_range_8_10": S.amplitude(res.t, res["q12"], 8.0, float(res.t[-1]))}
        method = res.solver_stats.get("method", "?")
        parts.append(f"{name} ({method}, rtol {res.solver_stats.get('rtol', float('nan')):g}): q12 "
                     f"{vals[name]['class']}, σ = {g.rate:+.3f} ± {g.stderr:.3f} 1/s, half-range "
                     f"{_e(vals[name]['half_range_0_2'])} m (0–2 s) → {_e(vals[name]['half_range_8_10'])} m (8–10 s)")
    reproduced = vals["soft-gear"]["class"] == "growing" and vals["soft"]["class"] != "growing"
    expl = ("Integrated as the report did (Gear's BDF family at EPS = 1e-5), flexarm's soft run shows the report's "
            "growing q12; integrated accurately it does not. Figure 26's instability is the integrator's "
            "(errata C15), so the report's figure is reproduced and explained, not the instability it claims."
            if reproduced else "The report's integrator does not reproduce Figure 26's growth here; see errata C15.")
    return "; ".join(parts), "agree" if reproduced else "disagree", expl, vals


def _soft_q2(runs):
    soft, base = runs["soft"], runs["base"]
    _need_time(soft, 10.0, "soft")
    vals, parts, ok = {}, [], True
    for c in ("q21", "q22"):
        a_s = S.amplitude(soft.t, soft[c], 2.0, 10.0)
        a_b = S.amplitude(base.t, base[c], 2.0, 10.0)
        vals[c] = {"amplitude_soft": a_s, "amplitude_base": a_b, "ratio": a_s / a_b}
        parts.append(f"{c} half-range 2–10 s: soft {_e(a_s)} m, base {_e(a_b)} m (× {a_s / a_b:.0f})")
        ok &= a_s > 2 * a_b
    return "; ".join(parts), "agree" if ok else "disagree", \
        "The soft beam's horizontal (q2) modes are slow and large, and the φ servo removes their energy more slowly.", vals


def _fast_amplitudes(runs):
    fast, g0 = runs["fast"], runs["base-g0"]
    vals, parts, ok = {}, [], True
    for c in ("q11", "q12", "q21", "q22"):
        pf, ps = S.peak_magnitude(fast.t, fast[c]), S.peak_magnitude(g0.t, g0[c])
        vals[c] = {"peak_fast": pf, "peak_base_g0": ps, "ratio": pf / ps}
        parts.append(f"{c}: peak {_e(pf)} m vs {_e(ps)} m (× {pf / ps:.0f})")
        ok &= pf > ps
    if fast.t[-1] >= 10.0 - 1e-9:
        for c in ("q11", "q21"):
            g = _growth(fast, c, MOTION_END, 10.0, f_min=0.5)
            vals[c]["growth_after_4s"] = {**g.as_dict(), "class": S.classify_growth(g)}
        parts.append(f"after 4 s q11 is {vals['q11']['growth_after_4s']['class']}, "
                     f"q21 {vals['q21']['growth_after_4s']['class']}")
    expl = ("The faster servo's larger accelerations excite the beam harder: the amplitudes are larger from the "
            "start; after the motion they do not grow in time (growth rates above).")
    return "; ".join(parts), "agree" if ok else "disagree", expl, vals


def _fast_increase_order(runs):
    fast, g0 = runs["fast"], runs["base-g0"]
    vals, parts, ok = {}, [], True
    for c in ("q11", "q21"):
        inc = S.peak_magnitude(fast.t, fast[c]) - S.peak_magnitude(g0.t, g0[c])
        vals[c] = {"increase": inc, "order": _order(inc)}
        parts.append(f"{c}: peak increases by {_e(inc)} m (order 10^{_order(inc)})")
        ok &= _order(inc) in (-2, -1)
    expl = ("Read as the increase of the peak deflection in metres (the report gives no unit); the order of "
            "magnitude is round(log10).")
    return "; ".join(parts), "agree" if ok else "disagree", expl, vals


def _fast_speed(runs):
    fast, g0 = runs["fast"], runs["base-g0"]
    vals, parts, ok = {}, [], True
    for k, c in enumerate(("r", "theta", "phi")):
        target = _final_rigid(g0)[k]
        tol = 0.02 * abs(target - g0[c][0])
        tf = S.settling_time(fast.t, fast[c], target, tol)
        ts = S.settling_time(g0.t, g0[c], target, tol)
        vals[c] = {"settling_fast": tf, "settling_base_g0": ts}
        parts.append(f"{c}: 2 % settling {tf:.2f} s vs {ts:.2f} s")
        ok &= tf < ts
    return "; ".join(parts), "agree" if ok else "disagree", \
        "Five times the servo frequencies: the rigid motion settles several times sooner.", vals


FINDINGS: list[Finding] = [
    Finding("rigid-vs-flexible", "Figures 9–14",
            "“there is no obvious difference between the results for r, ϑ, φ for the two cases … The plots for "
            "r and ϑ are expected to be the same due to the leadscrew constraints”",
            ("rigid", "base"), _rigid_vs_flexible),
    Finding("phi-difference", "Figures 11, 14",
            "“the plots … corresponding to the φ motion are expected to be slightly different … the difference "
            "is roughly in the order of 10⁻⁶ m”", ("rigid", "base"), _phi_difference_order),
    Finding("whip-effect", "Figures 15, 17, 18",
            "“Its transient response shows the whip effect that the rigid body motion has on the flexible "
            "motion” (q11; likewise q21, q22)", ("base",), _whip),
    Finding("q11-static-deflection", "Figure 15",
            "“the steady state response would be a sustained oscillation around a negative value. The latter "
            "represents the static deflection caused by gravity”", ("base",), _q11_about_static),
    Finding("q11-q12-magnitudes", "Figures 15–16",
            "“The magnitude of the vibratory motion [of q12] is on the order of 10⁻³ while the one for q11(t) "
            "was on the order of 10⁻¹”", ("base",), _magnitudes),
    Finding("q12-frequency-after-4s", "Figure 16",
            "“After 4 seconds, the natural frequency of the second flexible mode is decreased due to the "
            "vanishing effect of inertial forces”", ("base",), _q12_frequency_drop),
    Finding("q21-q22-die-out", "Figures 15–18",
            "“[q21, q22] transient responses show the whip effect … and then die out with time” (while q11 "
            "keeps “a sustained oscillation”)", ("base",), _q2_die_out),
    Finding("two-mass-x2-driven-to-zero", "Figures 20–21",
            "“the flexible motion, x2(t), could be driven to zero while exciting the rigid body motion, x1(t). "
            "The rigid body controller is then reactivated to bring x1(t) to its initial position”",
            ("two-mass",), _two_mass),
    Finding("g0-same-rigid-and-q2", "Section 5 (effect of gravity)",
            "“similar results are obtained to those as in the base run for the rigid body motion … and the "
            "flexible motion in the q21(t) and q22(t) directions”", ("base", "base-g0"), _g0_same_rigid),
    Finding("g0-oscillate-about-zero", "Figures 22–23",
            "“The steady state response of the q11(t) and q12(t) oscillate around zero instead of the static "
            "deformation position”", ("base", "base-g0"), _g0_about_zero),
    Finding("soft-r-theta", "Figures 12–13",
            "“The plots for r and ϑ are the same as in the base run results … since they are insensitive to "
            "either EI or g”", ("base", "soft"), _soft_r_theta),
    Finding("soft-phi-oscillatory", "Figure 24 vs 14",
            "“(1) φ becomes more oscillatory”", ("base", "soft"), _soft_phi),
    Finding("soft-q11-slower-larger", "Figure 25 vs 22",
            "“(2) … the reduction in the flexible motion frequency and … the increase in the magnitude of the "
            "oscillatory motion of q11(t)”", ("base-g0", "soft"), _soft_q11),
    Finding("soft-q12-unstable", "Figure 26",
            "“(3) Figure 26 shows the instability in the system”", ("soft",), _soft_unstable),
    Finding("soft-q12-growth-is-numerical", "Figure 26",
            "“(3) Figure 26 shows the instability in the system” — integrated as the report did (DGEAR, "
            "EPS = 1e-5)", ("soft-gear", "soft"), _soft_report_integrator),
    Finding("soft-q21-q22-oscillatory", "Figures 27–28 vs 17–18",
            "“(4) The response of q21(t) and q22(t) are more oscillatory”", ("base", "soft"), _soft_q2),
    Finding("fast-flexible-larger", "Figures 29–35 vs 17, 18, 22, 23",
            "“The overall oscillatory flexible motion has increased in magnitude”", ("base-g0", "fast"),
            _fast_amplitudes),
    Finding("fast-increase-order", "Figures 32, 34",
            "“This increase is in the order of 10⁻² to 10⁻¹ for q11(t) and q21(t)”", ("base-g0", "fast"),
            _fast_increase_order),
    Finding("fast-settles-sooner", "Figures 29–31 vs 12–14",
            "“the trade-off between speed and accuracy” (Abstract; Section 5: high-speed operation)",
            ("base-g0", "fast"), _fast_speed),
]
"""Every Section 5 statement, in the report's order."""


def evaluate_findings(runs: dict, findings: list[Finding] | None = None) -> list[Outcome]:
    """Measure every finding on ``runs`` (scenario name -> :class:`flexarm.results.SimulationResult`)."""
    return [f.evaluate(runs) for f in (findings if findings is not None else FINDINGS)]


def findings_section(outcomes: list[Outcome], output_step: float | None = None) -> "Section":
    """The findings table (report says / flexarm measures / verdict) as a report section."""
    from ..presentation.section import Section, Table

    counts = {v: sum(o.verdict == v for o in outcomes) for v in ("agree", "disagree", "not comparable")}
    grid = (f"The runs behind this table are sampled every {output_step:g} s (the report printed every "
            f"{REPORT_GRID:g} s, which aliases the beam's vibration); the grid changes only the sampling of the "
            "solver's dense output, not the solution." if output_step else "")
    paras = [
        "Every statement of the report's Section 5, the number flexarm computes for it from the runs, and the "
        "verdict. Amplitudes are half the peak-to-peak range over the window; dominant frequencies come from "
        "a Hann-windowed, zero-padded FFT with peak interpolation; growth rates σ are the slope of a line "
        "through the logarithm of the oscillation envelope (half range per segment of two periods), with "
        "their standard errors; an envelope counts as growing or decaying only if σ is at least three "
        "standard errors from zero and the amplitude changes by at least 1.5× over the window.",
        f"Verdicts: {counts['agree']} agree, {counts['disagree']} disagree, {counts['not comparable']} not "
        "comparable. Disagreements are explained in docs/errata.md.",
    ]
    if grid:
        paras.append(grid)
    rows = [[o.figures, o.report_says, o.measured, o.verdict, o.explanation] for o in outcomes]
    table = Table("The report's findings measured", ["Figures", "Report says", "flexarm measures", "Verdict",
                                                     "Why"], rows)
    return Section("Findings of Section 5", paragraphs=paras, tables=[table])
