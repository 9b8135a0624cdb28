"""The speed figures docs/controllers.md shows are a benchmark's dated record, rendered, never typed: the record
(benchmarks/records/bench_controllers.md) keeps its measurements beside its report, the report must be what
benchmarks/bench_controllers.py renders of them, and the doc's table what flexarm.reporting.doc_numbers renders
of the record.  Nothing is timed or rerun here: the record is one machine's measurement, dated."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from flexarm.reporting import doc_numbers as dn

ROOT = Path(__file__).resolve().parent.parent


def _script(path: Path):
    sys.path.insert(0, str(path.parent))  # the scripts import their sibling _timing
    try:
        spec = importlib.util.spec_from_file_location(f"_record_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
        return module
    finally:
        sys.path.remove(str(path.parent))


def _rendered_record(script: str):
    """(the benchmark module, its record's measurements), checked: the record's report is what the script renders
    of the measurements under it, and the record is dated in its heading."""
    bench = _script(ROOT / "benchmarks" / script)
    text = bench.RECORD.read_text(encoding="utf-8")
    report, data = bench.read_record(text)
    assert report == bench.render(data)
    assert data["date"] in text.split("```text", 1)[0]
    return bench, data


def test_the_controllers_speed_record_is_the_benchmarks_report():
    bench, data = _rendered_record("bench_controllers.py")
    assert data["t_end"] == 10.0 and [r["label"] for r in data["rows"]] == bench.LABELS.split(",")  # the docs' case
    assert dn.read_record("bench_controllers") == data


def test_the_docs_speed_table_is_the_records_rendering():
    doc = (ROOT / "docs" / "controllers.md").read_text(encoding="utf-8")
    assert dn.check_text(doc, dn.Context(), only=["controllers-speed"]) == []
    # a figure edited by hand is a stale block: the table is compared as text, exactly
    data = dn.read_record("bench_controllers")
    cell = f"{data['rows'][0]['sim'][1]:.3f} ("
    assert cell in doc
    edited = doc.replace(cell, f"{data['rows'][0]['sim'][1] + 0.001:.3f} (", 1)
    assert dn.check_text(edited, dn.Context(), only=["controllers-speed"])


def test_the_identification_runs_record_is_the_benchmarks_report():
    bench, data = _rendered_record("bench_identification_runs.py")
    assert set(data["rows"]) == {"before", "after"}
    assert all(set(row["stages_ms"]) == {label for label, _, _ in bench.STAGES} for row in data["rows"].values())


def test_the_sweep_resolution_record_is_the_benchmarks_report():
    bench, data = _rendered_record("bench_sweep_resolve.py")
    assert [row["workload"] for row in data["rows"]] == list(bench.WORKLOADS)
    # measured against the tree before the change, in one invocation: the same run ids (first and last point)
    assert data["baseline"] and all(row["baseline"]["ids"] == row["this"]["ids"] for row in data["rows"])


def test_the_stability_checks_record_is_the_scripts_report():
    """benchmarks/stability_checks.py's record of the nonlinear checks docs/analysis.md quotes: its report is what the
    script renders of its measurements, of the case the docs describe, and ``--check``'s comparison tells a value
    that moved beyond its tolerance from one within it."""
    import json

    bench, data = _rendered_record("stability_checks.py")
    assert dn.read_record("stability_checks") == data
    assert [c["scale"] for c in data["checks"]] == list(bench.CHECK_SCALES)
    assert [r["scale"] for r in data["runs"]] == list(bench.RUN_SCALES)
    assert all(c["t_end"] == bench.CHECK_T_END and c["amplitude"] == bench.AMPLITUDE for c in data["checks"])
    assert data["run_overrides"] == list(bench.RUN_OVERRIDES)
    assert f"(commit {data['commit']}," in bench.RECORD.read_text(encoding="utf-8").split("```text", 1)[0]
    assert bench.differences(data, data) == []
    moved = json.loads(json.dumps(data))
    moved["runs"][2]["peaks"][-1] *= 1 + 0.5 * bench.RTOL  # within the tolerance
    moved["date"], moved["cpu_s"] = "another day", 99.0  # the provenance is not compared
    assert bench.differences(data, moved) == []
    moved["runs"][2]["peaks"][-1] = data["runs"][2]["peaks"][-1] * (1 + 2 * bench.RTOL)
    moved["stopped"]["status"] = "completed"
    assert [d.partition(":")[0] for d in bench.differences(data, moved)] == ["runs.2.peaks.4", "stopped.status"]


def test_the_docs_map_checks_are_the_records_rendering(monkeypatch):
    """docs/analysis.md's "What the map can say" is exactly what flexarm.reporting.doc_numbers renders of the record
    (a figure edited by hand is stale), and a record whose linear growth rates are not the code's (eigenvalues,
    computed again here) is refused rather than rendered."""
    doc = (ROOT / "docs" / "analysis.md").read_text(encoding="utf-8")
    context = dn.Context()
    assert dn.write_text(doc, context, only=["analysis-map-checks"]) == doc
    data = dn.read_record("stability_checks")
    quoted = f"amplification {data['checks'][2]['amplification']:.4f} in"
    assert quoted in doc
    edited = doc.replace(quoted, f"amplification {data['checks'][2]['amplification'] - 0.002:.4f} in")
    assert dn.check_text(edited, context, only=["analysis-map-checks"])
    data["checks"][0]["linear_growth_rate"] *= 1.001  # soft x 3's σ, 0.1 % off: the printed 0.080 would not show it
    monkeypatch.setattr(dn, "read_record", lambda name: data)
    with pytest.raises(dn.StaleClaim, match="linear σ of soft x 3"):
        dn.generate("analysis-map-checks", context)


def test_the_cold_run_benchmark_compares_object_code_by_function():
    """benchmarks/cold_first_run.py: object files are matched by the compiled function they hold (the model's rhs,
    the kernel every model shares, a part), their digests aside, so that the shared kernel is compared with the
    shared kernel whatever its digest, and a function whose bytes differ under the same name (a digest that misses
    what changed them) is told from one whose source changed."""
    from flexarm.compiled.build import current_kernel_stems

    bench = _script(ROOT / "benchmarks" / "cold_first_run.py")
    stems = current_kernel_stems()
    model, kernel = stems["eom_n2"], stems["kernel"]
    other = kernel[:-16] + "f" * 16  # the shared kernel under another digest (another template)
    a = {f"{model}.rhs.o": "1", f"{model}.energies.o": "2", f"{kernel}.kernel.o": "3",
         f"{kernel}+radau_advance.radau_advance.o": "4"}
    assert bench.compare_objects(a, a) == "object code, by compiled function: 4 in both trees: 4 identical under " \
                                          "the same name"
    b = {f"{model}.rhs.o": "1", f"{model}.energies.o": "changed", f"{other}.kernel.o": "5",
         f"{other}+radau_advance.radau_advance.o": "4", "closed_loop_eom_n0_0123456789abcdef.rhs.o": "6"}
    text = bench.compare_objects(a, b)
    assert text.startswith("object code, by compiled function: 4 in both trees: 1 identical under the same name; ")
    assert "1 identical under another name (a digest changed needlessly) (kernel+radau_advance radau_advance)" in text
    assert "1 different under another name (their source changed) (kernel kernel)" in text
    assert "1 DIFFERENT UNDER THE SAME NAME (a cache would load the other tree's code) (eom_n2 energies)" in text
    assert text.endswith("only in one tree: eom_n0 rhs")


def test_result_identity_reports_a_known_added_key_of_run_json_as_no_difference(tmp_path, capsys):
    """benchmarks/result_identity.py compare: a record made before run.json gained ``warning_kinds`` against one
    made after is identical but for that key, said so, exit 0; any other difference still counts (exit 1), as does
    ``warning_kinds`` where both records have it with different values."""
    import json

    bench = _script(ROOT / "benchmarks" / "result_identity.py")
    before = {"warnings": ["a warning"], "solver": {"method": "DOP853", "wall_time_s": 0.5}, "status": "completed"}

    def write(folder, run_json: dict):
        for scenario in bench.RUNS:
            (folder / scenario).mkdir(parents=True)
            (folder / scenario / "timeseries.csv").write_text("t,r\n0,1\n")
            (folder / scenario / "run.json").write_text(json.dumps(run_json))
        (folder / "fingerprint.json").write_text(json.dumps({"base": {"summary": [1], "arrays": {"t": "ab"}}}))
        return folder

    a = write(tmp_path / "a", before)
    after = {**before, "warning_kinds": ["other"], "solver": {**before["solver"], "wall_time_s": 0.7}}
    assert bench.compare(a, write(tmp_path / "b", after)) == 0
    out = capsys.readouterr().out
    assert out.count("run.json identical except the added key warning_kinds (times left out)") == len(bench.RUNS)
    assert out.strip().endswith("all identical")
    changed = write(tmp_path / "c", {**after, "status": "failed"})
    assert bench.compare(a, changed) == 1
    out = capsys.readouterr().out
    assert "run.json differs in status (and the added key warning_kinds)" in out and "DIFFERENCES FOUND" in out
    assert bench.compare(write(tmp_path / "d", {**after, "warning_kinds": ["sample_time"]}), tmp_path / "b") == 1
    assert "run.json differs in warning_kinds" in capsys.readouterr().out
