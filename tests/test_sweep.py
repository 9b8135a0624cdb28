"""Parameter sweeps: expansion, validation before running, failures recorded, resume, parallel = serial."""

import csv
import json
import math

import pytest

import flexarm.runner
from flexarm.cli import main
from flexarm.errors import ParameterError
from flexarm.sweep import (
    Sweep,
    SweepError,
    SweepInterrupted,
    load_sweep,
    parse_grid_option,
    parse_range_option,
    read_metrics_csv,
    read_records,
    run_sweep,
)

from ctrl_c import ctrl_c_after, named

# the rigid model runs in milliseconds; in 6 s of simulated time the axes settle
FAST = ["solver.t_end=6", "solver.rtol=1e-6"]


def rigid_sweep(**kw):
    return Sweep(scenario="rigid", overrides=list(FAST), **kw)


def test_grid_is_the_cartesian_product_last_varying_fastest():
    sweep = rigid_sweep(grid={"arm.mp": [0.1, 0.2], "servo.omega_phi": [6.0, 8.0, 10.0]})
    points = sweep.expand()
    assert len(points) == 6
    assert points[0] == {"arm.mp": 0.1, "servo.omega_phi": 6.0}
    assert points[1] == {"arm.mp": 0.1, "servo.omega_phi": 8.0}
    assert points[5] == {"arm.mp": 0.2, "servo.omega_phi": 10.0}


def test_zip_and_points_form_a_list_crossed_with_the_grid():
    sweep = rigid_sweep(zipped={"servo.zeta_r": [0.9, 1.0], "servo.zeta_theta": [0.95, 1.1]},
                        points=[{"arm.mp": 0.3}], grid={"arm.EI": [500.0, 1000.0]})
    points = sweep.expand()
    assert len(points) == (1 + 2) * 2
    assert {"servo.zeta_r": 1.0, "servo.zeta_theta": 1.1, "arm.EI": 1000.0} in points
    with pytest.raises(SweepError, match="one length"):
        rigid_sweep(zipped={"servo.zeta_r": [0.9, 1.0], "servo.zeta_theta": [1.0]}).expand()


def test_toml_spec_with_quoted_and_bare_dotted_keys(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('[sweep]\nscenario = "rigid"\nset = ["solver.t_end=1"]\n'
                    '[sweep.grid]\n"arm.mp" = [0.1, 0.2]\nservo.omega_r = [3.0, 4.0]\n'
                    '[[sweep.points]]\n"arm.m1" = 1.5\n')
    sweep = load_sweep(spec)
    assert sweep.grid == {"arm.mp": [0.1, 0.2], "servo.omega_r": [3.0, 4.0]}
    assert sweep.points == [{"arm.m1": 1.5}] and sweep.overrides == ["solver.t_end=1"]
    points = sweep.resolve()
    assert len(points) == 4 and points[3].config.servo.omega_r == 4.0 and points[3].config.arm.m1 == 1.5


def test_the_example_spec_is_valid():
    from pathlib import Path

    sweep = load_sweep(Path(__file__).resolve().parent.parent / "examples" / "sweep_ei_servo.toml")
    assert len(sweep.resolve()) >= 4


def test_command_line_value_options():
    assert parse_grid_option("arm.EI=500,1121.9") == ("arm.EI", [500.0, 1121.9])
    assert parse_grid_option("initial.q1=[0.01,0],[0,0]") == ("initial.q1", [[0.01, 0], [0, 0]])
    assert parse_grid_option("model.gravity_on_beam=lumped,distributed")[1] == ["lumped", "distributed"]
    key, values = parse_range_option("servo.omega_phi=8:40:5")
    assert key == "servo.omega_phi" and values == pytest.approx([8, 16, 24, 32, 40])
    assert parse_range_option("arm.EI=10:1000:3:log")[1] == pytest.approx([10, 100, 1000])
    with pytest.raises(ParameterError, match="start:stop:num"):
        parse_range_option("arm.EI=10:1000")


def test_run_ids_are_stable_and_follow_the_resolved_configuration():
    a = rigid_sweep(grid={"arm.mp": [0.1, 0.2]}).resolve()
    b = rigid_sweep(grid={"arm.mp": [0.2, 0.1]}).resolve()
    assert a[0].run_id == b[1].run_id and a[0].run_id != a[1].run_id
    same = Sweep(scenario="rigid", overrides=[*FAST, "arm.mp=0.1"]).resolve()
    assert same[0].run_id == a[0].run_id  # the same configuration reached another way


def test_a_run_id_is_the_hash_of_the_canonical_json_of_its_configuration():
    """The definition a sweep folder's records rely on to resume (computed here independently of run_id)."""
    import hashlib

    points = Sweep(scenario="base", overrides=["solver.t_end=1"],
                   grid={"arm.EI": [400.0, 900.0], "servo.frequency_scale": [0.5, 2.0]}).resolve()
    for p in points:
        text = json.dumps(p.config.to_dict(), sort_keys=True, separators=(",", ":"), allow_nan=False)
        assert p.run_id == hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]
    assert len({p.run_id for p in points}) == 4


def test_every_invalid_point_is_reported_before_anything_runs(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(flexarm.runner, "run", lambda config, **kw: calls.append(config))
    sweep = rigid_sweep(grid={"arm.EI": [-1.0, 500.0, -2.0], "servo.omega_phi": [0.0, 8.0]})
    with pytest.raises(SweepError) as info:
        run_sweep(sweep, tmp_path / "out", jobs=1, progress=False)
    problems = info.value.problems
    # EI < 0 (2 values x 2 omegas) and omega_phi = 0 with the valid EI: 5 of the 6 points
    assert len(problems) == 5
    assert all("point" in p for p in problems)
    assert any("arm.EI = -2.0" in p for p in problems) and any("servo.omega_phi = 0.0" in p for p in problems)
    assert not calls and not (tmp_path / "out").exists()


def test_bare_parameter_names_become_dotted_columns(tmp_path):
    (point,) = Sweep(scenario="rigid", grid={"g": [0.0]}).resolve()
    assert point.values == {"arm.g": 0.0} and point.config.arm.g == 0.0
    with pytest.raises(SweepError, match="two names"):
        Sweep(scenario="rigid", grid={"g": [0.0], "arm.g": [1.0]}).resolve()


def test_unknown_variable_is_named_with_a_suggestion():
    with pytest.raises(SweepError, match="did you mean 'arm.EI'"):
        rigid_sweep(grid={"arm.EII": [1.0]}).resolve()


def test_frequency_scale_multiplies_omega_and_scales_given_integral_gains_by_its_cube():
    base, scaled = Sweep(scenario="base", grid={"servo.frequency_scale": [1.0, 2.0]}).resolve()
    s0, s2 = base.config.servo, scaled.config.servo
    assert (s2.omega_r, s2.omega_theta, s2.omega_phi) == (2 * s0.omega_r, 2 * s0.omega_theta, 2 * s0.omega_phi)
    assert s2.ki_phi == pytest.approx(8 * s0.ki_phi) and s2.ki_r == pytest.approx(8 * s0.ki_r)
    assert base.run_id == Sweep(scenario="base").resolve()[0].run_id  # scale 1 is the scenario itself
    (bk,) = Sweep(scenario="base", overrides=["servo.ki_rule=breakaway"],
                  grid={"servo.frequency_scale": [3.0]}).resolve()
    assert bk.config.servo.omega_phi == 3 * s0.omega_phi and bk.config.servo.ki_phi == s0.ki_phi  # recomputed by the servo
    with pytest.raises(SweepError, match="servo.frequency_scale"):
        Sweep(scenario="base", grid={"servo.frequency_scale": [0.0]}).resolve()


def test_failed_points_are_recorded_and_the_rest_finish(tmp_path):
    sweep = rigid_sweep(
        grid={"reference.r": [-0.5, 1.8]},  # a reference below 0: r reaches 0, the run stops
        points=[{"solver.strict_geometry": True}, {"servo.ki_rule": "breakaway", "servo.zeta_phi": 0.9}],
    )
    out = run_sweep(sweep, tmp_path, jobs=1, progress=False)
    rows = {(r["solver.strict_geometry"], r["servo.ki_rule"], r["reference.r"]): r
            for r in read_metrics_csv(tmp_path / "metrics.csv")}
    assert len(rows) == 4 and out.computed == 4
    geometry = rows[("true", "", -0.5)]
    assert geometry["status"] == "failed" and "r reached solver.r_min" in geometry["error"]
    assert rows[("true", "", 1.8)]["status"] == "completed"
    # without strict geometry a reference below 0 still drives r to 0: recorded as failed, the rest finish
    assert rows[("", "breakaway", -0.5)]["status"] == "failed" and "r reached solver.r_min" in rows[("", "breakaway", -0.5)]["error"]
    assert rows[("", "breakaway", 1.8)]["status"] == "completed"
    assert out.failed == 2
    # the summary says why, not only how many (the first failed point: the first of the plan's order)
    first = min((r for r in rows.values() if r["status"] == "failed"), key=lambda r: float(r["point"]))
    assert out.failures.startswith(f"2 of 4 points failed; the first, point {int(first['point'])} ("), out.failures
    assert "reference.r=-0.5" in out.failures and "r reached solver.r_min" in out.failures, out.failures
    assert out.summary()["failures"] == out.failures
    # zeta < sqrt(3)/2 has no breakaway gain: bad input, refused before any run
    from flexarm.sweep import SweepError

    with pytest.raises(SweepError, match="servo.zeta_phi = 0.5 is out of range"):
        run_sweep(rigid_sweep(points=[{"servo.ki_rule": "breakaway", "servo.zeta_phi": 0.5}]), tmp_path / "bad",
                  jobs=1, progress=False)


def test_a_run_over_the_time_limit_is_recorded_as_failed(tmp_path):
    sweep = Sweep(scenario="base-g0", overrides=["solver.t_end=20", "solver.max_step=1e-4"],  # ~1.5 s compiled
                  grid={"arm.mp": [0.1]})
    out = run_sweep(sweep, tmp_path, jobs=1, progress=False, timeout=0.2)
    (record,) = out.records.values()
    assert record["status"] == "failed" and record["error_kind"] == "timeout" and "time limit" in record["error"]
    assert record["run_wall_time_s"] < 5  # stopped, not run to the end
    with pytest.raises(ParameterError, match="timeout"):
        run_sweep(sweep, tmp_path, jobs=1, progress=False, timeout=-1)


def _journal_lines_that_parse(directory):
    out = []
    for line in (directory / "records.jsonl").read_text().splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:
            pass
    return out


def test_resume_recomputes_only_missing_runs(tmp_path):
    sweep = rigid_sweep(grid={"arm.mp": [0.1, 0.2, 0.3]})
    first = run_sweep(sweep, tmp_path, jobs=1, progress=False)
    assert (first.computed, first.reused) == (3, 0)
    lines = (tmp_path / "records.jsonl").read_text().splitlines(keepends=True)
    victim = json.loads(lines[1])["run_id"]
    (tmp_path / "records.jsonl").write_text(lines[0] + lines[2] + lines[1][: len(lines[1]) // 2])  # torn line
    second = run_sweep(sweep, tmp_path, jobs=1, progress=False)
    assert (second.computed, second.reused) == (1, 2)
    journal = _journal_lines_that_parse(tmp_path)
    assert [r["run_id"] for r in journal].count(victim) == 1 and len(journal) == 3  # recomputed once, kept others
    assert len(read_metrics_csv(tmp_path / "metrics.csv")) == 3
    state = json.loads((tmp_path / "sweep.json").read_text())
    assert state["state"] == "finished" and state["outcome"]["reused"] == 2


def test_records_share_their_repeated_parts_and_write_what_copies_would(tmp_path):
    """The records kept in memory hold one metric-settings dict, model fingerprint and version between them, and
    interned keys; the journal's lines are still each record's own JSON, and a resumed sweep (records read back)
    shares them the same way and rewrites the same table."""
    from flexarm import __version__
    from flexarm.analysis.metrics import MetricSettings
    from flexarm.provenance import model_fingerprint

    sweep = rigid_sweep(grid={"arm.mp": [0.1, 0.2, 0.3]})
    first = run_sweep(sweep, tmp_path, jobs=1, progress=False)
    lines = (tmp_path / "records.jsonl").read_text().splitlines()
    table = (tmp_path / "metrics.csv").read_bytes()
    for outcome in (first, run_sweep(sweep, tmp_path, jobs=1, progress=False)):
        recs = list(outcome.records.values())
        assert len(recs) == 3 and outcome.computed + outcome.reused == 3
        for part in ("metric_settings", "model", "flexarm"):
            assert all(r[part] is recs[0][part] for r in recs), part
        assert recs[0]["metric_settings"] == MetricSettings().to_dict()
        assert recs[0]["model"] == model_fingerprint() and recs[0]["flexarm"] == __version__
        keys = [list(r["metrics"]) for r in recs]
        assert len(keys[0]) > 20 and all(a is b for k in keys[1:] for a, b in zip(keys[0], k))
        by_id = {json.loads(line)["run_id"]: line for line in lines}
        assert {rid: json.dumps(r, separators=(",", ":")) for rid, r in outcome.records.items()} == by_id
    assert first.computed == 3 and outcome.reused == 3
    assert (tmp_path / "records.jsonl").read_text().splitlines() == lines  # nothing appended on reuse
    assert (tmp_path / "metrics.csv").read_bytes() == table


def test_records_read_back_share_only_parts_whose_json_is_the_same(tmp_path):
    """1, 1.0 and true are equal in Python but not in a journal's text: a record read back keeps its own."""
    lines = [json.dumps({"run_id": f"r{k}", "status": "completed", "metric_settings": {"a": a, "b": [1, 2]},
                         "model": "m", "flexarm": "0"}, separators=(",", ":"))
             for k, a in enumerate([1, 1.0, True, 1])]
    (tmp_path / "records.jsonl").write_text("\n".join(lines) + "\n")
    recs = read_records(tmp_path)
    settings = [recs[f"r{k}"]["metric_settings"] for k in range(4)]
    assert settings[0] is settings[3] and len({id(s) for s in settings[:3]}) == 3
    assert recs["r0"]["model"] is recs["r2"]["model"]
    assert [json.dumps(recs[f"r{k}"], separators=(",", ":")) for k in range(4)] == lines


def test_the_journal_is_read_line_by_line_within_its_limit(tmp_path, monkeypatch):
    """A sweep of MAX_POINTS runs writes a journal of a few GB (~1.7 kB a record): it is read a line at a time
    (the whole file was read into memory, then split, under a 2 GiB limit that 10^6 such records only just
    met), a torn last line skipped as before, and one past the limit refused naming the file, not read whole."""
    from flexarm.sweep import record
    from flexarm.sweep.values import MAX_POINTS

    assert record.MAX_JOURNAL_BYTES >= MAX_POINTS * 8 * 1024  # room for 10^6 records of 8 kB (warnings, retries)
    lines = [json.dumps({"run_id": f"r{k}", "status": "completed"}) for k in range(3)]
    (tmp_path / "records.jsonl").write_text("\n".join(lines) + '\n{"run_id": "torn')
    reads = []
    real = record.read_lines
    monkeypatch.setattr(record, "read_lines", lambda *a: reads.append(a) or real(*a))
    assert sorted(read_records(tmp_path)) == ["r0", "r1", "r2"] and len(reads) == 1
    # a tail of NUL bytes without a newline (a crash's) between records: cut at MAX_RECORD_BYTES, skipped as torn
    monkeypatch.setattr(record, "MAX_RECORD_BYTES", 64)
    (tmp_path / "records.jsonl").write_text(lines[0] + "\n" + "\0" * 10_000 + "\n" + lines[1] + "\n")
    assert sorted(read_records(tmp_path)) == ["r0", "r1"]
    assert max(len(line) for line in real(tmp_path / "records.jsonl", "j", 1 << 20, 64)) == 64
    monkeypatch.setattr(record, "MAX_JOURNAL_BYTES", len(lines[0]) + 5)
    with pytest.raises(SweepError, match="records.jsonl"):
        read_records(tmp_path)


@pytest.mark.skipif(__import__("sys").platform == "win32", reason="POSIX signals")
def test_ctrl_c_while_the_final_files_are_written_is_held_then_ends_the_sweep(tmp_path, monkeypatch):
    """Ctrl-C during the last writes neither tears the files nor is lost: the sweep ends as interrupted after
    them (a sweep inside a longer job, such as the trade-off section of ``flexarm reproduce``, stops there)."""
    import os
    import signal

    from flexarm.sweep import execution

    real_tables = execution.write_tables

    def ctrl_c_while_writing(*args, **kw):
        os.kill(os.getpid(), signal.SIGINT)  # delivered at once, in the middle of the writes
        return real_tables(*args, **kw)

    monkeypatch.setattr(execution, "write_tables", ctrl_c_while_writing)
    with pytest.raises(SweepInterrupted) as info:
        run_sweep(rigid_sweep(grid={"arm.mp": [0.1, 0.2]}), tmp_path, jobs=1, progress=False)
    assert info.value.outcome.computed == 2
    assert len(read_metrics_csv(tmp_path / "metrics.csv")) == 2  # the writes completed
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # and Ctrl-C is Ctrl-C again


def test_interrupted_sweep_keeps_finished_runs_and_resumes(tmp_path, monkeypatch):
    real_run = flexarm.runner.run
    calls = []

    def interrupting(config, **kw):
        calls.append(config)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real_run(config, **kw)

    monkeypatch.setattr(flexarm.runner, "run", interrupting)
    sweep = rigid_sweep(grid={"arm.mp": [0.1, 0.2, 0.3, 0.4]})
    with pytest.raises(SweepInterrupted) as info:
        run_sweep(sweep, tmp_path, jobs=1, progress=False)
    assert info.value.outcome.computed == 2
    assert len(read_metrics_csv(tmp_path / "metrics.csv")) == 2  # the finished runs are in the table
    assert json.loads((tmp_path / "sweep.json").read_text())["state"] == "interrupted"
    monkeypatch.setattr(flexarm.runner, "run", real_run)
    resumed = run_sweep(sweep, tmp_path, jobs=1, progress=False)
    assert (resumed.reused, resumed.computed, resumed.failed) == (2, 2, 0)
    assert len(read_metrics_csv(tmp_path / "metrics.csv")) == 4


@pytest.mark.parametrize("start", ["fork", "forkserver"])
def test_parallel_and_serial_give_identical_metrics(tmp_path, start):
    from flexarm.sweep.pool import ProcessPoolEngine

    if start not in __import__("multiprocessing").get_all_start_methods():
        pytest.skip(f"no {start} start method here")
    sweep = rigid_sweep(grid={"arm.mp": [0.1, 0.3], "servo.omega_theta": [3.0, 5.0]})
    run_sweep(sweep, tmp_path / "serial", jobs=1, progress=False)
    par = run_sweep(sweep, tmp_path / "parallel", engine=ProcessPoolEngine(2, start), progress=False)
    assert par.computed == 4 and par.failed == 0 and start in par.engine
    # each worker loaded the kernel the coordinator built (inherited or from the cache), none compiled it
    assert len(par.workers) == 2 and all(w["cache_misses"] == 0 for w in par.workers.values())
    pids = {r["worker"]["pid"] for r in read_records(tmp_path / "parallel").values()}
    import os

    assert os.getpid() not in pids  # really ran in worker processes

    def cells(name):  # the CSV text itself (NaN-safe), without the wall time
        with open(tmp_path / name / "metrics.csv", newline="") as fh:
            return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in csv.DictReader(fh)]

    serial, parallel = cells("serial"), cells("parallel")
    assert len(serial) == 4 and serial == parallel


def test_a_pool_starts_no_more_workers_than_runs(tmp_path):
    """--jobs 300 for 10 runs forked 300 workers (13 s of forking before the first run); a worker without a run
    only starts, warms up and waits."""
    from flexarm.sweep.pool import ProcessPoolEngine, default_start_method

    engine = ProcessPoolEngine(8, default_start_method())
    par = run_sweep(rigid_sweep(grid={"arm.mp": [0.1, 0.3]}), tmp_path, engine=engine, progress=False)
    assert par.computed == 2 and par.failed == 0
    assert engine.workers == 2 and par.engine.startswith("2 local worker processes")
    assert len({r["worker"]["pid"] for r in read_records(tmp_path).values()}) <= 2


def test_metrics_csv_is_plain_and_its_units_are_described(tmp_path):
    run_sweep(rigid_sweep(grid={"arm.mp": [0.1, 0.2]}), tmp_path, jobs=1, progress=False)
    with open(tmp_path / "metrics.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    assert header[:3] == ["point", "run_id", "arm.mp"] and "settling_time_r" in header
    assert len(rows) == 3 and all(len(r) == len(header) for r in rows)
    columns = {c["name"]: c for c in json.loads((tmp_path / "metrics.json").read_text())["columns"]}
    assert set(columns) == set(header)
    assert columns["settling_time_r"]["unit"] == "s" and columns["arm.mp"]["unit"] == "kg"
    assert columns["residual_peak_tip"]["unit"] == "m"
    for row in rows[1:]:
        values = dict(zip(header, row))
        assert math.isfinite(float(values["settling_time_phi"])) or values["settling_time_phi"] == "inf"
        float(values["residual_rms_tip"])  # numbers or 'nan', never empty
    record = read_records(tmp_path)[rows[1][1]]
    assert record["values"] == {"arm.mp": 0.1} and record["status"] == "completed"
    point = json.loads((tmp_path / "sweep.json").read_text())["points"][0]
    assert point["run_id"] == rows[1][1] and "arm.mp=0.1" in point["overrides"]  # what ran, reproducibly
    from flexarm.sweep import read_config

    assert read_config(tmp_path, rows[1][1]).arm.mp == 0.1  # rebuilt, and checked against its fingerprint
    pandas = pytest.importorskip("pandas")
    frame = pandas.read_csv(tmp_path / "metrics.csv")
    assert list(frame.columns) == header and frame["arm.mp"].tolist() == [0.1, 0.2]


def test_save_timeseries_and_resume_adds_missing_series(tmp_path):
    sweep = rigid_sweep(grid={"arm.mp": [0.1, 0.2]})
    run_sweep(sweep, tmp_path, jobs=1, progress=False)
    assert not list((tmp_path / "runs").glob("*/timeseries.csv"))
    again = run_sweep(sweep, tmp_path, jobs=1, save_timeseries=True, progress=False)
    assert again.computed == 2
    from flexarm.results import SimulationResult

    for d in (tmp_path / "runs").iterdir():
        assert SimulationResult.load(d).status == "completed"


def test_cli_sweep_grid_and_resume(tmp_path, capsys):
    args = ["sweep", "rigid", "--grid", "arm.mp=0.1,0.2", "--range", "servo.omega_r=3:5:2", "--set", "solver.t_end=1",
            "--out", str(tmp_path), "--jobs", "1", "--quiet", "--json"]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert (first["points"], first["computed"]) == (4, 4)
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["reused"] == 4
    assert main(["sweep", "rigid", "--grid", "arm.mp=-1,0.1", "--out", str(tmp_path / "bad")]) == 2
    assert "arm.mp = -1" in capsys.readouterr().err
    assert main(["sweep", "rigid", "--grid", "arm.mp=0.1,0.2", "--dry-run"]) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == 2


def test_the_dry_run_of_the_largest_sweep_makes_only_the_points_it_shows(capsys, monkeypatch):
    # --range KEY:LO:HI:1000000, the most points a sweep may have: the dry run made and validated every point's
    # configuration (> 60 s, ~3 GB); it makes the few it shows and a few to time, and says how many there are
    import flexarm.commands.sweep as command
    from flexarm.sweep.spec import Sweep
    from flexarm.sweep.values import MAX_POINTS, parse_range_option

    made = []
    resolved = Sweep._resolved

    def counted(self, expanded, *args):
        made.append(len(expanded))
        return resolved(self, expanded, *args)

    def every_point(self):
        raise AssertionError("the dry run of a large sweep made every point")

    monkeypatch.setattr(Sweep, "_resolved", counted)
    monkeypatch.setattr(Sweep, "expand", every_point)
    monkeypatch.setattr(Sweep, "cases", every_point)
    assert main(["sweep", "base", "--range", f"arm.EI=500:1500:{MAX_POINTS}", "--dry-run"]) == 0
    captured = capsys.readouterr()
    assert sum(made) <= 2 * command.DRY_RUN_SHOWN + command._TIMED + command.DRY_RUN_SHOWN
    lines = captured.out.splitlines()
    shown = command.DRY_RUN_SHOWN
    assert len(lines) == 2 * shown + 1 and f"{MAX_POINTS - 2 * shown:,} points more" in lines[shown]
    assert lines[0].split()[0] == "0" and lines[0].endswith("arm.EI=500.0")
    assert lines[-1].split()[0] == str(MAX_POINTS - 1) and lines[-1].endswith("arm.EI=1500.0")
    second = parse_range_option(f"arm.EI=500:1500:{MAX_POINTS}")[1][1]
    assert lines[1].endswith(f"arm.EI={second!r}") and 500 < second < 500.0011  # the range's second value
    assert f"{MAX_POINTS:,} points" in captured.err and "of CPU" in captured.err
    n = command.DRY_RUN_ALL + 1  # (the smallest sweep shown in part)
    assert main(["sweep", "base", "--range", f"arm.EI=500:1500:{n}", "--dry-run", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [p["index"] for p in listed] == [*range(shown), *range(n - shown, n)]


def test_a_dry_run_of_a_large_sweep_still_refuses_its_bad_shown_points(capsys):
    line = main(["sweep", "base", "--range", "arm.EI=-1:1500:20000", "--dry-run"])
    assert line == 2 and "point 0 (arm.EI=-1" in capsys.readouterr().err


@pytest.mark.skipif(__import__("sys").platform == "win32", reason="POSIX signals")
def test_sigint_to_a_parallel_sweep_keeps_finished_runs_and_a_rerun_resumes(tmp_path, capsys):
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    src = str(Path(__file__).resolve().parent.parent / "src")
    env = {**os.environ, "PYTHONPATH": src + os.pathsep + os.environ.get("PYTHONPATH", "")}
    args = ["sweep", "rigid", "--range", "arm.mp=0.1:0.5:400", "--set", "solver.t_end=6", "--set", "solver.rtol=1e-6",
            "--out", str(tmp_path), "--jobs", "2", "--quiet"]
    # a shell's background job inherits SIGINT ignored; give the sweep the default (KeyboardInterrupt)
    proc = subprocess.Popen([sys.executable, "-m", "flexarm", *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while len(read_records(tmp_path)) < 2 and time.monotonic() < deadline:
        if proc.poll() is not None:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    done = list(read_records(tmp_path).values())
    assert proc.returncode == 130, err
    assert err.strip().count("\n") == 0 and "resume" in err and "Traceback" not in err  # one line
    assert 2 <= len(done) < 400
    assert len(read_metrics_csv(tmp_path / "metrics.csv")) == len(done)
    for r in done:
        assert r["status"] == "completed"  # no half-written or 'failed' records
    assert json.loads((tmp_path / "sweep.json").read_text())["state"] == "interrupted"
    capsys.readouterr()
    assert main(args + ["--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["reused"] == len(done) and summary["computed"] == 400 - len(done)
    lines = (tmp_path / "records.jsonl").read_text().splitlines()
    assert len(lines) == len({json.loads(line)["run_id"] for line in lines}) == 400  # none lost, none repeated


def test_the_worker_count_defaults_to_the_cpus_this_process_may_use(monkeypatch):
    import os

    from flexarm.sweep.engine import SerialEngine
    from flexarm.sweep.engine_choice import default_jobs, make_engine
    from flexarm.sweep.pool import ProcessPoolEngine

    if not hasattr(os, "sched_getaffinity"):
        pytest.skip("no CPU affinity on this platform")
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {3})  # e.g. `taskset -c 3 flexarm sweep ...`
    assert default_jobs() == 1 and isinstance(make_engine(), SerialEngine)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(64)))
    engine = make_engine()
    assert isinstance(engine, ProcessPoolEngine) and engine.workers == default_jobs() <= 64
    assert make_engine(jobs=3).workers == 3
    with pytest.raises(ParameterError, match="jobs = 0"):
        make_engine(jobs=0)
    with pytest.raises(ParameterError, match="does not apply"):
        make_engine("tcp://127.0.0.1:8786", jobs=2)


def test_the_warm_up_takes_one_configuration_per_kernel():
    """Beam 1's mode count (modes.n1) changes case 1's equations, so case-1 configurations that differ in it each warm
    up their own kernel; in case 2 it changes nothing (one warm-up).  The key read ``model.n1``, which is not a field
    (it is ``modes.n1``), so it was always None and case 1's second kernel was compiled inside a run."""
    from flexarm.scenarios import load_scenario
    from flexarm.sweep.worker import representative_configs

    case1 = [load_scenario("base-case1", [f"modes.n1={k}"]) for k in (1, 2, 2)]
    case2 = [load_scenario("base", [f"modes.n1={k}"]) for k in (1, 2)]
    assert [c.modes.n1 for c in representative_configs(case1)] == [1, 2]
    assert len(representative_configs(case2)) == 1


@pytest.mark.parametrize("table", [
    {"grid": {"arm.EI": [500.0, 600.0], "arm": {"EI": [700.0]}}},
    {"grid": {"axes": {"r": {"drive": ["free"]}, "r.drive": ["leadscrew"]}}},
    {"points": [{"arm.EI": 500.0, "arm": {"EI": 600.0}}]},
    {"sample": {"n": 2, "parameters": {"arm.EI": {"distribution": "uniform", "low": 1.0, "high": 2.0},
                                       "arm": {"EI": {"distribution": "uniform", "low": 3.0, "high": 4.0}}}}},
])
def test_a_sweep_variable_given_by_a_quoted_key_and_in_its_table_is_refused_not_one_dropped(table):
    """``"arm.EI" = [500.0, 600.0]`` and ``[sweep.grid.arm] EI = [700.0]``: the sweep ran one point, EI = 700."""
    from flexarm.sweep import SweepError

    with pytest.raises(SweepError) as info:
        Sweep.from_dict({"sweep": {"scenario": "base", **table}})
    assert str(info.value).startswith("sweep: ") and str(info.value).count("sweep: ") == 1
    assert "is given twice: by a quoted key" in str(info.value) and "give it once" in str(info.value)


def test_the_help_says_in_which_unit_the_swept_values_are(capsys):
    """--grid arm.EI=...: N·m², m, rad? The options' help named no unit: a user sweeping an angle in degrees or
    a time in ms had nothing to go by."""
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    text = " ".join(capsys.readouterr().out.split(" options: ", 1)[-1].split())  # (past the usage lines)
    options = ("--grid KEY=v1,v2,...", "--range KEY=start:stop:num[:log]", "--zip KEY=v1,v2,...",
               "--sample KEY=DIST:ARGS", "--samples N_SAMPLES")
    for option, following in zip(options, options[1:]):  # (each one's text runs to the next option)
        described = text.split(option + " ", 1)[1].split(following, 1)[0]
        assert "SI unit" in described, (option, described)
    assert "radians" in text


def test_each_points_warnings_are_recorded_tabled_and_counted(tmp_path, capsys):
    """A point with controller.sample_time = 1 s (for 1 ms) or initial.phi = 30 (degrees for radians) runs and
    warns as flexarm run does; the sweep keeps each point's warnings (the sentences and kinds in its record,
    the kinds in metrics.csv's warning_kinds column and sweep.nc's) and says how many points warned of what in
    one line.  Before, a sweep said nothing of them."""
    code = main(["sweep", "rigid", "--set", "solver.t_end=0.1", "--grid", "controller.sample_time=0.001,1",
                 "--grid", "initial.phi=0,30", "--jobs", "1", "--quiet", "--no-figures", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0
    line = ("3 of 4 points warned: angle_turns (2), sample_time (2) (see the warning_kinds column of metrics.csv; "
            "the sentences in records.jsonl)")
    assert line in out.splitlines()
    rows = {(r["controller.sample_time"], r["initial.phi"]): r["warning_kinds"]
            for r in read_metrics_csv(tmp_path / "metrics.csv")}
    assert rows == {(0.001, 0.0): "", (0.001, 30.0): "angle_turns", (1.0, 0.0): "sample_time",
                    (1.0, 30.0): "sample_time angle_turns"}
    records = read_records(tmp_path)
    (warned,) = [r for r in records.values() if r["warning_kinds"] == ["sample_time", "angle_turns"]]
    assert warned["warnings"][0].startswith("controller.sample_time = 1 s is longer than 1/ω")
    assert warned["warnings"][1].startswith("initial.phi = 30 rad is 4.77 turns")
    assert json.loads((tmp_path / "sweep.json").read_text())["outcome"]["warned"] == line
    import importlib.util

    if importlib.util.find_spec("xarray") and importlib.util.find_spec("netCDF4"):  # the data extra
        from flexarm.sweep import load_dataset

        ds = load_dataset(tmp_path)
        assert ds.attrs["points_warned"] == 3
        assert ds.warning_kinds.sel(controller_sample_time=1.0, initial_phi=30.0).item() == "sample_time angle_turns"


def test_a_ctrl_c_right_after_a_run_is_journalled_keeps_it_in_the_tables(tmp_path, monkeypatch, capsys):
    # SIGINT arriving between the journal's append and the outcome's record of it: the journal had the run, the
    # tables written on the way out (metrics.csv) did not (seen once under load in the parallel SIGINT test
    # above); a rerun repaired them, but the interrupted sweep's own tables were short of a finished run
    from flexarm.sweep import record as store_module

    ctrl_c_after(monkeypatch, store_module.RunStore, "append", nth=2)  # right after the second journal line
    args = ["sweep", "rigid", "--range", "arm.mp=0.1:0.5:4", "--set", "solver.t_end=0.2", "--out", str(tmp_path),
            "--jobs", "1", "--quiet"]
    assert main(args) == 130
    assert len(read_records(tmp_path)) == 2
    assert len(read_metrics_csv(tmp_path / "metrics.csv")) == 2


def test_a_ctrl_c_while_the_engine_closes_still_writes_the_tables(tmp_path, monkeypatch):
    # a Ctrl-C stops the sweep after two runs; another lands while the engine closes, twice (the second close is
    # _close_quietly's harder one): it skipped the tables on the way out and left sweep.json saying "running"
    import signal

    from flexarm.sweep import engine as engine_module
    from flexarm.sweep import record as store_module

    ctrl_c_after(monkeypatch, store_module.RunStore, "append", nth=2)
    real_close = engine_module.SerialEngine.close

    def close(self, cancel=False):  # every close: the first and _close_quietly's
        real_close(self, cancel)
        signal.raise_signal(signal.SIGINT)

    monkeypatch.setattr(engine_module.SerialEngine, "close", close)
    args = ["sweep", "rigid", "--range", "arm.mp=0.1:0.5:4", "--set", "solver.t_end=0.2", "--out", str(tmp_path),
            "--jobs", "1", "--quiet"]
    assert main(args) == 130
    assert len(read_records(tmp_path)) == 2
    assert len(read_metrics_csv(tmp_path / "metrics.csv")) == 2
    assert json.loads((tmp_path / "sweep.json").read_text())["state"] == "interrupted"


def test_a_ctrl_c_while_the_record_opens_leaves_no_folder_and_no_lock(tmp_path, monkeypatch):
    # right after the folder's lock and journal were opened, before the old records were kept: the new folder
    # stayed behind with an empty journal, and locked by this process until it ended
    from flexarm.sweep import record as store_module
    from flexarm.sweep.record import RunStore

    ctrl_c_after(monkeypatch, RunStore, "open")
    out = tmp_path / "s"
    args = ["sweep", "rigid", "--range", "arm.mp=0.1:0.5:2", "--set", "solver.t_end=0.2", "--out", str(out),
            "--jobs", "1", "--quiet"]
    assert main(args) == 130
    assert not out.exists()
    monkeypatch.undo()
    store = store_module.RunStore(out, "m", {})
    store.open()  # not "being written by another flexarm command"
    store.close()


def test_a_ctrl_c_while_a_run_is_saved_leaves_a_sweep_that_resumes(tmp_path, monkeypatch):
    # --save-timeseries: SIGINT after a run's timeseries.csv, before its run.json; the resumed sweep refused to
    # save over that folder ("'timeseries.csv' there is not a file of an earlier flexarm run"), exit 2, for good
    # (found by real SIGINTs at random moments)
    import flexarm.results as results

    ctrl_c_after(monkeypatch, results, "atomic_write_text", named("timeseries.csv"), nth=2)
    args = ["sweep", "rigid", "--range", "arm.mp=0.1:0.5:4", "--set", "solver.t_end=0.2", "--out", str(tmp_path),
            "--jobs", "1", "--quiet", "--save-timeseries"]
    assert main(args) == 130
    assert len(read_records(tmp_path)) == 2  # the run being saved is recorded: its folder is whole
    monkeypatch.undo()
    assert main(args) == 0
    records = read_records(tmp_path)
    assert len(records) == 4 and all((tmp_path / r["timeseries"] / "run.json").is_file() for r in records.values())


def test_a_run_saved_again_loses_its_old_run_json_before_any_new_file(tmp_path, monkeypatch):
    # a whole earlier save of a run computed again (--retry-failed, other model code): a kill after the new samples
    # left the old run.json beside them, a folder that read as the old run with the new run's samples
    import os

    import numpy as np

    from flexarm.results import SimulationResult
    from flexarm.sweep.record import RunStore

    result = SimulationResult(data={"t": np.array([0.0, 1.0]), "r": np.array([1.0, 1.0])}, units={"t": "s", "r": "m"})
    store = RunStore(tmp_path, "model", {})
    store.open()
    try:
        result.save(store.begin_save("abc"))
        removed, real = [], os.unlink
        monkeypatch.setattr(os, "unlink", lambda path, *a, **k: (removed.append(os.path.basename(path)),
                                                                 real(path, *a, **k))[-1])
        folder = store.begin_save("abc")
        assert removed == ["run.json", "timeseries.csv"] and not any(folder.iterdir())
    finally:
        store.close()
