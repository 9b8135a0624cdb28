"""The comparison's outputs: ``compare.csv``, ``compare.json``, figures and a self-contained ``compare.html``.

Each measure (:data:`MEASURES`; smaller is better for all of them) gets a winner on the nominal arm and a
robust winner, the controller whose worst value over all arms is the best (a failed run or a value that never
settles counts as the worst).  Ties within 1 % are shared.  The verdict sentences say plainly who wins what,
with the numbers.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from pathlib import Path

import numpy as np

from ..fileio import atomic_write_text, written_together
from ..labels import frequency_text, hz
from ..json_values import jsonable
from .spec import nominal_value

__all__ = ["MEASURES", "REPORT_FILES", "REPORT_RECORD", "write_report", "verdicts", "number", "failure_sentences"]

#: The record of the files :func:`write_report` writes as one set (:func:`flexarm.fileio.written_together`).
REPORT_RECORD = ".flexarm-compare.json"
#: The files it may write (robustness.png only with perturbed arms), relative to the comparison's folder.
REPORT_FILES = ("compare.csv", "compare.json", "compare.html", "figures/tip_error.png", "figures/tip_paths.png",
                "figures/measures.png", "figures/robustness.png")

#: (metric, heading, unit shown, scale from SI to the unit shown).
MEASURES = (
    ("tip_settling_time_band", "tip settling to 1 mm", "s", 1.0),
    ("tip_settling_time", "tip settling to 2 % of the move", "s", 1.0),
    ("residual_peak_tip", "residual tip vibration after the move (peak)", "mm", 1e3),
    ("tip_late_peak", "tip error over the last 20 % of the run (peak)", "mm", 1e3),
    ("tip_peak_total", "peak tip deflection", "mm", 1e3),
    ("move_end_time", "joint settling (slowest axis, 2 %)", "s", 1.0),
    ("overshoot_r", "overshoot r", "%", 1.0),
    ("overshoot_theta", "overshoot θ", "%", 1.0),
    ("overshoot_phi", "overshoot φ", "%", 1.0),
    ("peak_F_c", "peak F_c", "N", 1.0),
    ("peak_T_c_theta", "peak T_c,θ", "N·m", 1.0),
    ("peak_T_c_phi", "peak T_c,φ", "N·m", 1.0),
)
#: The measures the summary names winners for (the efforts are reported, not "won").
HEADLINE = ("tip_settling_time_band", "tip_settling_time", "residual_peak_tip", "tip_late_peak", "tip_peak_total",
            "move_end_time", "peak_F_c", "peak_T_c_theta", "peak_T_c_phi")


def number(value) -> float:
    """A metric as a float (records keep inf/nan as strings)."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _fmt(value, scale: float = 1.0) -> str:
    x = number(value)
    if math.isnan(x):
        return "–"
    if math.isinf(x):
        return "never" if x > 0 else "-inf"
    x *= scale
    return f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"


def _cell(row, metric, scale) -> str:
    if row["status"] != "completed":
        return "failed"
    return _fmt(row.get(metric), scale)


def _badness(row, metric) -> float:
    """The value compared (failed or non-finite: +inf)."""
    if row["status"] != "completed":
        return math.inf
    x = number(row.get(metric))
    return math.inf if math.isnan(x) else x


def _winners(values: dict) -> list[str]:
    finite = {k: v for k, v in values.items() if math.isfinite(v)}
    if not finite:
        return []
    best = min(finite.values())
    return [k for k, v in finite.items() if v <= best + 0.01 * abs(best) + 1e-15]


def verdicts(result) -> list[dict]:
    """Per measure: nominal values and winners; worst value over the arms and the robust winners."""
    labels = [c.label for c in result.controllers]
    out = []
    for metric, heading, unit, scale in MEASURES:
        nominal = {r["controller"]: _badness(r, metric) for r in result.rows if r["arm"] == "nominal"}
        worst = {c: max([_badness(r, metric) for r in result.rows if r["controller"] == c] or [math.inf])
                 for c in labels}
        failed = {c: [r["arm"] for r in result.rows if r["controller"] == c and r["status"] != "completed"]
                  for c in labels}
        statuses = {c: {r["arm"]: r["status"] for r in result.rows if r["controller"] == c and r["status"] != "completed"}
                    for c in labels}
        out.append({"metric": metric, "heading": heading, "unit": unit, "scale": scale,
                    "nominal": nominal, "nominal_winners": _winners(nominal),
                    "worst": worst, "robust_winners": _winners(worst) if len(result.arms) > 1 else [],
                    "failed_arms": failed, "failed_status": statuses})
    return out


def _sentence(v: dict, arms: int) -> str:
    def show(x, controller=None):
        if controller is not None and not math.isfinite(x) and v["failed_arms"].get(controller):
            status = v.get("failed_status", {}).get(controller, {})
            groups = {}
            for arm in v["failed_arms"][controller]:
                groups.setdefault("diverged" if status.get(arm) == "diverged" else "run failed", []).append(arm)
            return "; ".join(f"{how} on {', '.join(arms)}" for how, arms in groups.items())
        return _fmt(x, v["scale"]) + ("" if not math.isfinite(x) else f" {v['unit']}")

    if not v["nominal_winners"]:
        text = f"{v['heading']}: no controller reaches it on the nominal arm"
    else:
        others = ", ".join(f"{c} {show(x)}" for c, x in v["nominal"].items() if c not in v["nominal_winners"])
        text = (f"{v['heading']}: {' and '.join(v['nominal_winners'])} "
                f"({show(v['nominal'][v['nominal_winners'][0]])})" + (f"; {others}" if others else ""))
    if arms > 1:
        if v["robust_winners"]:
            c = v["robust_winners"][0]
            text += (f". Worst over the {arms} arms: {' and '.join(v['robust_winners'])} ({show(v['worst'][c])}); "
                     + ", ".join(f"{k} {show(x, k)}" for k, x in v["worst"].items() if k not in v["robust_winners"]))
        else:
            text += f". Over the {arms} arms no controller reaches it on every arm"
    return text + "."


def warning_sentences(runs: dict) -> list[str]:
    """The nominal runs' warnings, every kind of them once (:mod:`flexarm.run_warnings`: an output step or sample
    time too long for the controller's fastest closed-loop pole, an angle beyond one turn, r beyond L2, a
    validity limit passed, ...), with the controllers whose runs gave it:
    ``warning (servo, servo+zvd): solver.output_step = 2 s is longer than ...``.

    Parameters
    ----------
    runs : dict
        Controller label -> its nominal run (:class:`flexarm.results.SimulationResult`, loaded from run.json).

    Returns
    -------
    list of str
        One line per kind, in the order the kinds first occur (controllers in their order): the sentence when
        every run said the same, else the first controller's, with how many different sentences of that kind
        the runs said (their times, their poles differ; each run's own in the nominal runs' journal,
        nominal/records.jsonl).
    """
    texts: dict[str, list[str]] = {}
    who: dict[str, list[str]] = {}
    for label, run in runs.items():
        for w in run.warning_records():
            said, labels = texts.setdefault(w.kind, []), who.setdefault(w.kind, [])
            if w.text not in said:
                said.append(w.text)
            if label not in labels:
                labels.append(label)
    out = []
    for kind, said in texts.items():
        line = f"warning ({', '.join(who[kind])}): {said[0]}"
        if len(said) > 1:
            line += (f" ({who[kind][0]}'s; {len(said)} different sentences of this kind in all, each run's own in "
                     "nominal/records.jsonl)")
        out.append(line)
    return out


def failure_sentences(rows) -> list[str]:
    """Per controller, the runs that did not complete, told by their status: "diverged" (the tip deflection
    grew until the model broke down, :func:`flexarm.validity.record.mark_diverged`) or "failed" with its reason."""
    out = []
    for c in dict.fromkeys(r["controller"] for r in rows):
        mine = [r for r in rows if r["controller"] == c and r["status"] != "completed"]
        diverged = [r["arm"] for r in mine if r["status"] == "diverged"]
        failed = [f"{r['arm']} ({_failure_reason(r)})" for r in mine if r["status"] != "diverged"]
        if diverged:
            out.append(f"{c} diverged on {len(diverged)} arm(s): {', '.join(diverged)} (its tip deflection grew until "
                       "the model broke down; the run keeps its samples up to then).")
        if failed:
            out.append(f"{c} failed on {len(failed)} arm(s): {'; '.join(failed)}.")
    return out


def _failure_reason(row) -> str:
    """What a failed run's row says in the summary: the reason's head (``stiff at t = 0 s``), or, for bad input
    that only the run's own build found (a ParameterError: the controller's design refused a value), the whole
    message, which names the parameter (the class name alone told the user nothing)."""
    kind, _, rest = str(row.get("error") or "").partition(":")
    if kind.strip() == "ParameterError" and rest.strip():
        return re.sub(r" \(at [\w./-]+:\d+\)$", "", rest.strip())  # (the worker's "at file:line" is for bugs)
    return kind or row["status"]


# --------------------------------------------------------------------------- tables


def _table_rows(result, arm_filter=None):
    rows = []
    for r in result.rows:
        if arm_filter is not None and not arm_filter(r["arm"]):
            continue
        rows.append([r["controller"], r["arm"]] + [_cell(r, m, s) for m, _, _, s in MEASURES])
    return rows


def _header():
    return ["controller", "arm"] + [f"{h} [{u}]" for _, h, u, _ in MEASURES]


def _csv(result) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    keys = ["controller", "arm", "run_id", "status", "error"] + [m for m, _, _, _ in MEASURES]
    w.writerow(keys)
    for r in result.rows:
        w.writerow([r.get(k, "") if k in ("controller", "arm", "run_id", "status", "error") else
                    repr(number(r.get(k))) for k in keys])
    return buf.getvalue()


# --------------------------------------------------------------------------- figures


def _load_nominal(result):
    from ..results import load_run

    runs = {}
    for label, folder in result.nominal_runs.items():
        try:
            runs[label] = load_run(folder)
        except (OSError, ValueError, KeyError):
            continue
    return runs


def _tip_error(run):
    from ..analysis.metrics import tip_error

    return tip_error(run)


def tip_figures(runs: dict, config, out: Path) -> list:
    """tip_error.png (distance from the goal, log scale) and tip_paths.png (paths overlaid), nominal arm."""
    from ..kinematics import body_frame
    from ..presentation.figures import plt, save_figure

    paths = []
    if not runs:
        return paths
    fig, ax = plt.subplots(figsize=(8, 4.2))
    for label, run in runs.items():
        e = _tip_error(run)
        if e is not None:
            ax.semilogy(run.t, np.maximum(e, 1e-7) * 1e3, lw=1.1, label=label)
    ax.axhline(1.0, color="0.4", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tip distance from the goal [mm]")
    ax.set_ylim(1e-4, None)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("Tip error |p_tip − p_goal| on the nominal arm (dotted: 1 mm)", fontsize=10)
    fig.tight_layout()
    paths.append(save_figure(fig, out / "tip_error.png"))

    ref = config.reference
    frame = body_frame(ref.theta, ref.phi)  # rows i, j, k of the goal's body frame (inertial components)
    frame = np.asarray(frame).reshape(3, 3)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.2))
    for label, run in runs.items():
        P = np.column_stack([run["tip_x"], run["tip_y"], run["tip_z"]])
        axes[0].plot(P[:, 0], P[:, 2], lw=1, label=label)
        axes[1].plot(np.hypot(P[:, 0], P[:, 2]), P[:, 1], lw=1, label=label)
        goal = np.asarray(run.metadata.get("tip_goal", P[-1]))
        d = (P - goal) @ frame.T * 1e3  # components along the goal's i, j, k, mm
        late = run.t >= 0.5 * run.t[-1] if len(run.t) else slice(None)
        axes[2].plot(d[late, 2], d[late, 1], lw=0.8, label=label)
    axes[0].set_xlabel("x [m]")
    axes[0].set_ylabel("z [m]")
    axes[0].set_title("tip path, top view", fontsize=10)
    axes[1].set_xlabel("horizontal distance from the pivot [m]")
    axes[1].set_ylabel("height y [m]")
    axes[1].set_title("tip path, side view", fontsize=10)
    axes[2].set_xlabel("along k [mm]")
    axes[2].set_ylabel("along j [mm]")
    axes[2].set_title("tip about the goal, second half of the run", fontsize=10)
    for a in axes:
        a.grid(alpha=0.3)
    axes[2].set_aspect("equal", adjustable="datalim")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    paths.append(save_figure(fig, out / "tip_paths.png"))
    return paths


def measure_figure(result, out: Path) -> Path:
    """Bar charts of the headline measures on the nominal arm."""
    from ..presentation.figures import plt, save_figure

    picks = [m for m in MEASURES if m[0] in ("tip_settling_time_band", "residual_peak_tip", "tip_peak_total",
                                               "peak_T_c_phi")]
    labels = [c.label for c in result.controllers]
    fig, axes = plt.subplots(1, len(picks), figsize=(3.2 * len(picks), 3.6))
    for ax, (metric, heading, unit, scale) in zip(np.atleast_1d(axes), picks):
        vals = []
        for c in labels:
            row = next((r for r in result.rows if r["controller"] == c and r["arm"] == "nominal"), None)
            x = _badness(row, metric) if row else math.inf
            vals.append(x * scale)
        finite = [v for v in vals if math.isfinite(v)]
        top = max(finite) * 1.15 if finite else 1.0
        bars = ax.bar(range(len(labels)), [v if math.isfinite(v) else top for v in vals],
                      color=["C%d" % k for k in range(len(labels))])
        for b, v in zip(bars, vals):
            if not math.isfinite(v):
                b.set_hatch("//")
                b.set_alpha(0.4)
                ax.text(b.get_x() + b.get_width() / 2, top * 0.5, "never", ha="center", rotation=90, fontsize=8)
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=40, ha="right", fontsize=8)
        ax.set_title(f"{heading} [{unit}]", fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return save_figure(fig, out / "measures.png")


def _parameter_label(name: str) -> str:
    """Axis label of a perturbed parameter with its unit: ``arm.mp [kg]`` (dimensionless: ``[–]``)."""
    from ..labels import display_unit
    from ..parameters import PARAMETER_DOCS

    unit = PARAMETER_DOCS[name][0] if name in PARAMETER_DOCS else ""
    return f"{name} [{display_unit(unit)}]"


def robustness_figure(result, out: Path) -> Path | None:
    """Tip settling (1 mm) and residual tip error against each perturbed parameter, per controller."""
    from ..presentation.figures import plt, save_figure

    params = []
    for a in result.arms:
        if a.parameter and a.parameter not in params:
            params.append(a.parameter)
    if not params:
        return None
    picks = (("tip_settling_time_band", "tip settling to 1 mm [s]", 1.0), ("residual_peak_tip",
                                                                          "residual tip vibration, peak [mm]", 1e3))
    fig, axes = plt.subplots(len(picks), len(params), figsize=(4.6 * len(params), 3.4 * len(picks)), squeeze=False)
    nominal_values = result.sweeps.get("nominal_values", {})
    for j, param in enumerate(params):
        for i, (metric, label, scale) in enumerate(picks):
            ax = axes[i][j]
            for k, c in enumerate(result.controllers):
                pts = []
                for r in result.rows:
                    if r["controller"] != c.label:
                        continue
                    arm = next(a for a in result.arms if a.name == r["arm"])
                    if arm.parameter == param:
                        pts.append((arm.value, _badness(r, metric) * scale))
                    elif arm.name == "nominal" and param in nominal_values:
                        pts.append((nominal_values[param], _badness(r, metric) * scale))
                pts.sort()
                xs = [p[0] for p in pts]
                ys = [p[1] if math.isfinite(p[1]) else np.nan for p in pts]
                ax.plot(xs, ys, "o-", color=f"C{k}", label=c.label, lw=1.2, ms=4)
            ax.set_xlabel(_parameter_label(param))
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    fig.suptitle("Across the perturbed arms (designs on the nominal arm; a missing point never settled or failed)",
                 fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out / "robustness.png")


# --------------------------------------------------------------------------- descriptions


def _controller_notes(runs: dict) -> list[list[str]]:
    """One row per controller: what it is and its design numbers, from the run records."""
    rows = []
    for label, run in runs.items():
        d = run.metadata.get("controller", {})
        notes = []
        if d.get("type") == "IntegralStateFeedback" or d.get("name") == "servo":
            servo = d.get("servo", d)
            omega = servo.get("omega", [])
            notes.append("report's servo, ω = " + ", ".join(f"{w:g}" for w in omega) + " rad/s ("
                         + ", ".join(f"{hz(w):.4g}" for w in omega) + " Hz)")
        ref = d.get("reference", {})
        if isinstance(ref, dict) and ref.get("type") == "shaped":
            for axis, s in zip(("r", "θ", "φ"), ref.get("shapers", [])):
                if len(s.get("times_s", [])) > 1:
                    modes = ", ".join(frequency_text(m["omega"]) for m in s.get("modes", []))
                    notes.append(f"{axis} shaped ({len(s['times_s'])} impulses over {1e3 * s['duration_s']:.0f} ms; "
                                 f"{modes})")
        srf = d.get("strain_rate_feedback")
        if srf:
            notes.append(f"strain-rate gains {srf['gain_theta_N_m_s']:.4g} (θ), {srf['gain_phi_N_m_s']:.4g} (φ) N·m·s")
        if "lqr" in d:
            poles = d["lqr"].get("poles", [])
            slow = min((math.hypot(*p) for p in poles), default=math.nan)
            fast = max((math.hypot(*p) for p in poles), default=math.nan)
            notes.append(f"LQR on the goal linearization, closed-loop |λ| {slow:.3g}–{fast:.3g} rad/s "
                         f"({hz(slow):.3g}–{hz(fast):.3g} Hz)")
        if "kalman" in d:
            k = d["kalman"]
            notes.append("Kalman filter on " + ", ".join(k.get("measurements", [])))
        rows.append([label, "; ".join(notes) or d.get("type", "")])
    return rows


# --------------------------------------------------------------------------- the report


def write_report(result, out: Path, config) -> dict:
    """Write compare.csv, compare.json, the figures and compare.html into ``out``; returns their paths."""
    from ..presentation.html import render_html
    from ..presentation.section import Figure, Section, Table

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fig_dir = out / "figures"
    fig_dir.mkdir(exist_ok=True)
    for a in result.arms:
        nominal = nominal_value(config, a.parameter) if a.parameter else None
        # (axes.r.friction was an AttributeError; controller.sample_time, unset by default, float(None): a TypeError)
        if isinstance(nominal, (int, float)) and not isinstance(nominal, bool):
            result.sweeps.setdefault("nominal_values", {})[a.parameter] = float(nominal)
    # the figures, the table, the summary and the page land as one set (written_together): a Ctrl-C or a failure
    # between two of them left, in a folder compared before, new figures (or a new compare.csv) beside the earlier
    # compare's summary and page
    with written_together(out, record=REPORT_RECORD):
        result.verdicts = verdicts(result)
        runs = _load_nominal(result)
        figures = tip_figures(runs, config, fig_dir)
        figures.append(measure_figure(result, fig_dir))
        rob = robustness_figure(result, fig_dir)
        csv_text = _csv(result)
        sentences = [_sentence(v, len(result.arms)) for v in result.verdicts if v["metric"] in HEADLINE]
        sentences += failure_sentences(result.rows)
        sentences += warning_sentences(runs)
        summary = {"scenario": result.scenario, "controllers": [c.label for c in result.controllers],
                   "arms": [{"name": a.name, "parameter": a.parameter, "value": a.value, "design_pinned": a.design_pinned}
                            for a in result.arms],
                   "rows": result.rows, "verdicts": result.verdicts, "summary": sentences, "failed": result.failed,
                   "sweeps": result.sweeps}
        json_text = json.dumps(jsonable(summary), indent=2) + "\n"
        measures_text = ("Measures (definitions in docs/controllers.md): tip error e = |p_tip − p_goal|, p_goal the rigid "
                         "tip at the references; tip settling = the time after which e stays within the band, provided it "
                         "stays there for at least a tenth of the run (metrics.settling_dwell); residual "
                         "tip vibration = the largest tip deflection |(V, W)| about its mean once the joints have "
                         "settled (slowest axis within 2 %); late tip error = the largest e over the last 20 % of the "
                         "run; peak deflection = largest |(V, W)|; joint settling and overshoot of the joints; efforts = "
                         "largest |input|. 'never': not settled within the run; 'failed': the run stopped (see below).")
        pinned = [a for a in result.arms if a.parameter and not a.design_pinned]
        arms_text = (f"{len(result.arms)} arms: " + ", ".join(a.name for a in result.arms) +
                     ". Every controller is designed on the nominal arm (model-based designs: [design] pinned) and "
                     "evaluated on the nonlinear model of each arm." +
                     (f" Perturbations of {', '.join(sorted({a.parameter for a in pinned}))} change the design too."
                      if pinned else ""))
        sections = [Section("Who wins what", paragraphs=sentences + [arms_text]),
                    Section("Nominal arm", paragraphs=[measures_text],
                            tables=[Table("Measures on the nominal arm", _header(),
                                          _table_rows(result, lambda a: a == "nominal"))],
                            figures=[Figure(p, "", c) for p, c in zip(figures, (
                                "Tip distance from the goal against time, nominal arm (log scale; dotted line 1 mm).",
                                "Tip paths overlaid: top view, side view, and the tip about the goal in the goal's body "
                                "axes j (in the plane of θ) and k over the second half of the run (mm).",
                                "Headline measures on the nominal arm (hatched: never within the horizon)."))])]
        if len(result.arms) > 1:
            sections.append(Section("Perturbed arms", tables=[Table("Measures on every arm", _header(),
                                                                     _table_rows(result))],
                                    figures=[Figure(rob, "", "Tip settling to 1 mm and residual tip vibration against each "
                                                             "perturbed parameter.")] if rob else []))
        sections.append(Section("Controllers", tables=[Table("What each controller is (from the run records)",
                                                             ["controller", "design"], _controller_notes(runs))]))
        failed = [r for r in result.rows if r["status"] != "completed"]
        if failed:
            sections.append(Section("Failed runs", tables=[Table("Runs that did not complete", ["controller", "arm", "error"],
                                                                 [[r["controller"], r["arm"], r["error"]] for r in failed])]))
        title = f"flexarm compare: {result.scenario}"
        intro = [f"Scenario '{result.scenario}', controllers {', '.join(c.label for c in result.controllers)}, on "
                 "flexarm's nonlinear arm. Runs, records and time series: nominal/ and perturbed/ next to this file."]
        html_text = render_html(sections, title, intro)
        paths = {"csv": atomic_write_path(out / "compare.csv", csv_text),
                 "json": atomic_write_path(out / "compare.json", json_text),
                 "html": atomic_write_path(out / "compare.html", html_text)}
    paths["figures"] = [str(p) for p in figures] + ([str(rob)] if rob else [])
    result.paths = paths
    return paths


def atomic_write_path(path: Path, text: str) -> Path:
    atomic_write_text(path, text)
    return path
