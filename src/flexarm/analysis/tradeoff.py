"""Speed against accuracy: how fast the servo moves the arm versus how much the beam vibrates afterwards.

The servo's frequency scale s multiplies the natural frequencies ω_r, ω_θ, ω_φ of every axis loop
(:data:`flexarm.sweep.DERIVED_VARIABLES` ``servo.frequency_scale``).  With the report's given integral gains
(``servo.ki_rule = "given"``) K^I is scaled by s³, so that each axis' closed-loop polynomial
m λ³ + 2ζω m λ² + ω² m λ + K^I keeps its pole pattern and is s times faster: a fixed K^I would make a slow
servo integral-dominated and a fast one nearly proportional, and the curve would mix two effects.  It is the
report's rule too: its K^I are near the root-locus breakaway gain, 4mω³/27 for ζ = 1, also ∝ ω³ (its fast
run, ω = 20, 20, 40 rad/s = 5 × the base 4, 4, 8, has exactly the breakaway gains 1192, 692, 5537; its base
gains 8.8, 5.8, 44.2 are within 8 % of breakaway; docs/errata.md C8).  Scaling the given gains by s³ keeps
scale 1 exactly the report's base run, and scale 5 is within 8 % of the fast run's gains; with
``--set servo.ki_rule=breakaway`` the servo recomputes K^I from ω instead and scale 5 is the fast run exactly.

For each scale one run gives the settling time of r, θ and φ (2 % band) and the residual tip vibration
after the move (peak and RMS of the tip deflection about its mean, after the slowest axis has settled;
definitions in :mod:`flexarm.analysis.metrics`).  The default scenario is ``base-g0`` (the base run without
gravity, the report's Figures 22–23): its scale 1 is the report's base servo and its scale 5 the report's
fast run (Figures 29–35, also g = 0), and without gravity the tip deflection after the move is all
vibration, not static sag.  The report's fast run itself (its own K^I) is added as a separate marked point.
The output grid is refined to 0.005 s (``solver.output_step``) so that the ~6 Hz first bending mode of
the extended beam is resolved in the peak and RMS.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..fileio import atomic_write_text, written_together
from ..labels import hz, tex_symbol
from ..json_values import jsonable

DEFAULT_SCENARIO = "base-g0"
DEFAULT_SCALES = (0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0)
#: The report's fast run has 5 × the base servo frequencies.
FAST_SCALE = 5.0
DEFAULT_OVERRIDES = ("solver.output_step=0.005",)
AXES = ("r", "theta", "phi")


class TradeoffFailed(RuntimeError):
    """No run of the trade-off sweep completed, so there is no curve: the message says why (the first run's error,
    or the workers lost); the sweep's records are kept (``flexarm analyze tradeoff``: exit status 3)."""


def _fast_point() -> dict:
    """The report's fast run as sweep values over ``base-g0`` (its servo table)."""
    from ..scenarios import load_scenario

    sv = load_scenario("fast").servo
    return {f"servo.{k}_{a}": getattr(sv, f"{k}_{a}") for k in ("omega", "ki") for a in AXES}


def tradeoff_sweep(scenario: str = DEFAULT_SCENARIO, scales=DEFAULT_SCALES, overrides=(), t_end: float | None = None,
                   include_fast: bool | None = None):
    """The :class:`flexarm.sweep.Sweep` of the trade-off: one point per scale (plus the report's fast run).

    Parameters
    ----------
    scenario : str
        Scenario to scale the servo of (default ``base-g0``).
    scales : sequence of float
        Frequency scales s (> 0).
    overrides : sequence of str
        Extra ``key=value`` overrides (after :data:`DEFAULT_OVERRIDES`).
    t_end : float, optional
        Horizon, s (default: the scenario's, 10 s for the report's runs).
    include_fast : bool, optional
        Add the report's fast run (its own gains); default: when ``scenario`` is ``base-g0``.
    """
    from ..sweep import Sweep

    fixed = list(DEFAULT_OVERRIDES) + list(overrides) + ([f"solver.t_end={float(t_end)!r}"] if t_end else [])
    points = [{"servo.frequency_scale": float(s)} for s in scales]
    if include_fast is None:
        include_fast = scenario == DEFAULT_SCENARIO
    if include_fast:
        points.append(_fast_point())
    return Sweep(scenario=scenario, points=points, overrides=fixed)


def _number(value) -> float:
    if isinstance(value, str):
        return float(value)  # "inf"/"nan" as stored in strict JSON
    return math.nan if value is None else float(value)


#: The record of the files :func:`run_tradeoff` writes as one set (:func:`flexarm.fileio.written_together`).
TRADEOFF_RECORD = ".flexarm-tradeoff.json"
#: The files it writes beside its sweep folder.
TRADEOFF_FILES = ("tradeoff.png", "tradeoff.nc", "tradeoff.json")


def run_tradeoff(out_dir, scenario: str = DEFAULT_SCENARIO, scales=DEFAULT_SCALES, overrides=(),
                 t_end: float | None = None, jobs: int | None = None, include_fast: bool | None = None,
                 progress: bool = True, *, out_name: str = "out_dir") -> dict:
    """Run (or resume) the trade-off sweep into ``out_dir/sweep``, write the figure and ``tradeoff.json``.

    ``out_name``: how the caller gave ``out_dir``, for the refusals of the sweep's folder (``… or choose another
    out_dir``): the keyword by default; ``flexarm analyze tradeoff`` passes ``"--out"``.

    Returns
    -------
    dict
        ``points`` (one per scale, increasing: scale, ω and K^I per axis, settling times (s), move end (s),
        residual peak/RMS tip vibration (m), status), ``report_fast`` (or None), ``figure``, ``sweep_dir``,
        ``finding`` (whether settling falls and vibration grows with the scale), and the definitions.
        Non-finite numbers are the strings "inf"/"nan" (strict JSON).
    """
    from ..sweep import run_sweep

    out_dir = Path(out_dir)
    sweep = tradeoff_sweep(scenario, scales, overrides, t_end, include_fast)
    outcome = run_sweep(sweep, out_dir / "sweep", jobs=jobs, progress=progress, directory_name=out_name)
    completed = [r for r in outcome.records.values() if r.get("status") == "completed"]
    if not completed:
        # no curve to draw: say why instead of drawing an empty figure
        failed = [r for r in outcome.records.values() if r.get("status") != "completed"]
        why = (f"first error: {failed[0].get('error', '?')}" if failed else
               f"{outcome.lost} run(s) lost: the worker processes died (a script read from standard input cannot "
               "start spawned workers; use jobs=1 or run from a file)")
        raise TradeoffFailed(f"no run of the trade-off sweep completed ({why}); records in {out_dir / 'sweep'}")
    resolved = sweep.resolve()
    rows, fast = [], None
    for p in resolved:
        rec = outcome.records.get(p.run_id, {})
        m = rec.get("metrics", {})
        sv = p.config.servo
        row = {
            "scale": p.values.get("servo.frequency_scale"),
            "run_id": p.run_id,
            "status": rec.get("status", "missing"),
            "error": rec.get("error", ""),
            "omega": {a: getattr(sv, f"omega_{a}") for a in AXES},
            "ki": {a: getattr(sv, f"ki_{a}") for a in AXES} if sv.ki_rule == "given" else "breakaway",
            "settling_time": {a: _number(m.get(f"settling_time_{a}")) for a in AXES},
            "overshoot": {a: _number(m.get(f"overshoot_{a}")) for a in AXES},
            "move_end_time": _number(m.get("move_end_time")),
        }
        for k in ("residual_peak_tip", "residual_rms_tip", "residual_peak_V", "residual_rms_V", "residual_peak_W",
                  "residual_rms_W", "tip_peak_total"):
            row[k] = _number(m.get(k))
        if row["scale"] is None:
            fast = row
        else:
            rows.append(row)
    rows.sort(key=lambda r: r["scale"])
    # the figure, the dataset and tradeoff.json land as one set (a Ctrl-C or a failure: the earlier set)
    with written_together(out_dir, record=TRADEOFF_RECORD):
        figure = plot_tradeoff(rows, fast, out_dir / "tradeoff.png",
                               title=f"{scenario}: servo frequency scale s (ω × s, K$^I$ × s³)")
        dataset = write_tradeoff_dataset(rows, out_dir / "tradeoff.nc", scenario)
        data = {
            "scenario": scenario,
            "overrides": list(sweep.overrides),
            "scales": [r["scale"] for r in rows],
            "settling_definition": "time after which |x − reference| stays within 2 % of the move (inf: not within "
                                   "the horizon)",
            "vibration_definition": "tip deflection about its mean after the slowest axis has settled; peak and RMS "
                                    "of the magnitude sqrt(dV² + dW²), m (nan: the move did not end in the horizon)",
            "points": rows,
            "report_fast": fast,
            "finding": finding(rows),
            "figure": str(figure),
            "dataset": dataset,
            "sweep_dir": str(out_dir / "sweep"),
            "sweep": outcome.summary(),
        }
        atomic_write_text(out_dir / "tradeoff.json", json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n")
    return data


def tradeoff_dataset(rows: list[dict], scenario: str = ""):
    """The curve as an :class:`xarray.Dataset` in the form of a sweep's ``sweep.nc``, following the CF
    conventions: dimension ``servo_frequency_scale`` (the parameter ``servo.frequency_scale``, kept in its
    ``parameter`` attribute), settling times, overshoots, move end and residual vibration as variables with a
    ``long_name``, UDUNITS ``units`` and a description (NaN for a failed run), ``status``, and the servo ω per
    axis (rad/s).  Needs the ``data`` extra."""
    from ..version import __version__
    from ..labels import CF_CONVENTIONS, netcdf_name, udunits
    from ..optional import require
    from ..sweep.spec import variable_doc, variable_label
    from .metrics import metric_description, metric_unit

    xr = require("xarray", "data", "the trade-off curve as a dataset")
    parameter = "servo.frequency_scale"
    dim = netcdf_name(parameter)
    unit, desc = variable_doc(parameter)
    ok = np.array([r["status"] == "completed" for r in rows])

    def var(name, values, unit=None, description=None):
        v = np.where(ok, np.asarray(values, dtype=float), np.nan)
        u = metric_unit(name) if unit is None else unit
        text = description or metric_description(name)
        return (dim, v, {"long_name": text or name.replace("_", " "), "units": udunits(u), "description": text})

    data = {"status": (dim, np.array([r["status"] for r in rows], dtype=object),
                       {"long_name": "status of the run", "description": "completed or failed"})}
    for a in AXES:
        data[f"settling_time_{a}"] = var(f"settling_time_{a}", [r["settling_time"][a] for r in rows])
        data[f"overshoot_{a}"] = var(f"overshoot_{a}", [r["overshoot"][a] for r in rows])
        data[f"omega_{a}"] = (dim, np.array([r["omega"][a] for r in rows], dtype=float),
                              {"long_name": f"servo natural frequency of {a}", "units": "rad/s",
                               "description": f"servo natural frequency of {a}"})
    data["move_end_time"] = var("move_end_time", [r["move_end_time"] for r in rows])
    for k in ("residual_peak_tip", "residual_rms_tip", "residual_peak_V", "residual_rms_V", "residual_peak_W",
              "residual_rms_W", "tip_peak_total"):
        data[k] = var(k, [r[k] for r in rows])
    scale = {"long_name": variable_label(parameter), "units": udunits(unit), "parameter": parameter, "description": desc}
    return xr.Dataset(data, coords={dim: (dim, np.array([r["scale"] for r in rows], dtype=float), scale)},
                      attrs={"Conventions": CF_CONVENTIONS, "title": "flexarm speed-accuracy trade-off",
                             "source": f"flexarm {__version__}",
                             "history": f"swept by flexarm {__version__} (flexarm.analysis.tradeoff)", "scenario": scenario})


def write_tradeoff_dataset(rows: list[dict], path, scenario: str = "") -> str:
    """Write :func:`tradeoff_dataset` as NetCDF (atomically); returns the path, or why not (no ``data`` extra)."""
    from ..sweep.dataset import save_dataset

    return save_dataset(lambda: tradeoff_dataset(rows, scenario), path, "the trade-off curve")


def finding(rows: list[dict]) -> dict:
    """Whether, over the scales whose move ended, the move end falls and the residual vibration grows."""
    ok = [r for r in rows if math.isfinite(r["move_end_time"]) and math.isfinite(r["residual_rms_tip"])]
    move = [r["move_end_time"] for r in ok]
    peak = [r["residual_peak_tip"] for r in ok]
    rms = [r["residual_rms_tip"] for r in ok]
    return {
        "scales_compared": [r["scale"] for r in ok],
        "faster_servo_settles_sooner": bool(len(ok) > 1 and np.all(np.diff(move) < 0)),
        "faster_servo_leaves_more_peak_vibration": bool(len(ok) > 1 and np.all(np.diff(peak) > 0)),
        "faster_servo_leaves_more_rms_vibration": bool(len(ok) > 1 and np.all(np.diff(rms) > 0)),
    }


def plot_tradeoff(rows: list[dict], fast: dict | None, path, title: str = "") -> Path:
    """Settling time against residual vibration (peak | RMS), the scale labelled along the curve."""
    from ..presentation.figures import plt, save_figure

    path = Path(path)
    fig, panels = plt.subplots(1, 2, figsize=(11, 4.6), sharex=True)
    for ax, key, name in ((panels[0], "residual_peak_tip", "peak"), (panels[1], "residual_rms_tip", "RMS")):
        ok = [r for r in rows if math.isfinite(r["move_end_time"]) and math.isfinite(r[key]) and r[key] > 0]
        y = [r[key] for r in ok]
        ax.plot([r["move_end_time"] for r in ok], y, "-", color="0.6", lw=7, alpha=0.4, solid_capstyle="round",
                label="move end (slowest axis)")
        for a, style in zip(AXES, (":", "--", "-.")):
            ax.plot([r["settling_time"][a] for r in ok], y, style, marker="o", ms=4, lw=1.3,
                    label=f"settling time of {tex_symbol(a)}")
        for r in ok:
            ax.annotate(f"s={r['scale']:g}", (r["move_end_time"], r[key]), textcoords="offset points",
                        xytext=(5, 4), fontsize=8)
        for r in ok:
            if math.isclose(r["scale"], 1.0):
                ax.plot(r["move_end_time"], r[key], "*", color="tab:green", ms=15, zorder=5,
                        label="report base servo (s = 1)")
            if math.isclose(r["scale"], FAST_SCALE):
                ax.plot(r["move_end_time"], r[key], "s", mfc="none", color="tab:red", ms=12, mew=2, zorder=5,
                        label="report fast servo frequencies (s = 5)")
        if fast and math.isfinite(fast["move_end_time"]) and math.isfinite(fast[key]) and fast[key] > 0:
            ax.plot(fast["move_end_time"], fast[key], "D", color="tab:red", ms=7, zorder=6,
                    label="report fast run (its own K$^I$)")
        ax.set_yscale("log")
        ax.set_xlabel("settling time [s] (2 % band)")
        ax.set_ylabel(f"residual tip vibration, {name} [m]")
        ax.grid(True, which="both", alpha=0.3)
    skipped = [r["scale"] for r in rows if not math.isfinite(r["move_end_time"])]
    if skipped:
        panels[0].text(0.02, 0.02, "not settled within the horizon: s = " + ", ".join(f"{s:g}" for s in skipped),
                       transform=panels[0].transAxes, fontsize=8)
    panels[1].legend(fontsize=7, loc="best")
    fig.suptitle(title or "speed–accuracy trade-off")
    fig.tight_layout()
    return save_figure(fig, path)


def tradeoff_section(out_dir, scenario: str = DEFAULT_SCENARIO, scales=DEFAULT_SCALES, overrides=(),
                     t_end: float | None = None, jobs: int | None = None, progress: bool = False):
    """The trade-off as a report :class:`flexarm.presentation.section.Section` (runs or resumes the sweep).

    Parameters
    ----------
    out_dir : str or Path
        Where the sweep, ``tradeoff.png`` and ``tradeoff.json`` go (finished runs there are reused).
    """
    from ..presentation.section import Figure, Section, Table

    data = run_tradeoff(out_dir, scenario=scenario, scales=scales, overrides=overrides, t_end=t_end, jobs=jobs,
                        progress=progress)

    def fmt(x, scale=1.0, digits=3):
        return "—" if not math.isfinite(x) else f"{x * scale:.{digits}g}"

    rows = []
    for r in data["points"] + ([data["report_fast"]] if data["report_fast"] else []):
        label = f"{r['scale']:g}" if r["scale"] is not None else "report fast run"
        rows.append([label, ", ".join(f"{r['omega'][a]:g}" for a in AXES), ", ".join(f"{hz(r['omega'][a]):.4g}" for a in AXES),
                     *(fmt(r["settling_time"][a]) for a in AXES), fmt(r["residual_peak_tip"], 1e3),
                     fmt(r["residual_rms_tip"], 1e3), r["status"]])
    f = data["finding"]
    verdict = ("A faster servo settles sooner and leaves more residual vibration at the tip, as the report found."
               if f["faster_servo_settles_sooner"] and f["faster_servo_leaves_more_rms_vibration"]
               else f"The simulated trend differs from the report's finding: {f}.")
    return Section(
        title="Speed–accuracy trade-off of the servo",
        paragraphs=[
            f"Scenario {scenario}; the servo natural frequencies of all three axes are multiplied by a scale s and "
            "the given integral gains by s³, so that every loop keeps its pole pattern and is s times faster "
            "(the report's fast run, s = 5, uses nearly these gains). Settling: the time after which each axis "
            "stays within 2 % of its move (for at least a tenth of the run: metrics.settling_dwell). Residual "
            "vibration: the tip deflection about its mean after the slowest axis has settled (peak and RMS of its "
            "magnitude).",
            verdict,
        ],
        tables=[Table(caption="Settling times and residual tip vibration against the servo frequency scale",
                      header=["scale s [–]", "ω_r, ω_θ, ω_φ [rad/s]",
                              "f_r, f_θ, f_φ = ω/2π [Hz]", "settling r [s]", "settling θ [s]",
                              "settling φ [s]", "peak vibration [mm]", "RMS vibration [mm]", "status"],
                      rows=rows)],
        figures=[Figure(path=Path(data["figure"]), number="",
                        caption="Settling time against residual tip vibration; the scale s is labelled along "
                                "the curve, the report's base (s = 1) and fast (s = 5) servos are marked.")],
    )
