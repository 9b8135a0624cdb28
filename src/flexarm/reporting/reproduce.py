"""``flexarm reproduce``: every run of the report's study, its figures, findings and one HTML report.

    from flexarm.reporting.reproduce import reproduce
    summary = reproduce("results/study")        # -> results/study/report.html, results/study/<scenario>/...

What it does (this module composes; each step's idea lives in its own module):

1. Runs every bundled scenario that names report figures in its ``[report]`` table
   (:func:`flexarm.reporting.study.report_scenarios`; data-driven, so a new scenario file joins by itself),
   and the supplementary ones, into ``DIR/<name>/`` exactly as ``flexarm run`` writes it (``timeseries.csv``,
   ``run.json``, ``figNN_*.png``, ``overview.png``), on the fine output grid
   :data:`flexarm.reporting.study.REPRODUCE_OUTPUT_STEP` (0.002 s instead of the report's 0.05 s: the same
   solution, sampled finely enough for the beam's vibration, which the findings' spectral measures need; the
   figures use the same samples).
2. Reuses a previous run in ``DIR/<name>/`` only when its ``run.json`` records the same full configuration,
   flexarm version and model fingerprint (:func:`flexarm.provenance.model_fingerprint`: a digest of the
   generated equations and of the model's source files; :func:`flexarm.reporting.study.cache_status`), and
   says so in the progress output and in the report; ``force=True`` reruns everything.
3. Builds the report from the providers in :data:`flexarm.reporting.providers.REPORT_SECTIONS` (overview,
   findings, figures, the base run on the physical model, the two-mass model, servo design, Appendix I,
   flexible frequencies, both beams flexible (case 1), stability map, speed–accuracy trade-off, validation,
   parameters, solver statistics, warnings, versions), reusing the slow analyses' sections from
   :class:`flexarm.reporting.section_cache.SectionCache`, and writes ``DIR/report.html`` (self-contained,
   :mod:`flexarm.presentation.html`) and ``DIR/findings.json``.

A provider is any callable ``provider(study, out_dir) -> Section | list[Section] | None``
(:mod:`flexarm.reporting.providers`).  A provider that raises is reported as a failed section, and
``reproduce`` returns a non-zero status.
"""

from __future__ import annotations

import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from .. import interrupts
from ..version import __version__
from ..provenance import model_fingerprint
from ..progress import Progress
from ..presentation.section import Section
from . import providers as report_providers
from .providers import SECTION_WORDS, Provider
from .section_cache import SectionCache
from .study import REPRODUCE_OUTPUT_STEP, SUPPLEMENTARY_SCENARIOS, Study, report_scenarios, run_scenario

__all__ = ["REPORT_FILES", "REPORT_RECORD", "REPORT_SOURCES", "REPORT_TITLE", "ReproduceSummary", "check_arguments",
           "report_changes", "write_report", "reproduce"]

REPORT_TITLE = "flexarm: reproduction of “Dynamic simulation of a flexible robot arm and controller”"


# --------------------------------------------------------------------------- the whole study


def write_report(study: Study, providers: list[Provider] | None = None, path=None, stream=None,
                 show_progress: bool = True) -> tuple[Path, bool]:
    """Build the sections of ``providers`` (default :data:`flexarm.reporting.providers.REPORT_SECTIONS`, read
    when called) and write the HTML report.

    Returns ``(path, failed)``; ``failed`` is True if a provider raised (its section then shows the error).
    The default path is ``study.out_dir / "report.html"``.  The sections of
    :data:`flexarm.reporting.section_cache.CACHED_SECTIONS` are reused from an earlier call whose inputs match
    (:class:`~flexarm.reporting.section_cache.SectionCache`); a progress line names the section being built.
    The report, ``findings.json`` (the findings provider's outcomes) and :data:`REPORT_SOURCES` land in the
    report's folder as one set once every section is built (:func:`flexarm.fileio.written_together`, record
    :data:`REPORT_RECORD`); the sections' own files land as each is made.
    """
    from ..presentation.html import write_html

    stream = stream if stream is not None else sys.stderr
    out_dir = study.out_dir
    sections: list[Section] = []
    failed = False
    chosen = providers if providers is not None else report_providers.REPORT_SECTIONS
    cache = SectionCache(out_dir, study)
    with Progress(len(chosen), label="report sections", unit="sections", stream=stream,
                  enabled=show_progress, delay=1.0) as bar:
        for k, provider in enumerate(chosen):
            interrupts.check()  # between sections: a Ctrl-C that a finaliser swallowed still stops the report
            pname = getattr(provider, "__name__", repr(provider))
            bar.update(k, note=SECTION_WORDS.get(pname, pname))
            try:
                made = cache.get(provider)
                if made is cache.MISSING:
                    made = provider(study, out_dir)
                    cache.put(provider, made)
            except Exception as exc:  # one broken section must not lose the rest of the report
                if interrupts.caused_by(exc):  # a Ctrl-C that Python wrapped (a class created by an import)
                    raise KeyboardInterrupt from None
                failed = True
                study.notes.append(f"section {pname} failed: {type(exc).__name__}: {exc}")
                bar.clear()
                print(f"flexarm: report section {pname} failed: {exc}", file=stream)
                sections.append(Section(f"{pname} (failed)", paragraphs=[traceback.format_exc()]))
                continue
            if made is None:
                continue
            sections.extend(made if isinstance(made, list) else [made])
        bar.update(len(chosen), note=f"({cache.summary()})")
    if cache.reused or cache.computed:
        print(f"flexarm: report sections: {cache.summary()}", file=stream, flush=True)
    _drop_repeated_figures(sections, set())
    from ..presentation.documents import cited_documents

    appendix = cited_documents(sections)
    if appendix is not None:
        sections.append(appendix)
    intro = [f"flexarm {__version__}. Report written {time.strftime('%Y-%m-%d %H:%M:%S %Z')}."
             + (f" Horizon shortened to {study.t_end:g} s." if study.t_end is not None else "")]
    report = Path(path) if path is not None else out_dir / "report.html"
    folder = report.parent
    import json

    from ..fileio import atomic_write_text, written_together
    from ..json_values import jsonable

    # the page, its findings and what it shows land as one set, last: a Ctrl-C while the sections were built left
    # the new findings.json beside the earlier page; the runs and analyses land as they finish (the cache that
    # lets the study resume), and REPORT_SOURCES says which of them the page in the folder shows
    sources = {"report": report.name, "files": _shown_digests(folder, study, sections)}
    with written_together(folder, record=REPORT_RECORD):
        if study.outcomes:  # (the findings provider's, computed or reused)
            data = jsonable([o.as_dict() for o in study.outcomes])
            atomic_write_text(folder / "findings.json",
                              json.dumps(data, indent=2, allow_nan=False, ensure_ascii=False) + "\n")
        atomic_write_text(folder / REPORT_SOURCES, json.dumps(sources, indent=1) + "\n")
        write_html(report, sections, REPORT_TITLE, intro)
    print(f"flexarm: wrote {report}", file=stream)
    return report, failed


#: The record of the files :func:`write_report` writes beside the study as one set
#: (:func:`flexarm.fileio.written_together`): report.html, findings.json and :data:`REPORT_SOURCES`.
REPORT_RECORD = ".flexarm-reproduce.json"
#: What report.html shows of its folder, with each file's SHA-256 as the report was written: every run's
#: run.json (which pins the run's files: "Data: base/timeseries.csv") and every figure and page of its sections.
REPORT_SOURCES = ".cache/report-sources.json"
#: The files of :data:`REPORT_RECORD`'s set, checked before any run (:func:`flexarm.fileio.check_set_files`).
REPORT_FILES = ("report.html", "findings.json", REPORT_SOURCES)


def _shown_files(sections: list[Section]) -> list[Path]:
    """Every figure and page the sections (and their subsections) show."""
    return [p for s in sections
            for p in [*(f.path for f in s.figures), *(g.path for g in s.pages), *_shown_files(s.subsections)]]


def _shown_digests(folder: Path, study: Study, sections: list[Section]) -> dict:
    """File -> SHA-256 (None: missing) of what the report shows: each run's run.json and the sections' figures
    and pages; named relative to ``folder`` when inside it."""
    from ..fileio import file_digest

    out: dict[str, str | None] = {}
    for path in [*(r.out_dir / "run.json" for r in study.runs.values()), *_shown_files(sections)]:
        path = Path(path)
        name = path.relative_to(folder).as_posix() if path.is_relative_to(folder) else str(path.resolve())
        try:
            out[name] = file_digest(path)
        except OSError:
            out[name] = None
    return out


def report_changes(out_dir) -> list[str]:
    """The files the study folder's report.html shows that changed since it was written.

    After a Ctrl-C the runs and analyses that finished are kept (the study resumes from them), while
    report.html is still the earlier study's: these are what it shows differently from the folder.

    Parameters
    ----------
    out_dir : path-like
        The study folder.

    Returns
    -------
    list of str
        The files (relative to ``out_dir`` when inside it, such as ``base/run.json``) whose SHA-256 is not the
        one :data:`REPORT_SOURCES` recorded, or that are gone; empty without a report or its record.
    """
    import json

    from ..fileio import file_digest

    folder = Path(out_dir)
    try:
        data = json.loads((folder / REPORT_SOURCES).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    files = data.get("files") if isinstance(data, dict) else None
    if not isinstance(files, dict) or not (folder / str(data.get("report", "report.html"))).is_file():
        return []
    changed = []
    for name, digest in files.items():
        try:
            now = file_digest(folder / name)  # (an absolute name stays itself)
        except OSError:
            now = None
        if now != digest:
            changed.append(str(name))
    return changed


def _drop_repeated_figures(sections: list[Section], seen: set) -> None:
    """Keep each numbered report figure once (the first time it appears), noting where it was dropped."""
    for sec in sections:
        kept, dropped = [], []
        for fig in sec.figures:
            if fig.number and fig.number in seen:
                dropped.append(fig.number)
                continue
            if fig.number:
                seen.add(fig.number)
            kept.append(fig)
        if dropped:
            sec.figures = kept
            sec.paragraphs.append("Figure" + ("s " if len(dropped) > 1 else " ") + ", ".join(dropped)
                                  + ": shown above, from the study's run.")
        _drop_repeated_figures(sec.subsections, seen)


@dataclass
class ReproduceSummary:
    """What :func:`reproduce` did: the report path, the study, and its exit status (0 all fine)."""

    report: Path
    study: Study
    status: int


def check_arguments(only=None, t_end: float | None = None, *,
                    names: tuple[str, str] = ("only", "t_end")) -> tuple[list[str], float | None]:
    """The scenarios :func:`reproduce` runs (``only``'s, in the study's order; all by default) and ``t_end`` (s,
    > 0, or None), checked without running anything.

    ``names``: how the caller gave the two, for the messages: the keywords (``t_end = -1.0 is out of range``)
    by default; ``flexarm reproduce`` passes its options ``("--only", "--t-end")`` (``--only nope: not a
    scenario of the study``).

    Raises
    ------
    ParameterError
        For an unknown scenario in ``only`` or a ``t_end`` that is not a number > 0.
    """
    from ..errors import ParameterError, check_real, format_value

    only_name, t_end_name = names
    reported = report_scenarios()  # (once: it loads every bundled scenario)
    scenarios = reported + [n for n in SUPPLEMENTARY_SCENARIOS if n not in reported]
    if only:
        unknown = [n for n in only if n not in scenarios]
        if unknown:
            given = f"{only_name} {' '.join(unknown)}" if only_name.startswith("--") else \
                f"{only_name} = {format_value(list(only))}"
            raise ParameterError(f"{given}: not a scenario of the study (its scenarios: {', '.join(scenarios)})")
        scenarios = [n for n in scenarios if n in set(only)]
    if t_end is not None:  # (nan was called out of range, inf was refused as too many samples)
        from ..parameters.solver import MAX_OUTPUT_SAMPLES

        # bounded by the study's output step (1e300 was refused as solver.output_step, which nobody gave)
        longest = REPRODUCE_OUTPUT_STEP * (MAX_OUTPUT_SAMPLES - 1)
        # (at least one output step: 0.001 was refused as solver.output_step, which nobody gave)
        t_end = float(check_real(t_end_name, t_end, lo=REPRODUCE_OUTPUT_STEP, hi=longest,
                                 what=f"the shortened horizon, s; the study samples every {REPRODUCE_OUTPUT_STEP:g} s, "
                                      f"at most {MAX_OUTPUT_SAMPLES:,} samples"))
    return scenarios, t_end


def reproduce(out_dir, force: bool = False, only=None, t_end: float | None = None, stream=None,
              show_progress: bool = True, providers: list[Provider] | None = None, *,
              out_name: str = "out_dir", force_name: str = "force=True") -> ReproduceSummary:
    """Run the study into ``out_dir`` and write ``out_dir/report.html``.

    Parameters
    ----------
    out_dir : path-like
        Study folder; each scenario goes to ``out_dir/<name>/``.
    force : bool
        Rerun every scenario even when a cached run matches.
    only : iterable of str, optional
        Restrict to these scenarios (names from
        :func:`~flexarm.reporting.study.report_scenarios` and :data:`~flexarm.reporting.study.SUPPLEMENTARY_SCENARIOS`).
    t_end : float, optional
        Shortened horizon, s (> 0; the report says so, as ``--t-end`` whoever called: the page is written for
        the command's reader, and a cached section (case 1's) keeps the wording of the call that computed it).
    stream : file-like, optional
        Progress output (default standard error).
    show_progress : bool
        False prints one line per run instead of the live display.
    providers : list, optional
        Report sections (default :data:`flexarm.reporting.providers.REPORT_SECTIONS`).
    out_name : str
        How the caller gave ``out_dir``, for the messages of its run folders: the keyword by default
        (``out_dir 'results/base' holds files that are not a flexarm run``); ``flexarm reproduce`` passes
        ``"--out"``.
    force_name : str
        How the caller asked for the reruns, for a forced run's progress line and cache note (``running:
        force=True``, ``ran (force=True)``): the keyword by default; ``flexarm reproduce`` passes ``"--force"``.

    Returns
    -------
    ReproduceSummary
        ``status`` is 0 if every run completed and every section was built, 3 otherwise.

    Raises
    ------
    ParameterError
        For an unknown scenario in ``only`` or a bad ``t_end`` (:func:`check_arguments`).
    """
    stream = stream if stream is not None else sys.stderr
    out_dir = Path(out_dir)
    names, t_end = check_arguments(only, t_end)
    from ..fileio import check_set_files

    check_set_files(out_dir, REPORT_RECORD, REPORT_FILES, what=out_name)  # before the runs, not after them
    overrides = [f"solver.output_step={REPRODUCE_OUTPUT_STEP!r}"]
    if t_end is not None:
        overrides.append(f"solver.t_end={float(t_end)!r}")
    fingerprint = model_fingerprint()
    runs = {}
    for k, name in enumerate(names, 1):
        interrupts.check()  # between runs (see flexarm.interrupts)
        runs[name] = run_scenario(name, out_dir / name, overrides, force=force, label=f"[{k}/{len(names)}]",
                                  stream=stream, show_progress=show_progress, fingerprint=fingerprint,
                                  out_name=out_name, force_name=force_name)
    study = Study(runs=runs, out_dir=out_dir, t_end=t_end, output_step=REPRODUCE_OUTPUT_STEP,
                  fingerprint=fingerprint)
    report, failed = write_report(study, providers, stream=stream, show_progress=show_progress)
    ok = all(r.result.ok for r in runs.values()) and not failed
    return ReproduceSummary(report=report, study=study, status=0 if ok else 3)
