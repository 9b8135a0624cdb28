"""When does beam 1's flexibility matter? Case 1 against case 2 for the report's arm (``flexarm reproduce``).

For the report's beam 1 (EI1 = 4806 N·m², the aluminium sleeve of :mod:`.constants`) and a stiffer and a softer
one (EI1 × 4 and ÷ 4) the study compares with case 2 (beam 1 rigid):

* the flexible natural frequencies against the protruding length r (rigid axes held, flexible coordinates at
  their static equilibrium: :func:`flexarm.analysis.modal.frequency_sweep`);
* the static tip sag under gravity against r (:func:`flexarm.analysis.static.static_deflection`);
* the base run's tip motion (scenario ``base`` against ``base-case1`` and its two variants): peak tip
  deflections, the static offset and ringing of the vertical tip deflection after the motion, its frequency,
  and the largest differences from case 2.

:func:`case1_section` returns the report section; the numbers are in ``case1.json`` beside its figures.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..labels import hz

#: Beam 1's flexural rigidity relative to the report's (4806 N·m²): softer, the report's, stiffer.
EI1_FACTORS = (0.25, 1.0, 4.0)
#: Protruding lengths of the frequency and sag curves, m (the base run goes from 1 m to 2 m).
R_VALUES = (0.5, 0.75, 1.0, 1.25, 1.5, 1.639, 1.75, 2.0)


def frequency_curves(case1_config, case2_config, r_values=R_VALUES, factors=EI1_FACTORS) -> dict:
    """First two V and W frequencies (rad/s) against r for case 2 and for case 1 at each EI1 factor."""
    from .modal import frequency_sweep

    def first_two(curve):
        out = {"V": [], "W": []}
        for freqs, dirs in zip(curve["frequencies_rad_s"], curve["directions"]):
            for d in ("V", "W"):
                out[d].append([f for f, k in zip(freqs, dirs) if k == d][:2])
        return out

    EI1 = case1_config.arm.EI1
    c2 = frequency_sweep(case2_config, r_values)["curves"][0]
    c1 = frequency_sweep(case1_config, r_values, parameter="arm.EI1", values=[EI1 * f for f in factors])["curves"]
    return {"r": list(map(float, r_values)), "case2": first_two(c2),
            "case1": {f"{f:g}": first_two(c) for f, c in zip(factors, c1)}}


def sag_curves(case1_config, case2_config, r_values=R_VALUES, factors=EI1_FACTORS) -> dict:
    """Static tip sag V (m, negative down) against r, arm horizontal, for case 2 and case 1 at each factor."""
    from .modal import configured
    from .static import static_deflection
    from ..plant import FlexibleArm

    def sag(config):
        plant = FlexibleArm.from_config(config)
        return [float(plant.tip_deflection(static_deflection(plant, (r, 0.0, 0.0)))[0]) for r in r_values]

    EI1 = case1_config.arm.EI1
    return {"r": list(map(float, r_values)), "case2": sag(case2_config),
            "case1": {f"{f:g}": sag(configured(case1_config, "arm.EI1", EI1 * f)) for f in factors}}


def tip_metrics(result, settle_from: float) -> dict:
    """Peak |tip V|, |tip W| (m) over the run; mean and standard deviation of tip V and its dominant frequency
    (rad/s, from the spectrum) after ``settle_from`` (s)."""
    t, V, W = result.t, result["tip_V"], result["tip_W"]
    late = t >= settle_from
    out = {"peak_V": float(np.max(np.abs(V))), "peak_W": float(np.max(np.abs(W))),
           "mean_V_late": float("nan"), "std_V_late": float("nan"), "frequency_V_late": float("nan")}
    if late.sum() > 8:
        v = V[late] - np.mean(V[late])
        dt = float(np.median(np.diff(t[late])))
        spectrum = np.abs(np.fft.rfft(v * np.hanning(v.size)))
        freqs = np.fft.rfftfreq(v.size, dt) * 2 * np.pi
        out.update(mean_V_late=float(np.mean(V[late])), std_V_late=float(np.std(V[late])),
                   frequency_V_late=float(freqs[1 + np.argmax(spectrum[1:])]))
    return out


def _differences(result, reference) -> dict:
    n = min(len(result.t), len(reference.t))
    return {k: float(np.max(np.abs(result[k][:n] - reference[k][:n]))) for k in ("tip_V", "tip_W", "phi")}


def _figures(freq, sag, runs, out_dir: Path) -> list[Path]:
    from ..presentation.figures import plt, save_figure

    paths = []
    r = np.asarray(freq["r"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for k, ax in enumerate(axes):
        w2 = np.array([v[k] for v in freq["case2"]["V"]])
        for c, (fac, curves) in enumerate(freq["case1"].items()):
            w1 = np.array([v[k] for v in curves["V"]])
            ax.plot(r, w1 / w2, "o-", color=f"C{c}", label=f"EI1 × {fac}")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xlabel("protruding length r [m]")
        ax.set_ylabel(f"ω{k + 1} (case 1) / ω{k + 1} (case 2)")
        ax.set_title(f"mode {k + 1} (V, in the plane of θ)", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(save_figure(fig, out_dir / "case1_frequency_ratio.png"))
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    ax.plot(sag["r"], -np.array(sag["case2"]) * 1e3, "k-", lw=2, label="case 2 (beam 1 rigid)")
    for c, (fac, v) in enumerate(sag["case1"].items()):
        ax.plot(sag["r"], -np.array(v) * 1e3, "o-", color=f"C{c}", label=f"case 1, EI1 × {fac}")
    ax.set_xlabel("protruding length r [m]")
    ax.set_ylabel("static tip sag [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(save_figure(fig, out_dir / "case1_static_sag.png"))
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.6), sharex=True)
    for label, res, style in runs:
        axes[0].plot(res.t, res["tip_V"] * 1e3, style, lw=1.0, label=label)
        axes[1].plot(res.t, res["tip_W"] * 1e3, style, lw=1.0, label=label)
    axes[0].set_ylabel("tip V [mm]")
    axes[1].set_ylabel("tip W [mm]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    paths.append(save_figure(fig, out_dir / "case1_tip_motion.png"))
    return paths


def case1_section(study, out_dir, r_values=R_VALUES):
    """The reproduce report's section "Both beams flexible (case 1)" (:class:`flexarm.presentation.section.Section`).

    ``study`` is the :class:`flexarm.reporting.study.Study`; its ``base`` and ``base-case1`` runs are used
    when present (else run here), with its output grid and horizon; the EI1 variants are run here (their
    results go into ``case1.json`` only, not into run folders of their own).
    """
    from ..fileio import atomic_write_text, written_together
    from ..presentation.section import Figure, Section, Table
    from ..runner import run
    from ..scenarios import load_scenario

    out_dir = Path(out_dir)
    overrides = [f"solver.output_step={study.output_step!r}"]
    if study.t_end is not None:
        overrides.append(f"solver.t_end={float(study.t_end)!r}")

    def result_of(name, extra=()):
        if not extra and name in study.runs:
            return study.runs[name].result
        return run(load_scenario(name, overrides + list(extra)))

    case1_config = load_scenario("base-case1")
    case2_config = load_scenario("base")
    EI1 = case1_config.arm.EI1
    base = result_of("base")
    runs = [(f, result_of("base-case1", () if f == 1.0 else (f"arm.EI1={EI1 * f!r}",))) for f in EI1_FACTORS]
    t_end = float(base.t[-1]) if len(base.t) else 0.0
    settle = min(5.0, t_end / 2)
    freq = frequency_curves(case1_config, case2_config, r_values)
    sag = sag_curves(case1_config, case2_config, r_values)
    metrics = {"case2": tip_metrics(base, settle)}
    for f, res in runs:
        metrics[f"{f:g}"] = {**tip_metrics(res, settle), "EI1": EI1 * f,
                             "difference_from_case2": _differences(res, base), "status": res.status,
                             "message": res.message, "steps": res.solver_stats.get("steps")}
    # the figures and case1.json land as one set (a Ctrl-C or a failure: the earlier set)
    with written_together(out_dir, record=".flexarm-case1.json"):
        figs = _figures(freq, sag, [("case 2 (beam 1 rigid)", base, "k-")]
                        + [(f"case 1, EI1 × {f:g}", res, f"C{c}-") for c, (f, res) in enumerate(runs)], out_dir)
        atomic_write_text(out_dir / "case1.json", json.dumps({"frequencies": freq, "static_sag": sag,
                                                              "runs": metrics, "EI1_N_m2": EI1,
                                                              "settle_from_s": settle}, indent=1))
    r = freq["r"]
    head = ["r [m]", "case 2 ω1 [rad/s]"] + [f"EI1 × {f:g}: ω1 [rad/s] (ratio)" for f in EI1_FACTORS] + \
        ["case 2 ω2 [rad/s]"] + [f"EI1 × {f:g}: ω2 [rad/s] (ratio)" for f in EI1_FACTORS]
    rows = []
    for i, ri in enumerate(r):
        row = [f"{ri:g}"]
        for k in range(2):
            w2 = freq["case2"]["V"][i][k]
            row.append(f"{w2:.4g}")
            for f in EI1_FACTORS:
                w1 = freq["case1"][f"{f:g}"]["V"][i][k]
                row.append(f"{w1:.4g} ({w1 / w2:.3f})")
        rows.append(row)
    sag_rows = [[f"{ri:g}", f"{-sag['case2'][i] * 1e3:.3f}"]
                + [f"{-sag['case1'][f'{f:g}'][i] * 1e3:.3f} ({sag['case1'][f'{f:g}'][i] / sag['case2'][i]:.3f})"
                   for f in EI1_FACTORS] for i, ri in enumerate(r)]
    run_rows = []
    for key, label in [("case2", "case 2")] + [(f"{f:g}", f"case 1, EI1 × {f:g} = {EI1 * f:.4g} N·m²")
                                               for f in EI1_FACTORS]:
        m = metrics[key]
        d = m.get("difference_from_case2", {})
        run_rows.append([label, f"{m['peak_V'] * 1e3:.3f}", f"{m['peak_W'] * 1e3:.3f}", f"{m['mean_V_late'] * 1e3:.3f}",
                         f"{m['std_V_late'] * 1e3:.3f}", f"{m['frequency_V_late']:.4g}",
                         f"{hz(m['frequency_V_late']):.4g}",
                         f"{d['tip_V'] * 1e3:.3f}" if d else "—", f"{d['tip_W'] * 1e3:.4f}" if d else "—",
                         f"{d['phi']:.2e}" if d else "—"])
    w_default = [freq["case1"]["1"]["V"][i][0] / freq["case2"]["V"][i][0] for i in range(len(r))]
    paragraphs = [
        "The report sets up case 1 (both beams flexible, Section 2) and runs only case 2. flexarm builds it "
        "(model.case = 1; docs/model.md, “Case 1”): beam 1 is an Euler–Bernoulli beam clamped at the pivot, "
        "beam 2 bends with it over the overlap (stiffness EI1 + EI2, both masses) and its protruding part is "
        "clamped to beam 1's deflected end. The report gives no EI1; 4806 N·m² is beam 1 as the aluminium sleeve "
        "of beam 2 (docs/model.md). Shown: that beam 1, a 4× softer one (about as stiff as beam 2) and a 4× "
        "stiffer one, each against case 2 (beam 1 rigid), with the base run's servo and references.",
        f"With the report's beam 1 the first flexible frequency is {100 * (1 - max(w_default)):.1f}–"
        f"{100 * (1 - min(w_default)):.1f} % below case 2's over r = {r[0]:g}–{r[-1]:g} m, and the vertical tip "
        f"motion of the base run differs from case 2's by up to "
        f"{metrics['1']['difference_from_case2']['tip_V'] * 1e3:.2f} mm (its peak: "
        f"{metrics['case2']['peak_V'] * 1e3:.2f} mm): beam 1's compliance adds to the static sag and lowers the "
        "ringing frequency, so the undamped vibration drifts out of phase. The joint angles barely change "
        "(φ by the last column; r and θ are leadscrew axes, unaffected).",
        "Runs that did not complete: " + (", ".join(f"EI1 × {k}: {m['message']}" for k, m in metrics.items()
                                                    if m.get("status", "completed") != "completed") or "none") + ".",
        f"Tip statistics after t = {settle:g} s: mean and standard deviation of tip V (static offset and "
        "ringing) and the ringing's dominant frequency (spectrum of the sampled tip V).",
    ]
    if study.t_end is not None:
        paragraphs.append(f"HORIZON SHORTENED to {study.t_end:g} s (--t-end).")
    tables = [
        Table("Flexible natural frequencies in the vertical plane (V; W equal at rest): case 2 and case 1 "
              "(ratio to case 2)", head, rows),
        Table("Static tip sag under gravity, arm horizontal, axes held [mm] (ratio to case 2)",
              ["r [m]", "case 2 [mm]"] + [f"EI1 × {f:g} [mm]" for f in EI1_FACTORS], sag_rows),
        Table("Base run: tip motion with and without beam 1's flexibility",
              ["run", "peak |tip V| [mm]", "peak |tip W| [mm]", "mean tip V late [mm]", "std tip V late [mm]",
               "ringing frequency [rad/s]", "ringing f = ω/2π [Hz]", "max |ΔV| vs case 2 [mm]", "max |ΔW| vs case 2 [mm]",
               "max |Δφ| vs case 2 [rad]"], run_rows),
    ]
    figures = [Figure(figs[0], "", "Case 1 against case 2: ratio of the first two flexible frequencies against r"),
               Figure(figs[1], "", "Static tip sag against r, case 2 and case 1 for three beam-1 stiffnesses"),
               Figure(figs[2], "", "Base run: tip deflections, case 2 and case 1 for three beam-1 stiffnesses")]
    return Section("Both beams flexible (case 1): when beam 1's flexibility matters", paragraphs, tables, figures)
