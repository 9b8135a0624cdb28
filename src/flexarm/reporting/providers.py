"""The sections of the ``flexarm reproduce`` report, each made by a provider, and their order.

A provider is any callable ``provider(study: Study, out_dir: pathlib.Path) -> Section | list[Section] |
None`` (:class:`flexarm.reporting.study.Study`); one that needs figures writes them under ``out_dir`` and
references them from its ``Section``.  Add one by inserting it into :data:`REPORT_SECTIONS` (in report order;
:func:`flexarm.reporting.reproduce.write_report` reads the list when it is called) and naming it in
:data:`SECTION_WORDS` (its progress label).  A provider that raises is reported as a failed section, and
``reproduce`` returns a non-zero status.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Callable

from ..analysis.findings import evaluate_findings, findings_section
from ..fileio import atomic_write_text
from ..labels import text_symbol
from ..json_values import flatten
from ..provenance import model_fingerprint, package_versions
from ..presentation.section import Figure, Page, Section, Table
from .study import Study

__all__ = ["Provider", "REPORT_SECTIONS", "SECTION_WORDS", "VIEWER_EMBED_LIMIT", "study_overview_section",
           "findings_provider", "figures_section", "viewers_provider", "physical_provider", "two_mass_provider",
           "design_provider", "equilibrium_provider", "frequencies_provider", "case1_provider",
           "stability_provider", "tradeoff_provider", "validation_provider", "parameters_section",
           "solver_section", "warnings_section", "versions_section"]


def _figure_caption(coordinate: str, config) -> str:
    symbol = text_symbol(coordinate) + ("(t)" if coordinate.startswith("q") else "")
    caption = config.report.caption or config.name
    return f"{symbol} displacement, obtained from the {caption} (flexarm scenario “{config.name}”)"


_FIG_NAME = re.compile(r"^fig(\d+)_(.+)\.png$")


def study_overview_section(study: Study, out_dir: Path) -> Section:
    """What was run, how, and whether each run was computed or reused."""
    paras = [
        "This report was produced by `flexarm reproduce`. Each run below is a bundled scenario "
        "(`flexarm list`), written to its own folder exactly as `flexarm run NAME --out DIR/NAME` writes it "
        "(timeseries.csv, run.json, the figures).",
        f"All runs are sampled every {study.output_step:g} s (solver.output_step) instead of the report's "
        "0.05 s: the solver's dense output is sampled, so the solution is the same, but the beam's vibration "
        "(up to ~40 Hz at r = 2 m, ~150 Hz at r = 1 m) is resolved in the figures and in the spectral "
        "measures of the findings.",
    ]
    if study.t_end is not None:
        paras.append(f"HORIZON SHORTENED: every run ends at t = {study.t_end:g} s instead of the report's 10 s "
                     "(--t-end). Findings that need later times are marked “not comparable”.")
    rows = [[r.name, r.config.description, f"{r.result.t[-1]:g}" if len(r.result.t) else "—",
             r.result.status, r.cache_note, str(r.out_dir.relative_to(out_dir)) if r.out_dir.is_relative_to(out_dir)
             else str(r.out_dir)] for r in study.runs.values()]
    table = Table("Runs of the study", ["Scenario", "Description", "t_end [s]", "Status", "Computed or reused",
                                        "Folder"], rows)
    return Section("How this report was made", paragraphs=paras, tables=[table])


def parameters_section(study: Study, out_dir: Path) -> Section:
    """The report's standard parameter set (every parameter, default, unit, range) and each run's changes."""
    from ..parameters import default_config, parameter_table_markdown

    rows = []
    for line in parameter_table_markdown().splitlines()[2:]:
        cells = [c.strip().replace("\\|", "|").strip("`") for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        rows.append(cells)
    table = Table("Parameters: the report's standard set (the defaults) with units and allowed ranges",
                  ["Parameter", "Default", "Unit", "Allowed range", "Description"], rows)
    base = _flatten(default_config().to_dict())
    diff_rows = []
    for run in study.runs.values():
        mine = _flatten(run.config.to_dict())
        changed = [f"{k} = {v}" for k, v in mine.items()
                   if k not in ("name", "description") and not k.startswith("report.") and base.get(k) != v]
        diff_rows.append([run.name, "; ".join(changed) or "(standard set)"])
    diffs = Table("What each run changes from the standard set (including the reproduce output grid)",
                  ["Scenario", "Changed parameters"], diff_rows)
    return Section("Parameters", paragraphs=["All values in SI units."], tables=[table, diffs])


def _flatten(tree) -> dict:
    return {k: json.dumps(v, ensure_ascii=False) if isinstance(v, list) else v for k, v in flatten(tree).items()}


def figures_section(study: Study, out_dir: Path) -> Section:
    """Every report figure each run reproduces, numbered and captioned as in the report, then its overview."""
    subs = []
    for run in study.runs.values():
        numbered, plain, others = [], [], []
        for path in run.figure_paths:
            m = _FIG_NAME.match(path.name)
            if m:
                numbered.append(Figure(path, str(int(m.group(1))), _figure_caption(m.group(2), run.config)))
            elif path.name == "overview.png":
                others.append(Figure(path, "", f"Overview of “{run.name}” (not a report figure): every "
                                               "coordinate, the control efforts and the total energy."))
            elif not run.config.report.figures and path.suffix == ".png":
                # a supplementary run (no report figure numbers): its coordinate plots, unnumbered
                plain.append(Figure(path, "", _figure_caption(path.stem, run.config) + " (not a report figure)"))
        numbered.sort(key=lambda f: int(f.number))
        status = "" if run.result.ok else f" The run stopped early: {run.result.message}."
        subs.append(Section(f"{run.name}: {run.config.description}",
                            paragraphs=[f"Data: {run.name}/timeseries.csv, {run.name}/run.json. "
                                        f"{run.cache_note.capitalize()}.{status}"],
                            figures=numbered + plain + others))
    return Section("Figures", paragraphs=["The report's figures did not survive the scan, only their captions; "
                                          "these are flexarm's, with the report's numbers."], subsections=subs)


VIEWER_EMBED_LIMIT = 300_000
"""A run's viewer (bytes) up to which the report embeds it as well as linking it (a 10 s run is ~0.4 MB)."""


def viewers_provider(study: Study, out_dir: Path) -> Section | None:
    """Each run of the arm's interactive 3D viewer (``flexarm view``), written as ``DIR/<name>/viewer.html``,
    linked from the report and embedded in it when small (:data:`VIEWER_EMBED_LIMIT`)."""
    from ..plants import plant_class
    from ..viz.geometry import ArmGeometry
    from ..viz.html_viewer import viewer_html

    pages = []
    for run in study.runs.values():
        if not plant_class(run.config).checks_telescoping_geometry or not len(run.result.t):  # the arm's runs
            continue
        path = run.out_dir / "viewer.html"
        atomic_write_text(path, viewer_html([ArmGeometry.from_result(run.result, run.name)]))
        href = path.relative_to(out_dir).as_posix() if path.is_relative_to(out_dir) else path.resolve().as_uri()
        size = path.stat().st_size
        pages.append(Page(path, href, f"{run.name}: the arm in 3D, scrub and play ({href}, {size / 1024:.0f} kB)",
                          embed=size <= VIEWER_EMBED_LIMIT))
    if not pages:
        return None
    return Section("Interactive 3D viewers", paragraphs=[
        "Each run of the arm as `flexarm view` draws it: the arm in 3D (the beams deflected from the modal "
        "coordinates and the shape functions of the run's model, the protruding part of beam 2 in case 2 and "
        "both beams in case 1, the deflection scaled as shown), play/pause, a time scrubber, speed and "
        "deflection-scale controls and linked plots. The pages lie in the run folders and open offline; "
        "small ones are shown here as well."],
        pages=pages)


def findings_provider(study: Study, out_dir: Path) -> Section:
    """The Section 5 findings table; the outcomes are left in ``study.outcomes`` (the report writes them as
    ``findings.json``, with report.html: :func:`flexarm.reporting.reproduce.write_report`)."""
    study.outcomes = evaluate_findings(study.results)
    return findings_section(study.outcomes, output_step=study.output_step)


def solver_section(study: Study, out_dir: Path) -> Section:
    """Solver statistics of every run."""
    rows = []
    for run in study.runs.values():
        s = run.result.solver_stats
        rows.append([run.name, str(s.get("method")), f"{s.get('rtol')}", f"{s.get('atol')}", str(s.get("steps")),
                     str(s.get("rhs_evaluations")), str(s.get("jacobian_evaluations")),
                     str(s.get("lu_decompositions")), f"{float(s.get('wall_time_s', 0)):.2f}",
                     str(len(run.result.t)), "reused" if run.reused else "ran"])
    table = Table("Solver statistics", ["Scenario", "Method", "rtol [–]", "atol [unit of each state]", "Steps [–]",
                                        "RHS evaluations [–]", "Jacobian evaluations [–]", "LU decompositions [–]",
                                        "Wall time [s]", "Samples [–]", "This time"], rows)
    return Section("Solver statistics", paragraphs=["Wall times are those of the run that produced the data "
                                                    "(for a reused run: when it was computed)."], tables=[table])


def warnings_section(study: Study, out_dir: Path) -> Section:
    """Warnings and events of every run (e.g. geometry violations), and notes from building the report."""
    rows = []
    for run in study.runs.values():
        said = {str(e.get("message", "")) for e in run.result.events}
        for w in run.result.warnings:
            if w not in said:  # a warning that repeats an event's message is listed once, with its time
                rows.append([run.name, "warning", "", w])
        for e in run.result.events:
            t = e.get("time")
            rows.append([run.name, str(e.get("kind", "event")), f"{float(t):.4g}" if t is not None else "",
                         str(e.get("message", ""))])
        if not run.result.ok:
            rows.append([run.name, "failed", "", run.result.message])
    for note in study.notes:
        rows.append(["report", "warning", "", note])
    paras = ["No warnings."] if not rows else [
        "A geometry warning “r exceeded L2” means the servo's overshoot of r beyond its 2 m reference pushes the "
        "protruding length past the beam length L2 = 2 m: the report's own base run does this (its reference "
        "is r = L2); flexarm records it and carries on, as the report's program did."]
    return Section("Warnings", paragraphs=paras,
                   tables=[Table("Warnings and events", ["Scenario", "Kind", "Time [s]", "Message"], rows)]
                   if rows else [])


def versions_section(study: Study, out_dir: Path) -> Section:
    """Versions of Python, flexarm and the numerical libraries, and the model fingerprint."""
    versions = package_versions()
    rows = [[k, str(v)] for k, v in versions.items()]
    rows.append(["model fingerprint", study.fingerprint or model_fingerprint()])
    return Section("Versions", tables=[Table("Software used", ["Package", "Version"], rows)])


def physical_provider(study: Study, out_dir: Path):
    """The base run beside the same run on the physical model (:mod:`flexarm.reporting.physical`), if both ran."""
    from .physical import physical_section

    base, physical = study.runs.get("base"), study.runs.get("base-physical")
    if base is None or physical is None:
        return None
    return physical_section(base.result, physical.result, base.config, physical.config, out_dir / "physical")


def two_mass_provider(study: Study, out_dir: Path):
    """The two-mass model of Figure 19 (:func:`flexarm.reporting.two_mass.two_mass_section`), if it is part of flexarm.

    Its Figures 20–21 come from the study's own ``two-mass`` run (in "Figures"); repeated figure numbers are
    dropped by :func:`write_report`.
    """
    from .two_mass import two_mass_section

    run = study.runs.get("two-mass")
    if run is None:
        return two_mass_section(None, out_dir / "two-mass-model")
    return two_mass_section(run.config, out_dir / "two-mass-model", result=run.result, figure_paths=run.figure_paths)


def design_provider(study: Study, out_dir: Path):
    """Servo design: Tables 2 and 3 and the root loci, Figures 37–39 (:mod:`flexarm.analysis.servo_design`)."""
    from .servo_design import design_section

    configs = [study.configs[n] for n in ("base", "fast") if n in study.configs]
    return design_section(configs or None, out_dir / "design")


def equilibrium_provider(study: Study, out_dir: Path):
    """Appendix I: static reactions of the two beams (:mod:`flexarm.analysis.equilibrium`)."""
    from ..analysis.equilibrium import equilibrium_section
    from ..parameters import default_config

    config = study.configs.get("base") or default_config()
    return equilibrium_section(config, out_dir / "equilibrium")


def frequencies_provider(study: Study, out_dir: Path) -> Section:
    """Flexible natural frequencies against r with the servo bandwidths (:mod:`flexarm.analysis.modal`)."""
    from ..parameters import default_config
    from .analysis_figures import frequencies_section

    return frequencies_section(study.configs.get("base") or default_config(), out_dir / "frequencies")


def case1_provider(study: Study, out_dir: Path) -> Section:
    """Both beams flexible (case 1) against case 2: frequencies, static sag and the base run's tip motion for
    three beam-1 stiffnesses (:mod:`flexarm.analysis.case1`)."""
    from ..analysis.case1 import case1_section

    return case1_section(study, out_dir / "case1")


def stability_provider(study: Study, out_dir: Path) -> Section:
    """The closed-loop stability map, with the soft and fast runs marked (:mod:`flexarm.analysis.stability`).

    Drawn for the gravity-free arm (``base-g0``), the setting of the report's soft and fast studies.
    """
    from ..scenarios import load_scenario
    from .analysis_figures import stability_section

    return stability_section(study.configs.get("base-g0") or load_scenario("base-g0"), out_dir / "stability")


def tradeoff_provider(study: Study, out_dir: Path) -> Section:
    """The speed–accuracy curve of the servo (:mod:`flexarm.analysis.tradeoff`), with the study's horizon."""
    from ..analysis.tradeoff import tradeoff_section

    t_end = study.t_end if study.t_end is not None and study.t_end < 10.0 else None
    return tradeoff_section(out_dir / "tradeoff", t_end=t_end)


def validation_provider(study: Study, out_dir: Path) -> Section:
    """Checks against independent references (:mod:`flexarm.validation`), quick form.

    The quick form leaves out the base-run convergence study in n (about 20 minutes); ``flexarm validate``
    runs it and docs/validation.md records its numbers.
    """
    from ..validation.report import validation_section

    return validation_section(out_dir / "validation", quick=True)


Provider = Callable[[Study, Path], "Section | list[Section] | None"]

REPORT_SECTIONS: list[Provider] = [
    study_overview_section,
    findings_provider,
    figures_section,
    viewers_provider,
    physical_provider,
    two_mass_provider,
    design_provider,
    equilibrium_provider,
    frequencies_provider,
    case1_provider,
    stability_provider,
    tradeoff_provider,
    validation_provider,
    parameters_section,
    solver_section,
    warnings_section,
    versions_section,
]
"""The report's sections in order: each ``provider(study, out_dir) -> Section | list[Section] | None``."""

SECTION_WORDS = {
    "study_overview_section": "overview", "findings_provider": "findings", "figures_section": "figures",
    "two_mass_provider": "two-mass model", "design_provider": "servo design", "equilibrium_provider":
    "static reactions", "frequencies_provider": "frequencies", "stability_provider": "stability map",
    "tradeoff_provider": "trade-off", "validation_provider": "validation", "case1_provider": "case 1", "parameters_section": "parameters",
    "solver_section": "solver statistics", "warnings_section": "warnings", "versions_section": "versions",
}
"""Provider name -> the words the progress line shows while it builds its section."""
