"""Every speed target in one invocation (the kernel's, the start-up and the sweeps' rows): measured CPU and wall time,
the target, the ratio, and the machine (CPU model, the flags numba's code depends on, a speed index).

    PYTHONPATH=src python3 benchmarks/speed_targets.py                       # all rows except the test suite (~6 min)
    PYTHONPATH=src python3 benchmarks/speed_targets.py --suite               # also time `python3 -m pytest` (+3-5 min)
    PYTHONPATH=src python3 benchmarks/speed_targets.py --study results/study # reuse a reproduce study (else a fresh one)

It calls the measuring functions of the topic benchmarks (bench_startup.py, bench_speed.py, bench_sweep.py,
which print the detail of where the time goes) and prints one table at the end.  Every figure is a median
over ``--repeat`` repetitions measured in this one invocation (ratios such as 2 workers against 1 are taken
from the same invocation, under the same load); CPU time is user + system of the processes concerned.  The
machine is shared: the load average is printed at the start and the end, and a wall-clock figure means
little when the load exceeds the core count.  Every row is judged on the quantity it names (CPU time unless the
row says otherwise: the 2-worker row is a ratio of wall times, its point).

The kernel's RHS row is explained against the 0.39 us recorded elsewhere (docs/performance.md: 0.388 us with a
speed index of 58.3 ms, 2026-12-16 09:50) by this machine's CPU and speed index: see :func:`machine` and
:func:`rhs_expected_us`; beside it a compiled reference loop (:func:`flop_loop_ns`: multiply-adds and a libm sin
per iteration, the RHS's kind of work) says what this CPU does per nanosecond now.  What differs between the record
and now is split in two by ``--rhs-tree SRC`` (e.g. the recorded tree's ``src/``, ``git archive 645dc53 src``):
the RHS of that tree and of this one, alternating in fresh processes of this invocation (:func:`rhs_between_trees`),
so that their ratio is the code's change and the rest is the machine's.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: The recorded pair the RHS row is explained against: one compiled RHS evaluation (n = 2, us CPU, median) and
#: the speed index of the same invocation (ms CPU), docs/performance.md, 2026-12-16 09:50 UTC.
RECORDED_RHS_US, RECORDED_SPEED_INDEX_MS = 0.388, 58.3
sys.path.insert(0, str(HERE))

import bench_speed  # noqa: E402
import json  # noqa: E402
import bench_startup  # noqa: E402
import bench_sweep  # noqa: E402


def _load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


class Table:
    """Rows of (what, measured, CPU s, wall s, target, ratio, met)."""

    def __init__(self):
        self.rows = []
        self.pool_overhead_ms = None  # the process pool's sweep overhead, for the Dask row

    def add(self, what: str, measured: str, cpu, wall, target: str, ratio, met):
        self.rows.append((what, measured, cpu, wall, target, ratio, met))
        print(f"  -> {what}: {measured}; target {target}; " + ("met" if met else "NOT met"), flush=True)

    def print(self):
        head = ("row", "measured", "CPU [s]", "wall [s]", "target", "ratio", "met")
        widths = (44, 40, 8, 8, 30, 6, 4)
        print("\n" + "  ".join(h.ljust(w) for h, w in zip(head, widths)))
        for what, measured, cpu, wall, target, ratio, met in self.rows:
            cells = (what, measured, "—" if cpu is None else f"{cpu:.3f}", "—" if wall is None else f"{wall:.3f}",
                     target, "—" if ratio is None else f"{ratio:.2f}", "yes" if met else "NO")
            print("  ".join(str(c).ljust(w) for c, w in zip(cells, widths)))


def startup_rows(table: Table, repeat: int, tmp: str) -> None:
    for label, args, target in bench_startup.COMMANDS:
        if target is None:
            continue
        cpus, walls = bench_startup.measure(args, repeat, tmp)
        cpu, wall = statistics.median(cpus), statistics.median(walls)
        table.add(label + ", whole process", f"{cpu:.2f} s CPU", cpu, wall, f"<= {target} s CPU", cpu / target,
                  cpu <= target)


def cold_rows(table: Table) -> None:
    for n, target in ((2, bench_speed.TARGET_COLD_CPU_S), (4, None)):
        cache = tempfile.mkdtemp(prefix="flexarm-cold-")
        try:
            info = bench_speed.fresh_process(n, cache)
        finally:
            shutil.rmtree(cache, ignore_errors=True)
        cpu, wall = info["process_cpu"], info["process_wall"]
        if target is None:
            table.add(f"first run, empty cache, n = {n}", f"{cpu:.1f} s CPU (no target; was 31 s)", cpu, wall,
                      "—", None, True)
        else:
            table.add(f"first run, empty cache, n = {n}", f"{cpu:.1f} s CPU", cpu, wall, f"<= {target} s CPU",
                      cpu / target, cpu <= target)
    warm = bench_speed.fresh_process(2, None)
    table.add("first run, warm cache, n = 2 (kernel loaded)", f"load {warm['load_s'] * 1e3:.0f} ms, "
              f"numba imported: {warm['numba_imported']}", warm["process_cpu"], warm["process_wall"],
              "loaded, not rebuilt", None, warm["kernels_built"] == 0)


def rhs_expected_us(index_ms: float) -> float:
    """The recorded RHS cost scaled to a machine whose speed index is ``index_ms``: the RHS is straight-line
    floating-point code and libm calls, so on a CPU of the same kind (x86-64 with AVX2 and FMA: numba compiles
    for the host, and glibc picks the same FMA variants of sin/cos/exp/log) it scales with the clock and the
    host's contention, which the index measures."""
    return RECORDED_RHS_US * index_ms / RECORDED_SPEED_INDEX_MS


def machine() -> dict:
    """The CPU as the kernel sees it: model, MHz, logical CPUs, and the flags numba's machine code and glibc's
    libm variants depend on (AVX2, FMA, AVX-512F: numba compiles for the host CPU; glibc's ifuncs choose the
    FMA/AVX2 versions of sin, cos, exp and log when both are present, and their last bits differ from the
    SSE2 versions')."""
    info = {"model": platform.processor() or platform.machine(), "mhz": None, "flags": set()}
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        text = ""
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip()
        if key == "model name":
            info["model"] = value.strip()
        elif key == "cpu MHz" and info["mhz"] is None:
            info["mhz"] = float(value)
        elif key == "flags" and not info["flags"]:
            info["flags"] = set(value.split())
    flags = info["flags"]
    info["simd"] = {name: name.replace("_", "-") in flags or name in flags for name in ("avx2", "fma", "avx512f")}
    info["libm"] = ("glibc FMA/AVX2 variants" if flags >= {"fma", "avx2"} else "glibc SSE2 variants (no FMA/AVX2)"
                    if flags else "unknown")
    return info


def machine_line() -> str:
    m = machine()
    simd = ", ".join(f"{k.upper().replace('AVX512F', 'AVX-512F')} {'yes' if v else 'no'}" for k, v in m["simd"].items())
    mhz = f", {m['mhz']:.0f} MHz" if m["mhz"] else ""
    return f"CPU: {m['model']}{mhz}, {os.cpu_count()} logical CPUs; {simd}; libm: {m['libm']}"


def flop_loop_ns(repeat: int = 5, count: int = 2_000_000) -> float:
    """Median CPU nanoseconds per iteration of a fixed compiled loop (numba, no fastmath): a dependent chain of
    multiply-adds, a division and one ``math.sin`` per iteration, the kind of work of the RHS (straight-line
    floating-point code and libm calls).  Unlike :func:`speed_index` (the interpreter and NumPy) it moves with
    what the kernel's machine code meets on this CPU: its clock, the contention of the shared host, and glibc's
    libm variant."""
    import math

    import numba

    @numba.njit(cache=False)
    def loop(n):
        x, s = 0.3, 0.0
        for i in range(n):
            x = x * 0.9999997 + 1.3e-7
            s += math.sin(x) * 0.5 + x * x / (1.0 + s * 1e-9)
        return s

    loop(10)
    times = []
    for _ in range(repeat):
        c0 = time.process_time()
        loop(count)
        times.append((time.process_time() - c0) / count * 1e9)
    return statistics.median(times)


#: One process of :func:`rhs_between_trees`: the compiled RHS of the tree on PYTHONPATH (n = 2, the state of
#: bench_speed.rhs_costs) and the reference loop, each median of 7, as JSON.
_RHS_PROBE = r"""
import json, statistics, sys, time
import numpy as np
from flexarm import compiled
from flexarm.plant import FlexibleArm
from flexarm.runner import build_controller
from flexarm.scenarios import load_scenario
sys.path.insert(0, sys.argv[1])
import speed_targets
config = load_scenario("base")
plant = FlexibleArm.from_config(config)
rng = np.random.default_rng(0)
x = np.concatenate([[1.3, 0.3, 0.2], rng.normal(0, 1e-3, plant.dof - 3), rng.normal(0, 0.1, plant.dof),
                    [0.01, 0.02, 0.03]])
loop = compiled.CompiledLoop(plant, build_controller(config), purpose="rhs")
loop.evaluate(0.1, x, 1000)
count, rhs = 50_000, []
for _ in range(7):
    c0 = time.process_time(); loop.evaluate(0.1, x, count); rhs.append((time.process_time() - c0) / count * 1e6)
print(json.dumps({"rhs_us": statistics.median(rhs), "flop_ns": speed_targets.flop_loop_ns(7)}))
"""


def rhs_between_trees(other_src: Path, rounds: int = 5) -> dict:
    """The compiled RHS (us CPU) of the tree ``other_src`` (its ``src/``) and of this one, and the reference
    loop in the same processes, alternating the trees round by round (fresh processes; the other tree's kernel
    is built into a temporary cache first).  Returns the medians and their ratio: this tree / the other, the
    code's change under the same machine."""
    cache = tempfile.mkdtemp(prefix="flexarm-rhs-tree-")
    trees = {"other": (Path(other_src).resolve(), {"FLEXARM_CACHE": cache}), "this": (HERE.parent / "src", {})}
    out: dict = {name: {"rhs_us": [], "flop_ns": []} for name in trees}
    try:
        for k in range(rounds + 1):
            for name in (("other", "this") if k % 2 else ("this", "other")):
                src, extra = trees[name]
                env = {**os.environ, **extra, "PYTHONPATH": str(src)}
                proc = subprocess.run([sys.executable, "-c", _RHS_PROBE, str(HERE)], env=env, capture_output=True,
                                      text=True)
                if proc.returncode != 0:
                    raise SystemExit(f"RHS probe of {src} failed: {proc.stderr[-800:]}")
                if k:  # the first round builds the kernels
                    for key, value in json.loads(proc.stdout.strip().splitlines()[-1]).items():
                        out[name][key].append(value)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    med = {name: {key: statistics.median(v) for key, v in d.items()} for name, d in out.items()}
    med["ratio"] = med["this"]["rhs_us"] / med["other"]["rhs_us"]
    return med


def kernel_rows(table: Table, repeat: int, index_ms: float, rhs_tree: Path | None = None) -> None:
    rhs = bench_speed.rhs_costs(2, repeat, reference=False)
    cpu_us, wall_us = rhs["cpu"][0] * 1e6, rhs["wall"][0] * 1e6
    expected = rhs_expected_us(index_ms)
    print(f"  one RHS evaluation: {cpu_us:.3f} us CPU here against {RECORDED_RHS_US} us recorded at a speed index of "
          f"{RECORDED_SPEED_INDEX_MS} ms; scaled by this invocation's index ({index_ms:.1f} ms) the recorded figure is "
          f"{expected:.3f} us: measured / scaled = {cpu_us / expected:.2f} (1 = the same code on a machine as much "
          "slower or faster as its index says; see machine())", flush=True)
    flop = flop_loop_ns(repeat)
    print(f"  reference loop (compiled multiply-adds and a sin, flop_loop_ns): {flop:.2f} ns CPU per iteration; the "
          f"RHS = {cpu_us * 1e3 / flop:.0f} iterations of it", flush=True)
    if rhs_tree is not None:
        between = rhs_between_trees(rhs_tree, max(3, repeat))
        other, this = between["other"], between["this"]
        code = between["ratio"]
        machine_factor = other["rhs_us"] / RECORDED_RHS_US
        print(f"  the RHS of {rhs_tree} and of this tree, alternating in fresh processes: {other['rhs_us']:.3f} us "
              f"and {this['rhs_us']:.3f} us (reference loop {other['flop_ns']:.2f} / {this['flop_ns']:.2f} ns): "
              f"this tree / that tree = {code:.2f} (the code's change); that tree here / its record "
              f"{RECORDED_RHS_US} us = {machine_factor:.2f} (the machine's)", flush=True)
    table.add("one compiled RHS evaluation, n = 2", f"{cpu_us:.3f} us CPU (min {rhs['cpu'][1] * 1e6:.3f}; "
              f"{expected:.3f} us scaled from the record; {cpu_us * 1e3 / flop:.0f} reference-loop iterations)",
              rhs["cpu"][0], rhs["wall"][0], f"<= {bench_speed.TARGET_RHS_US} us", cpu_us / bench_speed.TARGET_RHS_US,
              cpu_us <= bench_speed.TARGET_RHS_US)
    runs = bench_speed.base_runs([], repeat, rhs_loop=bench_speed.rhs_loop(2))
    ratio = runs["ratio"][0]
    table.add("base-run integration / (evaluations x RHS)", f"{ratio:.3f} (integration {runs['cpu'][0] * 1e3:.1f} ms "
              "CPU)", runs["cpu"][0], runs["wall"][0], f"<= {bench_speed.TARGET_OVERHEAD}",
              ratio / bench_speed.TARGET_OVERHEAD, ratio <= bench_speed.TARGET_OVERHEAD)


def sweep_rows(table: Table, repeat: int) -> None:
    from flexarm.sweep.engine import SerialEngine
    from flexarm.sweep.engine_choice import default_jobs
    from flexarm.sweep.pool import ProcessPoolEngine, default_start_method

    start = "fork" if default_start_method() == "fork" else None
    sweep = bench_sweep.base_variants(100)
    t_sim = bench_sweep.simulation_time(sweep, 100)
    parts = bench_sweep.breakdown(sweep)
    bench_sweep.measure(sweep, SerialEngine, 1, "in this process (warm-up)", 1, t_sim, 100)
    # 1 and 2 workers interleaved, sweep by sweep: the VM's speed drifts by tens of per cent within minutes
    # (other guests on the host), so each ratio is taken between neighbouring sweeps, and the median of them
    ones, twos = [], []
    for _ in range(repeat):
        ones.append(bench_sweep.measure(sweep, lambda: ProcessPoolEngine(1, start), 1, "1 worker process", 1, t_sim,
                                        100))
        twos.append(bench_sweep.measure(sweep, lambda: ProcessPoolEngine(2, start), 1, "2 worker processes", 2,
                                        t_sim, 100))
    ratios = [a["wall"] / b["wall"] for a, b in zip(ones, twos)]
    two = {key: statistics.median(m[key] for m in twos) for key in twos[0]}
    # everything but the simulation: the accounted overhead plus the metrics, which the workers' own
    # per-run CPU time includes (bench_sweep.measure)
    overhead = two["accounted_cpu_ms"] + parts["metrics_ms"]
    table.pool_overhead_ms = overhead
    table.add("100-run sweep: overhead per run", f"{overhead:.2f} ms CPU accounted ({two['overhead_cpu_ms']:.2f} "
              f"ms against t_sim, {two['overhead_ms']:.2f} ms wall)", two["cpu"], two["wall"], "<= 3 ms",
              overhead / 3.0, overhead <= 3.0)
    speedup = statistics.median(ratios)
    free = os.getloadavg()[0] < 0.5 * (os.cpu_count() or 1)
    table.add("100-run sweep: 2 workers vs 1 (wall)", f"{speedup:.2f}x (pairs {', '.join(f'{r:.2f}' for r in ratios)})"
              + ("" if free else " (cores busy)"), two["cpu"], two["wall"], ">= 1.7x when the cores are free",
              speedup / 1.7, speedup >= 1.7)
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    table.add("sweep workers by default", f"{default_jobs()} (CPUs this process may use: {usable})", None, None,
              "the usable CPUs", None, default_jobs() == usable)


def dask_start_cpu(workers: int = 2, fork_workers=None) -> float:
    """CPU seconds (a fresh process and its reaped children) of starting a sweep's Dask ``LocalCluster`` of
    ``workers`` (flexarm's cluster settings, its worker plugin; forked workers unless ``fork_workers`` is False,
    else spawned by Dask's nannies, which import distributed and flexarm and load the kernel) and closing it,
    with no run: the fixed part of a ``--scheduler local:N`` sweep (:func:`bench_sweep.fresh_start`)."""
    return bench_sweep.fresh_start(workers, fork_workers)["cpu"]


def dask_rows(table: Table, repeat: int, pool_overhead_ms: float | None, other_tree: Path | None = None) -> None:
    """``--scheduler local:2`` on the 100-run sweep: the accounted overhead per run (as the pool's row: the
    sweep's CPU, coordinator and workers, less the runs' own), and the fixed part of it (:func:`dask_start_cpu`),
    each in a fresh process as ``flexarm sweep`` runs it (:func:`bench_sweep.measure_fresh`: a later sweep in a
    process that has run one finds Dask's threads there and spawns its workers) after a 2-run serial sweep there
    (as the pool's row follows serial sweeps; the same sweep as the process's first is printed beside it),
    alternating in this invocation, with the nanny-spawned start beside it; target <= 5 ms per run.
    ``other_tree`` (``--dask-tree SRC``): the same sweep with that flexarm source tree alternating with this one's,
    its row beside (a before/after in one invocation)."""
    try:
        from flexarm.sweep.dask_engine import DaskEngine  # noqa: F401
    except Exception as exc:  # the dask extra is missing
        table.add("100-run sweep on local:2 Dask: overhead per run", f"not measured ({exc})", None, None, "<= 5 ms",
                  None, False)
        return
    parts = bench_sweep.breakdown(bench_sweep.base_variants(100))
    runs, firsts, starts, spawned, others = [], [], [], [], []
    for k in range(max(1, repeat // 2)):
        if other_tree is not None and k % 2 == 0:
            others.append(bench_sweep.measure_fresh("base:100", 2, None, src=str(other_tree),
                                                    label=f"the same, {other_tree}"))
        runs.append(bench_sweep.measure_fresh("base:100", 2, None, label="Dask LocalCluster(2), fresh process"))
        if other_tree is not None and k % 2 == 1:
            others.append(bench_sweep.measure_fresh("base:100", 2, None, src=str(other_tree),
                                                    label=f"the same, {other_tree}"))
        # the same sweep as the process's first (what writing a sweep's files imports, the versions sweep.json
        # records: paid once per process by any engine, and not in the pool's row, measured after a sweep)
        firsts.append(bench_sweep.measure_fresh("base:100", 2, None, first_sweep=True,
                                                label="the same, the process's first sweep"))
        starts.append(dask_start_cpu(2))
        spawned.append(dask_start_cpu(2, fork_workers=False))
    overhead = statistics.median(r["accounted_cpu_ms"] for r in runs) + parts["metrics_ms"]
    first = statistics.median(r["accounted_cpu_ms"] for r in firsts) + parts["metrics_ms"]
    start_ms = statistics.median(starts) / 100 * 1e3
    pool = f"; the pool's {pool_overhead_ms:.2f} ms" if pool_overhead_ms is not None else ""
    print(f"  start + close, no run: forked workers {', '.join(f'{c:.2f}' for c in starts)} s CPU; spawned by "
          f"Dask's nannies {', '.join(f'{c:.2f}' for c in spawned)} s CPU; {runs[0]['forked']}; tasks per sweep "
          f"{', '.join(str(r['tasks']) for r in runs)}; the process's first sweep {first:.2f} ms per run", flush=True)
    table.add("100-run sweep on local:2 Dask: overhead per run",
              f"{overhead:.2f} ms CPU accounted, of which {start_ms:.1f} ms starting the 2 forked workers and "
              f"closing the cluster ({statistics.median(starts):.2f} s per sweep; spawned "
              f"{statistics.median(spawned):.2f} s){pool}; {first:.2f} ms as the process's first sweep",
              statistics.median(r["cpu"] for r in runs), statistics.median(r["wall"] for r in runs), "<= 5 ms",
              overhead / 5.0, overhead <= 5.0)
    if others:
        other = statistics.median(r["accounted_cpu_ms"] for r in others) + parts["metrics_ms"]
        tasks = ", ".join(str(r["tasks"]) for r in others)
        table.add(f"  the same on {other_tree}", f"{other:.2f} ms CPU accounted ({tasks} tasks)",
                  statistics.median(r["cpu"] for r in others), statistics.median(r["wall"] for r in others),
                  "<= 5 ms", other / 5.0, other <= 5.0)


def reproduce_row(table: Table, repeat: int, study: Path | None, tmp: str) -> None:
    study = study or Path(tmp) / "study"
    cmd = [sys.executable, "-m", "flexarm", "reproduce", "--out", str(study), "--quiet"]
    c0, w0 = _children_cpu(), time.perf_counter()
    subprocess.run(cmd, env=bench_startup.ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    print(f"  (reproduce, first call or refresh: {_children_cpu() - c0:.1f} s CPU, {time.perf_counter() - w0:.1f} s "
          "wall)", flush=True)
    cpus, walls = bench_startup.measure(["reproduce", "--out", str(study), "--quiet"], repeat, tmp)
    cpu, wall = statistics.median(cpus), statistics.median(walls)
    target = bench_startup.REPRODUCE_TARGET
    table.add("flexarm reproduce again, nothing changed", f"{cpu:.2f} s CPU, {wall:.2f} s wall", cpu, wall,
              f"<= {target} s CPU", cpu / target, cpu <= target)


def speed_index(repeat: int = 5) -> float:
    """Median CPU seconds of a fixed workload (pure-Python arithmetic and a small NumPy kernel, ~0.1 s): the
    shared VM's speed drifts by tens of per cent within minutes (other guests on the host), and every CPU
    figure of the table moves with it; the index, printed at the start and the end, says how fast the machine
    was during this invocation."""
    import numpy as np

    a = np.linspace(0.0, 1.0, 2000)
    times = []
    for _ in range(repeat):
        c0 = time.process_time()
        x = 0.0
        for i in range(1_000_000):
            x += (i % 7) * 0.5
        for _ in range(1000):
            a = np.sin(a) * 0.999 + 0.001
        times.append(time.process_time() - c0)
    return statistics.median(times)


def suite_row(table: Table) -> None:
    root = HERE.parent
    c0, w0 = _children_cpu(), time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"], cwd=root,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    cpu, wall = _children_cpu() - c0, time.perf_counter() - w0
    last = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else ""
    table.add("python3 -m pytest", f"{wall / 60:.2f} min wall ({last[-40:]})", cpu, wall,
              "<= 3 min on 2 cores", wall / 180.0, wall <= 180.0 and proc.returncode == 0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="repetitions per figure (median)")
    ap.add_argument("--study", type=Path, help="reproduce study folder to reuse (default: a fresh one)")
    ap.add_argument("--no-reproduce", action="store_true", help="skip the reproduce row (its first call takes minutes)")
    ap.add_argument("--suite", action="store_true", help="also time the test suite (python3 -m pytest)")
    ap.add_argument("--no-dask", action="store_true", help="skip the --scheduler local:2 row")
    ap.add_argument("--dask-tree", type=Path, help="src/ of another tree: its --scheduler local:2 row alternating "
                    "with this one's (before/after in one invocation)")
    ap.add_argument("--only", choices=["sweeps"], help="only the sweep and Dask rows")
    ap.add_argument("--rhs-tree", type=Path, help="src/ of the tree the RHS was recorded with (e.g. `git archive "
                    "645dc53 src`): its RHS and this tree's, alternating, to split code from machine")
    args = ap.parse_args(argv)
    print(f"flexarm speed targets, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
          f"{platform.node()}, {platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}; "
          f"{_load()} at the start", flush=True)
    print(machine_line(), flush=True)
    start_index = speed_index()
    print(f"machine speed index at the start: {start_index * 1e3:.1f} ms CPU of a fixed workload "
          f"(smaller is faster; see speed_index)", flush=True)
    table = Table()
    tmp = tempfile.mkdtemp(prefix="flexarm-bench-")
    try:
        if args.only is None:
            print("\n[start-up]", flush=True)
            startup_rows(table, args.repeat, tmp)
            print("\n[first run after a fresh install]", flush=True)
            cold_rows(table)
            print("\n[kernel]", flush=True)
            kernel_rows(table, args.repeat, start_index * 1e3, args.rhs_tree)
        print("\n[sweeps]", flush=True)
        sweep_rows(table, args.repeat)  # pairs of 1- and 2-worker sweeps: the ratio is the noisiest figure
        if not args.no_dask:
            print("\n[Dask]", flush=True)
            # after the pool: a Dask client leaves threads
            dask_rows(table, args.repeat, table.pool_overhead_ms, args.dask_tree)
        if not args.no_reproduce and args.only is None:
            print("\n[reproduce]", flush=True)
            reproduce_row(table, args.repeat, args.study, tmp)
        if args.suite:
            print("\n[test suite]", flush=True)
            suite_row(table)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    table.print()
    end_index = speed_index()
    print(f"\n{_load()} at the end (a wall-clock figure means little when the load exceeds {os.cpu_count()})")
    print(f"machine speed index: {start_index * 1e3:.1f} ms at the start, {end_index * 1e3:.1f} ms at the end "
          "(the same fixed workload; the CPU figures above scale with it)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
