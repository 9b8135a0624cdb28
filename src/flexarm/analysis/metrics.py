"""Per-run figures of merit: settling, overshoot, final error, residual tip vibration, solver cost.

One simulated run (a :class:`flexarm.results.SimulationResult`) becomes one flat dict of numbers with SI
units, the row of a sweep's ``metrics.csv``.  The definitions, stated once here and in ``docs/sweeps.md``:

Move of an axis
    From its initial value x0 (the first sample) to its reference x_ref (``config.reference``); the
    references are steps applied at t = 0.  ``move = x_ref − x0`` (m for r, rad for θ and φ).

Settling band
    ``band = max(settling_fraction · |move|, settling_floor)``; by default 2 % of the move, with a floor of
    1e-6 (m or rad) so that an axis asked not to move still has a band.

Settling time ``settling_time_<axis>`` (s)
    The time after which |x − x_ref| stays within the band up to the end of the run: the instant the error
    last enters the band, linearly interpolated between the last sample outside it and the first sample
    after — provided the error then stays in the band for at least ``settling_dwell`` (10 %) of the run,
    the evidence that it settled rather than dipped into the band as the run ended.  0 if the axis is
    within the band from the start.  **inf** (written ``inf`` in CSV) if the error is outside the band at
    the last sample or entered it later than ``(1 − settling_dwell)`` of the run: the axis did not settle
    within the horizon (a settling time therefore does not follow the run's length).  NaN only when the
    run produced no samples.

Overshoot ``overshoot_<axis>`` (%)
    The largest excursion beyond the reference in the direction of the move, as a percentage of |move|;
    0 if the axis never passes its reference; NaN for an axis that does not move (|move| below the floor).

Final error ``final_error_<axis>`` (m or rad)
    x(t_end) − x_ref, signed.

Move end ``move_end_time`` (s)
    The settling time of the slowest axis, max over r, θ, φ.  "After the move" means t ≥ move_end_time.

Residual tip vibration (m)
    The tip deflections V (``tip_V``, in the vertical plane of the arm) and W (``tip_W``, horizontal) after
    the move, about their mean over that window (the static part, e.g. the sag under gravity, is not
    vibration; it is reported as ``tip_mean_V``/``tip_mean_W``).  ``residual_peak_V``/``_W`` are the largest
    |deviation|; ``residual_peak_tip`` the largest magnitude sqrt(dV² + dW²); ``residual_rms_V``/``_W``/
    ``_tip`` the root mean square over the window, sqrt(∫ d² dt / T) by the trapezoidal rule.  NaN when the
    move never ended within the horizon (no window) or the window holds fewer than two samples.  The
    vibration is only as well resolved as the output grid: use ``solver.output_step`` ≲ 1/20 of the
    shortest bending period (e.g. 0.005 s for the base arm) when these numbers matter.

Peak deflection ``tip_peak_total`` (m), ``max_abs_<coordinate>`` (m or rad)
    Largest tip-deflection magnitude over the whole run, and the largest |q| of every coordinate.

Tip error (m), from the payload's position ``tip_x, tip_y, tip_z`` (:mod:`flexarm.tip`)
    e(t) = |p_tip(t) − p_goal|, the distance of the payload (deflection included) from the goal, the rigid
    tip at the references (``run.json`` → ``tip_goal``).  ``tip_settling_time`` (s): the time after which
    e stays within ``settling_fraction`` (2 %) of the tip's move |p_goal − p_tip(0)|; ``tip_settling_time_band``
    (s): within ``tip_band`` (1 mm) — both by :func:`~flexarm.analysis.signals.settling_time` with the dwell
    ``settling_dwell`` above (inf: not settled within the run; with gravity the static sag counts as error).  ``tip_late_peak`` / ``tip_late_rms`` (m): the
    largest and the RMS e over the last ``late_fraction`` (20 %) of the run — what is left of the tip error
    (vibration and offset) long after the move, the same window for every controller;
    ``tip_final_error`` (m): e at the last sample.  (The residual *vibration* after the move is
    ``residual_peak_tip`` above: the deflection about its mean once the joints have settled.)

Peak effort ``peak_F_c`` (N), ``peak_T_c_theta``, ``peak_T_c_phi`` (N·m); ``peak_F1``, ``peak_F2`` (N) of the two-mass model
    The largest |input| over the run (with actuator limits it never exceeds them).

Status and cost
    ``status`` ("completed" or "failed"), ``message``, and the solver's ``steps``, ``rhs_evaluations``,
    ``wall_time_s`` (s) and ``final_time`` (s, the time reached).

:func:`run_metrics` computes them; :func:`metric_unit` and :func:`metric_description` describe the columns.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .signals import SETTLING_DWELL_FRACTION, settling_time

AXES = ("r", "theta", "phi")
_AXIS_UNIT = {"r": "m", "theta": "rad", "phi": "rad"}


@dataclass(frozen=True)
class MetricSettings:
    """How the metrics are defined (part of a sweep's record so that a changed definition is recomputed).

    Parameters
    ----------
    settling_fraction : float
        Half-width of the settling band as a fraction of |move| (default 0.02: 2 %).
    settling_floor : float
        Smallest band half-width, m or rad (default 1e-6).
    tip_band : float
        Absolute tip band of ``tip_settling_time_band``, m (default 0.001: 1 mm).
    late_fraction : float
        Final fraction of the run over which ``tip_late_peak``/``tip_late_rms`` are taken (default 0.2).
    settling_dwell : float
        Least fraction of the run (of t_end − t_0) the error must stay in its band after the last entry for
        a settling time to be finite (default 0.1: 1 s of a 10 s run); 0: the last entry however late.
    """

    settling_fraction: float = 0.02
    settling_floor: float = 1e-6
    tip_band: float = 1e-3
    late_fraction: float = 0.2
    settling_dwell: float = SETTLING_DWELL_FRACTION

    def __post_init__(self) -> None:
        from ..errors import check_real

        object.__setattr__(self, "settling_fraction", check_real(
            "metrics.settling_fraction", self.settling_fraction, lo=0.0, lo_open=True, hi=1.0, hi_open=True,
            what="settling band as a fraction of the move"))
        object.__setattr__(self, "settling_floor", check_real(
            "metrics.settling_floor", self.settling_floor, lo=0.0, what="smallest settling band, m or rad"))
        object.__setattr__(self, "tip_band", check_real(
            "metrics.tip_band", self.tip_band, lo=0.0, lo_open=True, what="absolute tip settling band, m"))
        object.__setattr__(self, "late_fraction", check_real(
            "metrics.late_fraction", self.late_fraction, lo=0.0, lo_open=True, hi=1.0,
            what="final fraction of the run for the late tip error"))
        object.__setattr__(self, "settling_dwell", check_real(
            "metrics.settling_dwell", self.settling_dwell, lo=0.0, hi=1.0, hi_open=True,
            what="least fraction of the run in the band after the last entry"))

    def dwell(self, t) -> float:
        """The least time in the band after the last entry, s, of a run sampled at ``t`` (s).

        Parameters
        ----------
        t : array of float
            Sample times, s (increasing).

        Returns
        -------
        float
            ``settling_dwell`` of the sampled span (0 without samples).
        """
        return self.settling_dwell * float(t[-1] - t[0]) if len(t) else 0.0

    def to_dict(self) -> dict:
        return asdict(self)


def _trap(y, x) -> float:
    """∫ y dx by the trapezoidal rule (numpy >= 2 calls it trapezoid, older numpy trapz)."""
    fn = getattr(np, "trapezoid", None) or np.trapz
    return float(fn(y, x))


def _rms(t, d) -> float:
    """sqrt(∫ d² dt / T) by the trapezoidal rule."""
    span = t[-1] - t[0]
    if span <= 0:
        return math.nan
    return float(math.sqrt(_trap(d * d, t) / span))


def _axis_targets(result, config) -> tuple[dict, dict]:
    """(reference, initial) of each axis from ``config`` (or the result's recorded config)."""
    if config is None:
        cfg = result.metadata.get("config", {})
        ref = cfg.get("reference", {})
        reference = {a: float(ref[a]) for a in AXES if a in ref}
    else:
        reference = {a: float(getattr(config.reference, a)) for a in AXES}
    initial = {a: float(result[a][0]) for a in AXES if a in result.data and len(result[a])}
    return reference, initial


def run_metrics(result, config=None, settings: MetricSettings | None = None, reference: dict | None = None) -> dict:
    """The metrics of one run (definitions in the module docstring).

    Parameters
    ----------
    result : flexarm.results.SimulationResult
        The run (columns r, theta, phi, tip_V, tip_W and the modal coordinates; a failed run's partial
        samples are used as they are).
    config : flexarm.parameters.RunConfig, optional
        Where the references come from; default: the configuration recorded in ``result.metadata``.
    settings : MetricSettings, optional
        Band definition; default 2 % of the move.
    reference : dict, optional
        Axis -> reference value (m or rad), overriding ``config`` (used for synthetic results).

    Returns
    -------
    dict
        Metric name -> value (float, or str for ``status``/``message``); units from :func:`metric_unit`.
    """
    settings = settings or MetricSettings()
    refs, initial = _axis_targets(result, config)
    if reference:
        refs.update({k: float(v) for k, v in reference.items()})
    t = np.asarray(result.t, dtype=float)
    out: dict = {"status": result.status, "message": result.message}
    settle = {}
    for a in AXES:
        if a not in result.data or a not in refs:
            continue
        x = np.asarray(result[a], dtype=float)
        if x.size == 0:
            settle[a] = math.nan
            out.update({f"settling_time_{a}": math.nan, f"overshoot_{a}": math.nan, f"final_error_{a}": math.nan})
            continue
        move = refs[a] - initial[a]
        band = max(settings.settling_fraction * abs(move), settings.settling_floor)
        settle[a] = settling_time(t, x, refs[a], band, settings.dwell(t))
        if abs(move) > settings.settling_floor:
            beyond = np.max((x - refs[a]) * math.copysign(1.0, move))
            overshoot = max(0.0, float(beyond)) / abs(move) * 100.0
        else:
            overshoot = math.nan
        out[f"settling_time_{a}"] = settle[a]
        out[f"overshoot_{a}"] = overshoot
        out[f"final_error_{a}"] = float(x[-1] - refs[a])
    values = list(settle.values())
    move_end = math.nan if not values or any(math.isnan(v) for v in values) else max(values)
    out["move_end_time"] = move_end

    has_tip = "tip_V" in result.data and "tip_W" in result.data and t.size > 0
    V = np.asarray(result["tip_V"], dtype=float) if has_tip else np.zeros(0)
    W = np.asarray(result["tip_W"], dtype=float) if has_tip else np.zeros(0)
    nan_keys = RESIDUAL_METRICS
    window = (t >= move_end) if has_tip and np.isfinite(move_end) else np.zeros(t.size, dtype=bool)
    if np.count_nonzero(window) >= 2:
        tw = t[window]
        mean_V = _mean(tw, V[window])
        mean_W = _mean(tw, W[window])
        dV = V[window] - mean_V
        dW = W[window] - mean_W
        mag = np.hypot(dV, dW)
        out.update({
            "tip_mean_V": mean_V, "tip_mean_W": mean_W,
            "residual_peak_V": float(np.max(np.abs(dV))), "residual_peak_W": float(np.max(np.abs(dW))),
            "residual_peak_tip": float(np.max(mag)),
            "residual_rms_V": _rms(tw, dV), "residual_rms_W": _rms(tw, dW), "residual_rms_tip": _rms(tw, mag),
        })
    else:
        out.update({k: math.nan for k in nan_keys})
    out["tip_peak_total"] = float(np.max(np.hypot(V, W))) if V.size else math.nan
    out.update(tip_metrics(result, settings))
    for name in PEAK_INPUTS:
        if name in result.data and len(result[name]):
            out[f"peak_{name}"] = float(np.max(np.abs(result[name])))

    for name in result.metadata.get("coordinates", [c for c in result.data if c in AXES or _is_modal(c)]):
        if name in result.data and len(result[name]):
            out[f"max_abs_{name}"] = float(np.max(np.abs(result[name])))
    stats = result.solver_stats or {}
    for key in SOLVER_METRICS[:2]:  # steps, rhs_evaluations
        out[key] = int(stats[key]) if key in stats and stats[key] is not None else math.nan
    for key in SOLVER_METRICS[2:]:  # wall_time_s, final_time
        out[key] = float(stats[key]) if key in stats and stats[key] is not None else math.nan
    out["warnings"] = len(result.warnings)
    return out


TIP_METRICS = ("tip_settling_time", "tip_settling_time_band", "tip_late_peak", "tip_late_rms", "tip_final_error")
#: The metrics of the deflection after the move (NaN when there is no window).
RESIDUAL_METRICS = ("tip_mean_V", "tip_mean_W", "residual_peak_V", "residual_peak_W", "residual_peak_tip",
                    "residual_rms_V", "residual_rms_W", "residual_rms_tip")
#: The inputs whose peak |u| is a metric (``peak_<input>``).
PEAK_INPUTS = ("F_c", "T_c_theta", "T_c_phi", "F1", "F2")  # the arm's inputs; the two-mass model's forces
#: The solver's cost of a run.
SOLVER_METRICS = ("steps", "rhs_evaluations", "wall_time_s", "final_time")


def metric_names(coordinates, inputs) -> tuple:
    """The numeric metrics :func:`run_metrics` gives a run of a plant, known before any run (what a limit of
    ``flexarm tune`` may name).

    Parameters
    ----------
    coordinates : sequence of str
        The plant's coordinate labels (``r, theta, phi, q11, ...``; ``x1, x2``): the result's coordinates.
    inputs : sequence of str
        The plant's input names (``F_c, T_c_theta, T_c_phi``; ``F1, F2``).

    Returns
    -------
    tuple of str
        The names, in :func:`run_metrics`' order (``status`` and ``message``, text, are not among them).
    """
    names = [f"{kind}_{a}" for a in AXES if a in coordinates
             for kind in ("settling_time", "overshoot", "final_error")]
    names += ["move_end_time", *RESIDUAL_METRICS, "tip_peak_total", *TIP_METRICS]
    names += [f"peak_{u}" for u in PEAK_INPUTS if u in inputs]
    names += [f"max_abs_{c}" for c in coordinates]
    return (*names, *SOLVER_METRICS, "warnings")


def tip_error(result) -> np.ndarray | None:
    """|p_tip(t) − p_goal| (m) of a run with tip columns and ``metadata["tip_goal"]``; None otherwise."""
    goal = result.metadata.get("tip_goal")
    if goal is None or any(c not in result.data for c in ("tip_x", "tip_y", "tip_z")):
        return None
    P = np.column_stack([np.asarray(result[c], dtype=float) for c in ("tip_x", "tip_y", "tip_z")])
    return np.linalg.norm(P - np.asarray(goal, dtype=float), axis=1)


def tip_metrics(result, settings: MetricSettings | None = None) -> dict:
    """The tip-error metrics of the module docstring (NaN where the run has no tip columns)."""
    settings = settings or MetricSettings()
    out = {k: math.nan for k in TIP_METRICS}
    err = tip_error(result)
    t = np.asarray(result.t, dtype=float)
    if err is None or err.size == 0:
        return out
    move = float(err[0])
    band = max(settings.settling_fraction * move, settings.settling_floor)
    out["tip_settling_time"] = settling_time(t, err, 0.0, band, settings.dwell(t))
    out["tip_settling_time_band"] = settling_time(t, err, 0.0, settings.tip_band, settings.dwell(t))
    out["tip_final_error"] = float(err[-1])
    window = t >= t[-1] - settings.late_fraction * (t[-1] - t[0]) - 1e-12
    if np.count_nonzero(window) >= 2:
        out["tip_late_peak"] = float(np.max(err[window]))
        out["tip_late_rms"] = _rms(t[window], err[window])
    return out


def _mean(t, x) -> float:
    """Time average of ``x`` over ``t`` (trapezoidal rule)."""
    return float(_trap(x, t) / (t[-1] - t[0])) if t[-1] > t[0] else float(np.mean(x))


def _is_modal(name: str) -> bool:
    return name.startswith(("q1", "q2")) and not name.endswith("_dot")


def metric_unit(name: str) -> str:
    """SI unit of a metric column (``""`` for counts and text)."""
    for a in AXES:
        if name in (f"final_error_{a}", f"max_abs_{a}"):
            return _AXIS_UNIT[a]
    if name.startswith(("settling_time_", "tip_settling_time")) or name in ("move_end_time", "wall_time_s",
                                                                             "final_time"):
        return "s"
    if name in ("peak_F_c", "peak_F1", "peak_F2"):
        return "N"
    if name in ("peak_T_c_theta", "peak_T_c_phi"):
        return "N*m"
    if name.startswith("overshoot_"):
        return "%"
    if name.startswith(("residual_", "tip_")) or name.startswith("max_abs_q"):
        return "m"
    return ""


_DESCRIPTIONS = {
    "status": "completed, or failed (see message/error)",
    "message": "why the run ended",
    "move_end_time": "settling time of the slowest axis; the residual-vibration window starts here",
    "tip_mean_V": "mean tip deflection V after the move (static part)",
    "tip_mean_W": "mean tip deflection W after the move (static part)",
    "residual_peak_V": "peak |V − mean| after the move",
    "residual_peak_W": "peak |W − mean| after the move",
    "residual_peak_tip": "peak tip vibration magnitude sqrt(dV² + dW²) after the move",
    "residual_rms_V": "RMS of V − mean after the move",
    "residual_rms_W": "RMS of W − mean after the move",
    "residual_rms_tip": "RMS of the tip vibration magnitude after the move",
    "tip_peak_total": "largest tip deflection magnitude over the whole run",
    "tip_settling_time": "time after which the tip stays within 2 % of its move from the goal (inf: not settled within the run)",
    "tip_settling_time_band": "time after which the tip stays within metrics.tip_band (1 mm) of the goal (inf: not settled within the run)",
    "tip_late_peak": "largest distance of the tip from the goal over the last 20 % of the run",
    "tip_late_rms": "RMS distance of the tip from the goal over the last 20 % of the run",
    "tip_final_error": "distance of the tip from the goal at the last sample",
    "peak_F_c": "largest |F_c| over the run",
    "peak_T_c_theta": "largest |T_c_theta| over the run",
    "peak_T_c_phi": "largest |T_c_phi| over the run",
    "peak_F1": "largest |F1| over the run (two-mass model)",
    "peak_F2": "largest |F2| over the run (two-mass model)",
    "steps": "integrator steps",
    "rhs_evaluations": "right-hand-side evaluations",
    "wall_time_s": "wall time of the integration",
    "final_time": "simulated time reached",
    "warnings": "number of warnings of the run",
}


def metric_description(name: str) -> str:
    """One-line description of a metric column."""
    if name in _DESCRIPTIONS:
        return _DESCRIPTIONS[name]
    for prefix, text in (("settling_time_", "time after which {a} stays within the settling band (inf: not settled within the run)"),
                         ("overshoot_", "overshoot of {a} beyond its reference, % of the move"),
                         ("final_error_", "{a}(t_end) − reference"),
                         ("max_abs_", "largest |{a}| over the run")):
        if name.startswith(prefix):
            return text.format(a=name[len(prefix):])
    return ""
