"""The runs of a fit, through the sweep engine: in this process, on local worker processes, or on Dask.

A fit needs batches of runs whose results it reads at once: the perturbed runs of a finite-difference
Jacobian (one per parameter and experiment), the sampled points of a global stage.  :class:`RunBatches`
hands each batch to an engine of :mod:`flexarm.sweep` (the same engines, the same definition of a run,
:func:`flexarm.sweep.worker.run_task`, with the run's result sent back) and returns the results in order.
The sweep's resumable record is not used: a fit's runs are intermediate, and a fit is repeated whole.

``mode``: ``"serial"`` (this process), ``"parallel"`` (the engine of ``jobs``/``scheduler``: local worker
processes by default, ``scheduler="local:N"`` or an address for Dask).  The engine starts on the first batch
that goes to it and stops in :meth:`RunBatches.close`; the CPU time of its local workers is counted when
they have ended (:attr:`RunBatches.cpu_seconds`).
"""

from __future__ import annotations

import os
import resource
import time

__all__ = ["RunBatches", "RunFailed"]


class RunFailed(Exception):
    """A run of the fit did not complete (the message says which and why)."""


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


class RunBatches:
    """Runs batches of configurations and returns their results, in order.

    Parameters
    ----------
    mode : {"serial", "parallel"}
    jobs : int, optional
        Local worker processes (default: the CPUs this process may use).
    scheduler : str, optional
        ``"local"``, ``"local:N"`` or a Dask scheduler address (``flexarm sweep --scheduler``).
    timeout : float, optional
        Wall-time limit of one run, s.
    connect_timeout : float
        Seconds to wait for a Dask scheduler (its connection, its handshake, its first worker), > 0; default 10.
    names : tuple of str
        How the caller gave ``scheduler``, ``jobs`` and ``connect_timeout``, for the engine's messages
        (:func:`flexarm.sweep.make_engine`'s ``names``): the keywords by default.
    engine : flexarm.sweep.engine.Engine, optional
        Instead of ``jobs``/``scheduler``, an engine the caller made (and perhaps checked); started on the first
        batch that goes to it, closed by :meth:`close`.
    """

    def __init__(self, mode: str = "serial", jobs: int | None = None, scheduler: str | None = None,
                 timeout: float | None = None, connect_timeout: float = 10.0,
                 names: tuple[str, str, str] = ("scheduler", "jobs", "connect_timeout"), engine=None):
        from ..sweep.worker import RunContext

        self.mode = mode
        self.jobs = jobs
        self.scheduler = scheduler
        self.connect_timeout = connect_timeout
        self.names = names
        self._given = engine  # the caller's engine, or None: made from jobs/scheduler (checked_engine)
        self._engine = None  # the engine once started
        self._checked = None  # the engine made (or given) and checked by check(), not started yet
        # no metrics: the fit reads the runs' results only
        self._context = RunContext(settings=None, timeout=timeout, save_timeseries=True, engine="identify")
        self.runs = 0
        self.failed = 0
        self.batches = 0
        self.parallel_runs = 0
        self.engine_description = "this process"
        self._cpu0 = time.process_time()
        self._children0 = _children_cpu()
        self._wall0 = time.perf_counter()
        self.run_cpu_seconds = 0.0  # the runs' own CPU time, wherever they ran

    # ------------------------------------------------------------------ engines
    @property
    def workers(self) -> int:
        """Runs at once in ``"parallel"`` mode: the engine's workers (before it starts: ``jobs``, default the CPUs
        this process may use, or a given engine's), 1 in ``"serial"`` mode."""
        if self.mode != "parallel":
            return 1
        engine = self._engine or self._checked or self._given
        if engine is not None:
            return max(1, int(engine.workers))
        from ..sweep import default_jobs

        return max(1, self.jobs or default_jobs())

    def check(self) -> None:
        """In ``"parallel"`` mode, make the engine (or take the caller's) and fail fast, before any run, if it cannot
        start (no Dask scheduler answering at the address: :class:`~flexarm.sweep.SweepError` says what was tried,
        within ``connect_timeout``); the engine starts on the first batch that goes to it."""
        if self.mode != "parallel" or self._engine is not None or self._checked is not None:
            return
        from ..sweep import checked_engine

        self._checked = checked_engine(self._given, self.scheduler, self.jobs, self.connect_timeout, names=self.names)

    def _start(self, configs) -> None:
        self.check()
        self._engine, self._checked = self._checked, None
        from ..sweep.worker import representative_configs

        self._engine.start(representative_configs(configs), len(configs), self._context)
        self.engine_description = self._engine.describe()

    def run(self, configs, parallel: bool = True, labels=None, strict: bool = True) -> list:
        """The results of ``configs`` in order (``parallel``: on the engine's workers if the mode allows;
        ``strict=False``: a run that did not complete gives None in its place).

        Raises
        ------
        RunFailed
            If a run did not complete (``strict``); the message names it (``labels[i]``) and says why.
        """
        configs = list(configs)
        if not configs:
            return []
        labels = list(labels) if labels is not None else [f"run {k + 1}" for k in range(len(configs))]
        self.batches += 1
        if parallel and self.mode == "parallel" and len(configs) > 1:
            records = self._run_engine(configs)
            self.parallel_runs += len(configs)
        else:
            from ..sweep.worker import run_task

            records = [run_task(f"identify-{self.runs + k}", c, self._context) for k, c in enumerate(configs)]
        self.runs += len(configs)
        out = []
        for (record, result), label in zip(records, labels):
            cpu = record.get("run_cpu_time_s")
            if isinstance(cpu, (int, float)):
                self.run_cpu_seconds += float(cpu)
            if result is None or record.get("status") != "completed" or not result.ok:
                why = record.get("error") or (result.message if result is not None else "no result")
                if strict:
                    raise RunFailed(f"{label}: {record.get('status', 'failed')}: {why}")
                self.failed += 1
                result = None
            out.append(result)
        return out

    def _run_engine(self, configs) -> list:
        from ..sweep.engine import BatchDone, BatchLost, Finished

        if self._engine is None:
            self._start(configs)
        engine = self._engine
        n = len(configs)
        per = max(1, -(-n // max(1, engine.workers)))  # one batch per worker
        pending = {}
        batch_id = self.batches * 1000
        for start in range(0, n, per):
            items = [(f"identify-{self.runs + k}", configs[k]) for k in range(start, min(n, start + per))]
            engine.name_batch(batch_id, f"identify: runs {start + 1}-{start + len(items)} of {n}")
            engine.submit(batch_id, items)
            pending[batch_id] = start
            batch_id += 1
        records: list = [None] * n
        while pending:
            for ev in engine.events(timeout=0.2):
                if isinstance(ev, Finished) and ev.batch_id in pending:
                    records[pending[ev.batch_id] + ev.index] = (ev.record, ev.result)
                elif isinstance(ev, BatchDone):
                    pending.pop(ev.batch_id, None)
                elif isinstance(ev, BatchLost):
                    raise RunFailed(f"a worker of the fit's runs died ({ev.reason})")
        return records

    # ------------------------------------------------------------------ accounting
    def close(self) -> None:
        """Stop the engine's workers (their CPU time is then counted)."""
        self._checked = None  # (made, never started: nothing to stop)
        if self._engine is not None:
            try:
                self._engine.close(cancel=False)
            finally:
                self._engine = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._checked = None
        if self._engine is not None:
            self._engine.close(cancel=exc[0] is not None)
            self._engine = None

    @property
    def cpu_seconds(self) -> float:
        """CPU time of this process and of its ended worker processes since the start, s."""
        return (time.process_time() - self._cpu0) + (_children_cpu() - self._children0)

    @property
    def wall_seconds(self) -> float:
        return time.perf_counter() - self._wall0

    def describe(self) -> dict:
        return {"mode": self.mode, "engine": self.engine_description, "runs": self.runs, "failed": self.failed,
                "batches": self.batches,
                "runs_on_workers": self.parallel_runs, "pid": os.getpid()}
