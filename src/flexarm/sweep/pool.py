"""The local engine: a pool of worker processes on this machine, each fed batches over its own pipe.

Why not :class:`concurrent.futures.ProcessPoolExecutor`: a worker that dies breaks the whole executor
(every pending run lost), and its workers outlive a parent killed with SIGKILL (they wait on a queue
whose other end they hold themselves).  Here every worker is a process with one duplex pipe, started by
``fork`` on Linux (it inherits the kernel the coordinator loaded), else by a fork server or ``spawn``
(:func:`default_start_method`):

* the coordinator sends ``("run", batch_id, items)``; the worker streams back one ``("rec", …)`` message
  per finished run and ``("done", batch_id)``, so a worker that dies loses only the run it was computing:
  that run is given to another worker (a replacement is started), and a run during which workers died
  :data:`MAX_WORKER_DEATHS` times is recorded as failed (``error_kind`` "worker-died") instead of being
  retried forever;
* a reader thread in the worker drains the pipe, so neither side ever blocks on a full pipe, and exits
  the worker when the pipe closes (the coordinator is gone);
* each worker dies with its parent (``PR_SET_PDEATHSIG`` and a watchdog thread) and holds no copy of the
  parent's standard output or error (:func:`flexarm.sweep.worker.prepare_worker`);
* SIGINT is ignored by the workers: Ctrl-C reaches the whole process group, and the coordinator, which
  receives it too, stops them.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import signal
import sys
import threading
from collections import deque
from multiprocessing.connection import wait
from pathlib import Path

from .engine import BatchDone, BatchLost, Engine, Finished
from .spec import SweepError

__all__ = ["ProcessPoolEngine"]


#: What a worker imports; preloaded once by the fork server, so that its workers start without importing.
#: (A run's first call also imports the generated-code loader's SymPy and SciPy's optimizer: listed too.  numba
#: is not: a worker loads the cached kernel with llvmlite, flexarm.compiled.build.)
PRELOAD = ["flexarm.sweep.worker", "flexarm.runner", "flexarm.plant", "flexarm.analysis.metrics",
           "flexarm.compiled.loop", "flexarm.derivation.codegen"]


def default_start_method() -> str:
    """How worker processes are started.

    ``"fork"`` on Linux when this process runs no other thread: the workers inherit the kernel the
    coordinator has loaded (no import, no load: ready in ~0.1 s).  With other threads (a notebook kernel, a
    Dask client) forking could copy a lock another thread holds, so ``"forkserver"`` where available: one
    fresh server process imports flexarm once (:data:`PRELOAD`) and forks the workers, which then only load
    the cached kernel.  Elsewhere (Windows) ``"spawn"``: each worker imports flexarm and loads the kernel.
    """
    methods = multiprocessing.get_all_start_methods()
    if sys.platform.startswith("linux") and threading.active_count() == 1 and "fork" in methods:
        return "fork"
    if "forkserver" in methods:
        return "forkserver"
    return "spawn"


def _worker_main(conn, parent_pid, configs, context, inherited=()) -> None:
    """Body of a worker process (see the module docstring)."""
    from .record import close_private_descriptors
    from .worker import prepare_worker, run_task

    for fd in inherited:  # a forked worker holds copies of the coordinator's ends of the other pipes
        try:
            os.close(fd)
        except OSError:
            pass
    close_private_descriptors()  # and of the folder lock and the journal: never this process's to keep
    info = prepare_worker(parent_pid, configs)
    conn.send(("ready", info))
    inbox: queue.Queue = queue.Queue()

    def reader():
        try:
            while True:
                inbox.put(conn.recv())
        except (EOFError, OSError):  # the coordinator closed the pipe or died
            os._exit(0)

    threading.Thread(target=reader, name="flexarm-inbox", daemon=True).start()
    while True:
        msg = inbox.get()
        if msg[0] == "stop":
            break
        _, batch_id, items = msg
        for k, (rid, config) in enumerate(items):
            record, result = run_task(rid, config, context)
            conn.send(("rec", batch_id, k, record, result))
        conn.send(("done", batch_id))
    conn.close()


def _same_flexarm_in_the_fork_server() -> None:
    """Start this process's fork server with the flexarm that this process runs.

    The server is a new interpreter that imports :data:`PRELOAD` from its own ``sys.path`` (the
    environment's), not this process's: a flexarm found through a ``sys.path`` entry added at run time
    (pytest's ``pythonpath``, a notebook's ``sys.path.insert``) would otherwise be another installed copy.
    """
    from multiprocessing import forkserver

    root = str(Path(__file__).resolve().parents[2])
    saved = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = root + (os.pathsep + saved if saved else "")
    try:
        forkserver.ensure_running()
    finally:
        if saved is None:
            del os.environ["PYTHONPATH"]
        else:
            os.environ["PYTHONPATH"] = saved


class _Slot:
    """One worker process and what it was given."""

    def __init__(self, process, conn):
        self.process = process
        self.conn = conn
        self.batches: deque = deque()  # [batch_id, items, reported count], in the order sent
        self.info: dict | None = None


class ProcessPoolEngine(Engine):
    """``workers`` local worker processes (``spawn``: the same on Linux, macOS and Windows)."""

    name = "pool"

    def __init__(self, workers: int, start_method: str | None = None):
        self.requested_workers = int(workers)
        self.workers = self.requested_workers  # those started: no more than the runs given to start()
        self.start_method = start_method or default_start_method()
        self._ctx = multiprocessing.get_context(self.start_method)
        if self.start_method == "forkserver":
            self._ctx.set_forkserver_preload(PRELOAD)  # takes effect when this process's server first starts
        self._slots: list[_Slot] = []
        self._configs = []
        self._context = None
        self._closing = False
        self.worker_info: list[dict] = []  # what each worker reported when ready (warm-up, cache hits/misses)
        self.deaths = 0
        self.start_failures = 0

    def describe(self) -> str:
        return f"{self.workers} local worker processes ({self.start_method})"

    def start(self, representatives: list, runs: int, context) -> None:
        """Start ``min(requested workers, runs)`` local worker processes, each warmed up on ``representatives``
        (:meth:`flexarm.sweep.engine.Engine.start`; a forked worker inherits this process's kernels instead).

        Parameters
        ----------
        representatives : list of RunConfig
            One configuration per compiled path of the runs to come.
        runs : int
            How many runs the engine will be given.
        context : flexarm.sweep.worker.RunContext
            What every run needs besides its configuration.
        """
        self._configs = list(representatives)
        self._context = context
        # (started again after close(): a new pool, its own workers' reports)
        self._closing = False
        self.worker_info = []
        self.deaths = self.start_failures = 0
        # a worker without a run would only start, warm up and wait (and --jobs 300 for 10 runs forked for 13 s)
        self.workers = min(self.requested_workers, max(1, int(runs)))
        for _ in range(self.workers):
            self._spawn()

    def _spawn(self) -> _Slot:
        if self.start_method == "forkserver" and not self._slots and not self.worker_info:
            _same_flexarm_in_the_fork_server()
        parent_conn, child_conn = self._ctx.Pipe(duplex=True)
        inherited = [parent_conn.fileno()] + [s.conn.fileno() for s in self._slots] \
            if self.start_method == "fork" else []
        # A forked worker inherits what the coordinator's own warm-up loaded (run_sweep warms up before it
        # starts an engine): its warm-up would only repeat the short runs (~20-40 ms CPU per worker).
        configs = () if self.start_method == "fork" else self._configs
        proc = self._ctx.Process(target=_worker_main, name="flexarm-sweep-worker", daemon=True,
                                 args=(child_conn, os.getpid(), configs, self._context, inherited))
        proc.start()
        child_conn.close()  # the worker holds its end; this process keeps only its own
        slot = _Slot(proc, parent_conn)
        self._slots.append(slot)
        return slot

    def submit(self, batch_id: int, items: list) -> None:
        slot = min(self._slots, key=lambda s: sum(len(b[1]) - b[2] for b in s.batches))
        slot.batches.append([batch_id, items, 0])
        try:
            slot.conn.send(("run", batch_id, items))
        except OSError:  # it died just now: its sentinel reports the batch as lost
            pass

    def events(self, timeout: float) -> list:
        if not self._slots:
            return []
        by_object = {}
        for s in self._slots:
            by_object[s.conn] = s
            by_object[s.process.sentinel] = s
        out: list = []
        dead: list[_Slot] = []
        for obj in wait(list(by_object), timeout):
            slot = by_object[obj]
            if obj is slot.conn:
                try:
                    while slot.conn.poll():
                        self._message(slot, slot.conn.recv(), out)
                except (EOFError, OSError):
                    dead.append(slot)
            elif slot not in dead:
                try:  # drain what it sent before dying
                    while slot.conn.poll():
                        self._message(slot, slot.conn.recv(), out)
                except (EOFError, OSError):
                    pass
                dead.append(slot)
        for slot in dead:
            self._lost(slot, out)
        return out

    def _message(self, slot: _Slot, msg, out: list) -> None:
        kind = msg[0]
        if kind == "ready":
            slot.info = msg[1]
            self.worker_info.append(msg[1])
        elif kind == "rec":
            _, batch_id, k, record, result = msg
            slot.batches[0][2] = k + 1
            out.append(Finished(batch_id, k, record, result))
        elif kind == "done":
            slot.batches.popleft()
            out.append(BatchDone(msg[1]))

    def _lost(self, slot: _Slot, out: list) -> None:
        if slot not in self._slots:
            return
        self._slots.remove(slot)
        slot.process.join(timeout=1.0)
        code = slot.process.exitcode
        try:
            why = f"killed by signal {signal.Signals(-code).name}" if code is not None and code < 0 else f"exit code {code}"
        except ValueError:
            why = f"exit code {code}"
        reason = f"the worker process (pid {slot.process.pid}) died ({why})"
        started = slot.info is not None
        for n, (batch_id, items, reported) in enumerate(slot.batches):
            # a worker that never became ready was not running anything: no run is to blame
            out.append(BatchLost(batch_id, reason, running=reported if n == 0 and started else None))
        slot.batches.clear()
        slot.conn.close()
        self.deaths += 1
        if not started:
            self.start_failures += 1
            if not self.worker_info and self.start_failures >= self.workers:
                raise SweepError([f"the sweep's worker processes cannot start ({why}); a program read from standard "
                                  "input or an interactive session cannot start spawned workers: run it from a "
                                  "file, or use jobs=1 (this process)"])
        if not self._closing:
            self._spawn()  # keep the pool at its size; the lost runs go to whichever worker is free

    def close(self, cancel: bool = False) -> None:
        self._closing = True
        for slot in self._slots:
            if cancel:
                slot.process.terminate()
            else:
                try:
                    slot.conn.send(("stop",))
                except OSError:
                    pass
        for slot in self._slots:
            slot.process.join(timeout=0.5 if cancel else 5.0)
            if slot.process.is_alive():
                slot.process.kill()
                slot.process.join(timeout=2.0)
            slot.conn.close()
        self._slots.clear()
