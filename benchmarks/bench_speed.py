"""Speed of the compiled kernel (flexarm.compiled) and the reference path; prints one report, no pass/fail.

    PYTHONPATH=src python3 benchmarks/bench_speed.py            # every section (~5-10 min on the shared machine)
    PYTHONPATH=src python3 benchmarks/bench_speed.py --quick    # n = 0/2/4 only, no reference-path runs, no n = 4 build

Each kernel row of the speed targets (benchmarks/speed_targets.py), with CPU time beside wall time, medians (and
minima, the figure least disturbed by other work on a shared machine) and the ratio to its target:

(1) one closed-loop RHS evaluation per mode count (machine code, the kernel's MODE_RHS in a loop), the
    reference path's Python RHS beside it; target n = 2: <= 0.45 us.
(2) the base run (10 s simulated, n = 2, the defaults): the integration against (RHS evaluations x RHS cost);
    target <= 1.2; the whole runner.run call; with --full also the reference path and SciPy over the compiled
    RHS, and the accuracy against a tight reference.
(3) where the time goes: RHS cost per n, reference counting in the machine code, the integration's own work,
    the split of a cold build by part, the load of a cached kernel.
(4) the first run after a fresh install: a new process with an empty FLEXARM_CACHE (target n = 2: <= 8 s CPU),
    and a new process with the cache warm (the load time).
(5) mode count: the base run with n = 2, 4 (and 6 with --full).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from flexarm import compiled
from flexarm.plant import FlexibleArm
from flexarm.runner import build_controller, initial_state, run
from flexarm.scenarios import load_scenario
from flexarm.simulator import ClosedLoop

SRC = str(Path(compiled.__file__).resolve().parents[2])
TARGET_RHS_US = 0.45  # one RHS evaluation, n = 2 (a speed target)
TARGET_OVERHEAD = 1.2  # integration / (evaluations x RHS cost)
TARGET_COLD_CPU_S = 8.0  # first run after a fresh install, n = 2


def _stats(values):
    return statistics.median(values), min(values)


def _state(plant, rng):
    return np.concatenate([[1.3, 0.3, 0.2], rng.normal(0, 1e-3, plant.dof - 3), rng.normal(0, 0.1, plant.dof),
                           [0.01, 0.02, 0.03]])


def rhs_costs(n: int, repeat: int, reference: bool = True) -> dict:
    """CPU and wall seconds per closed-loop RHS evaluation (median, min over ``repeat`` loops)."""
    config = load_scenario("base", [f"modes.n={n}"])
    plant = FlexibleArm.from_config(config)
    controller = build_controller(config)
    x = _state(plant, np.random.default_rng(0))
    loop = compiled.CompiledLoop(plant, controller, purpose="rhs")
    count = 100_000 // max(1, n)
    cpu, wall = [], []
    for _ in range(repeat):
        c0, w0 = time.process_time(), time.perf_counter()
        loop.evaluate(0.1, x, count)
        cpu.append((time.process_time() - c0) / count)
        wall.append((time.perf_counter() - w0) / count)
    out = {"cpu": _stats(cpu), "wall": _stats(wall)}
    if reference:
        ref = ClosedLoop(plant, controller)
        k = max(100, 2000 // max(1, n))
        c0 = time.process_time()
        for _ in range(k):
            ref.derivative(0.1, x)
        out["reference_cpu"] = (time.process_time() - c0) / k
    return out


class _Advance:
    """Times the kernel's integration calls (CPU) inside runner.run."""

    def __enter__(self):
        self.cpu = 0.0
        self._orig = compiled.CompiledLoop.advance
        outer = self

        def timed(loop, t_stop, budget):
            c0 = time.process_time()
            try:
                return outer._orig(loop, t_stop, budget)
            finally:
                outer.cpu += time.process_time() - c0

        compiled.CompiledLoop.advance = timed
        return self

    def __exit__(self, *exc):
        compiled.CompiledLoop.advance = self._orig


def base_runs(overrides, repeat: int, rhs_loop=None) -> dict:
    """Median/min of the compiled integration (CPU: the kernel's calls; wall: solver_stats) and of the whole
    runner.run call, over ``repeat`` runs of the base scenario.  ``rhs_loop()`` (seconds per RHS evaluation, CPU),
    if given, is timed before each run, so that both are measured under the same load."""
    cpu, wall, whole_cpu, whole_wall, rhs, res = [], [], [], [], [], None
    for _ in range(repeat):
        if rhs_loop is not None:
            rhs.append(rhs_loop())
        with _Advance() as timer:
            c0, w0 = time.process_time(), time.perf_counter()
            res = run(load_scenario("base", overrides))
            whole_cpu.append(time.process_time() - c0)
            whole_wall.append(time.perf_counter() - w0)
        cpu.append(timer.cpu)
        wall.append(res.solver_stats["wall_time_s"])
    out = {"cpu": _stats(cpu), "wall": _stats(wall), "whole_cpu": _stats(whole_cpu),
           "whole_wall": _stats(whole_wall), "result": res}
    if rhs:
        out["rhs"] = _stats(rhs)
        ratios = [c / (res.solver_stats["rhs_evaluations"] * r) for c, r in zip(cpu, rhs)]
        out["ratio"] = _stats(ratios)
    return out


def rhs_loop(n: int = 2):
    """A function timing one loop of RHS evaluations (CPU seconds per evaluation) for ``modes.n = n``."""
    config = load_scenario("base", [f"modes.n={n}"])
    plant = FlexibleArm.from_config(config)
    loop = compiled.CompiledLoop(plant, build_controller(config), purpose="rhs")
    x = _state(plant, np.random.default_rng(0))
    count = 50_000

    def timed():
        c0 = time.process_time()
        loop.evaluate(0.1, x, count)
        return (time.process_time() - c0) / count

    return timed


_FRESH = """
import json, sys, time
c0, w0 = time.process_time(), time.perf_counter()
import flexarm.runner, flexarm.scenarios
c1, w1 = time.process_time(), time.perf_counter()
res = flexarm.runner.run(flexarm.scenarios.load_scenario("base", sys.argv[1:]))
c2, w2 = time.process_time(), time.perf_counter()
from flexarm.compiled import build
# the artefacts the run used (the model's equations first, then the kernel every model shares), not another
# variant: asking for one with other features (kernel_for's default is every feature) would build it
records = [json.loads(p.with_suffix(".json").read_text()) for p in build._LOADED]
record = records[0] if records else {}
stats = build.kernel_stats()
# the build CPU of the artefacts this process compiled (a record written since it started), not of those it loaded
started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(time.time() - time.perf_counter() + w0))
built = [r for r in records if r.get("built_at", "") >= started]
built_cpu = sum(r.get("build_cpu_s", 0.0) for r in built)
split = {k: v for r in built for k, v in r.get("build_split_cpu_s", {}).items() if k != "import numba"}
print(json.dumps({"import_cpu": c1 - c0, "import_wall": w1 - w0, "run_cpu": c2 - c1, "run_wall": w2 - w1,
                  "load_s": res.solver_stats["compile_or_load_s"], "backend": res.solver_stats["backend"],
                  "numba_imported": "numba" in sys.modules, "kernels_built": stats["built"],
                  "built_cpu": built_cpu if stats["built"] else 0.0,
                  "record": record, "built_split": split}))
"""


def fresh_process(n: int, cache: str | None) -> dict:
    """A new Python process: import flexarm, run the base run (1 s simulated) with ``modes.n = n``; the
    process's total CPU (its rusage) and wall time, and what it measured itself.  ``cache``: FLEXARM_CACHE
    (None: the usual one)."""
    env = {**os.environ, "PYTHONPATH": SRC}
    if cache is not None:
        env["FLEXARM_CACHE"] = cache
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _FRESH, f"modes.n={n}", "solver.t_end=1.0"], env=env,
                         capture_output=True, text=True, check=True)
    wall = time.perf_counter() - w0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    info = json.loads(out.stdout.strip().splitlines()[-1])
    info["process_cpu"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    info["process_wall"] = wall
    return info


def machine_code_refcounts() -> str:
    """How many NRT reference-counting symbols the loaded kernels' object code refers to (the old kernel's
    RHS spent 42-48 % of its samples in NRT incref/decref)."""
    names = []
    for name, data, _ in compiled.build.artefact_files():
        if name.endswith(".o"):
            names += [s for s in compiled.build._undefined_symbols(data) if s.startswith("NRT_")]
    return f"{len(names)} NRT symbols referenced" + (f" ({', '.join(sorted(set(names)))})" if names else "")


def accuracy(res, ref) -> tuple[str, float]:
    cols = res.metadata["coordinates"]
    d = {c: float(np.max(np.abs(res[c] - ref[c])) / np.max(np.abs(ref[c]))) for c in cols}
    worst = max(d, key=d.get)
    return worst, d[worst]


def _load():
    try:
        return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    except OSError:
        return "load average unknown"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9, help="repetitions of each compiled timing (median, min)")
    ap.add_argument("--quick", action="store_true", help="n = 0/2/4, no reference-path runs, no n = 4 build")
    ap.add_argument("--full", action="store_true", help="also n = 6, the reference path and the accuracy")
    args = ap.parse_args()
    import numba  # only for the version line (the kernel itself does not need it once built)

    print(f"flexarm kernel benchmark, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
          f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numba "
          f"{numba.__version__}, numpy {np.__version__}")
    print(f"{_load()} at the start (CPU times are the reliable figures when other work shares the cores)")
    R = args.repeat
    ns = (0, 2, 4) + ((6,) if args.full else ())

    print("\n(1) one closed-loop RHS evaluation (plant + controller), machine code; us; median (min) of "
          f"{R} loops")
    print(f"  {'n':>2s} {'CPU':>16s} {'wall':>16s} {'reference (Python) CPU':>24s}")
    costs = {}
    for n in ns:
        c = costs[n] = rhs_costs(n, R, reference=not (args.quick and n > 2))
        ref = f"{c['reference_cpu'] * 1e6:20.1f}" if "reference_cpu" in c else f"{'-':>20s}"
        print(f"  {n:2d} {c['cpu'][0] * 1e6:8.3f} ({c['cpu'][1] * 1e6:5.3f}) {c['wall'][0] * 1e6:8.3f} "
              f"({c['wall'][1] * 1e6:5.3f}) {ref}")
    rhs2 = costs[2]["cpu"]
    print(f"  n = 2 against the target {TARGET_RHS_US} us: {rhs2[0] * 1e6 / TARGET_RHS_US:.2f} (median), "
          f"{rhs2[1] * 1e6 / TARGET_RHS_US:.2f} (min) of the target")

    print(f"\n(2) base run (10 s simulated, n = 2, DOP853, rtol 1e-8, atol 3e-11: the defaults); {R} runs")
    base = base_runs([], R, rhs_loop(2))
    res = base["result"]
    s = res.solver_stats
    ev = s["rhs_evaluations"]
    floor = ev * base["rhs"][0], ev * base["rhs"][1]
    print(f"  {s['steps']} steps, {s['rejected_steps']} rejected, {ev} RHS evaluations")
    print(f"  integration {base['cpu'][0] * 1e3:.1f} ms CPU ({base['cpu'][1] * 1e3:.1f} min), "
          f"{base['wall'][0] * 1e3:.1f} ms wall ({base['wall'][1] * 1e3:.1f} min)")
    print(f"  RHS cost timed before each run {base['rhs'][0] * 1e6:.3f} us ({base['rhs'][1] * 1e6:.3f} min): "
          f"evaluations x RHS cost {floor[0] * 1e3:.1f} ms; integration / (evaluations x RHS cost) = "
          f"{base['ratio'][0]:.2f} (median of the runs), {base['ratio'][1]:.2f} (min); target <= {TARGET_OVERHEAD}")
    print(f"  whole runner.run call {base['whole_cpu'][0] * 1e3:.1f} ms CPU, {base['whole_wall'][0] * 1e3:.1f} ms "
          "wall (plant, controller, tables, integration, result columns)")
    if args.full:
        config = load_scenario("base", [])
        plant = FlexibleArm.from_config(config)
        ctl = build_controller(config)
        q0, qd0 = initial_state(config, plant)
        so = config.solver
        kw = {"t_end": so.t_end, "output_step": so.output_step, "rtol": so.rtol, "atol": so.atol}
        from flexarm.simulator import simulate

        rows = {}
        for label, method, closed in (("reference LSODA", "LSODA", None), ("reference DOP853", "DOP853", None),
                                      ("SciPy DOP853 over the compiled RHS", "DOP853", "rhs")):
            loop = compiled.CompiledLoop(plant, ctl, purpose="rhs") if closed else None
            c0 = time.process_time()
            r = simulate(plant, ctl, q0, qd0, method=method, closed_loop=loop, **kw)
            rows[label] = r
            print(f"  {label:36s} {r.solver_stats['steps']:6d} steps {r.solver_stats['rhs_evaluations']:7d} RHS "
                  f"{time.process_time() - c0:8.3f} s CPU  {base['cpu'][0] and (time.process_time() - c0) / base['cpu'][0]:6.0f}x "
                  "the compiled loop")
        tight = run(load_scenario("base", ["solver.backend=reference", "solver.rtol=1e-11", "solver.atol=1e-14"]))
        print("  accuracy against the reference path at rtol 1e-11, atol 1e-14, max |difference| / peak:")
        for label, r in [*rows.items(), ("compiled DOP853", res)]:
            worst, value = accuracy(r, tight)
            print(f"    {label:36s} {value:8.1e} (worst: {worst})")

    print("\n(3) where the time goes")
    print("  RHS cost per n (CPU, median): " + ", ".join(f"n = {n}: {costs[n]['cpu'][0] * 1e6:.3f} us" for n in ns))
    print(f"  reference counting in the kernels' machine code: {machine_code_refcounts()}")
    own = base["cpu"][0] * (1.0 - 1.0 / base["ratio"][0])
    print(f"  the integration's own work (stage sums, error norm, step control, dense output, sampling): "
          f"~{own * 1e3:.1f} ms = {own / ev * 1e9:.0f} ns per evaluation = {1.0 - 1.0 / base['ratio'][0]:.0%} of "
          "the integration (from the median ratio)")

    print("\n(4) a new process: import flexarm, then the first run (base, 1 s simulated)")
    with tempfile.TemporaryDirectory(prefix="flexarm-bench-cache-") as tmp:
        cold_ns = (2,) if args.quick else (2, 4)
        for n in cold_ns:
            f = fresh_process(n, tmp)
            split = f["built_split"]
            print(f"  n = {n}, EMPTY cache (first run after a fresh install): {f['process_cpu']:.2f} s CPU, "
                  f"{f['process_wall']:.2f} s wall for the whole process"
                  + (f" = {f['process_cpu'] / TARGET_COLD_CPU_S:.2f} of the {TARGET_COLD_CPU_S:g} s target"
                     if n == 2 else ""))
            print(f"    build {f['built_cpu']:.2f} s CPU: " + ", ".join(f"{k} {v:.2f}" for k, v in split.items())
                  + f"; imports {f['import_cpu']:.2f} s CPU")
        for n in (2,):
            fresh_process(n, None)  # make sure the usual cache holds it
            w = [fresh_process(n, None) for _ in range(3)]
            med = {k: statistics.median(x[k] for x in w) for k in ("process_cpu", "process_wall", "import_cpu",
                                                                    "run_cpu", "load_s")}
            print(f"  n = {n}, WARM cache (median of 3): whole process {med['process_cpu']:.2f} s CPU, "
                  f"{med['process_wall']:.2f} s wall; import {med['import_cpu']:.2f} s CPU, first runner.run "
                  f"{med['run_cpu']:.2f} s CPU; loading the kernel {med['load_s'] * 1e3:.0f} ms wall; numba imported: "
                  f"{any(x['numba_imported'] for x in w)}")

    print("\n(5) mode count, the base run (compiled DOP853); median of "
          f"{max(3, R // 3)} runs")
    print(f"  {'n':>2s} {'steps':>6s} {'RHS':>7s} {'CPU ms':>8s} {'wall ms':>8s} {'vs n=2':>7s} {'us/RHS':>7s}")
    for n in (2, 4) + ((6,) if args.full else ()):
        b = base_runs([f"modes.n={n}"], max(3, R // 3))
        st = b["result"].solver_stats
        print(f"  {n:2d} {st['steps']:6d} {st['rhs_evaluations']:7d} {b['cpu'][0] * 1e3:8.1f} {b['wall'][0] * 1e3:8.1f} "
              f"{b['cpu'][0] / base['cpu'][0]:6.1f}x {b['cpu'][0] / st['rhs_evaluations'] * 1e6:7.3f}")
    print(f"\n{_load()} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
