"""The section cache of ``flexarm reproduce``: the slow analyses' sections kept as JSON between calls.

:class:`SectionCache` keeps the sections of the providers named in :data:`CACHED_SECTIONS` in
``DIR/.cache/sections/<provider>.json`` (a :class:`flexarm.records.JsonRecords`), each a
:class:`~flexarm.presentation.section.Section` tree written as plain JSON and read back as the same tree.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Callable

from ..version import __version__
from ..analysis.findings import Outcome
from ..fileio import file_digest
from ..provenance import code_fingerprint
from ..records import MISSING, JsonRecords, input_key
from ..scenarios import list_scenarios, scenario_path
from ..presentation.section import Figure, Page, Section, Table
from ..viz.html_viewer import assets_fingerprint

__all__ = ["CACHED_SECTIONS", "SectionCache"]

#: Providers whose sections take seconds to compute and depend only on the study's configurations and the
#: code: cached like the runs, in DIR/.cache/sections/.  The findings and the case-1 comparison read runs,
#: but a run is itself a function of its configuration and the code (the key holds both), so they are
#: cached too (they were 3.3 s and 10 s of the 13 s of a `reproduce` with nothing changed).  So are the
#: viewers and the physical-model comparison: both draw only the study's own runs (the physical one its
#: ``base`` and ``base-physical``), and the viewers' pages also paste in the viewer's HTML/CSS/JS assets,
#: which are not Python and so not in the code fingerprint: their digest is in that section's key
#: (:data:`_EXTRA_INPUTS`).
CACHED_SECTIONS = ("two_mass_provider", "design_provider", "equilibrium_provider", "frequencies_provider",
                   "stability_provider", "tradeoff_provider", "validation_provider", "findings_provider",
                   "case1_provider", "viewers_provider", "physical_provider")

#: Provider name -> what its section depends on besides the inputs every key holds (found when the key is).
_EXTRA_INPUTS: dict[str, Callable[[], dict]] = {"viewers_provider": lambda: {"viewer_assets": assets_fingerprint()}}


def _bundled_scenarios() -> dict[str, str]:
    """Bundled scenario name -> SHA-256 of its TOML file.

    Some analyses load a scenario of their own, not only the study's runs (the trade-off's ``fast``, case 1's
    ``base`` and ``base-case1``, the stability map's ``base-g0`` and the two-mass section's ``two-mass`` when
    the study has no such run: ``--only``), and TOML is not in the code fingerprint: the files are in every key.
    """
    return {n: hashlib.sha256(scenario_path(n).read_bytes()).hexdigest() for n in list_scenarios()}


def _section_json(section) -> dict:
    return {"title": section.title, "paragraphs": list(section.paragraphs),
            "tables": [{"caption": t.caption, "header": list(t.header), "rows": [list(r) for r in t.rows],
                        "number": t.number} for t in section.tables],
            "figures": [{"path": str(f.path), "number": f.number, "caption": f.caption} for f in section.figures],
            "pages": [{"path": str(p.path), "href": p.href, "caption": p.caption, "embed": p.embed}
                      for p in getattr(section, "pages", [])],
            "subsections": [_section_json(s) for s in section.subsections], "anchor": section.anchor}


def _section_from_json(data) -> Section:
    return Section(title=data["title"], paragraphs=list(data["paragraphs"]),
                   tables=[Table(t["caption"], t["header"], t["rows"], t.get("number", "")) for t in data["tables"]],
                   figures=[Figure(Path(f["path"]), f["number"], f["caption"]) for f in data["figures"]],
                   pages=[Page(Path(p["path"]), p["href"], p["caption"], p["embed"]) for p in data.get("pages", [])],
                   subsections=[_section_from_json(s) for s in data["subsections"]], anchor=data.get("anchor", ""))


def _figure_paths(data) -> list[str]:
    """Every file a cached section shows (figures and pages): each must still hold what was drawn for the cache
    to be used (:func:`_file_digests`)."""
    return ([f["path"] for f in data["figures"]] + [p["path"] for p in data.get("pages", [])]
            + [p for s in data["subsections"] for p in _figure_paths(s)])


def _file_digests(items) -> dict[str, str | None]:
    """Path -> SHA-256 of the file's bytes (None when it does not exist) of every file the sections ``items``
    (their JSON) show.

    A section is reused only when each of its files still has the digest it had when the section was made: a
    figure that was deleted, replaced by another command's file of the same name or edited by hand is drawn
    again, not shown beside a text that describes something else.
    """
    out: dict[str, str | None] = {}
    for path in (p for d in items for p in _figure_paths(d)):
        try:
            out[path] = file_digest(path)
        except OSError:
            out[path] = None
    return out


class SectionCache:
    """Sections of :data:`CACHED_SECTIONS` kept in ``DIR/.cache/sections/<provider>.json``.

    A cached section is reused only when its key matches: the provider's name, every run's full
    configuration, the horizon and output grid of the study, the flexarm version, the model fingerprint,
    :func:`~flexarm.provenance.code_fingerprint` (so a code change recomputes it) and the bundled scenario
    files (:func:`_bundled_scenarios`), and what else that
    provider's section depends on (:data:`_EXTRA_INPUTS`: the viewer's assets); and every figure and page it
    shows still exists with the bytes it had when the section was made (:func:`_file_digests`).
    """

    MISSING = MISSING

    def __init__(self, out_dir, study):
        self.records = JsonRecords(Path(out_dir) / ".cache" / "sections")
        self.dir = self.records.dir
        self.study = study
        self._inputs = None
        self.reused: list[str] = []
        self.computed: list[str] = []

    def _key(self, name: str) -> str:
        if self._inputs is None:
            self._inputs = {"configs": {n: c.to_dict() for n, c in self.study.configs.items()},
                            "t_end": self.study.t_end, "output_step": self.study.output_step,
                            "version": __version__, "model": self.study.fingerprint, "code": code_fingerprint(),
                            "scenarios": _bundled_scenarios()}
        extra = _EXTRA_INPUTS.get(name)
        return input_key(name, {**self._inputs, **extra()} if extra else self._inputs)

    def get(self, provider):
        name = getattr(provider, "__name__", "")
        if name not in CACHED_SECTIONS:
            return self.MISSING
        stored = self.records.get(name, self._key(name))
        items = stored.get("sections") if isinstance(stored, dict) else None
        if not isinstance(items, list):
            return self.MISSING
        files = _file_digests(items)
        if stored.get("files") != files or None in files.values():
            return self.MISSING
        if name == "findings_provider":  # what the provider leaves in the study: the command counts the verdicts
            outcomes = stored.get("outcomes")
            if not isinstance(outcomes, list):
                return self.MISSING
            self.study.outcomes = [Outcome(**o) for o in outcomes]
        self.reused.append(name)
        sections = [_section_from_json(d) for d in items]
        return sections if stored.get("list") else (sections[0] if sections else None)

    def put(self, provider, made) -> None:
        name = getattr(provider, "__name__", "")
        if name not in CACHED_SECTIONS:
            return
        self.computed.append(name)
        items = [] if made is None else (made if isinstance(made, list) else [made])
        record = {"list": isinstance(made, list), "sections": [_section_json(s) for s in items]}
        record["files"] = _file_digests(record["sections"])
        if name == "findings_provider":
            from ..json_values import jsonable

            record["outcomes"] = jsonable([o.as_dict() for o in self.study.outcomes])
        self.records.put(name, self._key(name), record)

    def summary(self) -> str:
        return f"{len(self.reused)} analyses reused, {len(self.computed)} computed"
