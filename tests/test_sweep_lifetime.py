"""A sweep's processes and files under kill -9, worker deaths and concurrent writers (issue 10 §6).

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
from flexarm.sweep import Sweep, read_metrics_csv, read_records, run_sweep, sweep_state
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
        assert "being written by another flexarm command (pid " in capsys.readouterr().err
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

    def start(self, configs, context):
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
