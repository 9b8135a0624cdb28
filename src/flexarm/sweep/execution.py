"""The executor: one code path from a plan to a complete, resumable results folder, for every engine.

:func:`run_sweep` (a :class:`~flexarm.sweep.spec.Sweep`) and :func:`run_configs` (any list of
``(label, RunConfig)`` pairs) both end in :func:`execute`, which

1. opens the record (:class:`~flexarm.sweep.record.RunStore`: the folder's lock and its journal) and
   keeps every reusable run;
2. builds or loads the compiled kernel here, once, before any worker starts
   (:func:`flexarm.sweep.worker.warm_up`), so that workers only load cached machine code;
3. feeds the remaining runs to the engine in batches (:func:`batch_size`: about :data:`TASK_SECONDS` of
   work each, so that the per-task cost of an engine is spread over many short runs, and smaller towards
   the end so that the workers finish together), at most two batches per worker in flight (one while a
   run's cost is unknown);
4. appends each run's record to the journal as it arrives (whichever worker computed it);
5. gives the runs of a worker that died to another worker; a run during which workers died
   :data:`MAX_WORKER_DEATHS` times (or, on Dask, a single-run task that came back ``KilledWorker``) is
   recorded as failed with the reason, not retried forever;
6. on Ctrl-C (KeyboardInterrupt) stops the engine at once and keeps every record that arrived;
7. always ends by writing sweep.json ("interrupted"), the tables (metrics.csv, metrics.json), the dataset
   (sweep.nc, with the ``data`` extra), the summary of a sampled study, and then, if every run is
   recorded, sweep.json "finished" (the order that keeps the state true, :mod:`flexarm.sweep.record`).
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import sys
import threading
from collections import Counter, deque
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from .. import interrupts
from ..analysis.metrics import MetricSettings
from ..errors import ParameterError, as_given, check_real
from .engine import (
    UNKNOWN,
    BatchDone,
    BatchLost,
    Engine,
    Finished,
    SerialEngine,
)
from .engine_choice import make_engine
from .plan import Plan
from .record import RUNS, RunStore, model_fingerprint, write_sweep_json
from .spec import PointConfigs, Sweep
from .tables import failure_summary, warning_summary, write_tables
from .worker import RunContext, representative_configs, warm_up, worker_identity

__all__ = [
    "MAX_BATCH",
    "MAX_WORKER_DEATHS",
    "TASK_SECONDS",
    "SweepInterrupted",
    "SweepOutcome",
    "batch_size",
    "check_batch",
    "execute",
    "run_configs",
    "run_sweep",
]

#: Work in one batch by default, s of CPU: long enough to spread an engine's per-task cost over many short runs,
#: short enough that a lost batch costs little (an engine may ask for more: ``Engine.task_seconds``).
TASK_SECONDS = 0.25
#: Largest batch (runs per task).
MAX_BATCH = 256
#: Worker deaths during one run after which it is recorded as failed ("worker-died") instead of retried.
MAX_WORKER_DEATHS = 2


@dataclass
class SweepOutcome:
    """What a sweep did.

    Attributes
    ----------
    directory : Path
    points : int
        Points in the plan (rows of metrics.csv when complete).
    runs : int
        Distinct run ids.
    reused : int
        Runs whose finished record was found and reused.
    computed : int
        Runs computed now.
    failed : int
        Runs with status "failed" (reused or new).
    lost : int
        Runs without a record although the sweep was not interrupted (0 unless an engine misbehaved).
    retried : int
        Runs given to another worker because theirs died.
    interrupted : bool
    engine : str
        Where the runs were computed.
    records : dict
        run_id -> record.
    dataset : str
        Path of sweep.nc, or why it was not written.
    workers : dict
        What each worker reported when it was prepared (warm-up seconds, numba cache hits and misses).
    warned : str
        How many points' runs warned, of what kinds (:func:`flexarm.sweep.tables.warning_summary`: ``3 of 12
        points warned: sample_time (3) ...``); '' when none did.
    failures : str
        How many points' runs failed and the first one's reason (:func:`flexarm.sweep.tables.failure_summary`);
        '' when none did.
    written : dict
        What a sampled study wrote beside the tables (:func:`flexarm.sweep.summary.write_summary`: ``csv``,
        ``json`` and, unless figures are off, ``figure`` -> path); empty for a grid study or an unfinished sweep.
    """

    directory: Path
    points: int = 0
    runs: int = 0
    reused: int = 0
    computed: int = 0
    failed: int = 0
    lost: int = 0
    retried: int = 0
    interrupted: bool = False
    engine: str = ""
    records: dict = field(default_factory=dict)
    dataset: str = ""
    workers: dict = field(default_factory=dict)
    warned: str = ""
    failures: str = ""
    written: dict = field(default_factory=dict)

    def summary(self) -> dict:
        return {"directory": str(self.directory), "points": self.points, "runs": self.runs, "reused": self.reused,
                "computed": self.computed, "failed": self.failed, "lost": self.lost, "retried": self.retried,
                "interrupted": self.interrupted, "engine": self.engine, "dataset": self.dataset,
                "warned": self.warned, "failures": self.failures}


class SweepInterrupted(KeyboardInterrupt):
    """The sweep was interrupted; finished runs are recorded (``outcome``) and a re-run resumes."""

    def __init__(self, outcome: SweepOutcome):
        super().__init__("sweep interrupted")
        self.outcome = outcome


#: Largest share of a batch's CPU that an engine's per-task cost (``Engine.task_cost_s``) may take in the last,
#: smaller batches of a sweep.
TASK_COST_SHARE = 0.05


def batch_size(mean_run_s: float | None, remaining: int, workers: int, task_seconds: float = TASK_SECONDS,
               task_cost_s: float = 0.0) -> int:
    """Runs per batch: about ``task_seconds`` of work (1 until a run's cost is known), at most
    :data:`MAX_BATCH`, and at most half the remaining runs shared among the workers (``remaining / (2 *
    workers)``: *factoring*, Hummel, Schonberg & Flynn, "Factoring: a method for scheduling parallel loops",
    CACM 35(8), 1992: each round hands out half of what is left, so that the batches shrink geometrically and
    the workers finish together), but not so small that the engine's CPU cost per task (``task_cost_s``)
    exceeds :data:`TASK_COST_SHARE` of a batch's work; and a batch takes the last runs with it when fewer than
    that smallest batch would be left behind (up to twice its size and :data:`MAX_BATCH`).  ``mean_run_s`` is the CPU time of a run (its work, which the
    load of a shared machine does not inflate the way it inflates wall time)."""
    if mean_run_s is None:
        return 1
    mean = max(mean_run_s, 1e-6)
    size = int(round(task_seconds / mean))
    smallest = math.ceil(task_cost_s / (TASK_COST_SHARE * mean))  # the smallest batch worth its task's cost
    tail = max(math.ceil(remaining / (2 * max(1, workers))), smallest)
    size = max(1, min(size, MAX_BATCH, tail))
    if remaining - size < smallest and remaining <= min(MAX_BATCH, 2 * size):
        return remaining  # (never more than MAX_BATCH, nor twice the batch it would have been)
    return size


def run_sweep(sweep, directory, jobs: int | None = None, save_timeseries: bool = False, retry_failed: bool = False,
              progress: bool = True, stream=None, timeout: float | None = None, scheduler: str | None = None,
              engine: Engine | None = None, batch: int | None = None, figures: bool = True,
              plan: Plan | None = None, connect_timeout: float = 10.0, dashboard: bool = True, *,
              directory_name: str = "directory") -> SweepOutcome:
    """Run every point of ``sweep`` not already finished in ``directory``; write the tables and the dataset.

    Parameters
    ----------
    sweep : Sweep
        What to run: a scenario, overrides and the points (grid, list, samples).
    directory : str or Path
        Results folder (created; an existing one is resumed).
    jobs : int, optional
        Local worker processes (default: the CPUs this process may use); 1 runs in this process.
    save_timeseries : bool
        Also write each run's ``timeseries.csv`` and ``run.json`` under ``runs/<id>/``.
    retry_failed : bool
        Recompute runs recorded as failed (default: reuse them; a failure is a result).
    progress : bool
        Show a progress line on ``stream`` (default standard error).
    stream : file-like, optional
        Where the progress line and the engine's messages go (default standard error).
    timeout : float, optional
        Wall-time limit of one run, s: a run still going is stopped and recorded as failed ("timeout").
    scheduler : str, optional
        ``"local"``, ``"local:N"`` (a Dask LocalCluster) or a Dask scheduler address (``tcp://host:8786``);
        default: the local worker processes (:func:`flexarm.sweep.engine_choice.make_engine`).
    engine : Engine, optional
        An engine object instead of ``scheduler``/``jobs``.
    batch : int, optional
        Runs per task (default: sized automatically, :func:`batch_size`).
    figures : bool
        Draw the distribution figure of a sampled study.
    plan : Plan, optional
        ``Plan.from_sweep(sweep)`` if the caller has made it already (resolving costs ~1 ms per point).
    connect_timeout : float
        Seconds to wait for a Dask scheduler (its connection, its handshake, its first worker), > 0; default 10.
    dashboard : bool
        With ``scheduler="local[:N]"``: serve Dask's dashboard (default, with bokeh installed); False starts the
        ``LocalCluster`` without it (~0.8 s less CPU).
    directory_name : str
        How the caller gave ``directory``, for the folder's refusals (``… is being written by another flexarm
        command …; wait for it to finish or choose another directory``): the keyword by default; ``flexarm
        sweep`` passes ``"--out"``, a study running its sweeps in its own folder the name of that folder.

    Returns
    -------
    SweepOutcome
        What was computed, reused, failed or lost, the records by run id, the engine used and the files
        written (tables, ``sweep.nc``); ``outcome.summary()`` as a dict.

    Raises
    ------
    SweepError
        If the spec or any point is invalid (nothing is run), the folder is being written by another sweep,
        or the scheduler cannot be reached.
    SweepInterrupted
        On KeyboardInterrupt, after the finished runs' tables are written.
    """
    if not isinstance(sweep, Sweep):  # a spec's path or dict: one line, not AttributeError: no attribute 'resolve'
        raise TypeError(f"run_sweep(sweep, directory): sweep must be a Sweep (flexarm.load_sweep(path) reads a spec "
                        f"file, flexarm.sweep.Sweep(scenario, grid={{...}}) makes one), not {type(sweep).__name__} "
                        f"{sweep!r:.60}")
    if not isinstance(directory, (str, os.PathLike)):
        raise TypeError(f"run_sweep(sweep, directory): directory must be the path of the results folder, not "
                        f"{type(directory).__name__} {directory!r:.60}")
    return execute(plan or Plan.from_sweep(sweep), directory, settings=sweep.metrics, jobs=jobs,
                   save_timeseries=save_timeseries, retry_failed=retry_failed, progress=progress, stream=stream,
                   timeout=timeout, scheduler=scheduler, engine=engine, batch=batch, figures=figures,
                   connect_timeout=connect_timeout, dashboard=dashboard, directory_name=directory_name)


def run_configs(pairs, directory, metrics: MetricSettings | None = None, spec: dict | None = None, **options):
    """Run ``(label, RunConfig)`` pairs through the sweep machinery: parallel, resumable, recorded, tabled.

    ``label`` is a string (the ``label`` column) or a dict of columns (``{"controller": "lqr", "arm": 3}``);
    ``spec`` is kept in sweep.json as what made the list.  Options are those of :func:`run_sweep`
    (``jobs``, ``scheduler``, ``save_timeseries``, ``retry_failed``, ``timeout``, ``progress``, ``batch``,
    ...).  Returns the :class:`SweepOutcome`; ``outcome.records[run_id]`` per configuration, the table in
    ``DIR/metrics.csv`` and the dataset (a ``case`` dimension) in ``DIR/sweep.nc``.
    """
    return execute(Plan.from_configs(pairs, spec), directory, settings=metrics or MetricSettings(), **options)



def check_batch(batch, name: str = "batch") -> None:
    """Refuse a ``batch`` (runs per task; None: automatic) that is not an integer >= 1.

    ``name``: how the caller gave it, for the message (the keyword; ``flexarm sweep`` passes ``"--batch"``)."""
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 1):
        raise ParameterError(f"{as_given(name, batch)} is out of range: must be an integer >= 1 (runs per task)")

def execute(plan: Plan, directory, settings: MetricSettings, jobs: int | None = None, save_timeseries: bool = False,
            retry_failed: bool = False, progress: bool = True, stream=None, timeout: float | None = None,
            scheduler: str | None = None, engine: Engine | None = None, batch: int | None = None,
            figures: bool = True, connect_timeout: float = 10.0, dashboard: bool = True,
            directory_name: str = "directory") -> SweepOutcome:
    """Run ``plan`` into ``directory`` (see the module docstring; parameters as :func:`run_sweep`)."""
    from ..progress import Progress

    directory = Path(directory)
    if timeout is not None:
        timeout = check_real("timeout", timeout, lo=0.0, lo_open=True, what="wall-time limit of one run, s")
    check_batch(batch)
    engine = engine if engine is not None else make_engine(scheduler, jobs, connect_timeout=connect_timeout,
                                                           dashboard=dashboard)
    engine.check()  # e.g. no Dask scheduler at the address: said before the folder is made or anything compiled
    created = not directory.exists()
    store = RunStore(directory, model_fingerprint(), settings.to_dict(), directory_name=directory_name)
    context = RunContext(settings=settings.to_dict(), timeout=timeout, save_timeseries=save_timeseries,
                         engine=engine.name)
    unique = plan.unique()
    outcome = SweepOutcome(directory=directory, points=len(plan.points), runs=len(unique), engine=engine.describe())
    todo: list = []
    started = False
    try:
        # (the record opened inside this try: a Ctrl-C while the old records were read left the folder locked
        # by this process, and a new folder behind with an empty journal)
        store.open()
        for rid in unique:
            rec = store.reusable(rid, save_timeseries, retry_failed)
            if rec is not None:
                outcome.records[rid] = rec
                outcome.reused += 1
            else:
                todo.append(rid)
        if save_timeseries:  # a run folder the save would refuse is said now, before any run (exit 2)
            for rid in todo:
                store.check_run_folder(rid)
        bar = Progress(len(unique), label="sweep", unit="runs", stream=stream, enabled=progress)
        if todo:
            # (each point's configuration rebuilt when read: a sweep's points do not keep theirs; read here once,
            # for the representatives the warm-up and the engine's workers load, and once more when submitted)
            representatives = representative_configs(PointConfigs([unique[r] for r in todo]))
            if not isinstance(engine, SerialEngine):
                warm_up(representatives)  # compile (or load) here once, before any worker starts
            engine.start(representatives, len(todo), context)
            started = True
            outcome.engine = engine.describe()
            if progress and engine.dashboard_link:
                print(f"flexarm: Dask dashboard: {engine.dashboard_link}", file=stream or sys.stderr, flush=True)
        write_sweep_json(directory, plan, "running", outcome)
    except BaseException as exc:  # no engine (unreachable scheduler, missing extra) or Ctrl-C while starting
        engine.close(cancel=True)
        opened = store.opened
        store.close()
        if created and opened:  # (made by this store: another process's folder, made meanwhile, is not removed)
            shutil.rmtree(directory, ignore_errors=True)
        if isinstance(exc, KeyboardInterrupt):
            outcome.interrupted = True
            raise SweepInterrupted(outcome) from None
        raise
    try:
        bar.update(done=outcome.reused, note=f"{outcome.reused} reused" if outcome.reused else "")
        if todo:
            _dispatch(engine, plan, unique, todo, store, outcome, bar, batch, save_timeseries)
    except KeyboardInterrupt:
        interrupts.handled()  # acted on here: the sweep ends as interrupted (SweepInterrupted)
        outcome.interrupted = True
    finally:
        try:
            if started:
                _close_quietly(engine, cancel=True if outcome.interrupted else sys.exc_info()[0] is not None)
                info = getattr(engine, "worker_info", None)
                outcome.workers = (info() if callable(info) else {str(i.get("pid")): i for i in (info or [])}) or {}
        except KeyboardInterrupt:  # (a Ctrl-C while the engine closed skipped the tables, and left "running")
            interrupts.handled()
            outcome.interrupted = True
        try:
            with _interrupt_after_writing(outcome):
                _finish(plan, directory, outcome, bar, figures)
        finally:
            store.close()
    if outcome.interrupted:
        raise SweepInterrupted(outcome)
    return outcome


@contextmanager
def _interrupt_after_writing(outcome: SweepOutcome):
    """Hold Ctrl-C while the final files are written (a fraction of a second): an impatient second Ctrl-C must
    not turn the one-line exit into a traceback, nor stop the writes that make the folder resumable.  A Ctrl-C
    that arrives meanwhile is not lost: the sweep then ends as interrupted once the files are written (a
    program running a sweep as one step of a longer job, ``flexarm reproduce``, stops there)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if received:
            outcome.interrupted = True


def _close_quietly(engine: Engine, cancel: bool) -> None:
    try:
        engine.close(cancel=cancel)
    except KeyboardInterrupt:  # a second Ctrl-C while stopping: stop harder
        engine.close(cancel=True)


def _dispatch(engine: Engine, plan: Plan, unique: dict, todo: list, store: RunStore, outcome: SweepOutcome, bar,
              fixed_batch: int | None, save_timeseries: bool) -> None:
    """Feed ``todo`` to ``engine`` and record what comes back (steps 3-5 of the module docstring)."""
    pending: deque = deque((rid, False) for rid in todo)  # (run id, alone: retried after a worker died)
    deaths: Counter = Counter()
    inflight: dict = {}  # batch id -> (run ids, indices reported)
    next_id = 0
    mean = None

    def record(rid: str, rec: dict, result=None) -> None:
        nonlocal mean
        rec["values"] = unique[rid].values
        # Ctrl-C held back from the run's folder to the tables' record of it: one between the journal's line and
        # that record lost the run from the tables; one inside the save (after timeseries.csv, before run.json)
        # left a folder that the resumed sweep refused to save over ("not a file of an earlier flexarm run").
        # A SIGKILL is not held back: the save is announced in the journal first (RunStore.begin_save), which
        # proves to the next sweep that what it finds in the folder is this sweep's unfinished save, to redo
        with interrupts.deferred():
            if result is not None and save_timeseries:
                result.save(store.begin_save(rid))
                rec["timeseries"] = f"{RUNS}/{rid}"
            outcome.records[rid] = store.append(rec)
            outcome.computed += 1
        t = rec.get("run_cpu_time_s", rec.get("run_wall_time_s"))
        if isinstance(t, (int, float)) and math.isfinite(t):
            mean = t if mean is None else 0.8 * mean + 0.2 * t
        bar.update(advance=1, note=f"{rid} {rec.get('status', '')}")

    while pending or inflight:
        # two batches per worker in flight (the next is there when one ends); one each while a run's cost is
        # unknown: those batches hold a single run, and a task's cost (``Engine.task_cost_s``) is paid per batch
        ahead = 2 if mean is not None or fixed_batch else 1
        while pending and len(inflight) < ahead * engine.workers:
            if pending[0][1]:
                rids = [pending.popleft()[0]]
            else:
                size = fixed_batch or batch_size(mean, len(pending), engine.workers, engine.task_seconds,
                                                 engine.task_cost_s)
                rids = []
                while pending and len(rids) < size and not pending[0][1]:
                    rids.append(pending.popleft()[0])
            engine.name_batch(next_id, plan.batch_name([unique[r] for r in rids]))
            engine.submit(next_id, [(r, unique[r].config) for r in rids])
            inflight[next_id] = (rids, set())
            next_id += 1
        for ev in engine.events(timeout=0.2):
            if isinstance(ev, Finished):
                entry = inflight.get(ev.batch_id)
                if entry is None or ev.index in entry[1]:
                    continue
                entry[1].add(ev.index)
                record(entry[0][ev.index], ev.record, ev.result)
            elif isinstance(ev, BatchDone):
                inflight.pop(ev.batch_id, None)
            elif isinstance(ev, BatchLost):
                rids, reported = inflight.pop(ev.batch_id, ([], set()))
                again = []
                for k, rid in enumerate(rids):
                    if k in reported:
                        continue
                    culprit = ev.running == k or (ev.running == UNKNOWN and len(rids) == 1)
                    if culprit:
                        deaths[rid] += 1
                    if culprit and (ev.running == UNKNOWN or deaths[rid] >= MAX_WORKER_DEATHS):
                        times = "" if ev.running == UNKNOWN else f" {deaths[rid]} times"
                        record(rid, {"run_id": rid, "status": "failed", "error_kind": "worker-died", "metrics": {},
                                     "error": f"{ev.reason}{times} while running this run; not retried",
                                     "worker": worker_identity(engine.name)})
                    else:
                        # the culprit (once) or any run of a batch whose culprit is unknown goes alone, so that
                        # a run that kills its workers is found; runs not yet started are batched as usual
                        again.append((rid, culprit or ev.running == UNKNOWN))
                outcome.retried += len(again)
                pending.extendleft(reversed(again))


def _finish(plan: Plan, directory: Path, outcome: SweepOutcome, bar, figures: bool) -> None:
    """Write the state, the tables, the dataset and the summary, in the order that keeps the state true."""
    records = outcome.records
    outcome.failed = sum(1 for r in records.values() if r.get("status") != "completed")
    outcome.warned = warning_summary(plan, records)
    outcome.failures = failure_summary(plan, records)
    missing = outcome.runs - len(records)
    if not outcome.interrupted:
        outcome.lost = missing
    note = f"{outcome.computed} computed, {outcome.reused} reused, {outcome.failed} failed"
    if outcome.retried:
        note += f", {outcome.retried} retried after a worker died"
    if outcome.interrupted:
        bar.clear()
    else:
        bar.close(note=note)
    # 1. not "running" any more: whatever happens from here, a re-run completes the folder
    write_sweep_json(directory, plan, "interrupted", outcome,
                     extra={"recorded": len(records), "note": "stopped before every run was recorded, or while "
                                                              "writing the tables; run the same sweep to resume"})
    write_tables(directory, plan, records)
    from .dataset import write_dataset

    outcome.dataset = write_dataset(directory, plan, records)
    complete = missing == 0 and not outcome.interrupted
    extra = {"recorded": len(records)}
    if complete and plan.list_dim == "sample":
        from .summary import write_summary

        extra["summary"] = outcome.written = write_summary(directory, plan, records, figures=figures)
    if complete:  # 2. only now: the tables hold every point
        write_sweep_json(directory, plan, "finished", outcome, extra=extra)
