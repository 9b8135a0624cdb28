"""What one run of a sweep is, wherever it runs, and how a worker process gets ready for runs.

:func:`run_task` is the only definition of a run: simulate the configuration (``runner.run``), compute its
metrics (:func:`flexarm.analysis.metrics.run_metrics`) and return a record; it never raises for a failing
run (an exception, a solver failure or the per-run time limit is a record with status "failed" and its
reason).  Every engine calls it: in this process, in a local worker pool, on Dask workers.

A worker process is prepared once (:func:`prepare_worker`): it loads the compiled kernel of every mode
count the plan uses by a very short run of a representative configuration (:func:`warm_up`), so that the
machine code comes from the artefact cache (:mod:`flexarm.compiled.build`) that the coordinating process
filled before any worker started: a worker loads, it does not compile (:func:`kernel_cache_stats` counts
kernels loaded and built to prove it).  A local worker also dies with its parent
(:func:`watch_parent`) and lets go of the parent's standard output and error (:func:`detach_std_streams`),
so that killing ``flexarm sweep`` (even with SIGKILL) leaves no process behind and a pipe reading the sweep
ends.
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import threading
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from ..interrupts import caused_by

__all__ = [
    "RunContext",
    "RunTimeout",
    "detach_std_streams",
    "kernel_cache_stats",
    "prepare_worker",
    "representative_configs",
    "run_batch",
    "run_task",
    "warm_up",
    "watch_parent",
    "worker_identity",
]


class RunTimeout(Exception):
    """A run took longer (wall time) than the sweep's per-run time limit."""


@dataclass(frozen=True)
class RunContext:
    """What every run of one sweep shares.

    Attributes
    ----------
    settings : dict or None
        :class:`flexarm.analysis.metrics.MetricSettings` as a dict; None: no metrics (a caller that reads the
        returned result only, as identification's fit: the metrics were 2 % of its run).
    timeout : float or None
        Wall-time limit of one run, s.
    save_timeseries : bool
        Return the run's result with its record (the coordinator writes ``runs/<id>/``).
    engine : str
        Name of the engine, for the record.
    """

    settings: dict | None
    timeout: float | None = None
    save_timeseries: bool = False
    engine: str = "serial"


def worker_identity(engine: str) -> dict:
    return {"pid": os.getpid(), "host": socket.gethostname(), "engine": engine}


def run_task(run_id: str, config, context: RunContext):
    """Simulate ``config`` and return ``(record, result or None)``; never raises an Exception.

    The record holds ``run_id``, ``status`` ("completed" or "failed"), ``error`` and ``error_kind`` ("",
    "solver", "exception", "timeout"), ``metrics``, the run's ``warnings`` (its sentences) and ``warning_kinds``
    (their kinds, :mod:`flexarm.run_warnings`; absent for a run that raised), ``worker``,
    ``run_wall_time_s`` and ``run_cpu_time_s``; the result is returned only with ``context.save_timeseries``.
    """
    from .. import runner
    from ..analysis.metrics import MetricSettings, run_metrics

    t0, c0 = time.perf_counter(), time.process_time()
    record = {"run_id": run_id, "worker": worker_identity(context.engine)}
    result = None
    try:
        settings = MetricSettings(**context.settings) if context.settings is not None else None
        if context.timeout:
            deadline = t0 + context.timeout

            def watchdog(t, t_end):
                if time.perf_counter() > deadline:
                    raise RunTimeout(f"run exceeded the time limit of {context.timeout:g} s (wall) at t = {t:.6g} s "
                                     f"of {t_end:g} s")

            result = runner.run(config, progress=watchdog)
        else:
            result = runner.run(config)
        metrics = run_metrics(result, config, settings) if settings is not None else {}
        typed = result.warning_records()
        record.update(status=result.status, error="" if result.ok else result.message,
                      error_kind="" if result.ok else "solver", metrics=metrics,
                      warnings=[w.text for w in typed], warning_kinds=[w.kind for w in typed])
    except RunTimeout as exc:
        result = None
        record.update(status="failed", error=str(exc), error_kind="timeout", metrics={})
    except Exception as exc:  # a failed point is data, not the end of the sweep
        if caused_by(exc):  # a Ctrl-C that Python wrapped (a class created by an import): no failed record
            raise KeyboardInterrupt from None
        result = None
        last = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
        where = f" (at {Path(last.filename).name}:{last.lineno})" if last else ""
        record.update(status="failed", error=f"{type(exc).__name__}: {exc}{where}", error_kind="exception",
                      metrics={})
    record["run_wall_time_s"] = time.perf_counter() - t0
    record["run_cpu_time_s"] = time.process_time() - c0  # the work itself, whatever else shares the core
    record["finished_at"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    return record, (result if context.save_timeseries else None)


def run_batch(items, context: RunContext) -> list:
    """:func:`run_task` of every ``(run_id, config)`` in ``items``: the unit of work sent to a Dask worker."""
    return [run_task(rid, config, context) for rid, config in items]


# --------------------------------------------------------------------------- the compiled kernel


def representative_configs(configs) -> list:
    """One configuration per distinct compiled path (plant, structural model, mode counts, backend, method
    family): each loads another kernel, or other functions of one."""
    seen, out = set(), []
    for c in configs:
        # c: a RunConfig; beam 1's mode count (modes.n1) makes another kernel only in case 1
        key = (c.plant, c.model.case, c.modes.n1 if c.model.case == 1 else None, c.modes.n, c.solver.backend,
               c.solver.method == "DOP853", c.arm.damped)  # damping: a kernel part
        if key not in seen:
            seen.add(key)
            out.append(c)
    return out


def _short(config):
    """``config`` integrated over one output step only (enough to load every compiled function it uses)."""
    from ..parameters import apply_overrides

    return apply_overrides(config, [f"solver.t_end={config.solver.output_step!r}"])


def warm_up(configs) -> dict:
    """Load (or, in the coordinator with a cold cache, compile) the kernels of ``configs``: a one-step run of
    each :func:`representative_configs` entry.  Returns seconds spent and the kernels loaded (hits) and built (misses)."""
    from .. import runner

    t0 = time.perf_counter()
    for config in representative_configs(configs):
        try:
            runner.run(_short(config))
        except Exception as exc:  # the real run will report whatever fails here
            if caused_by(exc):  # (a Ctrl-C that Python wrapped: the sweep went on to its end)
                raise KeyboardInterrupt from None
    hits, misses = kernel_cache_stats()
    return {"warm_up_s": time.perf_counter() - t0, "cache_hits": hits, "cache_misses": misses}


def kernel_cache_stats() -> tuple[int, int]:
    """(kernels loaded from the artefact cache, kernels compiled) by this process (flexarm.compiled.build): a
    compilation is a miss; a worker of a prepared sweep has none."""
    from ..compiled.build import kernel_stats

    stats = kernel_stats()
    return stats["loaded"], stats["built"]


# --------------------------------------------------------------------------- a local worker's lifetime


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # pragma: no cover - alive, someone else's
        return False
    return False


def watch_parent(parent_pid: int, interval: float = 0.25) -> None:
    """Exit this process as soon as the coordinating process ``parent_pid`` is gone.

    On Linux the kernel itself kills this process when its parent dies (``prctl(PR_SET_PDEATHSIG,
    SIGKILL)``); everywhere, a daemon thread checks every ``interval`` s that the parent is still the one this
    process started with and that ``parent_pid`` is alive, which also covers the instant before the
    ``prctl`` call and a worker whose parent is a fork server (which itself exits with the coordinator).
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except Exception:  # pragma: no cover - no libc prctl: the thread below still works
            pass
    parent = os.getppid()
    if parent == 1 or _gone(parent_pid):
        os._exit(1)

    def watch():
        while True:
            time.sleep(interval)
            if os.getppid() != parent or _gone(parent_pid):
                os._exit(1)

    threading.Thread(target=watch, name="flexarm-parent-watch", daemon=True).start()


def detach_std_streams() -> None:
    """Point this process's standard output and error at the null device: a worker must not keep the
    parent's pipes open (a reader of ``flexarm sweep | ...`` waits for every holder to close them)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    for fd in (1, 2):
        try:
            os.dup2(devnull, fd)
        except OSError:  # pragma: no cover
            pass
    os.close(devnull)


def prepare_worker(parent_pid: int | None, configs, ignore_sigint: bool = True) -> dict:
    """Everything a local worker process does before its first run; returns its :func:`warm_up` figures."""
    if parent_pid is not None:
        watch_parent(parent_pid)
        detach_std_streams()
    if ignore_sigint:  # Ctrl-C reaches the whole process group; the coordinator decides what stops
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return {**warm_up(configs), "pid": os.getpid(), "host": socket.gethostname()}
