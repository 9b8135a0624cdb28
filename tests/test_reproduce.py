"""``flexarm reproduce``: every scenario runs, the HTML report is well-formed and complete, the cache is honest.

Shortened horizons (1 s) keep this quick; the findings on full runs are tested in test_findings.py.
"""

import io
import json
import re
import shutil
from html.parser import HTMLParser

import pytest

from flexarm.cli import main
from flexarm.errors import ParameterError
from flexarm.provenance import model_fingerprint
from flexarm.reporting import providers as P, reproduce as R, section_cache as C, study as S
from flexarm.presentation.html import render_html
from flexarm.presentation.section import Figure, Section, Table
from flexarm.scenarios import list_scenarios, load_scenario

# what the figures are is checked here, not their pixels or size (tests/conftest.py: coarse_figures)
pytestmark = pytest.mark.usefixtures("coarse_figures")


T_END = 0.3
VOID = {"meta", "img", "br", "hr", "link", "input"}


class _Checker(HTMLParser):
    """Balanced tags and unique ids, and the figures (number + caption + embedded image) and tables of the document."""

    def __init__(self):
        super().__init__()
        self.stack, self.errors = [], []
        self.images, self.captions, self.table_captions, self.cells = [], [], [], []
        self.ids = set()
        self._text = None

    def handle_starttag(self, tag, attrs):
        ident = dict(attrs).get("id")
        if ident is not None:
            if ident in self.ids:
                self.errors.append(f"duplicate id {ident!r}")
            self.ids.add(ident)
        if tag in VOID:
            if tag == "img":
                self.images.append(dict(attrs))
            return
        self.stack.append(tag)
        if tag in ("figcaption", "caption", "td"):
            self._text = []

    def handle_endtag(self, tag):
        if tag in VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"unbalanced </{tag}> (open: {self.stack[-3:]})")
            return
        self.stack.pop()
        if tag in ("figcaption", "caption", "td") and self._text is not None:
            text = "".join(self._text).strip()
            {"figcaption": self.captions, "caption": self.table_captions, "td": self.cells}[tag].append(text)
            self._text = None

    def handle_data(self, data):
        if self._text is not None:
            self._text.append(data)


def _parse(text):
    checker = _Checker()
    checker.feed(text)
    checker.close()
    assert not checker.errors, checker.errors[:5]
    assert not checker.stack, f"unclosed tags: {checker.stack}"
    return checker


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    log = io.StringIO()
    # The stability maps on 4 x 4 grids instead of 21 x 19 and 21 x 11 (6-7 s of the study): this file checks
    # the report's structure; the maps themselves are tested in test_stability.py and test_findings.py.
    from flexarm.reporting import analysis_figures

    coarse = {name: (kind, lo, hi, 4) for name, (kind, lo, hi, _) in analysis_figures.DEFAULT_GRIDS.items()}
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(analysis_figures, "DEFAULT_GRIDS", coarse)
        summary = R.reproduce(out, t_end=T_END, stream=log, show_progress=True)
    # the full report as the study wrote it, every analysis computed (the tests below rewrite report.html)
    FIRST_REPORT["text"] = (out / "report.html").read_text(encoding="utf-8")
    return out, summary, log.getvalue()


#: The report.html of the :func:`study` fixture, as it wrote it.
FIRST_REPORT: dict = {}


def test_the_study_is_every_scenario_with_report_figures():
    names = S.report_scenarios()
    expected = [n for n in list_scenarios() if load_scenario(n).report.figures]
    assert sorted(names) == sorted(expected)
    assert {"rigid", "base", "base-g0", "soft", "fast"} <= set(names)
    firsts = [min(load_scenario(n).report.figures.values()) for n in names]
    assert firsts == sorted(firsts)  # report order


def test_every_scenario_runs_into_its_folder(study):
    out, summary, log = study
    assert summary.status == 0
    for name in S.report_scenarios():
        folder = out / name
        record = json.loads((folder / "run.json").read_text())
        assert record["status"] == "completed"
        assert record["config"]["solver"]["t_end"] == T_END
        assert record["config"]["solver"]["output_step"] == S.REPRODUCE_OUTPUT_STEP
        assert record["model_fingerprint"] == model_fingerprint()
        assert (folder / "timeseries.csv").exists()
        for number in load_scenario(name).report.figures.values():
            assert list(folder.glob(f"fig{number:02d}_*.png")), (name, number)
        assert f"{name} t =" in log  # the progress display names the run
    assert "running: no previous run" in log


def test_report_is_valid_self_contained_html_with_every_figure(study):
    out, summary, _ = study
    text = (out / "report.html").read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    doc = _parse(text)
    # offline: no external resources, every image embedded
    assert not re.search(r'(src|href)="(https?:|//|file:)', text)
    assert doc.images and all(img["src"].startswith("data:image/png;base64,") for img in doc.images)
    for name in S.report_scenarios():
        config = load_scenario(name)
        for coordinate, number in config.report.figures.items():
            wanted = [c for c in doc.captions if c.startswith(f"Figure {number}.")]
            assert len(wanted) == 1, (name, number, wanted)
            assert config.report.caption in wanted[0]
            assert f"Figure {number}. " in [img["alt"][: len(f"Figure {number}. ")] for img in doc.images]
    # tables: parameters, findings, solver statistics, versions
    joined = " | ".join(doc.table_captions)
    for caption in ("Parameters", "findings measured", "Solver statistics", "Software used"):
        assert caption in joined, caption
    assert "HORIZON SHORTENED" in text and f"{T_END:g} s" in text
    for verdict in ("not comparable",):
        assert verdict in doc.cells
    assert any("protruding length r exceeded" in c for c in doc.cells)  # the geometry warning is reported
    # the base run beside the same run on the physical model (model.preset = 'physical'), measured
    assert "The base run on the physical model" in text and "base-physical" in text
    assert any("report's model and on the physical model" in c for c in doc.table_captions)
    assert (out / "findings.json").exists()


# (these two read the full report of the fixture, before the cache tests below rewrite it with fewer sections)
def test_every_numeric_table_column_has_a_unit(study):
    out, _, _ = study
    parser = _Tables()
    parser.feed((out / "report.html").read_text(encoding="utf-8"))
    assert len(parser.tables) > 15
    missing = []
    for table in parser.tables:
        if table["caption"].startswith("quoted from docs/"):  # the cited docs, included verbatim at the end
            continue
        per_row_unit = "Unit" in table["header"]  # a table of quantities, each row in its own stated unit
        for c, head in enumerate(table["header"]):
            if per_row_unit:
                break
            cells = [row[c] for row in table["rows"] if c < len(row)]
            numbers = [x for x in cells if x not in ("", "—", "–", "-")]
            if numbers and all(_numeric(x) for x in cells) and not ("[" in head and "]" in head):
                missing.append(f"{table['caption'][:50]!r}: column {head!r}")
    assert not missing, "numeric columns without a unit:\n" + "\n".join(missing)


def test_report_links_and_embeds_each_runs_viewer(study):
    out, _, _ = study
    text = (out / "report.html").read_text(encoding="utf-8")
    arm_runs = [n for n in S.report_scenarios() + list(S.SUPPLEMENTARY_SCENARIOS) if load_scenario(n).plant == "arm"]
    # the viewers draw both models: the case-1 run (both beams flexible) has its viewer too
    assert "base-case1" in arm_runs and load_scenario("base-case1").model.case == 1
    assert "two-mass" not in arm_runs and len(arm_runs) >= 6
    for name in arm_runs:
        viewer = out / name / "viewer.html"
        assert viewer.exists() and viewer.stat().st_size <= P.VIEWER_EMBED_LIMIT  # short runs: small
        assert f'href="{name}/viewer.html"' in text
        assert "Content-Security-Policy" in viewer.read_text(encoding="utf-8")  # an offline page
    assert text.count('<iframe class="embedded-page"') == len(arm_runs)
    assert "Interactive 3D viewers" in text


# The cache tests rebuild the report several times; the analysis sections (which do not depend on the runs)
# are covered by the study fixture's full report, so these use the run-dependent sections only.
LIGHT = [P.study_overview_section, P.figures_section, P.solver_section]


def test_second_call_reuses_the_cache_and_says_so(study):
    out, _, _ = study
    log = io.StringIO()
    again = R.reproduce(out, t_end=T_END, stream=log, show_progress=False, providers=LIGHT)
    for run in again.study.runs.values():
        assert run.reused, run.name
        assert run.cache_note.startswith("reused cached result: inputs match")
    assert log.getvalue().count("reused cached result") == len(again.study.runs)
    text = (out / "report.html").read_text(encoding="utf-8")
    assert text.count("Reused cached result") >= len(again.study.runs)  # said in the report too


def test_a_changed_input_or_other_code_invalidates_the_cache(study, tmp_path):
    out, _, _ = study
    fp = model_fingerprint()
    overrides = [f"solver.output_step={S.REPRODUCE_OUTPUT_STEP!r}", f"solver.t_end={T_END!r}"]
    assert S.cache_status(load_scenario("rigid", overrides), out / "rigid", fp)[0]
    changed = load_scenario("rigid", overrides + ["servo.omega_phi=9"])
    assert S.cache_status(changed, out / "rigid", fp) == (False, "configuration changed")
    assert S.cache_status(load_scenario("rigid", overrides), out / "rigid", "0" * 64) == (False, "model code changed")
    assert S.cache_status(load_scenario("rigid", overrides), tmp_path, fp) == (False, "no previous run")
    # a copy whose record claims other model code, or with a figure deleted, is rerun
    shutil.copytree(out / "rigid", tmp_path / "rigid")
    record_path = tmp_path / "rigid" / "run.json"
    record = json.loads(record_path.read_text())
    record["versions"]["flexarm"] = "0.0.0"
    record_path.write_text(json.dumps(record))
    assert "flexarm version changed" in S.cache_status(load_scenario("rigid", overrides), tmp_path / "rigid", fp)[1]
    shutil.copy(out / "rigid" / "run.json", record_path)
    next((tmp_path / "rigid").glob("fig09_*.png")).unlink()
    assert "output files missing" in S.cache_status(load_scenario("rigid", overrides), tmp_path / "rigid", fp)[1]
    # a time series edited by hand (or another file in its place) is not the run either: its SHA-256 in run.json
    edited = tmp_path / "edited"
    shutil.copytree(out / "rigid", edited)
    with open(edited / "timeseries.csv", "a", encoding="utf-8") as fh:
        fh.write("\n")
    assert S.cache_status(load_scenario("rigid", overrides), edited, fp) == (
        False, "output files changed since the run (timeseries.csv)")
    # and reproduce reruns it, saying why; --force reruns a matching one
    log = io.StringIO()
    rerun = R.reproduce(tmp_path, only=["rigid"], t_end=T_END, stream=log, show_progress=False, providers=LIGHT)
    assert not rerun.study.runs["rigid"].reused and "output files missing" in rerun.study.runs["rigid"].cache_note
    assert "ran (output files missing" in log.getvalue()
    forced = R.reproduce(tmp_path, only=["rigid"], t_end=T_END, force=True, stream=log, show_progress=False,
                         providers=LIGHT)
    # (from Python the forced rerun is told as the keyword the caller gave; flexarm reproduce's --force:
    # test_cli_reproduce)
    assert not forced.study.runs["rigid"].reused and forced.study.runs["rigid"].cache_note == "ran (force=True)"
    assert "rigid: ran (force=True), completed" in log.getvalue()


def test_bad_arguments_name_the_parameter(tmp_path):
    with pytest.raises(ParameterError, match=r"only = \['nope'\]"):  # (the keyword; flexarm reproduce: --only nope)
        R.reproduce(tmp_path, only=["nope"], stream=io.StringIO())
    with pytest.raises(ParameterError, match="t_end"):
        R.reproduce(tmp_path, t_end=-1.0, stream=io.StringIO())
    # a horizon beyond what the study's output step can sample: named as given, with its range (it was refused
    # as "solver.output_step = 0.002 is out of range ... must be >= 1e+294 s", an option nobody gave)
    from flexarm.parameters.solver import MAX_OUTPUT_SAMPLES

    longest = S.REPRODUCE_OUTPUT_STEP * (MAX_OUTPUT_SAMPLES - 1)
    with pytest.raises(ParameterError, match=rf"^--t-end 1e\+300 is out of range: must be >= 0.002 and <= {longest:.10g} "
                                             r"\(the shortened horizon, s; .*1,000,000 samples"):
        R.check_arguments(["rigid"], 1e300, names=("--only", "--t-end"))
    assert R.check_arguments(["rigid"], longest)[1] == longest
    assert not list(tmp_path.iterdir())


def test_cli_reproduce(study, tmp_path, capsys, monkeypatch):
    out, _, _ = study
    monkeypatch.setattr(P, "REPORT_SECTIONS", LIGHT)
    shutil.copytree(out / "rigid", tmp_path / "rigid")  # cached: the command reuses it
    code = main(["reproduce", "--out", str(tmp_path), "--only", "rigid", "--t-end", str(T_END), "--quiet"])
    assert code == 0
    printed = capsys.readouterr()
    assert "report.html" in printed.out and "reused cached result" in printed.out
    assert (tmp_path / "report.html").exists()
    # a forced rerun is told as the option the user typed (reproduce() from Python: force=True)
    assert main(["reproduce", "--out", str(tmp_path), "--only", "rigid", "--t-end", str(T_END), "--quiet",
                 "--force"]) == 0
    printed = capsys.readouterr()
    assert "rigid: ran (--force), completed" in printed.err and "completed ran (--force)" in printed.out


def test_plugged_in_and_failing_providers(study, tmp_path):
    _, summary, _ = study

    def broken(study, out_dir):
        raise RuntimeError("boom")

    def extra(study, out_dir):
        return Section("Extra section", paragraphs=[f"{len(study.runs)} runs from a plugged-in provider"])

    path, failed = R.write_report(summary.study, [extra, broken, P.warnings_section], path=tmp_path / "r.html",
                                  stream=io.StringIO())
    assert failed
    text = path.read_text(encoding="utf-8")
    _parse(text)
    assert "Extra section" in text and "boom" in text and "section broken failed" in text


def test_html_escapes_text(tmp_path):
    png = tmp_path / "x.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n")
    sec = Section("A <b> & c", paragraphs=["x < y & \"z\""],
                  tables=[Table("t <1>", ["a&b"], [["<script>alert(1)</script>"]])],
                  figures=[Figure(png, "7", "q <11> & \"q12\"")])
    text = render_html([sec], "T & <T>")
    doc = _parse(text)
    assert "<script>" not in text and "&lt;script&gt;" in text
    assert doc.captions == ['Figure 7. q <11> & "q12"']
    assert doc.table_captions == ["Table S1. t <1>"]


def test_a_second_call_reuses_the_analyses_and_writes_the_same_report(study, capsys, monkeypatch):
    out, summary, _ = study
    # the fixture's full report, its analyses computed (other tests rewrite report.html with fewer sections)
    first = FIRST_REPORT["text"]
    calls, real = [], R.reproduce

    def reproduce(*args, **kwargs):  # the command's own call, kept
        calls.append(real(*args, **kwargs))
        return calls[-1]

    monkeypatch.setattr(R, "reproduce", reproduce)
    capsys.readouterr()
    assert main(["reproduce", "--out", str(out), "--t-end", str(T_END), "--quiet"]) == 0
    printed = capsys.readouterr()
    (again,) = calls
    assert again.status == 0
    assert f"{len(C.CACHED_SECTIONS)} analyses reused, 0 computed" in printed.err
    second = (out / "report.html").read_text(encoding="utf-8")
    # the reused findings section brings its outcomes back (those the study computed): the command still counts
    # the verdicts
    assert again.study.outcomes and [o.as_dict() for o in again.study.outcomes] == json.loads(
        (out / "findings.json").read_text()) == [o.as_dict() for o in summary.study.outcomes]
    counts = {}
    for o in again.study.outcomes:
        counts[o.verdict] = counts.get(o.verdict, 0) + 1
    line = next(x for x in printed.out.splitlines() if x.startswith("findings:"))
    # a shortened study says why findings are not comparable (the bare count read as a failed reproduction)
    note = (f" (every run shortened to --t-end {float(T_END):g} s: a finding about a longer stretch of a run is not "
            "comparable; findings.json says which and why)") if counts.get("not comparable") else ""
    assert line == "findings: " + ", ".join(f"{v} {k}" for k, v in counts.items()) + note
    assert sum(counts.values()) > 3

    def stable(text):  # the time of writing and the run's cache notes differ, nothing else
        text = re.sub(r"Report written [^.]*\.", "", text)
        text = re.sub(r"(Ran|ran) \([^)]*\)|(Reused|reused) cached result: inputs match \([^)]*\)", "", text)
        return re.sub(r"<td>(reused|ran)</td>", "", text)
    assert stable(second) == stable(first)


def test_the_analysis_cache_key_follows_configurations_and_code(study, monkeypatch):
    out, summary, _ = study
    cache = C.SectionCache(out, summary.study)
    assert cache.get(P.design_provider) is not cache.MISSING
    changed = S.Study(runs=dict(summary.study.runs), out_dir=out, t_end=summary.study.t_end,
                      output_step=summary.study.output_step, fingerprint=summary.study.fingerprint)
    run = changed.runs["base"]
    changed.runs["base"] = S.ScenarioRun(run.name, load_scenario("base", ["arm.EI=1000"]), run.result, run.out_dir,
                                         run.figure_paths, run.reused, run.cache_note, run.wall_time_s)
    assert C.SectionCache(out, changed).get(P.design_provider) is C.SectionCache.MISSING
    monkeypatch.setattr(C, "code_fingerprint", lambda: "other code")
    assert C.SectionCache(out, summary.study).get(P.design_provider) is C.SectionCache.MISSING
    assert C.SectionCache(out, summary.study).get(P.findings_provider) is C.SectionCache.MISSING  # never cached


def test_the_report_includes_the_docs_it_cites_and_every_link_resolves(study):
    out, _, _ = study
    text = (out / "report.html").read_text(encoding="utf-8")
    doc = _parse(text)
    targets = set(re.findall(r'href="#([^"]+)"', text))
    assert targets <= doc.ids, targets - doc.ids
    assert "doc-errata" in targets and "doc-errata" in doc.ids  # "explained in docs/errata.md" -> the copy
    assert "Documentation cited in this report" in text
    for name in re.findall(r"docs/(\w+)\.md", re.sub(r"<[^>]+>", "", text)):
        assert f'id="doc-{name}"' in text, name
    for key in re.findall(r'href="#errata-([a-e]\d+)"', text):
        assert f'id="errata-{key}"' in text


class _Tables(HTMLParser):
    """Every table of the document as (caption, header, rows)."""

    def __init__(self):
        super().__init__()
        self.tables, self._table, self._cell, self._row = [], None, None, None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self._table = {"caption": "", "header": [], "rows": []}
        elif tag in ("th", "td", "caption"):
            self._cell = []
        elif tag == "tr":
            self._row = []

    def handle_endtag(self, tag):
        if tag in ("th", "td", "caption") and self._table is not None and self._cell is not None:
            text = "".join(self._cell).strip()
            self._cell = None
            if tag == "caption":
                self._table["caption"] = text
            elif tag == "th":
                self._table["header"].append(text)
            else:
                self._row.append(text)
        elif tag == "tr" and self._row:
            self._table["rows"].append(self._row)
        elif tag == "table":
            self.tables.append(self._table)
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


_NUMBER = re.compile(r"^[<>≈~]?\s*[-+−]?(\d+\.?\d*|\.\d+)([eE][-+−]?\d+)?\s*%?$")


def _numeric(cell: str) -> bool:
    """A cell that is one number (maybe with <, %), or empty / a dash."""
    text = cell.strip()
    return text in ("", "—", "–", "-") or bool(_NUMBER.match(text))


def test_the_viewers_and_the_physical_section_are_reused_until_what_they_show_changes(study, tmp_path, monkeypatch):
    out, summary, _ = study
    cache = C.SectionCache(out, summary.study)
    viewers, physical = cache.get(P.viewers_provider), cache.get(P.physical_provider)
    assert cache.reused == ["viewers_provider", "physical_provider"]
    assert [p.path for p in viewers.pages] == [r.out_dir / "viewer.html" for r in summary.study.runs.values()
                                               if load_scenario(r.name).plant == "arm"]
    assert physical.figures[0].path == out / "physical" / "base_vs_physical.png"
    # a changed configuration of a run they draw (base-physical's end stop) recomputes both
    changed = S.Study(runs=dict(summary.study.runs), out_dir=out, t_end=summary.study.t_end,
                      output_step=summary.study.output_step, fingerprint=summary.study.fingerprint)
    run = changed.runs["base-physical"]
    changed.runs[run.name] = S.ScenarioRun(run.name, load_scenario("base-physical", ["arm.min_overlap=0.3"]),
                                           run.result, run.out_dir, run.figure_paths, run.reused, run.cache_note,
                                           run.wall_time_s)
    assert C.SectionCache(out, changed).get(P.viewers_provider) is C.SectionCache.MISSING
    assert C.SectionCache(out, changed).get(P.physical_provider) is C.SectionCache.MISSING
    # the viewer's pages paste in its HTML/CSS/JS, which the code fingerprint leaves out: their digest is the
    # viewers' key (and only theirs)
    from flexarm.viz import html_viewer

    real = html_viewer._asset
    first = html_viewer.assets_fingerprint()
    monkeypatch.setattr(html_viewer, "_asset", lambda name: real(name) + ("//" if name == "viewer.js" else ""))
    assert html_viewer.assets_fingerprint() != first
    monkeypatch.setattr(C, "assets_fingerprint", html_viewer.assets_fingerprint)
    assert C.SectionCache(out, summary.study).get(P.viewers_provider) is C.SectionCache.MISSING
    assert C.SectionCache(out, summary.study).get(P.physical_provider) is not C.SectionCache.MISSING
    monkeypatch.undo()
    # a deleted page or figure, or one another file took the place of (same name, other bytes: an edit, another
    # command's output), is redrawn, the same as before, and the section is reused again
    for provider, path, damage in ((P.viewers_provider, out / "base" / "viewer.html", "delete"),
                                   (P.physical_provider, physical.figures[0].path, "delete"),
                                   (P.physical_provider, physical.figures[0].path, "replace")):
        kept = tmp_path / path.name
        shutil.move(path, kept)
        if damage == "replace":
            path.write_bytes(kept.read_bytes()[:-1] + b"\0")
        try:
            assert C.SectionCache(out, summary.study).get(provider) is C.SectionCache.MISSING
            log = io.StringIO()
            R.write_report(summary.study, [provider], path=tmp_path / "r.html", stream=log, show_progress=False)
            assert "0 analyses reused, 1 computed" in log.getvalue()
            assert path.read_bytes() == kept.read_bytes()
            again = C.SectionCache(out, summary.study)
            assert again.get(provider) is not C.SectionCache.MISSING and again.reused == [provider.__name__]
        finally:
            if not path.exists():
                shutil.move(kept, path)


def test_a_changed_bundled_scenario_file_recomputes_the_analyses_that_load_it(study, tmp_path, monkeypatch):
    # the trade-off loads the bundled "fast" servo itself, whatever the study ran (--only): the scenario files,
    # not Python and so not in the code fingerprint, are in the key
    out, summary, _ = study
    assert C.SectionCache(out, summary.study).get(P.tradeoff_provider) is not C.SectionCache.MISSING
    edited = tmp_path / "fast.toml"
    edited.write_text(C.scenario_path("fast").read_text().replace("omega_r", "omega_r = 9.0\n# was omega_r", 1))
    real = C.scenario_path
    monkeypatch.setattr(C, "scenario_path", lambda name: edited if name == "fast" else real(name))
    assert C.SectionCache(out, summary.study).get(P.tradeoff_provider) is C.SectionCache.MISSING
