"""Speed of the sweep engines (flexarm.sweep); prints one report, no pass/fail.

    PYTHONPATH=src python3 benchmarks/bench_sweep.py            # ~5-10 min on 2 shared cores
    PYTHONPATH=src python3 benchmarks/bench_sweep.py --quick    # 2 000 short runs, 1 repeat

(1) A 100-run sweep of base-run variants (n = 2, 10 s simulated, EI x servo frequency scale, ~50 ms each)
    with every engine: in this process, 1 and 2 local worker processes (the default engine), and a Dask
    LocalCluster of 2 workers; the ratio 1 worker / 2 workers; the per-run overhead beyond the simulation.
(2) 10 000 short runs (n = 2, 0.5 s simulated, a few ms each) on a local 2-worker Dask cluster and on the
    2-worker process pool: throughput against a single process running the same simulations in a loop,
    and the per-run overhead.
(3) The floor: runs that simulate almost nothing, so that what a sweep costs per run beyond
    ``runner.run`` stands out.

Definitions.  t_sim: median wall time (and mean CPU time) of ``runner.run`` of the same configurations in
a plain loop in this process (the simulation alone, warm).  Accounted overhead: a sweep's CPU time less the
CPU time its workers measured around each run (simulation and metrics), per run; measured within the same
sweep, it does not drift with the machine's speed as the difference from t_sim does.  Per-run overhead of an engine with P workers
and wall time W for N runs: W·P/N − t_sim (wall), i.e. the worker-seconds a run costs beyond its
simulation (metrics, transport, the record, the tables, starting the workers, amortised), and
CPU/N − t_sim,CPU (CPU), which a shared machine inflates far less.  CPU time is this process plus its
(reaped) children.  Medians of ``--repeat`` sweeps, each into a fresh folder; the load average is printed because
the machine is shared.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import sys
import tempfile
import time

import numpy as np

from flexarm import runner
from flexarm.sweep import Plan, Sweep, run_sweep
from flexarm.sweep.engine import SerialEngine


from _timing import cpu_with_children as _cpu  # noqa: E402  (a sibling module: the script runs from benchmarks/)
from _timing import load_average as _load  # noqa: E402


def base_variants(n: int, t_end: float | None = None) -> Sweep:
    side = int(round(np.sqrt(n)))
    fixed = ["solver.rtol=1e-8"] + ([f"solver.t_end={t_end!r}", "solver.output_step=0.05"] if t_end else [])
    return Sweep(scenario="base", overrides=fixed,
                 grid={"arm.EI": [float(v) for v in np.linspace(400.0, 3000.0, side)],
                       "servo.frequency_scale": [float(v) for v in np.linspace(0.5, 2.0, int(np.ceil(n / side)))]})


def simulation_time(sweep: Sweep, limit: int) -> tuple[float, float]:
    """(median wall, mean CPU) time of runner.run over (up to ``limit`` of) the sweep's configurations, spread
    evenly over the sweep (a stiffer beam or a faster servo takes more steps), s."""
    configs = [p.config for p in sweep.resolve()]
    configs = configs[:: max(1, len(configs) // limit)][:limit]
    runner.run(configs[0])  # imports and kernel loaded before timing
    times = []
    c0 = time.process_time()
    for c in configs:
        t0 = time.perf_counter()
        runner.run(c)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), (time.process_time() - c0) / len(configs)


def breakdown(sweep: Sweep) -> None:
    """Where a run's overhead goes, each piece timed alone in this process (insensitive to the engines'
    start-up and to the load of the machine, unlike the sweep totals)."""
    import pickle

    from flexarm.analysis.metrics import MetricSettings, run_metrics
    from flexarm.sweep.dataset import write_dataset
    from flexarm.sweep.record import RunStore
    from flexarm.sweep.tables import write_tables
    from flexarm.sweep.worker import RunContext, run_task

    t0 = time.process_time()
    plan = Plan.from_sweep(sweep)
    n = len(plan.points)
    resolve = (time.process_time() - t0) / n
    configs = [p.config for p in plan.points]
    result = runner.run(configs[0])
    k = 50
    t0 = time.process_time()
    for _ in range(k):
        run_metrics(result, configs[0], MetricSettings())
    metrics = (time.process_time() - t0) / k
    record, _ = run_task(plan.points[0].run_id, configs[0], RunContext(settings=MetricSettings().to_dict()))
    t0 = time.process_time()
    for _ in range(k):
        pickle.loads(pickle.dumps((plan.points[0].run_id, configs[0])))
        pickle.loads(pickle.dumps((record, None)))
    transport = (time.process_time() - t0) / k
    with tempfile.TemporaryDirectory() as tmp:
        store = RunStore(tmp, "model", MetricSettings().to_dict())
        store.open()
        records = {}
        t0 = time.process_time()
        for p in plan.points:
            records[p.run_id] = store.append({**record, "run_id": p.run_id})
        append = (time.process_time() - t0) / n
        store.close()
        t0 = time.process_time()
        write_tables(tmp, plan, records)
        write_dataset(tmp, plan, records)
        tables = (time.process_time() - t0) / n
    total = resolve + metrics + transport + append + tables
    print(f"  per run, CPU: resolve and validate {resolve * 1e3:.2f} ms, metrics {metrics * 1e3:.2f} ms, pickling "
          f"the task and its record {transport * 1e3:.3f} ms, appending the record {append * 1e3:.3f} ms, "
          f"metrics.csv + sweep.nc {tables * 1e3:.3f} ms: {total * 1e3:.2f} ms in all (before an engine's own "
          "scheduling and start-up)", flush=True)
    return {"resolve_ms": resolve * 1e3, "metrics_ms": metrics * 1e3, "transport_ms": transport * 1e3,
            "append_ms": append * 1e3, "tables_ms": tables * 1e3, "total_ms": total * 1e3}


def measure(sweep: Sweep, make_engine, repeat: int, label: str, workers: int, t_sim: tuple, runs: int,
            quiet: bool = False, batch: int | None = None) -> dict:
    """Median wall and CPU time of ``repeat`` sweeps, and the per-run overhead two ways: against ``t_sim``
    measured beforehand (``overhead_cpu_ms``), and accounted within each sweep (``accounted_cpu_ms``: the
    sweep's CPU time, coordinator and workers, less the CPU time each worker measured around each of its runs
    (``run_cpu_time_s``: the simulation and its metrics), over the runs).  The accounted figure does not move
    when the machine's speed drifts between the measurement of t_sim and the sweep, as a shared VM's does."""
    walls, cpus, accounted = [], [], []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            engine = make_engine()
            c0, w0 = _cpu(), time.perf_counter()
            out = run_sweep(sweep, tmp, engine=engine, progress=False, batch=batch)
            walls.append(time.perf_counter() - w0)
            cpus.append(_cpu() - c0)
            assert out.computed == runs and out.failed == 0, out.summary()
            work = sum(r["run_cpu_time_s"] for r in out.records.values())
            accounted.append((cpus[-1] - work) / runs * 1e3)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    overhead = (wall * workers / runs - t_sim[0]) * 1e3
    overhead_cpu = (cpu / runs - t_sim[1]) * 1e3
    acct = statistics.median(accounted)
    if not quiet:
        print(f"  {label:30s} {wall:7.2f} s wall {cpu:7.2f} s CPU {runs / wall:7.1f} runs/s; overhead/run "
              f"{overhead:6.2f} ms wall, {overhead_cpu:6.2f} ms CPU against t_sim, {acct:5.2f} ms CPU accounted  "
              f"(walls {', '.join(f'{w:.2f}' for w in walls)})", flush=True)
    return {"wall": wall, "cpu": cpu, "overhead_ms": overhead, "overhead_cpu_ms": overhead_cpu,
            "accounted_cpu_ms": acct}


def _sweep_by_name(name: str) -> Sweep:
    kind, _, n = name.partition(":")
    return base_variants(int(n)) if kind == "base" else base_variants(int(n), t_end=0.5)


def _fresh_child(sweep_name: str, workers: int, fork_workers, dashboard: bool, batch=None,
                 first_sweep: bool = False) -> dict:
    """In the fresh process of :func:`measure_fresh`: warm up (imports, the kernel loaded, and a 2-run sweep in
    this process, which imports what writing a sweep's files needs and reads the package versions sweep.json
    records: as the in-process figures have it, which follow a serial sweep), then one sweep measured by
    :func:`measure`.  ``first_sweep``: no 2-run sweep (the measured sweep is the process's first, as a
    ``flexarm sweep`` command's is; ~40-50 ms more, for any engine)."""
    import threading

    from flexarm.sweep.dask_engine import DaskEngine
    from flexarm.sweep.worker import warm_up

    sweep = _sweep_by_name(sweep_name)
    warm_up([p.config for p in sweep.resolve()])
    if not first_sweep:
        with tempfile.TemporaryDirectory() as tmp:  # the serial engine: no thread is left behind
            run_sweep(base_variants(2, t_end=0.05), tmp, engine=SerialEngine(), progress=False)
    threads = threading.active_count()
    engines = []

    def make():
        how = {} if fork_workers is None else {"fork_workers": fork_workers}  # (None: also an older flexarm's)
        engines.append(DaskEngine(n_workers=workers, dashboard=dashboard, **how))
        return engines[-1]

    runs = len(sweep.expand())
    m = measure(sweep, make, 1, "", workers, (0.0, 0.0), runs, quiet=True, batch=batch)
    return {**m, "runs": runs, "threads_at_start": threads, "forked": engines[0].describe(),
            "tasks": engines[0]._batches}


def _fresh_start_child(workers: int, fork_workers, dashboard: bool) -> dict:
    """In a fresh process: CPU (this process and its reaped children) of starting a ``LocalCluster`` of ``workers``
    (flexarm's settings, its worker plugin) and closing it, with no run, after the kernel is loaded."""
    from flexarm.scenarios import load_scenario
    from flexarm.sweep.dask_engine import DaskEngine
    from flexarm.sweep.worker import RunContext, warm_up

    warm_up([load_scenario("base")])
    how = {} if fork_workers is None else {"fork_workers": fork_workers}
    c0, w0 = _cpu(), time.perf_counter()
    engine = DaskEngine(n_workers=workers, dashboard=dashboard, **how)
    engine.start([load_scenario("base")], RunContext(settings={}, engine="dask"))
    described = engine.describe()
    engine.close()
    return {"cpu": _cpu() - c0, "wall": time.perf_counter() - w0, "forked": described}


def fresh_start(workers: int = 2, fork_workers=None, dashboard: bool = False, src: str | None = None) -> dict:
    """:func:`_fresh_start_child` in a fresh Python process (see :func:`measure_fresh` for why; ``src``: the
    flexarm source tree it imports, default this process's)."""
    return _in_fresh_process(f"bench_sweep._fresh_start_child({workers}, {fork_workers!r}, {dashboard!r})", src)


def _in_fresh_process(call: str, src: str | None = None) -> dict:
    import json
    import subprocess

    here = os.path.dirname(os.path.abspath(__file__))
    code = f"import json, sys; sys.path.insert(0, {here!r}); import bench_sweep; print('RESULT ' + json.dumps({call}))"
    env = None if src is None else {**os.environ, "PYTHONPATH": os.path.abspath(src)}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=900, env=env)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"the fresh-process Dask measurement failed: {proc.stderr[-2000:]}")
    return json.loads(lines[-1][7:])


def measure_fresh(sweep_name: str, workers: int = 2, fork_workers=None, dashboard: bool = False,
                  label: str = "", batch: int | None = None, src: str | None = None,
                  first_sweep: bool = False) -> dict:
    """One Dask ``LocalCluster`` sweep in a fresh Python process, as ``flexarm sweep --scheduler local:N`` runs it
    (no other thread in the process yet, so the workers are forked unless ``fork_workers`` is False), measured
    inside that process by :func:`measure` (its CPU and its reaped children's, less the runs' own).  A sweep
    after another in one process finds Dask's threads there and has its workers spawned by Dask's nannies, so
    the in-process figures would measure that path, not the command's.  ``sweep_name``: "base:100" (the 100
    base-run variants) or "short:N".  ``src``: the flexarm source tree the process imports (default this
    process's), to set two trees side by side in one invocation; ``first_sweep``: see :func:`_fresh_child`."""
    m = _in_fresh_process(f"bench_sweep._fresh_child({sweep_name!r}, {workers}, {fork_workers!r}, {dashboard!r}, "
                          f"{batch!r}, first_sweep={first_sweep!r})", src)
    if label:
        print(f"  {label:30s} {m['wall']:7.2f} s wall {m['cpu']:7.2f} s CPU; {m['accounted_cpu_ms']:5.2f} ms CPU "
              f"accounted per run, {m['tasks']} tasks  ({m['forked']})", flush=True)
    return m


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="sweeps per figure (median)")
    ap.add_argument("--short-runs", type=int, default=10_000, help="runs of section (2)")
    ap.add_argument("--quick", action="store_true", help="1 repeat, 2 000 short runs")
    ap.add_argument("--no-dask", action="store_true", help="skip the Dask LocalCluster figures")
    ap.add_argument("--sections", default="123", help="which of the sections 1, 2, 3 to run (default all); "
                                                      "Dask figures for each unless --no-dask")
    args = ap.parse_args()
    if args.quick:
        args.repeat, args.short_runs = 1, min(args.short_runs, 2000)
    from flexarm.sweep.engine_choice import default_jobs
    from flexarm.sweep.pool import ProcessPoolEngine, default_start_method

    dask = None
    if not args.no_dask:
        try:
            from flexarm.sweep.dask_engine import DaskEngine as dask
        except Exception as exc:  # the dask extra is missing
            print(f"(no Dask figures: {exc})")
    print(f"flexarm sweep benchmark, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
          f"{platform.machine()}, {os.cpu_count()} cores ({default_jobs()} usable), Python "
          f"{platform.python_version()}, numba {__import__('numba').__version__}, pool start method "
          f"{default_start_method()}")
    print(f"{_load()} at start (timings are inflated when other work shares the cores)")

    # every process-pool figure first: a Dask client leaves threads in this process, after which the pool
    # would fork from a fork server, whose children's CPU time this process cannot count
    pool2 = lambda: ProcessPoolEngine(2, "fork" if default_start_method() == "fork" else None)  # noqa: E731
    work = {}  # section -> (label, sweep, t_sim, runs, repeat)
    if "1" in args.sections:
        sweep = base_variants(100)
        t_sim = simulation_time(sweep, 100)
        print(f"\n(1) 100 base-run variants (n = 2, 10 s simulated); simulation alone t_sim = {t_sim[0] * 1e3:.1f} "
              f"ms wall (median), {t_sim[1] * 1e3:.1f} ms CPU (mean) per run of runner.run in a loop")
        breakdown(sweep)
        serial = measure(sweep, SerialEngine, args.repeat, "in this process (--jobs 1)", 1, t_sim, 100)
        one = measure(sweep, lambda: ProcessPoolEngine(1), args.repeat, "1 worker process", 1, t_sim, 100)
        two = measure(sweep, pool2, args.repeat, "2 worker processes (default)", 2, t_sim, 100)
        print(f"  2 workers vs 1 worker process: {one['wall'] / two['wall']:.2f}x (target >= 1.7x); vs this "
              f"process: {serial['wall'] / two['wall']:.2f}x;  {_load()}")
        work["1"] = ("(1) 100 base runs", sweep, t_sim, 100, args.repeat, two)
    if "2" in args.sections:
        short = base_variants(args.short_runs, t_end=0.5)
        n = len(short.expand())  # the nearest square grid
        t_short = simulation_time(short, 500)
        print(f"\n(2) {n} short runs (n = 2, 0.5 s simulated); simulation alone t_sim = {t_short[0] * 1e3:.2f} ms "
              f"wall, {t_short[1] * 1e3:.2f} ms CPU per run: a single process runs {1 / t_short[0]:.0f} runs/s")
        breakdown(short)
        repeat = 1 if n > 2000 else args.repeat
        two = measure(short, pool2, repeat, "2 worker processes (default)", 2, t_short, n)
        print(f"  throughput {n / two['wall']:.0f} runs/s = {n / two['wall'] * t_short[0]:.2f}x the single process")
        work["2"] = (f"(2) {n} short runs", short, t_short, n, repeat, two)
    if "3" in args.sections:
        n = 3000 if not args.quick else 1000
        empty = Sweep(scenario="rigid", overrides=["solver.t_end=0.05", "solver.output_step=0.05"],
                      grid={"arm.mp": [0.1 + 1e-5 * i for i in range(n)]})
        t_empty = simulation_time(empty, 500)
        print(f"\n(3) the floor: {n} runs that simulate almost nothing (rigid model, 0.05 s): t_sim = "
              f"{t_empty[0] * 1e3:.2f} ms wall, {t_empty[1] * 1e3:.2f} ms CPU per run (runner.run's own set-up)")
        measure(empty, SerialEngine, 1, "in this process (--jobs 1)", 1, t_empty, n)
        two = measure(empty, pool2, 1, "2 worker processes (default)", 2, t_empty, n)
        work["3"] = (f"(3) {n} empty runs", empty, t_empty, n, 1, two)
    if dask is not None and work:
        print(f"\n(4) the same on a Dask LocalCluster of 2 worker processes;  {_load()}")
        for section, (label, sweep, t_sim, n, repeat, pool) in work.items():
            if section == "1":  # as `flexarm sweep --scheduler local:2` runs it: a fresh process (measure_fresh)
                runs = [measure_fresh("base:100", 2, None, dashboard=True) for _ in range(repeat)]
                d = {k: statistics.median(r[k] for r in runs) for k in ("wall", "cpu", "accounted_cpu_ms")}
                print(f"  {label:30s} {d['wall']:7.2f} s wall {d['cpu']:7.2f} s CPU; {d['accounted_cpu_ms']:5.2f} ms "
                      f"CPU accounted per run (fresh processes, dashboard on; {runs[0]['forked']})", flush=True)
            else:
                d = measure(sweep, lambda: dask(n_workers=2), repeat, label, 2, t_sim, n)
            print(f"      LocalCluster(2) / process pool(2): {d['wall'] / pool['wall']:.2f}x the wall time, "
                  f"{d['cpu'] / pool['cpu']:.2f}x the CPU time; throughput {n / d['wall']:.0f} runs/s = "
                  f"{n / d['wall'] * t_sim[0]:.2f}x the single process")
    print(f"  {_load()} at the end")


if __name__ == "__main__":
    sys.exit(main())
