"""The Dask engine: batches of runs as tasks on a ``dask.distributed`` cluster (needs the ``dask`` extra).

``DaskEngine(address="tcp://host:8786")`` submits to the workers of a running scheduler (``dask scheduler``
plus ``dask worker`` processes, ``dask-ssh``, dask-jobqueue, dask-kubernetes: see docs/sweeps.md);
``DaskEngine(n_workers=N)`` starts a ``LocalCluster`` of N single-threaded worker processes on this
machine and closes it at the end; with bokeh installed (the ``dask`` extra) it serves Dask's dashboard on
127.0.0.1 (port 8787, or a free one if that is taken: :attr:`DaskEngine.dashboard_link`) unless
``dashboard=False``.  Its worker processes are forked from a single-threaded copy of this process
(:mod:`flexarm.sweep.forked_workers`: ~0.03 s each instead of ~1.2 s for an interpreter that imports
distributed and flexarm), unless this process already runs other threads or the user's Dask configuration
chooses ``distributed.worker.multiprocessing-method``; then Dask's nannies spawn them.

**Tasks are named after what they run**: a batch's key is ``run <scenario>-<token>-<batch>: <scenario>
point 3 (arm.EI=900, ...)`` (or ``points 4-11 (8 runs)``), so the dashboard groups the sweep's tasks under
``run <scenario>`` (Dask's key prefix; a ``-`` in the scenario's name is ``_`` there) and shows each task's
points (:func:`task_key`).

**Workers are prepared once** by a worker plugin (:class:`FlexarmWorkerPlugin`, registered with
``Client.register_plugin``, so that a worker joining later, or started again after it died, gets it too):

* it checks that the worker runs the same flexarm code (version and model fingerprint) as this process;
  a mismatch stops the sweep with the worker named, instead of mixing results of two models;
* it installs the compiled kernels that this process built or loaded for the plan (the cached machine code
  of :mod:`flexarm.compiled.build`, shipped inside the plugin) into the worker's own artefact cache when the
  worker does not have it, so that a worker on another machine loads it instead of compiling it again
  (reused when the worker's CPU and toolchain match; the cache key says so, otherwise it compiles);
* it loads the kernel (:func:`flexarm.sweep.worker.warm_up`) and keeps the kernels it loaded and built, which
  :meth:`DaskEngine.worker_info` reports (a miss is a compilation); a forked local worker holds the kernels
  this process loaded already and loads nothing (its counts are then this process's, inherited);
* a worker of a ``LocalCluster`` also dies with this process (spawned: :func:`flexarm.sweep.worker.watch_parent`;
  forked: its parent-death signal, the fork server's own dying with this process).

**A local cluster idles cheaply**: the ``LocalCluster`` this engine starts runs Dask's periodic background work
(event-loop ticks, the workers' profiler, memory and system monitors, the client's scheduler-info poll) at the
slower intervals of :data:`LOCAL_CLUSTER_CONFIG` (without the dashboard, also :data:`LOCAL_NO_DASHBOARD_CONFIG`),
unless the user's Dask configuration sets them, asks its workers for a heartbeat every :data:`LOCAL_HEARTBEAT_S`,
and checks whether it is idle or without workers every :data:`LOCAL_CHECKS_S` when no timeout acts on it; a
scheduler at an address runs as it was configured.  Its forked workers inherit what every Dask process computes
once (:func:`_fill_caches_for_forked_workers`).

**Failures.**  A worker that dies mid-task: the scheduler gives its task to another worker (the runs of
that batch are recomputed there; none is recorded twice, records are written here).  A batch that killed
``distributed.scheduler.allowed-failures`` workers (3 by default) comes back as ``KilledWorker``; the
executor then retries its runs one per task, and a single run that kills its workers again is recorded as
failed (error_kind "worker-died").  A run that raises is an ordinary failed record (never retried).
"""

from __future__ import annotations

import logging
import os
import queue
import socket
import sys
import time
import uuid
from pathlib import Path

from ..errors import check_real
from ..optional import require
from .engine import UNKNOWN, BatchDone, BatchLost, Engine, Finished
from .addresses import scheduler_address
from .spec import SweepError

distributed = require("distributed", "dask", "flexarm sweep --scheduler (a Dask cluster)", package="dask[distributed]")
from distributed import WorkerPlugin  # after the check above, which names the extra

from .forked_workers import ForkedWorker, ForkServer, can_fork  # noqa: E402  (needs distributed)

__all__ = ["DaskEngine", "FlexarmWorkerPlugin", "WorkerMismatch", "kernel_files", "task_key"]

_PREPARED: dict = {}  # plugin name -> what its setup measured on this worker
_IDENTITY: dict = {}


class WorkerMismatch(RuntimeError):
    """A worker runs other flexarm code than the coordinating process."""


def code_identity() -> dict:
    """flexarm version and model fingerprint of this process (computed once)."""
    if not _IDENTITY:
        from ..version import __version__
        from .record import model_fingerprint

        _IDENTITY.update(flexarm=__version__, model=model_fingerprint())
    return dict(_IDENTITY)


def kernel_files(configs=None) -> list:
    """The compiled-kernel artefacts this process has loaded (after :func:`flexarm.sweep.worker.warm_up` of
    the plan: every kernel the sweep's runs use, whatever the structural model), from its cache:
    ``(name, bytes, mtime)`` of each kernel's record, object code and assembled source
    (:func:`flexarm.compiled.build.artefact_files`)."""
    from ..compiled.build import artefact_files

    return artefact_files()


def install_kernel_files(files) -> int:
    """Write shipped kernel artefacts into this process's cache where they are missing; returns how many
    were written (:func:`flexarm.compiled.build.install_artefacts`)."""
    from ..compiled.build import install_artefacts

    return install_artefacts(files)


class FlexarmWorkerPlugin(WorkerPlugin):
    """Prepares a Dask worker for the runs of one sweep (see the module docstring)."""

    def __init__(self, name: str, configs, files, identity: dict, parent_pid: int | None):
        self.name = name
        self.configs = configs
        self.files = files
        self.identity = identity
        self.parent_pid = parent_pid

    def setup(self, worker=None):
        from .worker import detach_std_streams, warm_up, watch_parent

        mine = code_identity()
        if mine != self.identity:
            _PREPARED[self.name] = {"error": f"worker has flexarm {mine['flexarm']} model {mine['model'][:12]}, the "
                                             f"sweep flexarm {self.identity['flexarm']} model "
                                             f"{self.identity['model'][:12]}"}
            return
        if self.parent_pid is not None and os.getppid() == self.parent_pid:  # a LocalCluster worker
            watch_parent(self.parent_pid)
            detach_std_streams()
        installed = install_kernel_files(self.files) if self.files else 0
        info = warm_up(self.configs)
        _PREPARED[self.name] = {**info, "installed_files": installed, "pid": os.getpid(),
                                "host": socket.gethostname()}


def _fill_caches_for_forked_workers() -> None:
    """Compute here, before the fork server is forked, what every Dask process computes once and caches, so
    that forked workers inherit it instead of each computing it again: the package versions a worker sends
    the scheduler when it registers (``distributed.versions.get_versions``: ~9 ``importlib.metadata`` look-ups,
    also asked by this process's client and scheduler), :func:`code_identity`, which the worker plugin
    compares with this process's (a forked worker runs this process's code, so its identity is this one's;
    a spawned or remote worker computes its own), and the modules of a worker's HTTP routes
    (``distributed.worker.http.routes``), which a worker imports as it starts."""
    import importlib

    import dask.config
    from distributed.versions import get_versions

    get_versions()
    code_identity()
    for module in ("tornado.platform.asyncio", *dask.config.get("distributed.worker.http.routes", [])):
        try:
            importlib.import_module(module)
        except ImportError:  # the worker will say so itself
            pass


def _prepared(name: str) -> dict:
    return _PREPARED.get(name, {"error": "the flexarm worker plugin did not run on this worker"})


def task_key(name: str, token: str, batch_id: int) -> str:
    """The Dask key of a batch: ``run <scenario>-<token>-<batch>: <name>``.  Dask's dashboard groups tasks by
    the key's prefix (``dask.utils.key_split``: up to the first ``-`` followed by a word that is not all
    letters), so the prefix is ``run <scenario>`` with the scenario's own ``-`` written ``_``."""
    scenario = name.split(" point", 1)[0]
    return f"run {scenario.replace('-', '_')}-{token}-{batch_id}: {name}"


def _run_batch(items, context, plugin: str):
    """The task: check this worker was prepared for the sweep, then run the batch."""
    from .worker import run_batch

    info = _PREPARED.get(plugin)
    if info is None or "error" in info:
        raise WorkerMismatch((info or {}).get("error", "the flexarm worker plugin did not run on this worker"))
    return run_batch(items, context)


#: Dask's periodic background work in the processes of a ``LocalCluster`` that flexarm starts, slowed down: an event-
#: loop tick every 20 ms (it only detects a blocked loop), the worker's statistical profiler sampling its thread every
#: 10 ms (the dashboard's profile page), the nanny polling its worker's memory every 100 ms and the system monitor
#: every 500 ms.  Idle, they cost ~0.095 CPU-s per second of wall time in a 2-worker cluster (0.37 coordinator,
#: 0.58 workers per 10 s), ~0.014 with these values (measured, docs/performance.md "Sweeps"), which a sweep pays for
#: as long as it runs.  A key the user's Dask configuration sets is left as it is (:func:`local_cluster_config`).
LOCAL_CLUSTER_CONFIG = {
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.client.scheduler-info-interval": "10s",
}


#: Seconds between a worker's heartbeats to the scheduler of a ``LocalCluster`` flexarm starts (Dask asks for 0.5 s
#: below 11 workers).  A heartbeat carries the worker's metrics for the dashboard and its liveness for the worker
#: TTL (5 min); a dead local worker is noticed at once by its closed connection, and its process by its parent.
#: Idle for 20 s, a 2-worker cluster's heartbeats cost 0.16 of its 0.30 CPU-s (0.5 s interval; 0.14 with 5 s).
LOCAL_HEARTBEAT_S = 5.0


#: Seconds between the idle and no-workers checks of a ``LocalCluster``'s scheduler that has neither timeout
#: (Dask: 0.25 s).  Idle, with :data:`LOCAL_NO_DASHBOARD_CONFIG`: the coordinating process's event loop 20 -> 15 ms
#: of CPU per 5 s (3 pairs, 2026-12-24 08:10 UTC, load ~5).
LOCAL_CHECKS_S = 5.0


class _LocalScheduler(distributed.Scheduler):
    """Dask's scheduler, asking the workers of a local cluster for a heartbeat every :data:`LOCAL_HEARTBEAT_S`."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # Dask checks every 250 ms whether the scheduler is idle or without workers, to act on its idle and
        # no-workers timeouts; without them (a local cluster's defaults) the checks only keep `idle_since`
        for name, timeout in (("idle-timeout", self.idle_timeout), ("no-workers-timeout", self.no_workers_timeout)):
            callback = self.periodic_callbacks.get(name)
            if callback is not None and timeout is None:
                callback.callback_time = LOCAL_CHECKS_S * 1000

    def heartbeat_worker(self, **kwargs):
        reply = super().heartbeat_worker(**kwargs)
        if isinstance(reply, dict) and "heartbeat-interval" in reply:
            reply["heartbeat-interval"] = max(reply["heartbeat-interval"], LOCAL_HEARTBEAT_S)
        return reply


class _LocalCluster(distributed.LocalCluster):
    """Dask's ``LocalCluster`` with :class:`_LocalScheduler` as its scheduler."""

    async def _start(self):
        if self.scheduler_spec and self.scheduler_spec.get("cls") is distributed.Scheduler:
            self.scheduler_spec = {**self.scheduler_spec, "cls": _LocalScheduler}
        await super()._start()


#: What a ``LocalCluster`` without the dashboard changes besides :data:`LOCAL_CLUSTER_CONFIG`: the system monitor
#: (each process's CPU, memory, network and disk counters through psutil, which only the dashboard's pages and the
#: workers' table show) every 10 s instead of 2 s.  Idle for 5 s, a 2-worker cluster's workers 14-19 -> 9 ms CPU
#: (2026-12-24 08:10 UTC, load ~5).
LOCAL_NO_DASHBOARD_CONFIG = {"distributed.admin.system-monitor.interval": "10s"}


def local_cluster_config(dashboard: bool = True) -> dict:
    """The :data:`LOCAL_CLUSTER_CONFIG` entries (and, without the dashboard, :data:`LOCAL_NO_DASHBOARD_CONFIG`'s)
    the user has not set: neither in Dask's configuration files nor its ``DASK_*`` environment variables
    (``dask.config.collect``), nor, in this process, to a value other than distributed's default (a
    ``dask.config.set`` to the default value itself cannot be told from no setting)."""
    import dask.config

    defaults = dask.config.merge(*dask.config.defaults)
    users = dask.config.collect()
    out = {}
    wanted = LOCAL_CLUSTER_CONFIG if dashboard else {**LOCAL_CLUSTER_CONFIG, **LOCAL_NO_DASHBOARD_CONFIG}
    for key, value in wanted.items():
        unset = object()
        if dask.config.get(key, unset, config=users) is not unset:
            continue
        if dask.config.get(key, None) == dask.config.get(key, None, config=defaults):
            out[key] = value
    return out


def _dashboard_address(wanted: bool) -> str | None:
    """Where a LocalCluster serves its dashboard: 127.0.0.1:8787 (this machine only; Dask moves to a free port
    when 8787 is taken) when bokeh is installed, else None (Dask would only warn that it is missing)."""
    import importlib.util

    return "127.0.0.1:8787" if wanted and importlib.util.find_spec("bokeh") is not None else None


#: Largest first frame of a Dask handshake accepted by :func:`_read_greeting` (it is ~100 bytes).
_GREETING_MAX = 1 << 16


def _recv_exactly(sock, n: int, deadline: float) -> bytes | None:
    """``n`` bytes from ``sock`` before ``deadline`` (time.monotonic), or None (timeout, or the peer closed)."""
    data = b""
    while len(data) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            return None
        sock.settimeout(min(left, 0.5))  # short slices: a Ctrl-C meanwhile ends the wait at once
        try:
            chunk = sock.recv(n - len(data))
        except socket.timeout:
            continue
        except OSError:
            return None
        if not chunk:
            return None
        data += chunk
    return data


def _read_greeting(sock, timeout: float) -> str:
    """"dask" if the peer's first frame is a Dask handshake (distributed's TCP framing: an 8-byte little-endian
    length, then msgpack naming ``pickle-protocol``), "silent" if it sent nothing within ``timeout`` s, else
    "other"."""
    deadline = time.monotonic() + timeout
    head = _recv_exactly(sock, 8, deadline)
    if head is None:
        return "silent"
    size = int.from_bytes(head, "little")
    if not 0 < size <= _GREETING_MAX:
        return "other"
    body = _recv_exactly(sock, size, deadline)
    return "dask" if body is not None and b"pickle-protocol" in body else "other"


def _answers_http(sock, timeout: float) -> bool:
    """Whether the (silent) peer answers an HTTP request."""
    try:
        sock.sendall(b"HEAD / HTTP/1.0\r\nHost: flexarm\r\n\r\n")
    except OSError:
        return False
    reply = _recv_exactly(sock, 5, time.monotonic() + timeout)
    return reply == b"HTTP/"


def _interrupted_sync_noise(record: logging.LogRecord) -> bool:
    """False for the one log record distributed's ``sync`` leaves on a Ctrl-C that arrives before its
    coroutine's future exists: its ``cancel`` callback then reads the unbound ``future`` (a ``NameError`` in
    distributed/utils.py, logged by tornado with a traceback beside the command's one-line interrupt message).
    Every other record passes (a filter of the ``tornado.application`` logger, added when a Dask sweep starts)."""
    exc = record.exc_info[1] if record.exc_info else None
    if not isinstance(exc, NameError):
        return True
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    code = tb.tb_frame.f_code if tb is not None else None
    return not (code is not None and code.co_name == "cancel"
                and code.co_filename.replace("\\", "/").endswith("distributed/utils.py"))


class DaskEngine(Engine):
    """Runs batches as Dask tasks (see the module docstring).

    Parameters
    ----------
    address : str, optional
        Scheduler address (``tcp://host:8786``; ``host:8786`` is taken as tcp, checked by
        :func:`~flexarm.sweep.addresses.scheduler_address`); None starts a ``LocalCluster``.
    n_workers : int, optional
        Worker processes of the ``LocalCluster``.
    connect_timeout : float
        Seconds to wait for the scheduler's TCP connection, for its handshake, for the client to connect, and for
        its first worker (each; > 0).
    dashboard : bool
        Serve Dask's dashboard from the ``LocalCluster`` (with bokeh installed; ~0.8 s CPU to start it).
    fork_workers : bool, optional
        Start the ``LocalCluster``'s workers by forking this process (:mod:`flexarm.sweep.forked_workers`; only
        when it runs no other thread); False: Dask's nannies spawn them.  None (default): forked unless the
        user's Dask configuration sets ``distributed.worker.multiprocessing-method``.
    names : tuple of str
        How the caller gave ``address`` and ``connect_timeout``, for the messages: the keywords ``("scheduler",
        "connect_timeout")`` by default (``scheduler = 'tcp://host' is invalid: no port``); ``flexarm sweep``
        passes its options ``("--scheduler", "--connect-timeout")`` (``--scheduler 'tcp://host'``).
    """

    name = "dask"
    #: A Dask task costs ~10-20 ms of CPU between client, scheduler and worker on a 2-core machine (measured,
    #: docs/performance.md): a second of work per task keeps that within ~2 % of the runs.
    task_seconds = 1.0
    #: ~11 ms of CPU per task (client, scheduler and worker; 100 one-run tasks against 4 of 25 runs on the 100-run
    #: base sweep, local:2, 2026-12-24): the last batches of a sweep hold at least ~0.2 s of work.
    task_cost_s = 0.011

    def __init__(self, address: str | None = None, n_workers: int | None = None, connect_timeout: float = 10.0,
                 dashboard: bool = True, fork_workers: bool | None = None,
                 names: tuple[str, str] = ("scheduler", "connect_timeout")):
        self.names = names
        self.dashboard = dashboard
        self.fork_workers = fork_workers
        # (refused here, with the same words as the commands' options: a port is needed to connect at all)
        self.address = None if address is None else scheduler_address(address, names[0])
        self.n_workers = n_workers
        self.connect_timeout = check_real(names[1], connect_timeout, lo=0.0, lo_open=True,
                                          what="seconds to wait for the Dask scheduler and its first worker")
        self.client = None
        self.cluster = None
        self.fork_server = None
        self._context = None
        self._checked = False
        self._fresh()

    def _fresh(self) -> None:
        """The state of one start (:meth:`start` again after :meth:`close`: new task keys and plugin name, so that
        nothing of the previous start's tasks is taken for this one's)."""
        self._names: dict = {}  # batch id -> what it runs (name_batch)
        self._started = ""  # how the local cluster's workers were started, for describe()
        self.workers = self.n_workers or 1
        self._futures: dict = {}  # key -> (batch_id, items, future)
        self._done: queue.Queue = queue.Queue()
        self._token = uuid.uuid4().hex[:8]
        self._plugin = f"flexarm-sweep-{self._token}"
        self._batches = 0
        self.info: dict = {}

    def describe(self) -> str:
        where = f"the Dask scheduler at {self.address}" if self.address else "a local Dask cluster" + self._started
        link = f" (dashboard {self.dashboard_link})" if self.dashboard_link else ""
        return f"{self.workers} worker thread(s) of {where}{link}"

    @property
    def dashboard_link(self) -> str | None:
        """The dashboard's status page (``http://127.0.0.1:8787/status``), None without one (no bokeh)."""
        if self.client is None or (self.address is None and not self.dashboard):
            return None  # (a LocalCluster without the dashboard still serves Dask's HTTP routes, no bokeh page)
        try:
            info = self.client.scheduler_info()
        except Exception:
            return None
        return self.client.dashboard_link if "dashboard" in info.get("services", {}) else None

    # ----------------------------------------------------------------- start
    def check(self) -> None:
        """A scheduler address: :meth:`_check_reachable`, once (a ``LocalCluster`` is started by :meth:`start`)."""
        if self.address is not None and not self._checked:
            self._check_reachable()
            self._checked = True

    def _check_reachable(self) -> None:
        """Fail within the connect timeout, saying what was tried, unless a Dask scheduler answers at the address.

        A ``Client`` would retry for long when nothing listens, and wait without end on a port that accepts
        connections but is not a scheduler (a silent socket, an HTTP server such as the scheduler's own
        dashboard on 8787): after the TCP connection it reads the peer's handshake with no time limit.  A Dask
        scheduler sends its handshake (a length-prefixed frame naming its compression, Python and pickle
        protocol) as soon as it accepts a connection, so here the TCP connection and that first frame are each
        awaited at most ``connect_timeout`` s; a peer that sends nothing is then asked for HTTP, to say which.
        """
        timeout_name = self.names[1]  # as the caller gave it: the keyword, or flexarm sweep's option
        proto, _, rest = self.address.partition("://")
        if proto not in ("tcp", "tls"):
            return
        host, _, port = rest.rpartition(":")
        host = host.strip("[]") or "127.0.0.1"
        port_number = int(port.split("/")[0])  # (digits: scheduler_address checked it in __init__)
        limit = self.connect_timeout
        tried = f"connected to {host}:{port_number} and waited {limit:g} s ({timeout_name}) for its handshake"
        try:
            sock = socket.create_connection((host, port_number), timeout=min(limit, 5.0))
        except OSError as exc:
            raise SweepError([f"cannot reach the Dask scheduler at {self.address}: {exc.strerror or exc}; start one "
                              "(`dask scheduler`, then `dask worker ADDRESS`) or check the address"]) from None
        with sock:
            if proto == "tls":
                return  # the handshake comes after TLS's own, which the Client bounds by its timeout
            greeting = _read_greeting(sock, limit)
            if greeting == "dask":
                return
            if greeting == "silent":
                web = _answers_http(sock, min(limit, 2.0))
                what = ("it answers HTTP instead: a web server (the scheduler's dashboard is on 8787, its own port "
                        "8786 by default)" if web else "it sent nothing (a Dask scheduler greets every client at "
                        "once)")
            else:
                what = "it sent something other than the Dask handshake"
        raise SweepError([f"{self.address} accepts connections but is not a Dask scheduler: {what}; {tried}: check "
                          f"the address and port, or give a longer {timeout_name} for a slow network"])

    def start(self, representatives: list, runs: int, context) -> None:
        """Start a local cluster (or connect to the scheduler) and prepare every worker on ``representatives``
        (:meth:`flexarm.sweep.engine.Engine.start`).

        Parameters
        ----------
        representatives : list of RunConfig
            One configuration per compiled path of the runs to come: the kernels each worker loads.
        runs : int
            How many runs the engine will be given (unused: a cluster's size is its own).
        context : flexarm.sweep.worker.RunContext
            What every run needs besides its configuration.
        """
        from distributed import Client

        self._fresh()
        self._context = context
        for name in ("distributed", "distributed.worker", "distributed.nanny", "distributed.scheduler",
                     "distributed.core", "distributed.comm"):
            logging.getLogger(name).setLevel(logging.ERROR)
        tornado_log = logging.getLogger("tornado.application")
        if _interrupted_sync_noise not in tornado_log.filters:
            tornado_log.addFilter(_interrupted_sync_noise)
        reps = list(representatives)
        if self.address is None:
            import dask.config

            # the servers read the intervals when they start; the fork server's workers inherit the configuration,
            # the nannies pass it to theirs
            with dask.config.set(local_cluster_config(dashboard=_dashboard_address(self.dashboard) is not None)):
                fork = self._fork_workers() if self.fork_workers is None else (self.fork_workers and can_fork())
                if fork:
                    _fill_caches_for_forked_workers()
                self.fork_server = ForkServer.start() if fork else None
                self._started = (" (worker processes forked from this one)" if self.fork_server else
                                 " (worker processes spawned by Dask's nannies)")
                how = {"worker_class": ForkedWorker, "fork_server": self.fork_server} if self.fork_server else {}
                try:
                    self.cluster = _LocalCluster(n_workers=self.n_workers, threads_per_worker=1, processes=True,
                                                dashboard_address=_dashboard_address(self.dashboard),
                                                silence_logs=logging.ERROR, **how)
                    self.client = Client(self.cluster, set_as_default=False, timeout=self.connect_timeout)
                except BaseException:
                    self.close(cancel=True)
                    raise
            files, parent = [], os.getpid()  # same disk: the workers load this process's cache directly
            # forked workers hold the kernels this process loaded (the executor's warm-up): nothing to load again
            reps = [] if self.fork_server else reps
        else:
            if not self._checked:
                self._check_reachable()
            try:
                self.client = Client(self.address, set_as_default=False, timeout=self.connect_timeout)
            except (OSError, TimeoutError) as exc:
                raise SweepError([f"cannot connect to the Dask scheduler at {self.address} within "
                                  f"{self.connect_timeout:g} s: {exc}"]) from None
            files, parent = kernel_files(reps), None
        try:  # a local cluster's forked workers connect after it started: wait for all of them
            self.client.wait_for_workers(self.n_workers if self.fork_server else 1, timeout=self.connect_timeout)
        except (TimeoutError, OSError):
            self.close(cancel=True)
            raise SweepError([f"no Dask worker connected to the scheduler at {self.address} within "
                              f"{self.connect_timeout:g} s: start workers with `dask worker {self.address}`"]) from None
        identity = code_identity()
        self.client.register_plugin(FlexarmWorkerPlugin(self._plugin, reps, files, identity, parent),
                                    name=self._plugin)
        self.info = self.client.run(_prepared, self._plugin)
        bad = {w: i["error"] for w, i in self.info.items() if "error" in i}
        if bad:
            self.close(cancel=True)
            raise SweepError([f"Dask worker {w}: {why}; install the same flexarm on every worker" for w, why in bad.items()])
        self.workers = max(1, sum(w.get("nthreads", 1) for w in self.client.scheduler_info()["workers"].values()))

    @staticmethod
    def _fork_workers() -> bool:
        """Whether the local cluster's workers are forked (:mod:`flexarm.sweep.forked_workers`): when this process
        runs no other thread (:func:`~flexarm.sweep.forked_workers.can_fork`) and the user's Dask configuration
        does not choose how nannies start workers (``distributed.worker.multiprocessing-method``, else spawned
        by Dask's nannies)."""
        import dask.config

        key, unset = "distributed.worker.multiprocessing-method", object()
        defaults = dask.config.merge(*dask.config.defaults)
        chosen = dask.config.get(key, unset, config=dask.config.collect()) is not unset or \
            dask.config.get(key, None) != dask.config.get(key, None, config=defaults)
        return not chosen and can_fork()

    def worker_info(self) -> dict:
        """Worker address -> what the plugin measured there (warm-up s, kernels loaded and built, pid)."""
        if self.client is not None:
            try:
                self.info = self.client.run(_prepared, self._plugin)
            except Exception:
                pass
        return self.info

    # ----------------------------------------------------------------- batches
    def name_batch(self, batch_id: int, name: str) -> None:
        self._names[batch_id] = name

    def submit(self, batch_id: int, items: list) -> None:
        key = task_key(self._names.pop(batch_id, f"flexarm batch {batch_id}"), self._token, batch_id)
        fut = self.client.submit(_run_batch, items, self._context, self._plugin, key=key, pure=False)
        self._futures[key] = (batch_id, items, fut)
        fut.add_done_callback(self._done.put)
        if self._batches == 0 or self._batches % 16 == 0:  # workers may have joined or left
            try:
                self.workers = max(1, sum(w.get("nthreads", 1)
                                          for w in self.client.scheduler_info()["workers"].values()))
            except Exception:
                pass
        self._batches += 1

    def events(self, timeout: float) -> list:
        from distributed import KilledWorker

        try:
            done = [self._done.get(timeout=timeout)]
        except queue.Empty:
            return []
        while True:
            try:
                done.append(self._done.get_nowait())
            except queue.Empty:
                break
        out: list = []
        for fut in done:
            entry = self._futures.pop(fut.key, None)
            if entry is None:
                continue
            batch_id, items, _ = entry
            if fut.status == "finished":
                for k, (record, result) in enumerate(fut.result()):
                    out.append(Finished(batch_id, k, record, result))
                out.append(BatchDone(batch_id))
            elif fut.status == "cancelled":
                continue
            else:
                exc = fut.exception()
                if isinstance(exc, KilledWorker):
                    out.append(BatchLost(batch_id, f"its Dask workers died while running it ({exc})", UNKNOWN))
                elif isinstance(exc, WorkerMismatch):
                    raise SweepError([f"a Dask worker cannot run this sweep: {exc}; install the same flexarm "
                                      "on every worker"])
                else:  # the task itself failed on the worker (not a run: those never raise)
                    from .worker import worker_identity

                    for k, (rid, _) in enumerate(items):
                        out.append(Finished(batch_id, k, {
                            "run_id": rid, "status": "failed", "error_kind": "exception", "metrics": {},
                            "error": f"the Dask task failed: {type(exc).__name__}: {exc}",
                            "worker": worker_identity("dask")}))
                    out.append(BatchDone(batch_id))
            fut.release()
        return out

    def close(self, cancel: bool = False) -> None:
        if self.client is not None:
            if cancel:
                for name in ("distributed", "tornado", "asyncio"):
                    logging.getLogger(name).setLevel(logging.CRITICAL)
            try:
                if self._futures:
                    self.client.cancel([f for _, _, f in self._futures.values()], force=True)
                self._futures.clear()
                if self.address is not None:
                    try:
                        self.client.unregister_worker_plugin(self._plugin)
                    except Exception:
                        pass
                self.client.close(timeout=5)
            except Exception:
                pass
            self.client = None
        if self.cluster is not None:
            try:
                self.cluster.close(timeout=10)
            except Exception:
                pass
            self.cluster = None
        if self.fork_server is not None:
            self.fork_server.close()  # reaped: the workers' CPU time is counted in this process's children's
            self.fork_server = None
        time.sleep(0)  # let the loop thread finish closing
