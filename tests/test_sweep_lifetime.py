"""A sweep's processes and files under kill -9, worker deaths and concurrent writers: a sweep that survives what kills
its parts.

Real ``flexarm sweep`` subprocesses are killed with SIGKILL while their workers run; afterwards no worker
may be alive, a pipe reading the sweep must end, and sweep.json must agree with the table.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import flexarm
from flexarm.cli import main
from flexarm.sweep import Sweep, SweepError, read_metrics_csv, read_records, run_sweep, sweep_state
from flexarm.sweep.engine import BatchDone, BatchLost, Engine, Finished
from flexarm.sweep.execution import MAX_WORKER_DEATHS

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc; POSIX signals")

SRC = str(Path(flexarm.__file__).resolve().parents[1])
ENV = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
RIGID = ["--set", "solver.t_end=6", "--set", "solver.rtol=1e-6"]


def _children() -> dict:
    """pid -> parent pid of every process."""
    out = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
                out[int(d.name)] = int(stat.rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                pass
    return out


def descendants(pid: int) -> set:
    table = _children()
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in table.items() if p in frontier} - found
        found |= frontier
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _wait_for(predicate, timeout: float, proc=None) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        if proc is not None and proc.poll() is not None:
            return predicate()
        time.sleep(0.05)
    return False


@pytest.mark.parametrize("engine", [["--jobs", "2"], ["--scheduler", "local:1"]], ids=["pool", "dask-local"])
def test_kill_9_of_a_sweep_leaves_no_worker_and_ends_the_pipe(tmp_path, engine):
    if engine[0] == "--scheduler":
        pytest.importorskip("distributed")
    out = tmp_path / "out"
    args = [sys.executable, "-m", "flexarm", "sweep", "rigid", "--range", "arm.mp=0.1:0.5:400", *RIGID,
            "--out", str(out), *engine]
    proc = subprocess.Popen(args, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert _wait_for(lambda: len(read_records(out)) >= 2, 120, proc), proc.stderr.read1().decode(errors="replace")
        workers = descendants(proc.pid)
        pids = {r["worker"]["pid"] for r in read_records(out).values()}
        assert pids <= workers and proc.pid not in pids  # the runs were computed by child processes
        proc.kill()  # SIGKILL: no handler, no cleanup in the sweep process itself
        proc.communicate(timeout=20)  # returns only when every holder of its stdout/stderr pipes is gone
        assert _wait_for(lambda: not any(_alive(p) for p in workers), 15), [p for p in workers if _alive(p)]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        for p in descendants(proc.pid):
            os.kill(p, signal.SIGKILL)
    state = sweep_state(out)
    assert state["state"] == "interrupted" and "no longer running" in state["note"]
    assert json.loads((out / "sweep.json").read_text())["state"] == "running"  # as the killed process left it
    assert read_records(out)  # the runs recorded before the kill are kept for the resume


KILL_AFTER_THE_TABLE = """
import os, signal, sys
import flexarm.sweep.tables as tables
real = tables.atomic_write_text
def write_then_die(path, text):
    real(path, text)
    if str(path).endswith("metrics.csv"):
        os.kill(os.getpid(), signal.SIGKILL)   # between the table and sweep.json
tables.atomic_write_text = write_then_die
from flexarm.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_a_sigkill_between_the_table_writes_never_leaves_running_beside_a_complete_table(tmp_path):
    out = tmp_path / "out"
    args = ["sweep", "rigid", "--grid", "arm.mp=0.1,0.2,0.3", *RIGID, "--out", str(out), "--jobs", "1", "--quiet"]
    done = subprocess.run([sys.executable, "-c", KILL_AFTER_THE_TABLE, *args], env=ENV, capture_output=True,
                          timeout=120)
    assert done.returncode == -signal.SIGKILL
    assert len(read_metrics_csv(out / "metrics.csv")) == 3  # the table is complete ...
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["state"] == "interrupted" and doc["recorded"] == 3  # ... and the state does not say "running"
    assert main(args + ["--json"]) == 0  # a re-run computes nothing and finishes the folder
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["state"] == "finished" and doc["outcome"]["computed"] == 0 and doc["outcome"]["reused"] == 3


def test_a_second_sweep_into_the_same_folder_is_refused(tmp_path, capsys):
    from flexarm.sweep.record import RunStore

    holder = RunStore(tmp_path, "model", {})
    holder.open()  # another sweep writing this folder
    try:
        assert main(["sweep", "rigid", "--grid", "arm.mp=0.1", *RIGID, "--out", str(tmp_path), "--jobs", "1"]) == 2
        err = capsys.readouterr().err
        assert "being written by another flexarm command (pid " in err
        assert err.strip().endswith("wait for it to finish or choose another --out")  # the option the user typed
        # from Python the remedy names run_sweep's keyword, which the caller gave, not the command's --out
        with pytest.raises(SweepError, match=r"being written by another flexarm command \(pid .*\); wait for it to "
                                             r"finish or choose another directory$"):
            run_sweep(Sweep(scenario="rigid", grid={"arm.mp": [0.1]}), tmp_path, jobs=1, progress=False)
    finally:
        holder.close()
    assert main(["sweep", "rigid", "--grid", "arm.mp=0.1", *RIGID, "--out", str(tmp_path), "--jobs", "1",
                 "--quiet"]) == 0


def test_a_pool_worker_killed_mid_sweep_is_replaced_and_nothing_is_lost_or_repeated(tmp_path):
    sweep = Sweep(scenario="rigid", overrides=["solver.t_end=6", "solver.rtol=1e-6"],
                  grid={"arm.mp": [0.1 + 0.002 * i for i in range(150)]})
    killed = []

    def killer(signum, frame):  # a timer signal, not a thread: this process stays single-threaded
        recs = read_records(tmp_path)
        if not killed and len(recs) >= 5:
            pid = next(iter(recs.values()))["worker"]["pid"]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    previous = signal.signal(signal.SIGALRM, killer)
    signal.setitimer(signal.ITIMER_REAL, 0.05, 0.05)
    try:
        outcome = run_sweep(sweep, tmp_path, jobs=2, progress=False, batch=2)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert killed and outcome.failed == 0 and outcome.lost == 0 and outcome.computed == 150
    lines = (tmp_path / "records.jsonl").read_text().splitlines()
    ids = [json.loads(line)["run_id"] for line in lines]
    assert len(ids) == len(set(ids)) == 150  # every run recorded exactly once
    assert killed[0] in {json.loads(line)["worker"]["pid"] for line in lines}
    assert len({json.loads(line)["worker"]["pid"] for line in lines}) >= 3  # the replacement worked too


class DyingEngine(Engine):
    """An engine whose worker dies whenever it runs ``deadly`` (a run that crashes its process), as the pool
    reports it; the other runs complete."""

    name = "test"
    workers = 2

    def __init__(self, deadly):
        self.deadly = deadly
        self.queue = []
        self.runs = []

    def start(self, representatives, runs, context):
        self.context = context

    def submit(self, batch_id, items):
        self.queue.append((batch_id, items))

    def events(self, timeout):
        from flexarm.sweep.worker import run_task

        if not self.queue:
            return []
        batch_id, items = self.queue.pop(0)
        out = []
        for k, (rid, config) in enumerate(items):
            self.runs.append(rid)
            if rid == self.deadly:
                return out + [BatchLost(batch_id, "the worker process (pid 1) died (killed by signal SIGSEGV)", k)]
            out.append(Finished(batch_id, k, run_task(rid, config, self.context)[0]))
        return out + [BatchDone(batch_id)]


def test_a_run_that_kills_its_workers_is_recorded_as_failed_not_retried_forever(tmp_path):
    sweep = Sweep(scenario="rigid", overrides=["solver.t_end=1"], grid={"arm.mp": [0.1, 0.2, 0.3, 0.4]})
    deadly = sweep.resolve()[1].run_id
    engine = DyingEngine(deadly)
    outcome = run_sweep(sweep, tmp_path, engine=engine, progress=False, batch=3)
    rec = outcome.records[deadly]
    assert rec["status"] == "failed" and rec["error_kind"] == "worker-died" and "SIGSEGV" in rec["error"]
    assert engine.runs.count(deadly) == MAX_WORKER_DEATHS  # tried on another worker once, then given up
    assert all(engine.runs.count(r) == 1 for r in set(engine.runs) - {deadly})
    assert outcome.failed == 1 and outcome.computed == 4 and outcome.retried >= 1
    again = run_sweep(sweep, tmp_path, engine=DyingEngine(deadly), progress=False)
    assert again.reused == 4 and again.computed == 0  # a deterministic failure is a result: reused


# ---------------------------------------------------------------- a SIGKILL while a point's run folder is written
# (--save-timeseries).  The sweep process kills itself with SIGKILL at a named moment of the second point's save
# (no handler runs: as kill -9, power loss or the OOM killer would stop it), then the same command resumes.

KILL_WHILE_SAVING = """
import os, signal, sys
import flexarm.results as results
moment, name, nth = (sys.argv[1] + ":2").split(":")[:3]
seen = []

def die_at(target):
    seen.append(target)
    if len(seen) == int(nth):  # by default the second point's file: the first point is whole and recorded
        os.kill(os.getpid(), signal.SIGKILL)

if moment == "after":  # the file is in place, the next one not begun
    real_write = results.atomic_write_text
    def write_then_die(path, text):
        real_write(path, text)
        if os.path.basename(str(path)) == name:
            die_at(path)
    results.atomic_write_text = write_then_die
else:  # "before": the file's temporary is written and flushed, not yet renamed over the file
    real_replace = os.replace
    def die_then_replace(src, dst, *args, **kwargs):
        if os.path.basename(str(dst)) == name:
            die_at(dst)
        return real_replace(src, dst, *args, **kwargs)
    os.replace = die_then_replace
from flexarm.cli import main
sys.exit(main(sys.argv[2:]))
"""

SAVED = ["rigid", "--grid", "arm.mp=0.1,0.2", "--set", "solver.t_end=0.2", "--jobs", "1", "--quiet",
         "--save-timeseries"]


@pytest.fixture(scope="module")
def killed_while_saving(tmp_path_factory):
    """``killed(moment, out)``: a copy in ``out`` of the 2-point sweep that a subprocess SIGKILLed at ``moment`` of
    its second point's save (each moment killed once per module); returns the second point's run id."""
    import shutil

    made: dict = {}

    def killed(moment: str, out: Path) -> str:
        if moment not in made:
            folder = tmp_path_factory.mktemp("killed") / "out"
            done = subprocess.run([sys.executable, "-c", KILL_WHILE_SAVING, moment, "sweep", *SAVED, "--out",
                                   str(folder)], env=ENV, capture_output=True, timeout=120)
            assert done.returncode == -signal.SIGKILL, done.stderr.decode(errors="replace")
            recorded = read_records(folder)
            assert len(recorded) == 1  # the first point; the second was being saved
            (rid,) = [p.name for p in (folder / "runs").iterdir() if p.name not in recorded]
            made[moment] = folder, rid
        folder, rid = made[moment]
        shutil.copytree(folder, out, symlinks=True)
        return rid

    return killed


def _rows(folder: Path) -> list:
    """metrics.csv's rows without the wall time (the one column that differs between two runs of one point)."""
    import csv

    with open(folder / "metrics.csv", newline="") as fh:
        return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> Path:
    """The same sweep, never interrupted: what a resumed one must equal."""
    out = tmp_path_factory.mktemp("uninterrupted") / "out"
    assert main(["sweep", *SAVED, "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("moment", ["after:timeseries.csv", "before:timeseries.csv", "before:run.json",
                                    "after:run.json"])
def test_a_sweep_killed_while_a_point_is_saved_resumes_to_the_uninterrupted_results(tmp_path, moment, uninterrupted,
                                                                                    killed_while_saving):
    # after:timeseries.csv, before:run.json: the samples without the run.json that makes them a run's; the resumed
    # sweep refused to save over them ("not a file of an earlier flexarm run", exit 2) and the user had to delete
    # the folder by hand.  before:timeseries.csv: a temporary of the killed process stayed in the point's folder
    # for good.  after:run.json: the run is whole but not in the journal (recomputed and saved again)
    from flexarm.results import load_run

    out = tmp_path / "out"
    killed = killed_while_saving(moment, out)
    assert main(["sweep", *SAVED, "--out", str(out)]) == 0
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["state"] == "finished" and doc["outcome"]["computed"] == 1 and doc["outcome"]["reused"] == 1
    assert _rows(out) == _rows(uninterrupted)
    assert sorted(p.name for p in (out / "runs" / killed).iterdir()) == ["run.json", "timeseries.csv"]  # no temporary
    for rid in read_records(uninterrupted):
        a, b = load_run(out / "runs" / rid), load_run(uninterrupted / "runs" / rid)
        assert a.status == b.status and a.units == b.units and list(a.data) == list(b.data)
        assert all((a.data[c] == b.data[c]).all() for c in a.data)  # the same samples, bit for bit
        assert (out / "runs" / rid / "timeseries.csv").read_bytes() == \
            (uninterrupted / "runs" / rid / "timeseries.csv").read_bytes()


@pytest.mark.parametrize("intruder", ["file", "link", "folder"])
def test_a_killed_point_folder_holding_what_flexarm_did_not_write_is_refused_and_left_as_it_is(tmp_path, intruder,
                                                                                              capsys,
                                                                                              killed_while_saving):
    # provable ownership, not a looser check: the journal says which files the killed sweep was writing there;
    # anything else (a note of the user's, a link even under a name flexarm writes, a folder) is refused before
    # any run, and nothing is deleted
    out = tmp_path / "out"
    killed = killed_while_saving("after:timeseries.csv", out)
    folder = out / "runs" / killed
    if intruder == "file":
        (folder / "notes.txt").write_text("mine\n")
        name = "notes.txt"
    elif intruder == "link":
        (tmp_path / "elsewhere.csv").write_text("t\n0\n")
        (folder / "timeseries.csv").unlink()
        (folder / "timeseries.csv").symlink_to(tmp_path / "elsewhere.csv")
        name = "timeseries.csv"
    else:
        (folder / "plots").mkdir()
        name = "plots"
    before = sorted(p.name for p in folder.iterdir())
    journal = (out / "records.jsonl").read_bytes()
    assert main(["sweep", *SAVED, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"'{name}'" in err and str(folder) in err and "Traceback" not in err
    assert sorted(p.name for p in folder.iterdir()) == before  # nothing removed, nothing written
    assert (out / "records.jsonl").read_bytes() == journal  # nothing was run
    assert (tmp_path / "elsewhere.csv").exists() or intruder != "link"
    if intruder == "link":
        (folder / "timeseries.csv").unlink()
    else:
        os.rmdir(folder / name) if intruder == "folder" else (folder / name).unlink()
    assert main(["sweep", *SAVED, "--out", str(out)]) == 0  # moved away: the point is redone


def test_a_point_folder_that_is_a_link_is_refused(tmp_path, capsys, killed_while_saving):
    out = tmp_path / "out"
    killed = killed_while_saving("after:timeseries.csv", out)
    folder = out / "runs" / killed
    folder.rename(tmp_path / "moved")
    folder.symlink_to(tmp_path / "moved")
    assert main(["sweep", *SAVED, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "symbolic link" in err and str(folder) in err
    assert (tmp_path / "moved" / "timeseries.csv").is_file() and folder.is_symlink()


def test_a_runs_entry_that_is_a_file_is_refused_before_any_run(tmp_path, capsys):
    # DIR/runs a file (not made by flexarm): the save's mkdir was a NotADirectoryError traceback, after the run
    out = tmp_path / "out"
    assert main(["sweep", *SAVED[:-1], "--out", str(out)]) == 0  # no time series: no runs/ folder
    (out / "runs").write_text("mine\n")
    journal = (out / "records.jsonl").read_bytes()
    assert main(["sweep", *SAVED, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{out / 'runs'} is not a folder" in err
    assert (out / "runs").read_text() == "mine\n" and (out / "records.jsonl").read_bytes() == journal


def test_a_sweep_killed_while_it_writes_its_own_files_resumes_and_removes_their_temporaries(tmp_path, uninterrupted):
    # killed inside the atomic write of metrics.csv at the end (every run recorded): its temporary stayed in the
    # results folder for good; the folder's lock file names the files the killed sweep wrote there, which proves
    # the temporary its own
    from flexarm.fileio import atomic_temporary_of
    from flexarm.sweep.record import FOLDER_FILES

    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-c", KILL_WHILE_SAVING, "before:metrics.csv:1", "sweep", *SAVED, "--out",
                           str(out)], env=ENV, capture_output=True, timeout=120)
    assert done.returncode == -signal.SIGKILL, done.stderr.decode(errors="replace")
    assert [atomic_temporary_of(p.name) for p in out.iterdir() if atomic_temporary_of(p.name)] == ["metrics.csv"]
    (out / ".metrics.csv.notmine.tmp").write_text("mine\n")  # not named as flexarm's temporaries are: kept
    assert main(["sweep", *SAVED, "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir() if p.name.endswith(".tmp")) == [".metrics.csv.notmine.tmp"]
    assert _rows(out) == _rows(uninterrupted)
    # every file a sweep writes in its folder is one whose temporaries the next sweep may remove
    assert {p.name for p in uninterrupted.iterdir()} - {"records.jsonl", ".lock", "runs"} <= set(FOLDER_FILES)
