"""The study of ``flexarm reproduce``: which scenarios it runs, each run (or its reuse), and what providers get.

    from flexarm.reporting.study import report_scenarios, run_scenario
    run = run_scenario("base", "results/study/base")      # reused if results/study/base/run.json matches

:func:`report_scenarios` finds the bundled scenarios whose ``[report]`` table names report figures (data-driven,
so a new scenario file joins by itself); :data:`SUPPLEMENTARY_SCENARIOS` are the study's other runs.
:func:`run_scenario` writes a run as ``flexarm run`` does, on the output grid :data:`REPRODUCE_OUTPUT_STEP`, or
reuses the run already in its folder when :func:`cache_status` says its ``run.json`` records the same full
configuration, flexarm version and model fingerprint (:func:`flexarm.provenance.model_fingerprint`).
:class:`Study` is what every report provider (:mod:`flexarm.reporting.providers`) is given.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..version import __version__
from ..analysis.findings import FINDINGS_OUTPUT_STEP
from ..provenance import model_fingerprint
from ..fileio import file_digest
from ..input_files import read_text
from ..results import MAX_RECORD_BYTES, SimulationResult

__all__ = ["REPRODUCE_OUTPUT_STEP", "SUPPLEMENTARY_SCENARIOS", "Study", "ScenarioRun", "report_scenarios",
           "cache_status", "run_scenario"]

REPRODUCE_OUTPUT_STEP = FINDINGS_OUTPUT_STEP
"""Output grid of every reproduce run, s (the report printed every 0.05 s)."""


def report_scenarios() -> list[str]:
    """Bundled scenarios whose ``[report]`` table names report figures, ordered by their first figure."""
    from ..scenarios import list_scenarios, load_scenario

    found = []
    for name in list_scenarios():
        figures = load_scenario(name).report.figures
        if figures:
            found.append((min(figures.values()), name))
    return [name for _, name in sorted(found)]


SUPPLEMENTARY_SCENARIOS = ("soft-gear", "base-case1", "base-physical")
"""Runs of the study that reproduce no report figure but explain one (the soft run integrated as the report
did, which shows where Figure 26's growth comes from; errata C15) or extend the report (the base run with both
beams flexible, case 1, which the report derives but does not run; the base run on the physical model)."""


@dataclass
class ScenarioRun:
    """One scenario of the study: its configuration, result, output folder and whether it was reused."""

    name: str
    config: object
    result: SimulationResult
    out_dir: Path
    figure_paths: list[Path]
    reused: bool
    cache_note: str
    wall_time_s: float


@dataclass
class Study:
    """Everything a report provider may use.

    Attributes
    ----------
    runs : dict[str, ScenarioRun]
        By scenario name, in report order.
    out_dir : Path
        The study folder (``DIR``).
    t_end : float or None
        The shortened horizon (s) if ``--t-end`` was given, else None (each scenario's own, 10 s).
    output_step : float
        Output grid of the runs, s.
    outcomes : list
        Findings outcomes (:class:`flexarm.analysis.findings.Outcome`), filled by the findings provider.
    notes : list of str
        Warnings collected while building the report (failed providers, ...).
    fingerprint : str
        :func:`~flexarm.provenance.model_fingerprint` of the code that made (or was checked to have made) the runs.
    """

    runs: dict
    out_dir: Path
    t_end: float | None
    output_step: float
    outcomes: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    fingerprint: str = ""

    @property
    def results(self) -> dict:
        """Scenario name -> :class:`~flexarm.results.SimulationResult`."""
        return {name: run.result for name, run in self.runs.items()}

    @property
    def configs(self) -> dict:
        """Scenario name -> :class:`~flexarm.parameters.RunConfig`."""
        return {name: run.config for name, run in self.runs.items()}


def cache_status(config, out_dir, fingerprint: str | None = None) -> tuple[bool, str]:
    """Whether the run recorded in ``out_dir`` can stand for a run of ``config``: ``(reusable, reason)``.

    Reusable only if ``run.json`` exists, says "completed", and records the same full configuration, the same
    flexarm version and the same :func:`~flexarm.provenance.model_fingerprint`, and every file it lists still exists
    with the SHA-256 it recorded (``files.sha256``; a folder written before the digests: existence only): a
    ``timeseries.csv`` edited by hand, or a figure another command wrote in its place, is not "the run".
    """
    out_dir = Path(out_dir)
    fingerprint = fingerprint or model_fingerprint()
    record_path = out_dir / "run.json"
    if not record_path.exists():
        return False, "no previous run"
    try:  # a regular file within the limit (a pipe or device is unreadable, not waited on)
        record = json.loads(read_text(record_path, "run record", MAX_RECORD_BYTES))
    except (OSError, ValueError):
        return False, "previous run.json unreadable"
    if record.get("status") != "completed":
        return False, f"previous run {record.get('status', 'unknown')}"
    if record.get("config") != json.loads(json.dumps(config.to_dict())):
        return False, "configuration changed"
    if record.get("versions", {}).get("flexarm") != __version__:
        return False, f"flexarm version changed ({record.get('versions', {}).get('flexarm')} -> {__version__})"
    if record.get("model_fingerprint") != fingerprint:
        return False, "model code changed"
    files = record.get("files", {})
    needed = [files.get("timeseries", "timeseries.csv")] + list(files.get("figures", []))
    missing = [f for f in needed if not (out_dir / f).exists()]
    if missing:
        return False, f"output files missing ({', '.join(missing[:3])})"
    digests = files.get("sha256")
    if isinstance(digests, dict):
        changed = [f for f in needed if f in digests and file_digest(out_dir / f) != digests[f]]
        if changed:
            return False, f"output files changed since the run ({', '.join(changed[:3])})"
    return True, f"inputs match (configuration, flexarm {__version__}, model {fingerprint[:12]})"


def run_scenario(name: str, out_dir, overrides=(), force: bool = False, label: str = "",
                 stream=None, show_progress: bool = True, fingerprint: str | None = None, *,
                 out_name: str = "out_dir", force_name: str = "force=True") -> ScenarioRun:
    """Run (or reuse) one scenario into ``out_dir`` as ``flexarm run`` writes it.

    Parameters
    ----------
    name : str
        Bundled scenario name or TOML path.
    out_dir : path-like
        Its output folder.
    overrides : sequence of str
        ``--set`` overrides (e.g. the output grid).
    force : bool
        Rerun even if the cached run matches.
    label : str
        Prefix of the progress line (e.g. ``"[2/5]"``).
    stream : file-like, optional
        Progress output (default standard error).
    show_progress : bool
        False silences the progress display (the cache decision is still printed).
    fingerprint : str, optional
        :func:`~flexarm.provenance.model_fingerprint`, if already computed.
    out_name : str
        How the caller gave the folder, for the messages (:func:`flexarm.reporting.summary.inspect_run_folder`):
        ``out_dir`` by default; ``flexarm reproduce`` passes ``"--out"``.
    force_name : str
        How the caller asked for the rerun, for the progress line of a forced one (``running: force=True``, by
        default); ``flexarm reproduce`` passes ``"--force"``.
    """
    from ..runner import run_with_progress
    from ..scenarios import load_scenario
    from .summary import write_run_outputs

    stream = stream if stream is not None else sys.stderr
    out_dir = Path(out_dir)
    config = load_scenario(name, list(overrides))
    fingerprint = fingerprint or model_fingerprint()
    reusable, reason = cache_status(config, out_dir, fingerprint)
    head = f"{label} {config.name}".strip()
    if reusable and not force:
        result = SimulationResult.load(out_dir)
        record = json.loads(read_text(out_dir / "run.json", "run record", MAX_RECORD_BYTES))
        figures = [out_dir / f for f in record.get("files", {}).get("figures", [])]
        note = f"reused cached result: {reason}"
        print(f"{head}: {note}", file=stream, flush=True)
        return ScenarioRun(config.name, config, result, out_dir, figures, True, note, 0.0)
    why = force_name if force else reason
    start = time.perf_counter()
    if show_progress:
        print(f"{head}: running: {why}", file=stream, flush=True)
    result = run_with_progress(config, stream=stream, enabled=show_progress, label=head, delay=0.0)
    # one folder, written as a whole; run.json (last) holds the fingerprint the cache compares
    paths = write_run_outputs(result, config, out_dir, extra={"model_fingerprint": fingerprint}, out_name=out_name)
    wall = time.perf_counter() - start
    if not show_progress:
        print(f"{head}: ran ({why}), {result.status}, {wall:.1f} s", file=stream, flush=True)
    return ScenarioRun(config.name, config, result, out_dir, list(paths["figures"]), False,
                       f"ran ({why})", wall)
