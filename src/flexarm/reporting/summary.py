"""Writing a run's outputs (data, figures, run record) as one folder, and its short text summary.

A run folder is written as a whole (:func:`flexarm.fileio.staged_folder`): everything goes into a fresh
temporary sibling folder, ``run.json`` last, and that folder then takes the place of the old one in one
step, so a folder never mixes two runs, and a crash or Ctrl-C leaves the previous run intact.
"""

from __future__ import annotations

import json
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path

from ..fileio import atomic_write_text, file_digest, folder_lock, staged_folder
from ..json_values import jsonable

#: The sample files and the viewer page: names a run writes whatever its configuration.
DATA_FILES = ("timeseries.csv", "timeseries.nc")
#: Names of the figures a run draws (``fig12_r.png``, ``theta.png``, ``overview.png``): a listing of an old
#: ``run.json`` without digests is trusted for these names only.
FIGURE_NAME = re.compile(r"(?:fig\d{2}_)?[A-Za-z][A-Za-z0-9_]*\.png")
#: Files other flexarm commands write into a run folder by default (``flexarm animate``, ``flexarm view``):
#: a new run keeps them (they show the earlier run) and says so.
OTHER_COMMANDS = {"animation.mp4": "flexarm animate", "animation.gif": "flexarm animate",
                  "viewer.html": "flexarm view"}
#: Longest title text taken from a name, caption or description (longer text is shortened with "…").
TITLE_LENGTH = 120


def figure_text(text: str, limit: int = TITLE_LENGTH) -> str:
    """User text as Matplotlib shows it literally: ``$`` escaped (no mathtext), shortened to ``limit``."""
    text = " ".join(str(text).split())
    if len(text) > limit:
        text = text[: limit - 1].rstrip() + "…"
    return text.replace("$", r"\$")


@dataclass
class RunFolder:
    """What an existing output folder holds, seen by the run about to replace it.

    Attributes
    ----------
    path : pathlib.Path
    record : dict or None
        Its ``run.json`` (None: no earlier run).
    owned : set of str
        Entries flexarm can prove the earlier run wrote: ``run.json``, and the files ``run.json`` lists with a
        SHA-256 that the file still has (folders of flexarm before the digests: the listed sample files,
        viewer and figures, by their names).  Only these are replaced; everything else is kept.
    kept : list of str
        The other entries (the user's files, other commands' outputs, changed files): carried over.
    """

    path: Path
    record: dict | None = None
    owned: set = field(default_factory=set)
    kept: list = field(default_factory=list)

    def notes(self, config=None) -> list[str]:
        """What the summary says about the kept entries: another command's output shows the earlier run
        (unless the configuration is unchanged), a file of the run's own name was changed since."""
        if not self.kept:
            return []
        same = (config is not None and isinstance(self.record, dict)
                and self.record.get("config") == jsonable(config.to_dict()))
        listed = _listed(self.record)
        out = []
        for name in self.kept:
            # a viewer page is said to be flexarm view's only if it is one (a page of the user's of that name is not)
            if name in OTHER_COMMANDS and (name != "viewer.html" or _replaceable(self.path / name)):
                out.append(f"{name} (written by {OTHER_COMMANDS[name]}"
                           + ("; the configuration is unchanged)" if same else
                              f" from the earlier run, which it shows: {OTHER_COMMANDS[name]} {self.path} redraws it)"))
            elif name in listed:
                out.append(f"{name} (not as the earlier run wrote it)")
            else:
                out.append(f"{name} (not written by flexarm run)")
        return out


def _listed(record) -> set[str]:
    files = record.get("files") if isinstance(record, dict) else None
    if not isinstance(files, dict):
        return set()
    names = set()
    for key, value in files.items():
        if key == "sha256":
            continue
        for name in value if isinstance(value, list) else [value]:
            if isinstance(name, str):
                names.add(name)
    return names


def _regular_file(path: Path) -> bool:
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def inspect_run_folder(out_dir, writes=(), *, out_name: str = "out_dir") -> RunFolder:
    """What :func:`write_run_outputs` into ``out_dir`` would replace and keep (:class:`RunFolder`).

    ``writes``: file names the new run is sure to write (its sample files, ``viewer.html``): one that is in
    the folder but not flexarm's (a file of the user's, or a run's file changed since) is refused rather
    than overwritten.  A missing or empty folder gives an empty :class:`RunFolder`.  ``out_name``: how the
    caller gave ``out_dir``, for the messages: the keyword by default (``out_dir 'x' holds files ...``);
    ``flexarm run`` and ``reproduce`` pass their option (``--out 'x' holds files ...``).

    Raises
    ------
    flexarm.errors.ParameterError
        If the folder holds files but is not a run folder (no ``run.json`` of flexarm's): a run never
        replaces a folder of other files; or if it holds a file of a name in ``writes`` that flexarm cannot
        prove it wrote.
    """
    from ..errors import ParameterError
    from ..input_files import read_text
    from ..results import MAX_RECORD_BYTES

    out_dir = Path(out_dir)
    folder = RunFolder(out_dir)
    if not out_dir.is_dir():
        return folder
    entries = sorted(e.name for e in out_dir.iterdir() if not (e.name.startswith(".") and e.name.endswith(".tmp")))
    if not entries:
        return folder
    record = None
    if _regular_file(out_dir / "run.json"):
        try:
            record = json.loads(read_text(out_dir / "run.json", "run record", MAX_RECORD_BYTES))  # bounded
        except (OSError, ValueError):  # (a ParameterError too: a pipe, a device, too large)
            pass
    if not isinstance(record, dict) or "flexarm_run" not in record:
        shown = ", ".join(repr(e) for e in entries[:3]) + (", …" if len(entries) > 3 else "")
        raise ParameterError(f"{out_name} {str(out_dir)!r} holds files that are not a flexarm run ({shown}): give a "
                             "new or empty folder, or the folder of an earlier run")
    folder.record = record
    files = record.get("files") if isinstance(record.get("files"), dict) else {}
    digests = files.get("sha256")
    owned = {"run.json"}
    if isinstance(digests, dict):
        for name, digest in digests.items():
            if (isinstance(name, str) and name in entries and _regular_file(out_dir / name)
                    and isinstance(digest, str) and file_digest(out_dir / name) == digest):
                owned.add(name)
    else:  # written before the digests: its listing, for the names a run writes
        owned |= {name for name in _listed(record) if name in entries and _regular_file(out_dir / name)
                  and (name in DATA_FILES or name == "viewer.html" or FIGURE_NAME.fullmatch(name))}
    folder.owned = owned
    folder.kept = [e for e in entries if e not in owned]
    refused = [name for name in writes if name in folder.kept and not _replaceable(out_dir / name)]
    if refused:
        raise ParameterError(
            f"{out_name} {str(out_dir)!r}: {', '.join(repr(n) for n in refused)} there is not a file flexarm can "
            f"tell it wrote (yours, or changed since the earlier run): a new run would overwrite it; move it away or "
            f"choose another {out_name}")
    return folder


def _replaceable(path: Path) -> bool:
    """A kept file that a run may still overwrite: a viewer page of ``flexarm view`` (recognised by its footer)."""
    if path.name != "viewer.html" or not _regular_file(path):
        return False
    try:
        with open(path, "rb") as fh:
            text = fh.read()
    except OSError:
        return False
    return text.startswith(b"<!DOCTYPE html>") and re.search(rb"flexarm [^ <]+ viewer\. Runs: ", text) is not None


def run_folder_entries(out_dir, writes=()) -> list[str]:
    """Entries of an existing output folder that a new run keeps (:func:`inspect_run_folder`'s ``kept``)."""
    return inspect_run_folder(out_dir, writes).kept


def run_writes(formats=("csv",), viewer: bool = False) -> tuple:
    """The file names a run is sure to write (besides ``run.json`` and its figures)."""
    from ..results import TIMESERIES_FILES

    return tuple(TIMESERIES_FILES[f] for f in formats) + (("viewer.html",) if viewer else ())


def write_run_outputs(result, config, out_dir, figures: bool = True, extra: dict | None = None,
                      formats=("csv",), viewer: bool = False, on_swapped=None, *, out_name: str = "out_dir") -> dict:
    """Write the samples, the figures, then ``run.json`` into ``out_dir``, as one folder.

    Parameters
    ----------
    result : flexarm.results.SimulationResult
    config : flexarm.parameters.RunConfig
    out_dir : path-like
        The run folder; an earlier run there is replaced as a whole: the files it can prove the earlier run
        wrote (:func:`inspect_run_folder`) are replaced, every other entry (the user's files, the video of
        ``flexarm animate``) is kept.  A figure whose name a kept file has is not drawn (the summary says so).
    figures : bool
        Draw the PNG figures.
    extra : dict, optional
        More entries for ``run.json`` (e.g. the scenario and the overrides).
    formats : sequence of {"csv", "netcdf"}
        Sample files (``timeseries.csv``, ``timeseries.nc``; :func:`flexarm.results.write_timeseries`).
    viewer : bool
        Also write ``viewer.html``, the interactive 3D viewer (:mod:`flexarm.viz.html_viewer`).
    on_swapped : callable, optional
        Called as soon as the new folder is in place (with Ctrl-C held back until it returns).
    out_name : str
        How the caller gave ``out_dir``, for the messages (:func:`inspect_run_folder`): the keyword by default;
        ``flexarm run`` passes ``"--out"``.

    Returns
    -------
    dict
        The written paths inside ``out_dir``: ``timeseries`` (the first sample file), ``data`` (every sample
        file), ``run``, ``figures`` (list), with ``viewer`` the ``viewer``; ``kept``, what the summary says
        about the entries kept from before (list of str).
    """
    from ..results import write_timeseries

    out_dir = Path(out_dir)
    names: dict = {"figures": []}
    with folder_lock(out_dir, what=out_name):
        before = inspect_run_folder(out_dir, run_writes(formats, viewer), out_name=out_name)
        notes = before.notes(config)
        with staged_folder(out_dir, keep=before.kept, on_swapped=on_swapped, what=out_name) as stage:
            data = write_timeseries(result, stage, formats)
            names["timeseries"], names["data"] = data["timeseries"].name, [p.name for p in data["data"]]
            if figures:
                from ..presentation.figures import coordinate_figures, overview_figure

                caption = figure_text(config.report.caption or config.name)
                drawn = coordinate_figures(result, stage, config.report.figures, caption)
                title = figure_text(f"{config.name}: {config.description}" if config.description else config.name)
                drawn.append(overview_figure(result, stage / "overview.png", title))
                for p in [p for p in drawn if p.name in before.kept]:  # the kept file wins; it was said
                    p.unlink()
                    notes.append(f"the run's figure {p.name} was not drawn: a kept file has its name")
                names["figures"] = [p.name for p in drawn if p.exists()]
            files = {"timeseries": names["timeseries"], "data": names["data"], "figures": names["figures"]}
            if viewer:
                from ..viz.geometry import ArmGeometry
                from ..viz.html_viewer import viewer_html

                if "viewer.html" in before.kept:  # a page of flexarm view (inspect_run_folder refuses others)
                    before.kept.remove("viewer.html")
                    notes = [n for n in notes if not n.startswith("viewer.html ")]
                    notes.append("viewer.html of flexarm view replaced by this run's")
                atomic_write_text(stage / "viewer.html", viewer_html([ArmGeometry.from_result(result, config.name)]))
                files["viewer"] = "viewer.html"
            written = [*names["data"], *names["figures"]] + (["viewer.html"] if viewer else [])
            files["sha256"] = {name: file_digest(stage / name) for name in written}
            result.write_record(stage / "run.json", {**(extra or {}), "files": files})
    paths = {"timeseries": out_dir / names["timeseries"], "data": [out_dir / n for n in names["data"]],
             "run": out_dir / "run.json", "figures": [out_dir / f for f in names["figures"]], "kept": notes}
    if viewer:
        paths["viewer"] = out_dir / "viewer.html"
    return paths


def _stop_after_last_sample(result, t_last: float):
    """The event that stopped ``result`` (its kind the solver's ``stop_reason``, with the state there) if it lies
    after the last output sample ``t_last`` (s); else None (a completed run, or a stop on a sample)."""
    if result.ok:
        return None
    reason = result.solver_stats.get("stop_reason")
    coords = result.metadata.get("coordinates", [])
    for event in reversed(result.events):
        if (event.get("kind") == reason and event.get("state") is not None and coords
                and len(event["state"]) >= min(3, len(coords)) and float(event.get("time", t_last)) > t_last):
            return event
    return None


def summary_text(result, paths: dict | None = None, changes: dict | None = None) -> str:
    """A few lines: status, the changed parameters, the model's validity (:func:`flexarm.validity.record.validity_lines`:
    deflection, geometry excursions, end-stop contacts, friction events — before any final value), final rigid
    coordinates, peak flexible coordinates, warnings, solver statistics."""
    import numpy as np

    from ..validity.record import validity_lines

    lines = [f"status: {result.status} ({result.message})"]
    if changes:
        lines.append("changed from the scenario: " + ", ".join(f"{k} = {_show(new)} (was {_show(old)})"
                                                              for k, (old, new) in changes.items()))
    lines.extend(validity_lines(result))
    coords = result.metadata.get("coordinates", [])
    if len(result.t):
        fin = result.final()
        stop = _stop_after_last_sample(result, fin["t"])
        lines.append(f"final values at t = {fin['t']:.4g} s" + (":" if stop is None else " (the last output sample):"))
        lines.append("  " + "  ".join(f"{c} = {fin[c]:.6g} {result.units[c]}" for c in coords[:3]))
        if stop is not None:
            # a run that stopped between two output samples: its last sample is not where the arm went (a
            # failure 14 ms into a run sampled every 50 ms showed the start as its final values)
            lines.append(f"the run stopped between output samples, at t = {float(stop['time']):.6g} s, where:")
            lines.append("  " + "  ".join(f"{c} = {float(stop['state'][i]):.6g} {result.units[c]}"
                                          for i, c in enumerate(coords[:3])))
        flex = coords[3:]
        if flex:
            # the peaks are those of the output samples, not bounds: between samples the vibration may reach
            # further (the fast run's tip W, 48.7 mm sampled every 0.05 s, reaches 50.7 mm)
            t = np.asarray(result.t)
            every = f", every {float(np.median(np.diff(t))):.3g} s" if len(t) > 1 else ""
            lines.append(f"peak |deflection| on the output samples{every} (modal coordinates; a shorter "
                         "solver.output_step resolves the vibration's peaks):")
            lines.append("  " + "  ".join(f"{c} = {np.max(np.abs(result[c])):.3e} m" for c in flex))
            lines.append(f"  tip: largest |V| {np.max(np.abs(result['tip_V'])):.3e} m, |W| "
                         f"{np.max(np.abs(result['tip_W'])):.3e} m")
    for w in result.warnings:
        lines.append(f"warning: {w}")
    s = result.solver_stats
    lines.append(
        f"solver {s.get('method')}: {s.get('steps')} steps, {s.get('rhs_evaluations')} RHS evaluations, "
        f"{s.get('jacobian_evaluations')} Jacobian evaluations, {s.get('wall_time_s', 0):.3f} s wall time"
        + (f", {s['backend']} path" if s.get("backend") else "")
        + (f" ({s['fallback_reason']})" if s.get("fallback_reason") else "")
        + (f"; solver.method = 'auto' chose {s['method_choice']['method']} ({s['method_choice']['rule']}: "
           f"{s['method_choice']['why']})" if s.get("method_choice") else "")
    )
    if paths:
        data = ", ".join(str(p) for p in paths.get("data", [paths["timeseries"]]))
        viewer = f", {paths['viewer']}" if paths.get("viewer") else ""
        count = len(paths["figures"])
        figures = {0: "no figures", 1: "1 figure"}.get(count, f"{count} figures")
        lines.append(f"wrote {data}, {paths['run']}{viewer} and {figures}")
        if paths.get("kept"):
            lines.append("kept from before: " + "; ".join(paths["kept"]))
    return "\n".join(lines)


def _show(value) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, str):
        return repr(value)
    return json.dumps(value) if isinstance(value, (list, dict)) else str(value)
