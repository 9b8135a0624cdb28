"""Which engine runs a sweep: its ``scheduler`` and ``jobs`` (the ``--scheduler`` and ``--jobs`` options) read,
and the engine made.

The engines themselves are :class:`flexarm.sweep.engine.SerialEngine` (this process),
:class:`flexarm.sweep.pool.ProcessPoolEngine` (local worker processes) and
:class:`flexarm.sweep.dask_engine.DaskEngine` (a Dask cluster).
"""

from __future__ import annotations

import math
import os

from ..errors import ParameterError, as_given
from .addresses import scheduler_address
from .engine import Engine, SerialEngine

__all__ = ["check_engine_choice", "check_engine_options", "checked_engine", "default_jobs", "make_engine", "max_jobs",
           "parse_scheduler", "scheduler_address"]


def default_jobs() -> int:
    """Worker processes by default: the CPUs this process may use (its affinity mask, and the cgroup CPU
    quota of a container when it is smaller)."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        cpus = os.cpu_count() or 1
    try:  # cgroup v2: "max 100000" (no limit) or "200000 100000" (2 CPUs)
        quota, period = open("/sys/fs/cgroup/cpu.max", encoding="ascii").read().split()[:2]
        if quota != "max":
            cpus = min(cpus, max(1, math.ceil(int(quota) / int(period))))
    except (OSError, ValueError):
        pass
    return max(1, cpus)


def max_jobs() -> int:
    """The most local worker processes ``--jobs`` / ``local:N`` may ask for: four per CPU of :func:`default_jobs`,
    and at least 64.

    A run is one single-threaded process: beyond a few per CPU more workers only share the same CPUs, and a
    mistyped ``--jobs 100000`` would fork until the machine's process table is full (a 2-CPU machine reached a
    load average of ~1500 with thousands of processes).
    """
    return max(64, 4 * default_jobs())


def parse_scheduler(text: str | None, name: str = "scheduler") -> tuple[str, object]:
    """``None`` -> ("pool", None); ``"local"`` / ``"local:N"`` -> ("local", N or None); an address
    (``tcp://host:8786``, ``host:8786``, ``tls://…``) -> ("address", text).

    ``name``: how the caller gave ``text``, for the messages (the keyword; ``flexarm sweep`` passes
    ``"--scheduler"``)."""
    if text is None:
        return "pool", None
    text = str(text).strip()
    given = as_given(name, text)
    if text == "local" or text.startswith("local:"):
        n = text.partition(":")[2]
        if text == "local":  # ("local:" with its N left out was a local cluster of the default size, unsaid)
            return "local", None
        try:
            workers = int(n)
        except ValueError:
            workers = 0
        if workers < 1:
            raise ParameterError(f"{given} is invalid: local:N needs an integer N >= 1 (worker processes)")
        return "local", workers
    if "://" not in text and ":" not in text:
        raise ParameterError(f"{given} is invalid: must be local, local:N or a scheduler address such as "
                             "tcp://host:8786")
    return "address", scheduler_address(text, name)


def check_engine_options(scheduler: str | None = None, jobs: int | None = None, *,
                         names: tuple[str, str] = ("scheduler", "jobs")) -> tuple[str, object]:
    """``scheduler`` and ``jobs`` checked together, without starting anything (so that ``flexarm sweep
    --dry-run`` refuses what the run would): ``(kind, argument)`` of :func:`parse_scheduler`.

    ``names``: how the caller gave the two, for the messages: the keywords (``jobs = 0 is out of range``) by
    default; the commands pass their options ``("--scheduler", "--jobs")`` (``--jobs 0 is out of range``).

    Raises
    ------
    flexarm.errors.ParameterError
        ``jobs`` not an integer >= 1, contradicting ``local:N``, or given with a scheduler's address.
    """
    scheduler_name, jobs_name = names
    kind, arg = parse_scheduler(scheduler, scheduler_name)
    if jobs is not None and (isinstance(jobs, bool) or int(jobs) != jobs or int(jobs) < 1):
        raise ParameterError(f"{as_given(jobs_name, jobs, quoted=False)} is out of range: must be an integer >= 1 "
                             "(worker processes)")
    most = max_jobs()
    for given, count in ((as_given(jobs_name, jobs, quoted=False), jobs),
                         (as_given(scheduler_name, f"local:{arg}", quoted=False), arg if kind == "local" else None)):
        if count is not None and int(count) > most:
            raise ParameterError(f"{given} is out of range: must be an integer from 1 to {most} (worker processes: "
                                 f"at most 4 per CPU, and 64, on this machine's {default_jobs()} CPU(s))")
    if kind == "local" and arg is not None and jobs is not None and int(jobs) != arg:
        raise ParameterError(f"{as_given(jobs_name, jobs, quoted=False)} contradicts "
                             f"{as_given(scheduler_name, f'local:{arg}', quoted=False)}; give one of them")
    if kind == "address" and jobs is not None:
        raise ParameterError(f"{as_given(jobs_name, jobs, quoted=False)} does not apply to "
                             f"{as_given(scheduler_name, arg, quoted=False)}: the cluster's workers are those "
                             "connected to its scheduler")
    return kind, arg


def make_engine(scheduler: str | None = None, jobs: int | None = None, connect_timeout: float = 10.0,
                dashboard: bool = True, *,
                names: tuple[str, str, str] = ("scheduler", "jobs", "connect_timeout")) -> Engine:
    """The engine for the ``--scheduler`` and ``--jobs`` options.

    ============================  ===========================================================
    scheduler                     engine
    ============================  ===========================================================
    None (default)                ``jobs`` local worker processes (default :func:`default_jobs`);
                                  ``jobs = 1``: this process
    ``"local"``, ``"local:N"``    a Dask ``LocalCluster`` of N (default ``jobs`` or
                                  :func:`default_jobs`) single-threaded worker processes
    ``"tcp://host:port"``         the workers of a running Dask scheduler
    ============================  ===========================================================

    ``dashboard``: whether a ``LocalCluster`` serves Dask's dashboard (with bokeh installed).

    ``names``: how the caller gave ``scheduler``, ``jobs`` and ``connect_timeout``, for the messages (also those
    of a Dask engine when it starts): the keywords by default; ``flexarm sweep`` passes its options
    ``("--scheduler", "--jobs", "--connect-timeout")``.
    """
    scheduler_name, jobs_name, timeout_name = names
    kind, arg = check_engine_options(scheduler, jobs, names=(scheduler_name, jobs_name))
    if kind == "pool":
        n = default_jobs() if jobs is None else int(jobs)
        if n == 1:
            return SerialEngine()
        from .pool import ProcessPoolEngine

        return ProcessPoolEngine(n)
    if kind == "local":
        from .dask_engine import DaskEngine

        return DaskEngine(address=None, n_workers=arg or (int(jobs) if jobs else default_jobs()),
                          connect_timeout=connect_timeout, dashboard=dashboard, names=(scheduler_name, timeout_name))
    from .dask_engine import DaskEngine

    return DaskEngine(address=arg, connect_timeout=connect_timeout, names=(scheduler_name, timeout_name))


def checked_engine(engine: Engine | None = None, scheduler: str | None = None, jobs: int | None = None,
                   connect_timeout: float = 10.0, *,
                   names: tuple[str, str, str] = ("scheduler", "jobs", "connect_timeout")) -> Engine:
    """The engine a study's runs go to, made once and checked once, before any run.

    A study that runs batches of runs (``flexarm tune``'s generations, ``flexarm identify``'s Jacobians) takes
    either an engine its caller made (and may have checked already, as the commands do before they announce
    the work: :meth:`Engine.check` contacts a Dask scheduler once per engine, however often it is called), or
    ``scheduler``, ``jobs`` and ``connect_timeout`` for :func:`make_engine`.  The study starts the engine for its
    batches and closes it after them (an engine may be started again once closed).

    Parameters
    ----------
    engine : Engine, optional
        The caller's engine; then ``scheduler`` and ``jobs`` must be None (``connect_timeout`` is the engine's own).
    scheduler, jobs, connect_timeout
        As :func:`make_engine`, without ``engine``.
    names : tuple of str
        How the caller gave ``scheduler``, ``jobs`` and ``connect_timeout``, for the messages
        (:func:`make_engine`'s ``names``).

    Returns
    -------
    Engine
        ``engine``, or the one made, checked (not started).

    Raises
    ------
    flexarm.errors.ParameterError
        ``engine`` given with ``scheduler`` or ``jobs``; bad ``scheduler``, ``jobs`` or ``connect_timeout``.
    flexarm.sweep.SweepError
        No Dask scheduler answering at the address within the connect timeout (what was tried).
    """
    check_engine_choice(engine, scheduler, jobs, names=names[:2])
    if engine is None:
        engine = make_engine(scheduler, jobs, connect_timeout=connect_timeout, names=names)
    engine.check()
    return engine


def check_engine_choice(engine: Engine | None, scheduler: str | None = None, jobs: int | None = None, *,
                        names: tuple[str, ...] = ("scheduler", "jobs")) -> None:
    """Refuse an ``engine`` given together with ``scheduler`` or ``jobs`` (which would be ignored), without
    contacting anything.

    ``names``: how the caller gave ``scheduler`` and ``jobs``, for the message (the keywords by default).

    Raises
    ------
    flexarm.errors.ParameterError
        ``engine`` and ``scheduler`` or ``jobs`` both given.
    """
    if engine is None:
        return
    given = [as_given(n, v, quoted=False) for n, v in zip(names, (scheduler, jobs)) if v is not None]
    if given:
        raise ParameterError(f"{' and '.join(given)} given with an engine: the engine's workers run the runs; "
                             "give one or the other")
