"""Sweeps on a real Dask cluster: a ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1.

The workers get an empty artefact cache of their own (``FLEXARM_CACHE``), as on another machine, so the
compiled kernel they load is the one the sweep ships to them: none of them compiles.  The cluster is
started once for the module, bounded in time, and torn down in a finalizer even when a test fails.
"""

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import flexarm
from flexarm.cli import main
from flexarm.sweep import Sweep, read_records, run_sweep, sweep_state

distributed = pytest.importorskip("distributed")
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="POSIX signals")

SRC = str(Path(flexarm.__file__).resolve().parents[1])
ENV = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
# the flexible arm (n = 2, compiled), short runs: ~20 ms each
SPEC = ["base-g0", "--grid", "arm.EI=600,900,1121.9,1500", "--range", "servo.frequency_scale=1:2:6",
        "--set", "solver.t_end=3"]


def sweep_of(args) -> Sweep:
    from flexarm.cli import _parser
    from flexarm.commands.sweep import build_sweep

    return build_sweep(_parser().parse_args(["sweep", *args]))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _descendants(pid: int) -> set:
    table = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                table[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                pass
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in table.items() if p in frontier} - found
        found |= frontier
    return found


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    logs = tmp_path_factory.mktemp("dask-logs")
    cache = tmp_path_factory.mktemp("worker-cache")  # empty: what a worker on another machine has
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = []

    def start(args, env, name):
        log = open(logs / f"{name}.log", "wb")
        procs.append(subprocess.Popen([sys.executable, "-m", *args], env=env, stdout=log, stderr=log,
                                      stdin=subprocess.DEVNULL))

    try:
        start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], ENV,
              "scheduler")
        for i in range(2):
            # no nanny: a worker killed by a test stays dead, and its tasks must go to the other one
            start(["distributed.cli.dask_worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                   "--name", f"w{i}", "--host", "127.0.0.1", "--death-timeout", "60"],
                  {**ENV, "FLEXARM_CACHE": str(cache)}, f"worker{i}")
        with distributed.Client(address, timeout=60, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=90)
        yield {"address": address, "logs": logs, "cache": cache}
    finally:
        everything = set()
        for p in procs:
            everything |= _descendants(p.pid) | {p.pid}
        # the workers first, while their scheduler still answers (a worker whose scheduler is gone waits for it,
        # and was killed at the 5 s limit: 5.3 s of the module's teardown), then the scheduler
        for group in (procs[1:], procs[:1]):
            for p in group:
                p.terminate()
            for p in group:
                try:
                    p.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait(timeout=5)
        for pid in everything:  # nanny children included
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


@pytest.fixture(scope="module")
def local_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    run_sweep(sweep_of(SPEC), out, jobs=1, progress=False)
    return out


def _rows(directory):
    with open(Path(directory) / "metrics.csv", newline="") as fh:
        return {row["run_id"]: {k: v for k, v in row.items() if k != "wall_time_s"} for row in csv.DictReader(fh)}


def test_a_sweep_on_the_cluster_equals_the_local_run_and_no_worker_compiles(cluster, local_reference, tmp_path,
                                                                            capsys):
    out = tmp_path / "cluster"
    assert main(["sweep", *SPEC, "--scheduler", cluster["address"], "--out", str(out), "--quiet", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["computed"] == 24 and summary["failed"] == 0 and "Dask scheduler" in summary["engine"]
    assert _rows(out) == _rows(local_reference)  # every metric, bit for bit, as text
    records = read_records(out).values()
    assert {r["worker"]["engine"] for r in records} == {"dask"}
    assert len({r["worker"]["pid"] for r in records}) == 2 and os.getpid() not in {r["worker"]["pid"] for r in records}
    # the kernel came from the sweep: installed into the workers' empty caches, loaded, never compiled
    with distributed.Client(cluster["address"], set_as_default=False) as client:
        from flexarm.sweep import dask_engine

        info = client.run(lambda: dict(dask_engine._PREPARED))
    prepared = [v for per_worker in info.values() for v in per_worker.values()]
    assert prepared and all(p["cache_misses"] == 0 and p["cache_hits"] > 0 for p in prepared), prepared
    assert any(p["installed_files"] > 0 for p in prepared)
    assert list(Path(cluster["cache"]).rglob("closed_loop_eom_n2_*.json"))
    ds = flexarm.load_sweep(out)
    assert ds.sizes == {"arm_EI": 4, "servo_frequency_scale": 6}


def test_killing_a_worker_mid_sweep_loses_and_repeats_nothing(cluster, local_reference, tmp_path):
    out = tmp_path / "kill"
    killed = []

    def killer():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(read_records(out)) < 4:
            time.sleep(0.02)
        recs = list(read_records(out).values())
        if recs:
            pid = recs[-1]["worker"]["pid"]  # a worker that is busy with the next batches
            os.kill(pid, signal.SIGKILL)
            killed.append((pid, len(recs)))

    t = threading.Thread(target=killer)
    t.start()
    outcome = run_sweep(sweep_of(SPEC), out, scheduler=cluster["address"], progress=False, batch=1)
    t.join()
    assert killed and killed[0][1] < 24, "the worker was killed before the end"
    assert (outcome.computed, outcome.failed, outcome.lost) == (24, 0, 0)
    ids = [json.loads(line)["run_id"] for line in (out / "records.jsonl").read_text().splitlines()]
    assert len(ids) == len(set(ids)) == 24  # nothing lost, nothing recorded twice
    assert _rows(out) == _rows(local_reference)
    assert json.loads((out / "sweep.json").read_text())["state"] == "finished"


def test_an_interrupted_cluster_sweep_resumes_with_nothing_lost_or_repeated(cluster, local_reference, tmp_path, capsys):
    out = tmp_path / "interrupted"
    args = [sys.executable, "-m", "flexarm", "sweep", *SPEC, "--scheduler", cluster["address"], "--out", str(out),
            "--quiet", "--batch", "1"]
    proc = subprocess.Popen(args, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None and len(read_records(out)) < 3:
            time.sleep(0.02)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("flexarm: interrupted:") and "resume" in lines[0], err
    recorded = len(read_records(out))
    assert 3 <= recorded < 24 and sweep_state(out)["state"] == "interrupted"
    assert main(["sweep", *SPEC, "--scheduler", cluster["address"], "--out", str(out), "--quiet", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert (summary["reused"], summary["computed"]) == (recorded, 24 - recorded)
    ids = [json.loads(line)["run_id"] for line in (out / "records.jsonl").read_text().splitlines()]
    assert len(ids) == len(set(ids)) == 24
    assert _rows(out) == _rows(local_reference)


def test_an_unreachable_scheduler_is_a_fast_clear_error(tmp_path, capsys):
    port = _free_port()  # nothing listens there
    t0 = time.monotonic()
    code = main(["sweep", *SPEC, "--scheduler", f"tcp://127.0.0.1:{port}", "--out", str(tmp_path / "x"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and time.monotonic() - t0 < 10
    assert f"cannot reach the Dask scheduler at tcp://127.0.0.1:{port}" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()
    assert main(["sweep", *SPEC, "--scheduler", "local:0", "--out", str(tmp_path / "y")]) == 2
    assert "local:N needs an integer N >= 1" in capsys.readouterr().err


# --------------------------------------------------------------------------- contacts with the scheduler

@pytest.fixture
def counting_proxy(cluster):
    """A TCP forwarder on 127.0.0.1 in front of the cluster's scheduler (threads of this process, closed after the
    test) that keeps, for every connection made to it, the bytes its client sent.  A reachability probe
    (DaskEngine.check: it reads the scheduler's handshake and hangs up) sends nothing; a Dask client sends its
    own handshake at once.  Yields {"address": tcp://127.0.0.1:PORT, "connections": [{"sent": n, "closed": b}]}."""
    upstream = ("127.0.0.1", int(cluster["address"].rpartition(":")[2]))
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(16)
    listener.settimeout(0.02)  # the acceptor notices the teardown's stop within 20 ms (its join waited up to 0.2 s)
    stop, lock = threading.Event(), threading.Lock()
    connections, sockets, threads = [], [], []

    def pump(src, dst, entry, count):
        try:
            while True:
                data = src.recv(65536)
                if not data:
                    break
                if count:
                    with lock:
                        entry["sent"] += len(data)
                dst.sendall(data)
        except OSError:
            pass
        finally:
            for s in (src, dst):
                try:
                    s.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
            if count:
                entry["closed"] = True

    def serve():
        while not stop.is_set():
            try:
                client, _ = listener.accept()
            except OSError:
                continue
            server = socket.create_connection(upstream, timeout=10)
            server.settimeout(None)
            client.settimeout(None)
            entry = {"sent": 0, "closed": False}
            with lock:
                connections.append(entry)
                sockets.extend((client, server))
            for args in ((client, server, entry, True), (server, client, entry, False)):
                t = threading.Thread(target=pump, args=args, daemon=True)
                t.start()
                threads.append(t)

    acceptor = threading.Thread(target=serve, daemon=True)
    acceptor.start()
    try:
        yield {"address": f"tcp://127.0.0.1:{listener.getsockname()[1]}", "connections": connections}
    finally:
        stop.set()
        acceptor.join(timeout=5)
        listener.close()
        for s in sockets:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()
        for t in threads:
            t.join(timeout=5)


def _probes(proxy) -> int:
    """Connections to the proxy whose client hung up having sent nothing: reachability checks (a probe's end is
    awaited up to 5 s: the forwarding thread notices it a moment after the prober hung up)."""
    deadline = time.monotonic() + 5
    while any(not c["closed"] and c["sent"] == 0 for c in list(proxy["connections"])) and time.monotonic() < deadline:
        time.sleep(0.02)
    return sum(1 for c in list(proxy["connections"]) if c["closed"] and c["sent"] == 0)


TUNE = ["tune", "fast", "--tune", "servo.omega_phi=10:50", "--objective", "tip_peak_total", "--budget", "5",
        "--set", "modes.n=1", "--set", "solver.t_end=1"]


def test_flexarm_tune_checks_its_scheduler_once(counting_proxy, tmp_path, capsys):
    """flexarm tune --scheduler ADDRESS checked the engine, then tune() made its own from the address and checked it
    again: two probes of the scheduler.  Now tune runs on the engine the command checked: one probe, then the
    client's connections (a generation of 5 candidates on the cluster's workers)."""
    out = tmp_path / "t"
    code = main([*TUNE, "--scheduler", counting_proxy["address"], "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 0, err
    assert json.loads((out / "tune.json").read_text())["evaluations"] == 5
    assert _probes(counting_proxy) == 1, counting_proxy["connections"]
    assert any(c["sent"] > 0 for c in counting_proxy["connections"])  # the client's: the runs went through it


def test_tune_on_the_callers_engine_probes_once_for_every_generation_and_gives_the_local_results(counting_proxy,
                                                                                                 tmp_path):
    """tune(engine=...) runs every generation's sweep on the caller's engine (started and closed for each): the
    scheduler is probed once (it was probed again for every generation), as by tune(scheduler=...); the
    optimiser's path, the best and the front are those of the runs in this process, to the bit."""
    from flexarm.errors import ParameterError
    from flexarm.optimize.tune import TuneProblem, tune
    from flexarm.sweep import make_engine

    problem = TuneProblem("fast", parameters={"servo.omega_phi": (10, 50)}, objective="tip_peak_total",
                          overrides=["modes.n=1", "solver.t_end=1"])
    engine = make_engine(counting_proxy["address"])
    engine.check()
    engine.check()  # (once per engine, however often it is asked)
    assert _probes(counting_proxy) == 1
    with pytest.raises(ParameterError, match=r"^scheduler = 'tcp://127\.0\.0\.1:\d+' given with an engine"):
        tune(problem, tmp_path / "x", budget=10, engine=engine, scheduler=counting_proxy["address"])
    # two generations of 5 (SciPy's smallest population): the second drawn from the first's costs
    dask = tune(problem, tmp_path / "dask", budget=10, engine=engine)
    assert _probes(counting_proxy) == 1, counting_proxy["connections"]
    assert sum(1 for c in counting_proxy["connections"] if c["sent"] > 0) >= 2  # a client for each generation
    here = tune(problem, tmp_path / "here", budget=10, jobs=1)
    assert dask.evaluations == here.evaluations == 10 and dask.runs == here.runs
    assert dask.best == here.best and dask.best_value == here.best_value and dask.front == here.front
    # the keyword path (one generation): the engine made from the address and checked once, the same code
    keyword = tune(problem, tmp_path / "keyword", budget=5, scheduler=counting_proxy["address"])
    assert keyword.evaluations == 5 and _probes(counting_proxy) == 2, counting_proxy["connections"]


def test_the_log_filter_drops_only_distributeds_interrupted_sync_noise():
    """A Ctrl-C before distributed's sync() has its future: its cancel callback's NameError (distributed/utils.py),
    logged by tornado with a traceback beside the one-line interrupt message, is dropped; anything else passes."""
    import logging

    from flexarm.sweep.dask_engine import _interrupted_sync_noise

    def record_of(source: str, filename: str, name: str) -> logging.LogRecord:
        space: dict = {}
        exec(compile(source, filename, "exec"), space)
        try:
            space[name]()
        except Exception:
            import sys

            info = sys.exc_info()
        return logging.LogRecord("tornado.application", logging.ERROR, filename, 1, "Exception in callback", (),
                                 info)

    unbound = "def cancel():\n    if future is not None:\n        pass\n    future = 1\n"
    assert not _interrupted_sync_noise(record_of(unbound, "/x/site-packages/distributed/utils.py", "cancel"))
    assert _interrupted_sync_noise(record_of(unbound, "/x/site-packages/mine/utils.py", "cancel"))  # not distributed's
    assert _interrupted_sync_noise(record_of(unbound.replace("cancel", "other"), "/x/distributed/utils.py", "other"))
    other = "def cancel():\n    raise ValueError('a real error')\n"
    assert _interrupted_sync_noise(record_of(other, "/x/distributed/utils.py", "cancel"))
    assert _interrupted_sync_noise(logging.LogRecord("tornado.application", logging.ERROR, "f", 1, "no exc", (), None))
