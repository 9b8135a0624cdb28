"""``flexarm view``: one self-contained HTML file to watch and scrub through runs of the arm, offline.

    from flexarm.viz.html_viewer import write_viewer
    write_viewer(["results/base", "results/fast"], "results/compare.html")

The page (``viewer.html``, ``viewer.css``, ``viewer.js`` beside this module, inlined) draws the arm in 3D on a
canvas with a small vanilla-JavaScript renderer (no library, no network: a Content-Security-Policy forbids
any request), with play/pause, a time scrubber, playback speed, the deflection scale (automatic or chosen),
several runs overlaid or side by side, and plots of chosen signals whose cursor follows the animation.

The data are embedded as JSON: per run its lengths, the deflection at fixed drawn stations along both
beams as tables linear in the flexible coordinates (:meth:`~flexarm.viz.geometry.ArmGeometry.
deflection_table`, read off the run's structural model, case 1 or case 2: so the page computes no shape
function of its own), the goal (the undeflected tip at the reference's final value) and, for a reference that
moves (a profile or a shaped step), the undeflected tip at the reference at every sample, the sample times
(float64) and the coordinates and signals (float32, base64: about 5.3 characters a value; a 10 s run sampled
every 2 ms is about 0.4 MB).  ``window.flexarm`` in the page
exposes the time, the controls and the projection of a 3D point to pixels (used by the browser tests).
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import re
from collections.abc import Mapping
from importlib import resources
from pathlib import Path

import numpy as np

from ..version import __version__
from ..errors import ParameterError, closest_name
from ..fileio import atomic_write_text, check_replaceable, file_starts_with_mark
from ..labels import describe, text_label
from .geometry import ArmGeometry

__all__ = ["viewer_html", "write_viewer", "viewer_payload", "script_json", "assets_fingerprint", "ASSETS",
           "DEFAULT_SIGNALS", "SHOWN_SIGNALS"]

#: The page's template, style sheet and script (package data beside this module): :func:`viewer_html` pastes
#: them into every page, so a page depends on them as much as on the code.
ASSETS = ("viewer.html", "viewer.css", "viewer.js")

#: Signals the page can plot (besides every coordinate of the arm), when the run has them.
DEFAULT_SIGNALS = ("tip_V", "tip_W", "F_c", "T_c_theta", "T_c_phi", "energy_total")
#: Signals plotted when the page opens.
SHOWN_SIGNALS = ("r", "theta", "phi", "tip_V", "tip_W")
#: Initial camera: azimuth (yaw) and elevation (pitch) of the eye around the scene, rad.
CAMERA = {"yaw": 1.05, "pitch": 0.42}


def _b64(values, dtype) -> str:
    return base64.b64encode(np.ascontiguousarray(values, dtype=dtype).tobytes()).decode("ascii")


def _run_payload(g: ArmGeometry, columns: list[str]) -> dict:
    res = g.result
    names = list(res.metadata["coordinates"])
    table = g.deflection_table()
    goal = g.goal_position()
    moving = g.reference_tip_path() if g.reference_moves() else None
    return {
        "name": g.name, "description": g.description, "status": res.status, "message": res.message,
        "case": g.case, "L1": g.L1, "L2": g.L2,
        "stations": {"x0": table["x0"].tolist(), "x1": table["x1"].tolist(), "beam1": table["beam1"],
                     "beam2": table["beam2"]},
        "A": table["A"].tolist(), "B": table["B"].tolist(),
        "coordinates": names, "goal_tip": goal.tolist() if goal is not None else None,
        "reference_tip": _b64(moving, "<f4") if moving is not None else None,
        "auto_scale": g.auto_scale(),
        "bounds": [b.tolist() for b in g.bounds(g.auto_scale())],
        "t": _b64(g.t, "<f8"),
        "columns": {c: _b64(res.data[c], "<f4") for c in columns if c in res.data},
    }


def viewer_payload(geometries: list[ArmGeometry], signals=None, *, signals_name: str = "signals") -> dict:
    """The JSON the page reads: the runs, the plottable signals (label and unit) and the initial state.

    ``signals`` (column names) are added to the plottable ones (every coordinate and :data:`DEFAULT_SIGNALS`);
    an unknown one is a :class:`ParameterError` naming the columns there are, and ``signals`` as the caller
    gave it: ``signals_name``, the keyword (``signals 'nope': no such column``) or ``flexarm view``'s option
    (``--signal nope: no such column``).
    """
    available = {c for g in geometries for c in g.result.data if c != "t"}
    extra = list(signals or [])
    unknown = [s for s in extra if s not in available]
    if unknown:
        option = signals_name.startswith("--")  # (an option's value as typed; a keyword's a repr)
        shown = ", ".join(s if option and s.strip() == s and s else repr(s) for s in unknown)  # ("--signal : ...")
        close = closest_name(unknown[0], sorted(available)) if len(unknown) == 1 else None
        hint = f" (did you mean {close!r}?)" if close else ""
        raise ParameterError(f"{signals_name} {shown}: no such column{hint}; the runs have: "
                             f"{', '.join(sorted(available))}")
    wanted = []
    for g in geometries:
        wanted += list(g.result.metadata["coordinates"])
    wanted += [s for s in DEFAULT_SIGNALS if s in available] + extra
    columns = list(dict.fromkeys(wanted))
    units = {}
    for g in geometries:
        units.update({c: g.result.units.get(c, "") for c in columns if c in g.result.data})
    plottable = {c: {"label": text_label(c, units[c]), "unit": units[c], "description": describe(c, units[c])}
                 for c in columns if c in units}
    shown = [c for c in SHOWN_SIGNALS if c in plottable] + [c for c in extra if c not in SHOWN_SIGNALS]
    return {"flexarm": __version__, "runs": [_run_payload(g, columns) for g in geometries],
            "signals": plottable, "shown": shown, "camera": CAMERA}


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


def assets_fingerprint() -> str:
    """SHA-256 over the viewer's assets (:data:`ASSETS`), which :func:`~flexarm.provenance.code_fingerprint` omits.

    Returns
    -------
    str
        Hex digest of each asset's name and text, in the order of :data:`ASSETS`: it changes when any of them does,
        so a cached page (the report's viewers section) is redrawn.
    """
    digest = hashlib.sha256()
    for name in ASSETS:
        digest.update(name.encode())
        digest.update(_asset(name).encode("utf-8"))
    return digest.hexdigest()


def viewer_html(geometries: list[ArmGeometry], title: str | None = None, signals=None, *,
                signals_name: str = "signals") -> str:
    """The whole page for ``geometries`` (:class:`ArmGeometry`, one per run) as a string (``signals``,
    ``signals_name``: :func:`viewer_payload`)."""
    if not geometries:
        raise ParameterError("flexarm view: give at least one run folder")
    payload = viewer_payload(geometries, signals, signals_name=signals_name)
    title = title or "flexarm: " + " vs ".join(g.name for g in geometries)
    data = script_json(payload)
    footer = (f"flexarm {html.escape(__version__)} viewer. Runs: "
              + "; ".join(html.escape(f"{g.name} ({len(g.t)} samples, t = {g.t[0]:g} … {g.t[-1]:g} s, "
                                      f"{g.result.status})") for g in geometries)
              + ". Lengths in m, angles in rad, time in s.")
    parts = {"STYLE": _asset("viewer.css"), "SCRIPT": _asset("viewer.js"), "FOOTER": footer,
             "TITLE": html.escape(title), "DATA": data}
    # one pass: a placeholder inside a substituted text (a description reading "{{SCRIPT}}") stays text
    return re.sub(r"\{\{(STYLE|SCRIPT|FOOTER|TITLE|DATA)\}\}", lambda m: parts[m.group(1)], _asset("viewer.html"))


def script_json(payload) -> str:
    """``payload`` as JSON that is safe inside an HTML ``<script>`` element, whatever its strings hold.

    The HTML parser ends a script element at ``</script`` and, after ``<!--``, a ``<script`` opens a nested
    state in which even ``</script>`` no longer ends it (the page's own code would be swallowed into the data
    block: a description reading ``<!--<script>`` blanked the viewer).  Every ``<``, ``>`` and ``&`` is
    therefore written as its JSON escape (``\\u003c`` …), which is the same string to ``JSON.parse`` and
    leaves no such sequence in the page, in any letter case; non-ASCII characters are escaped too
    (``ensure_ascii``), U+2028 and U+2029 included."""
    text = json.dumps(payload, separators=(",", ":"), allow_nan=False, ensure_ascii=True)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


#: The mark of a page :func:`write_viewer` wrote (in its head: what it may replace).
VIEWER_MARK = b'<meta name="generator" content="flexarm viewer">'


def is_flexarm_viewer(path) -> bool:
    """Whether the file ``path`` is a viewer page flexarm wrote (its head carries :data:`VIEWER_MARK`)."""
    return file_starts_with_mark(path, VIEWER_MARK, 4096)


def write_viewer(run_dirs, out, title: str | None = None, signals=None, *,
                 names: Mapping[str, str] | None = None) -> Path:
    """Write the viewer of the runs in ``run_dirs`` (folders written by ``flexarm run``) to ``out``, atomically.

    Parameters
    ----------
    run_dirs : sequence of path-like
        The run folders, one run each.
    out : path-like
        The page to write: a new file, or a viewer page flexarm wrote (never a file of the user's or a link).
    title : str, optional
        The page's title (default: the runs' names).
    signals : sequence of str, optional
        More result columns to offer as plots (:func:`viewer_payload`).
    names : mapping, optional
        How the caller gave ``out`` and ``signals``, for the messages: the keywords by default (``out
        'page.html' is a symbolic link``, ``signals 'nope': no such column``); ``flexarm view`` passes its
        options (``{"out": "--out", "signals": "--signal"}``).

    Returns
    -------
    Path
        The page written.

    Raises
    ------
    ParameterError
        For a folder that is not a run, a run of the two-mass model, or an unknown signal.
    """
    called = dict(names or {})
    out = check_replaceable(out, called.get("out", "out"), is_flexarm_viewer, "a viewer page")  # (never a user's)
    geometries = [ArmGeometry.from_run(d) for d in run_dirs]
    atomic_write_text(out, viewer_html(geometries, title, signals, signals_name=called.get("signals", "signals")))
    return out
