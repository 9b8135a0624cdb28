"""Speed of each controller on the report's fast case, against the report's servo (issue 13 §8); no pass/fail.

    PYTHONPATH=src python3 benchmarks/bench_controllers.py            # 10 s fast runs, 3 repeats each
    PYTHONPATH=src python3 benchmarks/bench_controllers.py --quick    # 2 s runs, 1 repeat

For each controller label (as ``flexarm compare`` reads them): the path that ran (compiled / reference and
why), median wall and CPU time of the run (controller design included, as a user sees it), integrator
steps, and the ratios to the report servo's wall and CPU time measured in the same invocation.  The target
is a ratio <= 2; until the compiled path runs the linear-block controllers they use the reference path.
"""

from __future__ import annotations

import argparse
import datetime
import platform
import statistics
import time

from flexarm.compare import parse_controllers
from flexarm.runner import run
from flexarm.scenarios import load_scenario

LABELS = "servo,servo+zvd,servo+strain,lqr,lqg"


def measure(overrides, repeat):
    walls, cpus, res = [], [], None
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        res = run(load_scenario("fast", overrides))
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus), res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=None)
    ap.add_argument("--controllers", default=LABELS)
    args = ap.parse_args()
    repeat = args.repeat or (1 if args.quick else 3)
    t_end = 2.0 if args.quick else 10.0
    print(f"# flexarm controllers on the fast case, t_end = {t_end:g} s, {repeat} repeat(s), "
          f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, {platform.processor() or platform.machine()}")
    run(load_scenario("fast", ["solver.t_end=0.1"]))  # load the compiled kernel once (not timed)
    rows = []
    for c in parse_controllers(args.controllers):
        ov = [f"solver.t_end={t_end}", f"controller.type={c.controller}", f"shaper.type={c.shaper}"]
        wall, cpu, res = measure(ov, repeat)
        rows.append((c.label, res.solver_stats.get("backend"), res.solver_stats.get("fallback_reason", ""), wall, cpu,
                     res.solver_stats["steps"]))
    base = rows[0] if rows and rows[0][0] == "servo" else None
    print(f"{'controller':14s} {'path':10s} {'wall s':>8s} {'cpu s':>8s} {'steps':>7s} {'wall/servo':>10s} {'cpu/servo':>9s}")
    for label, path, _why, wall, cpu, steps in rows:
        rw = f"{wall / base[3]:10.1f}" if base else " " * 10
        rc = f"{cpu / base[4]:9.1f}" if base else " " * 9
        print(f"{label:14s} {path:10s} {wall:8.2f} {cpu:8.2f} {steps:7d} {rw} {rc}")
    for label, _path, why, *_ in rows:
        if why:
            print(f"  {label}: {why}")


if __name__ == "__main__":
    main()
