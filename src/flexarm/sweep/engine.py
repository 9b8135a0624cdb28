"""The engines that run a sweep's batches, behind one small interface.

An engine knows how to get batches of runs computed somewhere; it knows nothing about records, tables or
resuming (the executor, :mod:`flexarm.sweep.execution`, does that identically for every engine).  The
interface:

``start(representatives, runs, context)``
    Start or connect to the workers and prepare them (:func:`flexarm.sweep.worker.prepare_worker`: the
    compiled kernel loaded once per worker); ``representatives`` are one configuration per compiled path of the
    runs to come (:func:`flexarm.sweep.worker.representative_configs`, found by the caller in one walk of
    them), ``runs`` how many runs there are (no more workers are started), ``context`` the
    :class:`~flexarm.sweep.worker.RunContext`.
``workers``, ``task_seconds``, ``task_cost_s``
    How many runs it can compute at once, how much work a batch should hold and what a task costs it (for
    sizing the batches).
``submit(batch_id, items)``
    Queue a batch: a list of ``(run_id, RunConfig)``.  ``name_batch(batch_id, name)``, called just before,
    says what it runs in words (the scenario and the points), for engines that show their tasks.
``dashboard_link``
    Where to watch the work in a browser (Dask's dashboard), or None.
``events(timeout)``
    What happened since the last call (waiting up to ``timeout`` s for something): :class:`Finished` (one
    run of a batch, with its record), :class:`BatchDone`, :class:`BatchLost` (the worker died: the runs of
    the batch not yet reported must be given to another worker).
``close(cancel)``
    Stop the workers (``cancel``: now, abandoning queued and running batches).  A closed engine may be started
    again (``flexarm tune`` runs one sweep per generation on the engine its caller made and checked).
``check()``
    Fail fast, before any work, if the engine cannot start at all; a Dask engine contacts its scheduler once,
    however often it is called (:func:`flexarm.sweep.engine_choice.checked_engine`).

The engines: :class:`SerialEngine` (this process; ``jobs = 1``), :class:`flexarm.sweep.pool.ProcessPoolEngine`
(local worker processes, the default) and :class:`flexarm.sweep.dask_engine.DaskEngine` (a Dask
``LocalCluster`` or a running ``dask.distributed`` scheduler).  :func:`flexarm.sweep.engine_choice.make_engine`
chooses from the ``scheduler`` and ``jobs`` options.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

__all__ = [
    "UNKNOWN",
    "BatchDone",
    "BatchLost",
    "Engine",
    "Finished",
    "SerialEngine",
]

#: ``BatchLost.running`` when the engine cannot tell which run of the batch was in progress.
UNKNOWN = -1


@dataclass
class Finished:
    """Run ``index`` of batch ``batch_id`` finished: its ``record`` and (with save_timeseries) ``result``."""

    batch_id: int
    index: int
    record: dict
    result: object = None


@dataclass
class BatchDone:
    """Every run of batch ``batch_id`` was reported."""

    batch_id: int


@dataclass
class BatchLost:
    """The worker of batch ``batch_id`` died (``reason``).

    ``running`` is the index of the run it was computing (its death counts against that run), None if the
    batch had not started, :data:`UNKNOWN` if the engine cannot tell (a Dask batch that killed its workers).
    """

    batch_id: int
    reason: str
    running: int | None = UNKNOWN


class Engine:
    """Base class of the engines (see the module docstring)."""

    name = "engine"
    workers = 1
    #: CPU seconds of work per batch this engine wants (its per-task cost is spread over them).
    task_seconds = 0.25
    #: CPU seconds a task costs the engine beyond its runs (coordinator and worker together): the smallest batch
    #: keeps it within ``TASK_COST_SHARE`` of its work (:func:`flexarm.sweep.execution.batch_size`).
    task_cost_s = 0.0

    def check(self) -> None:
        """Fail fast, before any work (no folder created, nothing compiled), if the engine cannot start at all
        (e.g. no Dask scheduler at its address); :class:`~flexarm.sweep.spec.SweepError` then says what was
        tried."""

    def start(self, representatives: list, runs: int, context) -> None:
        """Start or connect to the workers and prepare them to run the ``runs`` runs to come.

        Parameters
        ----------
        representatives : list of RunConfig
            One configuration per compiled path of those runs
            (:func:`flexarm.sweep.worker.representative_configs`): what a worker warms up on.
        runs : int
            How many runs the engine will be given (an engine starts no more workers than runs).
        context : flexarm.sweep.worker.RunContext
            What every run needs besides its configuration (metric settings, time limit, ...).
        """
        raise NotImplementedError

    #: URL of a page showing the work (Dask's dashboard), None if there is none.
    dashboard_link: str | None = None

    def name_batch(self, batch_id: int, name: str) -> None:
        """What the next batch ``batch_id`` runs, in words (:meth:`flexarm.sweep.plan.Plan.batch_name`); an
        engine that shows its tasks names them so.  Called before :meth:`submit`; the default ignores it."""

    def submit(self, batch_id: int, items: list) -> None:
        raise NotImplementedError

    def events(self, timeout: float) -> list:
        raise NotImplementedError

    def close(self, cancel: bool = False) -> None:
        pass

    def describe(self) -> str:
        """One line for the progress display, e.g. ``2 local worker processes``."""
        return self.name


class SerialEngine(Engine):
    """Runs every batch in this process, one run per :meth:`events` call (Ctrl-C stops at once)."""

    name = "serial"
    workers = 1

    def __init__(self):
        self._queue: deque = deque()
        self._context = None

    def start(self, representatives: list, runs: int, context) -> None:
        """Keep ``context`` for the runs (nothing to start: they run in this process, which the caller's
        runs load the kernels of).

        Parameters
        ----------
        representatives : list of RunConfig
            Unused (see :meth:`Engine.start`).
        runs : int
            Unused.
        context : flexarm.sweep.worker.RunContext
            What every run needs besides its configuration.
        """
        self._context = context

    def submit(self, batch_id: int, items: list) -> None:
        self._queue.append([batch_id, list(items), 0])

    def events(self, timeout: float) -> list:
        from .worker import run_task

        if not self._queue:
            return []
        entry = self._queue[0]
        batch_id, items, k = entry
        record, result = run_task(items[k][0], items[k][1], self._context)
        entry[2] += 1
        out = [Finished(batch_id, k, record, result)]
        if entry[2] == len(items):
            self._queue.popleft()
            out.append(BatchDone(batch_id))
        return out

    def close(self, cancel: bool = False) -> None:
        self._queue.clear()

    def describe(self) -> str:
        return "in this process"
