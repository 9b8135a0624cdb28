"""Dask worker processes forked from a copy of this process: a ``LocalCluster`` whose workers start in ~30 ms.

A ``LocalCluster``'s nannies start each worker with ``multiprocessing``'s ``spawn``: a new interpreter that
imports distributed (~0.8 s CPU) and flexarm and loads the compiled kernel (~0.4 s), ~1.2 s of CPU per worker
and ~24 ms per run of a 100-run sweep on two workers.  Forking this process instead would inherit all of it,
but once a cluster runs, this process has threads (the event loop's, the nannies' process watchers, the
client's), and a fork copies whatever lock one of them holds at that instant into a child that never
releases it.

So :class:`ForkServer` forks this process **once, while it runs no other thread** (the executor has already
loaded the sweep's kernels, :func:`flexarm.sweep.worker.warm_up`): the copy (the *fork server*) stays
single-threaded for its whole life, a loop that reads requests on a pipe, forks a Dask worker process for
each (:func:`_worker_process`: a plain ``distributed.Worker`` in a fresh event loop, connected to the
scheduler on 127.0.0.1), reaps them and reports their exit.  Every worker is thus forked from a process with
one thread: the same safety as ``fork`` in :mod:`flexarm.sweep.pool` (numba's threading layer is never
started: flexarm's kernels are serial, and OpenBLAS's own threads are re-created by its ``pthread_atfork``
handlers).

:class:`ForkedWorker` is the worker class of the ``LocalCluster`` (``distributed.deploy.spec.ProcessInterface``),
and does a nanny's job for its worker: it starts it, restarts it when it dies abnormally (a signal or a
non-zero exit, as a nanny does; the scheduler meanwhile gives its task to another worker), and kills it when
the cluster closes it.  The scheduler, the client and the workers are Dask's own; only the processes are
started otherwise.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
import signal
import sys
import threading
import time

from distributed.core import Status
from distributed.deploy.spec import ProcessInterface

__all__ = ["ForkServer", "ForkedWorker", "can_fork"]


def can_fork() -> bool:
    """Whether this process may fork its fork server now: Linux (``fork``, and ``prctl`` for the children to die
    with their parent) and no thread but this one (:func:`threading.active_count`)."""
    return (sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1)


def _die_with_parent() -> None:
    """SIGKILL this process when its parent dies (Linux ``PR_SET_PDEATHSIG``; no thread is started)."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    except Exception:  # pragma: no cover - the pipe's end-of-file still ends the server
        pass


class ForkServer:
    """A single-threaded copy of this process that forks Dask worker processes on request (module docstring).

    Created by :meth:`start` (None unless :func:`can_fork`); :meth:`close` ends it and its workers and reaps it,
    so that their CPU time is counted in this process's children's.
    """

    def __init__(self, pid: int, conn):
        self.pid = pid
        self.conn = conn  # requests out, ("forked", token, pid) and ("exit", pid, code) back
        self._waiting: dict = {}  # token -> future of the forked pid
        self._workers: dict = {}  # pid -> ForkedWorker
        self._tokens = 0
        self._reading: asyncio.AbstractEventLoop | None = None
        self.closed = False

    @classmethod
    def start(cls) -> "ForkServer | None":
        if not can_fork():
            return None
        from .record import close_private_descriptors
        from .worker import detach_std_streams

        ours, theirs = multiprocessing.get_context("fork").Pipe(duplex=True)
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:  # the fork server
            code = 1
            try:
                ours.close()
                close_private_descriptors()  # the folder's lock and journal are the coordinator's alone
                detach_std_streams()  # a reader of the coordinator's output must not wait for the workers
                _die_with_parent()
                if os.getppid() != parent:
                    os._exit(1)
                _serve(theirs)
                code = 0
            finally:
                os._exit(code)
        theirs.close()
        return cls(pid, ours)

    # ---------------------------------------------------------------- in the cluster's event loop
    def _listen(self) -> None:
        if self._reading is None:
            loop = self._reading = asyncio.get_running_loop()
            loop.add_reader(self.conn.fileno(), self._read)

    def _read(self) -> None:
        try:
            while self.conn.poll():
                msg = self.conn.recv()
                if msg[0] == "forked":
                    fut, worker = self._waiting.pop(msg[1], (None, None))
                    if fut is not None:
                        self._workers[msg[2]] = worker  # before its exit can be read
                        if not fut.done():
                            fut.set_result(msg[2])
                elif msg[0] == "exit":
                    worker = self._workers.pop(msg[1], None)
                    if worker is not None:
                        worker._exited(msg[2])
        except (EOFError, OSError):  # the server is gone: so are its workers
            self._stop_reading()
            for fut, _ in self._waiting.values():
                if not fut.done():
                    fut.set_exception(RuntimeError("the flexarm fork server of the Dask workers died"))
            self._waiting.clear()
            for pid, worker in list(self._workers.items()):
                self._workers.pop(pid, None)
                worker._exited(-signal.SIGKILL)

    def _stop_reading(self) -> None:
        if self._reading is not None:
            try:
                self._reading.remove_reader(self.conn.fileno())
            except (ValueError, OSError):
                pass
            self._reading = None

    async def fork(self, worker: "ForkedWorker", scheduler: str, options: dict) -> int:
        """Fork a worker process connecting to ``scheduler`` with ``distributed.Worker`` ``options``; its pid."""
        self._listen()
        self._tokens += 1
        token = self._tokens
        fut = asyncio.get_running_loop().create_future()
        self._waiting[token] = (fut, worker)
        self.conn.send(("fork", token, scheduler, options))
        return await fut

    def kill(self, pid: int, sig: int = signal.SIGTERM) -> None:
        """Send ``sig`` to worker ``pid`` (by the server, whose child it is while it has not reported its exit)."""
        try:
            self.conn.send(("kill", pid, int(sig)))
        except OSError:
            pass

    def close(self, timeout: float = 5.0) -> None:
        """End the server (its workers are killed by it, or by their parent-death signal) and reap it."""
        if self.closed:
            return
        self.closed = True
        self._stop_reading()
        try:
            self.conn.close()  # end of file: the server kills its workers, reaps them and exits
        except OSError:
            pass
        deadline = time.monotonic() + timeout
        while True:
            try:
                done, _ = os.waitpid(self.pid, os.WNOHANG)
            except ChildProcessError:
                return
            if done:
                return
            if time.monotonic() > deadline:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
                return
            time.sleep(0.005)


def _serve(conn) -> None:
    """The fork server's loop (single-threaded): fork a worker per request, reap them, report each exit;
    at end of file on the pipe (the coordinator closed it, or died) kill the workers and return."""
    import selectors

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the process group: the coordinator decides
    children: set = set()
    sel = selectors.DefaultSelector()
    sel.register(conn.fileno(), selectors.EVENT_READ)
    try:
        while True:
            ready = sel.select(timeout=0.2)
            while children:  # reap (their CPU time is then counted in this process's children's)
                try:
                    pid, status = os.waitpid(-1, os.WNOHANG)
                except ChildProcessError:
                    break
                if pid == 0:
                    break
                children.discard(pid)
                conn.send(("exit", pid, os.waitstatus_to_exitcode(status)))
            if not ready:
                continue
            try:
                msg = conn.recv()
            except (EOFError, OSError):
                break
            if msg[0] == "fork":
                _, token, scheduler, options = msg
                pid = os.fork()
                if pid == 0:
                    code = 1
                    try:
                        sel.close()
                        conn.close()
                        code = _worker_process(scheduler, options)
                    finally:
                        os._exit(code)
                children.add(pid)
                conn.send(("forked", token, pid))
            elif msg[0] == "kill":
                if msg[1] in children:
                    os.kill(msg[1], msg[2])
    finally:
        for pid in children:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        for pid in children:
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:
                pass


def _worker_process(scheduler: str, options: dict) -> int:
    """A Dask worker process: a ``distributed.Worker`` in a fresh event loop until the scheduler closes it."""
    from distributed import Worker

    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    async def serve():
        async with Worker(scheduler, **options) as worker:
            await worker.finished()

    asyncio.run(serve())
    return 0


class ForkedWorker(ProcessInterface):
    """The ``LocalCluster`` worker class: one Dask worker process forked by a :class:`ForkServer`, started again
    when it dies abnormally (a nanny's job; see the module docstring).

    Parameters
    ----------
    scheduler : str
        The scheduler's address.
    fork_server : ForkServer
    **options
        ``distributed.Worker`` keyword arguments (the ``LocalCluster``'s: name, nthreads, host, memory_limit, ...).
    """

    def __init__(self, scheduler: str, fork_server: ForkServer, name=None, **options):
        super().__init__(scheduler=scheduler, name=name)
        self.scheduler = scheduler
        self.name = name
        self.fork_server = fork_server
        self.options = {**options, "name": name}
        self.pid: int | None = None
        self.restarts = 0
        self._closing = False
        self._gone: asyncio.Event | None = None

    async def start(self) -> None:
        self._gone = asyncio.Event()
        self.pid = await self.fork_server.fork(self, self.scheduler, self.options)
        await super().start()

    def _exited(self, code: int) -> None:
        self.pid = None
        if self._closing or self.status == Status.closed or code == 0:  # closed by the cluster, or by Dask itself
            if self._gone is not None:
                self._gone.set()
            return
        self.restarts += 1  # died (a signal, an error): another process takes its name, as a nanny's restart does
        asyncio.ensure_future(self._restart())

    async def _restart(self) -> None:
        try:
            self.pid = await self.fork_server.fork(self, self.scheduler, self.options)
        except Exception:
            if self._gone is not None:
                self._gone.set()

    async def close(self) -> None:
        self._closing = True
        pid = self.pid
        if pid is not None and self._gone is not None and not self.fork_server.closed:
            self.fork_server.kill(pid, signal.SIGTERM)
            try:
                await asyncio.wait_for(self._gone.wait(), 5.0)
            except asyncio.TimeoutError:
                self.fork_server.kill(pid, signal.SIGKILL)
        await super().close()
