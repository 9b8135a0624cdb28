"""The outputs of an identification, written as one folder.

========================  ==========================================================================
``fit.json``              everything: values, standard errors, 95 % intervals, correlations, cost,
                          iterations, runs, strategy, per-channel residual and noise check, history
``identified.toml``       the first experiment's scenario at the identified values, replaying its
                          efforts (``efforts_<experiment>.csv``): ``flexarm run identified.toml``
                          reproduces the measured signals to the reported residual; one
                          ``identified-<experiment>.toml`` for every further experiment
``<exp>_<channel>.png``   measured and simulated channel, and the residual in noise units
``cost.png``              cost against iteration, every local fit
``correlation.png``       the correlation matrix of the estimates
``identify.html``         all of it in one self-contained page (figures embedded)
========================  ==========================================================================

The folder is written as a whole (:func:`flexarm.fileio.staged_folder`): a crash or Ctrl-C leaves the
earlier content.  An earlier identification's files are replaced only where ``fit.json`` proves they are its
own (their SHA-256 digests); every other entry of the folder is kept, and a file of the user's with one of
these names is refused rather than overwritten.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..errors import ParameterError

__all__ = ["check_folder", "write_outputs", "owned_files", "estimates_markdown", "FIXED_NAMES"]

#: Files every identification writes.
FIXED_NAMES = ("fit.json", "identified.toml", "identify.html", "cost.png", "correlation.png")



def significant_digits(value: float, error: float) -> int:
    """Digits that show ``value`` to a tenth of its ``error`` (at least 6, at most 15)."""
    import math

    if not (error > 0 and math.isfinite(error)) or value == 0 or not math.isfinite(value):
        return 6
    return int(min(15, max(6, math.ceil(math.log10(abs(value) / error)) + 2)))

def check_folder(out, out_name: str = "out") -> Path:
    """``out`` usable as the outputs' folder (before any work), and free of files of these names that are not
    an earlier identification's.

    Parameters
    ----------
    out : path
        The outputs' folder.
    out_name : str
        How the caller gave it, for the messages: ``"out"`` (the keyword, the default; as
        :func:`~flexarm.identification.study.identify`'s) or ``"--out"`` (flexarm identify's option).

    Returns
    -------
    pathlib.Path
        The folder.

    Raises
    ------
    ParameterError
        One line saying why it cannot be used.
    """
    from ..fileio import check_output_dir

    out = check_output_dir(out, out_name, replaced=True)
    owned = owned_files(out)
    for entry in FIXED_NAMES:
        if (out / entry).exists() and entry not in owned:
            raise ParameterError(f"{out_name} {str(out)!r}: {entry} there was not written by flexarm identify (or was "
                                 "changed since): give another folder, or move it")
    return out


def owned_files(out) -> set:
    """Entries of ``out`` that an earlier ``flexarm identify`` provably wrote: ``fit.json`` and the files it
    lists with the SHA-256 digest they still have."""
    from ..fileio import file_digest

    out = Path(out)
    path = out / "fit.json"
    if not path.is_file() or path.is_symlink():
        return set()
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return set()
    if not isinstance(record, dict) or "flexarm_identify" not in record:
        return set()
    owned = {"fit.json"}
    digests = record.get("files", {}).get("sha256", {}) if isinstance(record.get("files"), dict) else {}
    for name, digest in digests.items() if isinstance(digests, dict) else []:
        p = out / str(name)
        if "/" not in str(name) and p.is_file() and not p.is_symlink():
            try:
                if file_digest(p) == digest:
                    owned.add(str(name))
            except OSError:
                pass
    return owned


# --------------------------------------------------------------------------------------------- identified.toml


def _identified_configs(result, experiments, out: Path) -> dict:
    """File name -> (configuration, the experiment's name): the run of each experiment at the estimate, its tables
    in ``out``."""
    from ..parameters import apply_overrides

    files = {}
    for k, e in enumerate(experiments):
        config = result.configs[e.name]
        # its own description: the scenario's ("standard parameters") would misdescribe the identified arm
        fitted = ", ".join(result.record["parameters"])
        description = (f"experiment {e.name} of {result.spec.name} at the values flexarm identify fitted "
                       f"({fitted}), from scenario {config.name}")
        changes = [f"name={_run_name(result.spec.name, e.name, k)!r}",
                   f"description={json.dumps(description[:1000], ensure_ascii=False)}"]
        if "efforts" in e.tables:
            changes.append(f"feedforward.table={str((out / e.tables['efforts'].name).resolve())!r}")
        if "references" in e.tables:
            changes.append(f"reference.table={str((out / e.tables['references'].name).resolve())!r}")
        name = "identified.toml" if k == 0 else f"identified-{e.name}.toml"
        files[name] = (apply_overrides(config, changes), e.name)
    return files


def _run_name(spec_name: str, experiment: str, k: int) -> str:
    import re

    base = re.sub(r"[^A-Za-z0-9._+=-]+", "-", f"{spec_name}-{experiment}-identified").strip("-.")
    return (base or "identified")[:64]


def _toml_header(result, experiment: str) -> str:
    lines = [f"identified by flexarm identify ({result.spec.name}); the run of experiment {experiment!r} at the "
             "identified values:"]
    for name, p in result.record["parameters"].items():
        unit = f" {p['unit']}" if p["unit"] else ""
        note = "" if p["identifiable"] else "  (not identifiable: see fit.json)"
        lines.append(f"  {name} = {p['value']!r}{unit} ± {p['standard_error']:.3g}{note}")
    lines.append("flexarm run this file reproduces the measured signals (fit.json: per-channel rms residual); for")
    lines.append("your own runs of this arm take its [arm] and [sensors] values")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------- figures


def _channel_figure(result, experiment: str, channel: dict, path: Path) -> Path:
    from ..labels import si_prefixed
    from ..presentation.figures import new_figure, save_figure

    t = result.times[experiment]
    name = channel["channel"]
    meas = result.measured[experiment][name]
    sim = result.simulated[experiment][name]
    unit = channel["unit"]
    peak = float(np.max(np.abs(meas))) or 1.0
    if not unit and peak < 1e-2:  # strain: in microstrain, as gauges are read
        factor, label = 1e-6, "µε"
    else:
        factor, prefix = si_prefixed(peak, unit)
        label = f"{prefix}{unit}" if unit else "–"
    fig = new_figure(figsize=(9, 5.2))
    ax1, ax2 = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    ax1.plot(t, meas / factor, lw=0.8, color="0.45", label="measured")
    ax1.plot(t, sim / factor, lw=1.0, color="C0", label="simulated at the estimate")
    ax1.set_ylabel(f"{name} [{label}]")
    filt = f", high-pass {channel['highpass_hz']:g} Hz" if channel.get("highpass_hz") else ""
    ax1.set_title(f"{experiment}: {name}{filt}")
    ax1.legend(loc="best", fontsize=8)
    ax2.plot(t, result.residuals[experiment][name] / channel["noise_used"], lw=0.6, color="C3")
    ax2.axhline(0, color="0.3", lw=0.6)
    ax2.set_ylabel("residual / noise")
    ax2.set_xlabel("t [s]")
    ax2.set_title(f"rms {channel['rms_over_noise']:.3g} × noise, lag-1 autocorrelation "
                  f"{channel['lag1_autocorrelation']:.2f}", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)


def _cost_figure(result, path: Path) -> Path:
    from ..presentation.figures import new_figure, save_figure

    history = result.record["history"]
    fig = new_figure(figsize=(7, 4))
    ax = fig.subplots()
    if history:
        ax.semilogy([h["iteration"] for h in history], [max(h["cost"], 1e-300) for h in history], "o-", ms=3)
    ax.set_xlabel("iteration (Jacobian evaluation, all local fits in order)")
    ax.set_ylabel("cost ½ Σ (residual / noise)²")
    ax.set_title(f"strategy: {result.record['strategy']['kind']}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def _correlation_figure(result, path: Path) -> Path:
    from ..presentation.figures import new_figure, save_figure

    names = result.record["correlation"]["parameters"]
    corr = np.asarray(result.record["correlation"]["matrix"], dtype=float)
    fig = new_figure(figsize=(1.2 + 0.9 * len(names), 1.0 + 0.8 * len(names)))
    ax = fig.subplots()
    im = ax.imshow(np.nan_to_num(corr), vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(len(names)), names, rotation=45, ha="right", fontsize=8)
    ax.set_yticks(range(len(names)), names, fontsize=8)
    for i in range(len(names)):
        for j in range(len(names)):
            ax.text(j, i, f"{corr[i, j]:.2f}" if np.isfinite(corr[i, j]) else "–", ha="center", va="center",
                    fontsize=7)
    fig.colorbar(im, ax=ax, shrink=0.8)
    ax.set_title("correlation of the estimates", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)


# --------------------------------------------------------------------------------------------- identify.html


def _fmt(x, digits: int = 6) -> str:
    if x is None:
        return "–"
    if isinstance(x, float) and not np.isfinite(x):
        return "∞" if x > 0 else "–"
    return f"{x:.{digits}g}"


def _sections(result, figures: dict) -> list:
    from ..presentation.section import Figure, Section, Table

    rec = result.record
    rows = []
    for name, p in rec["parameters"].items():
        d = significant_digits(p["value"], p["standard_error"])
        rows.append([f"`{name}`", p["unit"] or "–", _fmt(p["value"], d), _fmt(p["standard_error"], 3),
                     _fmt(p["standard_error_noise"], 3), f"{_fmt(p['widening'], 3)} ×", _fmt(p["model_error"], 3),
                     f"[{_fmt(p['interval_95'][0], d)}, {_fmt(p['interval_95'][1], d)}]",
                     f"[{_fmt(p['interval_95_noise'][0], d)}, {_fmt(p['interval_95_noise'][1], d)}]",
                     "yes" if p["identifiable"] else "no", _fmt(p["start"]), p["start_from"]])
    summary = Section("Identified parameters", paragraphs=[
        f"{len(rec['parameters'])} parameters fitted to {len(rec['experiments'])} experiment(s), "
        f"{rec['cost']['residuals']} residuals; cost {_fmt(rec['cost']['final'])}, χ²/(N−p) = "
        f"{_fmt(rec['cost']['chi2_reduced'], 4)} (the covariance is scaled by "
        f"{_fmt(rec['cost']['covariance_scale'], 4)}). "
        "The noise's standard error ('noise only') is that of a coloured residual (the long-run covariance: "
        "'widened' is it over the white-noise one); the standard error and the 95 % interval add the model error "
        "(the largest shift of the estimate over the fits with more assumed modes, where the data show a model "
        "error).",
        f"Model error: {rec['model_error']['statement']}", *(f"Warning: {w}" for w in rec.get("warnings", []))],
        tables=[Table("Estimates (SI units)", ["parameter", "unit", "value", "standard error", "noise only",
                                               "widened", "model error", "95 % interval",
                                               "95 % interval, noise only",
                                               "identifiable", "start", "start from"], rows)])
    issues = Section("What the data cannot separate")
    if rec["non_identifiable"]:
        issues.tables.append(Table("Parameters not identifiable from these experiments",
                                   ["parameters", "why", "an experiment that would separate them"],
                                   [[", ".join(f"`{n}`" for n in i["parameters"]), i["reason"],
                                     i["separating_experiment"]] for i in rec["non_identifiable"]]))
    else:
        issues.paragraphs.append(f"Every parameter is identifiable: no |correlation| above "
                                 f"{result.spec.options.correlation_threshold:g}, condition number of the scaled "
                                 f"information matrix {_fmt(rec['information_condition_number'], 3)}.")
    if "correlation.png" in figures:
        issues.figures.append(Figure(figures["correlation.png"], "", "Correlation matrix of the estimates."))
    ch_rows = [[c["experiment"], f"`{c['channel']}`", c["unit"] or "–", str(c["samples"]), _fmt(c["noise_used"], 3),
                c["noise_source"], _fmt(c["rms"], 3), _fmt(c["rms_over_noise"], 3),
                _fmt(c["lag1_autocorrelation"], 2), _fmt(c["ljung_box_p"], 2), c["verdict"]] for c in rec["channels"]]
    quality = Section("Residuals against the noise", paragraphs=[
        "Per channel: the rms residual (simulated − measured) against the noise, the lag-1 autocorrelation and the "
        "Ljung–Box whiteness test (20 lags; p < 0.01: not white)."],
        tables=[Table("Fit quality per channel", ["experiment", "channel", "unit", "samples", "noise", "noise from",
                                                  "rms residual", "rms / noise", "lag-1 autocorr.", "Ljung–Box p",
                                                  "verdict"], ch_rows)])
    for key in sorted(figures):
        if key not in ("cost.png", "correlation.png"):
            quality.figures.append(Figure(figures[key], "", f"{key[:-4]}: measured and simulated (top), residual "
                                                             "in noise standard deviations (bottom)."))
    st = rec["strategy"]
    fits = [[str(k + 1), ", ".join(f"{n} = {_fmt(v, 5)}" for n, v in f["start"].items()),
             ", ".join(f"{n} = {_fmt(v, 6)}" for n, v in f["end"].items()), _fmt(f["cost"]), str(f["iterations"]),
             str(f["evaluations"]), f["message"]] for k, f in enumerate(rec["local_fits"])]
    strategy = Section("How the fit went", paragraphs=[
        f"Strategy: {st['kind']}: {st['reason']}." + (f" {st['note']}." if st.get("note") else ""),
        f"{rec['iterations']} iterations, {rec['evaluations']} evaluations of the residual, {rec['runs']['total']} "
        f"runs ({_where_runs(rec['runs'])}); Jacobian by {rec['jacobian']['method']} "
        f"(relative step {rec['jacobian']['relative_step']:g}, {rec['jacobian']['runs_per_jacobian']} runs each). "
        f"CPU {rec['timing']['cpu_s']:.3g} s (this process and its ended workers), wall "
        f"{rec['timing']['wall_s']:.3g} s."],
        tables=[Table("Local fits", ["fit", "start", "end", "cost", "iterations", "evaluations", "SciPy's message"],
                      fits)])
    if "cost.png" in figures:
        strategy.figures.append(Figure(figures["cost.png"], "", "Cost against iteration."))
    exp_rows = [[e["name"], e["data"], e["scenario"], e["input"], f"{e['window_s'][0]:.4g}-{e['window_s'][1]:.4g}",
                 str(e["samples"])] for e in rec["experiments"]]
    experiments = Section("Experiments", tables=[Table("Data", ["experiment", "data", "scenario", "input",
                                                                "window [s]", "samples"], exp_rows)])
    return [summary, issues, quality, strategy, experiments]


def estimates_markdown(result, truth: dict) -> str:
    """A Markdown table of the estimates of ``result`` against a known ``truth`` (parameter -> value): what
    docs/identification.md quotes of a synthetic test (checked there against the test's own fit)."""
    lines = ["| parameter | truth | estimate | error | standard error of the noise | model error (more modes) | "
             "error / noise's standard error | 95 % interval, noise only | holds the truth | 95 % interval | "
             "holds the truth |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, value in truth.items():
        p = result.record["parameters"][name]
        lo, hi = p["interval_95"]
        lo_n, hi_n = p["interval_95_noise"]
        se_n = p["standard_error_noise"]
        # what the fit determines: the estimate, its model error and its intervals to the decimal of the noise's
        # standard error's first digit (the fit stops at a cost change of 1e-8 of itself, which leaves the
        # estimate within ~1 % of that standard error: the digits below differ with the machine's arithmetic)
        dec = max(0, -math.floor(math.log10(se_n))) if se_n > 0 and math.isfinite(se_n) else 6

        def f(x: float) -> str:
            return f"{x:.{dec}f}"

        lines.append(f"| `{name}` | {value:g} | {f(p['value'])} | {100 * (p['value'] / value - 1):+.2g} % | "
                     f"{se_n:.2g} | {f(p['model_error'])} | {(p['value'] - value) / se_n:+.1f} | "
                     f"[{f(lo_n)}, {f(hi_n)}] | {'yes' if lo_n <= value <= hi_n else 'no'} | "
                     f"[{f(lo)}, {f(hi)}] | {'yes' if lo <= value <= hi else 'no'} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------- the folder


def _where_runs(runs: dict) -> str:
    """Where the fit's runs went, for the report: "33 on 2 local worker processes", or "all in this process" when
    no engine took any (the serial Jacobian: the record's engine is then "this process")."""
    if not runs["on_workers"]:
        return "all in this process"
    return f"{runs['on_workers']} on {runs['engine']}, the others in this process"


def write_outputs(result, out, experiments, figures: bool = True, out_name: str = "out") -> dict:
    """Write the outputs of ``result`` (:class:`~flexarm.identification.study.Identification`) into ``out`` as
    one folder; returns name -> path.  ``out_name``: how the caller gave ``out``, for the messages (as
    :func:`check_folder`'s)."""
    import shutil

    from ..fileio import atomic_write_text, folder_lock, staged_folder
    from ..parameters.toml_file import config_toml
    from ..fileio import file_digest
    from ..results import jsonable

    out = Path(out)
    if out.is_symlink():
        out = out.resolve()
    configs = _identified_configs(result, experiments, out)
    names = set(FIXED_NAMES) | set(configs)
    names |= {e.tables[k].name for e in experiments for k in e.tables}
    if figures:
        names |= {f"{c['experiment']}_{c['channel']}.png" for c in result.channels}
    with folder_lock(out, what=out_name):
        owned = owned_files(out)
        clash = sorted(n for n in names if (out / n).exists() and n not in owned)
        if clash:
            raise ParameterError(f"{out_name} {str(out)!r}: {', '.join(clash)} there {'was' if len(clash) == 1 else 'were'} "
                                 "not written by flexarm identify (or changed since): give another folder, or move it")
        keep = [p.name for p in out.iterdir() if p.name not in owned] if out.is_dir() else []
        written = []
        with staged_folder(out, keep=keep, what=out_name) as stage:
            for e in experiments:
                for path in e.tables.values():
                    shutil.copyfile(path, stage / path.name)
                    written.append(path.name)
            for name, (config, experiment) in configs.items():
                atomic_write_text(stage / name, config_toml(config, header=_toml_header(result, experiment)))
                written.append(name)
            figs = {}
            if figures:
                for c in result.channels:
                    name = f"{c['experiment']}_{c['channel']}.png"
                    figs[name] = _channel_figure(result, c["experiment"], c, stage / name)
                figs["cost.png"] = _cost_figure(result, stage / "cost.png")
                figs["correlation.png"] = _correlation_figure(result, stage / "correlation.png")
                written += list(figs)
                from ..presentation.html import write_html

                intro = [f"flexarm identify: {result.spec.name}" + (f" ({result.spec.description})"
                                                                    if result.spec.description else "") +
                         ". All values in SI units. The numbers are in fit.json; identified.toml replays the first "
                         "experiment at the identified values (flexarm run identified.toml)."]
                write_html(stage / "identify.html", _sections(result, figs), f"Identification: {result.spec.name}",
                           intro)
                written.append("identify.html")
            files = {"written": sorted(written), "sha256": {n: file_digest(stage / n) for n in written}}
            result.record["files"] = files
            atomic_write_text(stage / "fit.json", json.dumps(jsonable(result.record), indent=1, allow_nan=False) + "\n")
    return {name: out / name for name in ["fit.json", *written]}
