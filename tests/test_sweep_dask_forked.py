"""``--scheduler local:2`` in a fresh process, as ``flexarm sweep`` runs it: a real Dask scheduler on 127.0.0.1 and
two worker processes forked from a single-threaded copy of the coordinator (flexarm.sweep.forked_workers).

The sweep runs in a child process (a pytest process may already hold Dask's threads from other tests, and then
the workers are spawned by Dask's nannies instead, which test_sweep_dask_dashboard.py and test_tune.py cover).
There one worker is killed with SIGKILL as soon as the cluster is up: it is started again (a nanny's job) and
the sweep's records equal those of the same sweep run in that process; the fork server and both workers are
gone and reaped after the close.  The workers looked up no package version of their own (inherited from the
coordinator) and the cluster runs flexarm's slower background work for a local cluster without the dashboard.  Bounded in time (the child is killed after 240 s).
"""

import csv
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import flexarm

pytest.importorskip("distributed")
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork and PR_SET_PDEATHSIG")

SRC = str(Path(flexarm.__file__).resolve().parents[1])

CHILD = textwrap.dedent("""
    import json, os, signal, sys, threading, time
    from flexarm.sweep import Sweep, run_sweep
    from flexarm.sweep.dask_engine import DaskEngine

    out = sys.argv[1]
    sweep = Sweep(scenario="base-g0", overrides=["solver.t_end=1"],
                  grid={"arm.EI": [600.0, 900.0, 1500.0], "servo.frequency_scale": [1.0, 1.5]})
    run_sweep(sweep, out + "/local", jobs=1, progress=False)  # the reference, in this process
    assert threading.active_count() == 1
    engine = DaskEngine(n_workers=2, dashboard=False, connect_timeout=60.0)
    seen = {}
    start, close = engine.start, engine.close

    import distributed.versions
    distributed.versions.lookups = {}  # process id -> package versions looked up in that process
    _version = distributed.versions.version

    def counted_version(package):
        found = sys.modules["distributed.versions"].lookups
        found[os.getpid()] = found.get(os.getpid(), 0) + 1
        return _version(package)

    distributed.versions.version = counted_version

    def version_lookups():
        return sys.modules["distributed.versions"].lookups.get(os.getpid(), 0)

    def start_then_kill_a_worker(representatives, runs, context):
        start(representatives, runs, context)
        # what the forked workers inherit instead of computing: distributed's package versions (looked up by the
        # coordinator before the fork), and the local cluster's slower background work (no dashboard here)
        seen["lookups"] = {"coordinator": version_lookups(),
                           "workers": sorted(engine.client.run(version_lookups).values())}
        seen["monitor"] = sorted(set(engine.client.run(
            lambda: __import__("dask").config.get("distributed.admin.system-monitor.interval")).values()))
        checks = engine.cluster.scheduler.periodic_callbacks
        seen["checks_ms"] = [checks[n].callback_time for n in ("idle-timeout", "no-workers-timeout")]
        seen["described"] = engine.describe()
        seen["server"] = engine.fork_server.pid
        workers = list(engine.cluster.workers.values())
        seen["parents"] = sorted({int(open(f"/proc/{w.pid}/stat").read().rsplit(")", 1)[1].split()[1])
                                  for w in workers})
        victim = workers[0]
        seen["killed"] = victim.pid
        os.kill(victim.pid, signal.SIGKILL)
        deadline = time.monotonic() + 60
        while victim.restarts == 0 or victim.pid is None:  # restarted by its ForkedWorker
            assert time.monotonic() < deadline, "the killed worker was not started again"
            time.sleep(0.05)
        seen["restarted"] = victim.pid
        engine.client.wait_for_workers(2, timeout=60)

    def close_and_look(cancel=False):
        pids = [w.pid for w in engine.cluster.workers.values()] if engine.cluster else []
        close(cancel)
        seen["alive_after"] = [p for p in pids + [seen.get("server")] if p and os.path.exists(f"/proc/{p}")]
        try:
            os.waitpid(seen["server"], os.WNOHANG)
            seen["server_reaped"] = False
        except ChildProcessError:
            seen["server_reaped"] = True

    engine.start, engine.close = start_then_kill_a_worker, close_and_look
    outcome = run_sweep(sweep, out + "/dask", engine=engine, progress=False, batch=2)
    seen.update(computed=outcome.computed, failed=outcome.failed, engine=outcome.engine)
    print("RESULT " + json.dumps(seen))
""")


def _rows(directory):
    with open(Path(directory) / "metrics.csv", newline="") as fh:
        return {row["run_id"]: {k: v for k, v in row.items() if k != "wall_time_s"} for row in csv.DictReader(fh)}


def test_forked_local_workers_restart_after_a_kill_and_give_the_local_results(tmp_path):
    proc = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path)], capture_output=True, text=True,
                          timeout=240, env={**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")})
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    assert proc.returncode == 0 and lines, proc.stderr[-3000:]
    seen = json.loads(lines[-1][7:])
    # forked: both workers are children of the one fork server, not of the coordinator nor spawned interpreters
    assert "forked from this one" in seen["described"] and seen["parents"] == [seen["server"]]
    assert seen["restarted"] != seen["killed"]
    lookups = seen["lookups"]
    assert lookups["coordinator"] > 0 and lookups["workers"] == [0, 0], lookups
    assert seen["monitor"] == ["10s"] and seen["checks_ms"] == [5000.0, 5000.0], seen
    assert seen["computed"] == 6 and seen["failed"] == 0
    assert _rows(tmp_path / "dask") == _rows(tmp_path / "local")  # the same numbers, run by run
    with open(tmp_path / "dask" / "records.jsonl") as fh:  # each run recorded once, whatever the kill cost
        ids = [json.loads(line)["run_id"] for line in fh if line.strip()]
    assert len(ids) == len(set(ids)) == 6
    # the close ends and reaps the fork server and its workers
    assert seen["alive_after"] == [] and seen["server_reaped"]
