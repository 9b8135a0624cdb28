"""Speed of each controller on the report's fast case, against the report's servo; no pass/fail.

    PYTHONPATH=src python3 benchmarks/bench_controllers.py            # 10 s fast runs, 5 repeats each
    PYTHONPATH=src python3 benchmarks/bench_controllers.py --quick    # 2 s runs, 3 repeats
    PYTHONPATH=src python3 benchmarks/bench_controllers.py --record   # and write benchmarks/records/bench_controllers.md

For each controller label (as ``flexarm compare`` reads them), in one invocation: the path that ran (compiled /
reference and why), the integrator steps, and median wall and CPU times of

- ``sim``: the run of the built controller (``run(config, controller=...)``: integration and result columns);
- ``design``: building the controller from the configuration (``build_controller``: linearizations, LQR/Kalman
  designs, automatic gains, shaper design) with the design cache (:mod:`flexarm.design.design_cache`)
  holding this configuration's design, as for every run after the first with equal design inputs;
- ``cold``: the same with the cache emptied and off before each call (a first run, or a new design input);
- ``total``: ``run(config)`` as a user runs it (design included, cache warm),

and the ratios of sim, total and sim + cold design to the report servo's.  The target is sim/servo <= 2
on the compiled path (printed with whether it is met); the totals are shown beside it: what a user waits for
includes the design.  Each timing is preceded by one untimed call of the same thing (imports of python-control,
the kernel load), so the medians are warm.

``--record`` (10 s runs only) writes the printed report with its measurements (JSON) to
``benchmarks/records/bench_controllers.md``: the dated record docs/controllers.md's table "controllers-speed" is
rendered from (``python3 -m flexarm.reporting.doc_numbers --write --only controllers-speed``;
flexarm.reporting.doc_numbers.controllers_speed_table).  tests/test_benchmark_records.py checks that the record's
report is what this script renders of its measurements, and tests/test_doc_numbers.py that the doc's table is
what the record renders: no figure can be edited by hand.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
from pathlib import Path

import _timing
from _timing import medians
from flexarm.compare import parse_controllers
from flexarm.design import design_cache
from flexarm.runner import build_controller, run
from flexarm.scenarios import load_scenario

LABELS = "servo,servo+zvd,servo+strain,lqr,lqg"
TARGET = 2.0


def _cold(fn, *args):
    """fn(*args) with the design cache empty and off (what the first run of a configuration pays)."""
    saved = os.environ.get("FLEXARM_DESIGN_CACHE")
    os.environ["FLEXARM_DESIGN_CACHE"] = "0"
    design_cache.clear_memory()
    try:
        return fn(*args)
    finally:
        design_cache.clear_memory()
        if saved is None:
            del os.environ["FLEXARM_DESIGN_CACHE"]
        else:
            os.environ["FLEXARM_DESIGN_CACHE"] = saved


HERE = Path(__file__).resolve().parent
RECORD = HERE / "records" / "bench_controllers.md"


def _commit() -> str:
    return _timing.commit(HERE)


def measure(labels: str, t_end: float, repeat: int) -> dict:
    """The measurements of the report (module docstring): per controller the path, the steps and the
    median [wall, CPU] seconds of sim, design, cold and total, and first = sim + cold."""
    data = {"date": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC",
            "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs",
            "load": round(os.getloadavg()[0], 2), "commit": _commit(), "t_end": t_end, "repeat": repeat,
            "target": TARGET, "rows": []}
    for c in parse_controllers(labels):
        config = load_scenario("fast", [f"solver.t_end={t_end}", f"controller.type={c.controller}",
                                        f"shaper.type={c.shaper}"])
        d_cpu, d_wall, controller = medians(lambda: build_controller(config), repeat)
        c_cpu, c_wall, _ = medians(lambda: _cold(build_controller, config), repeat)
        s_cpu, s_wall, res = medians(lambda: run(config, controller=controller), repeat)
        t_cpu, t_wall, _ = medians(lambda: run(config), repeat)
        data["rows"].append({"label": c.label, "path": res.solver_stats.get("backend"),
                             "why": res.solver_stats.get("fallback_reason", ""), "steps": res.solver_stats["steps"],
                             "sim": [s_wall, s_cpu], "design": [d_wall, d_cpu], "cold": [c_wall, c_cpu],
                             "total": [t_wall, t_cpu], "first": [s_wall + c_wall, s_cpu + c_cpu]})
    return data


def render(data: dict) -> str:
    """The report of the measurements ``data`` (:func:`measure`), as printed and recorded."""
    rows = data["rows"]
    lines = [f"# flexarm controllers on the fast case, t_end = {data['t_end']:g} s, medians of {data['repeat']}, "
             f"{data['date']}, {data['machine']}, commit {data['commit']}, load average {data['load']:.2f}"]
    base = rows[0] if rows and rows[0]["label"] == "servo" else None
    lines.append(f"{'controller':13s} {'path':9s} {'steps':>6s} | {'sim wall':>8s} {'cpu':>6s} | {'design wall':>11s} "
                 f"{'cpu':>6s} | {'cold wall':>9s} {'cpu':>6s} | {'total wall':>10s} {'cpu':>6s} | "
                 f"{'sim/servo wall':>14s} {'cpu':>5s} | {'total/servo wall':>16s} {'cpu':>5s} | "
                 f"{'sim+cold/servo wall':>19s} {'cpu':>5s}")
    for r in rows:
        ratio = ([r[k][i] / base[k][i] for k in ("sim", "total", "first") for i in (0, 1)] if base
                 else [float("nan")] * 6)
        lines.append(f"{r['label']:13s} {r['path']:9s} {r['steps']:6d} | {r['sim'][0]:8.3f} {r['sim'][1]:6.3f} | "
                     f"{r['design'][0]:11.3f} {r['design'][1]:6.3f} | {r['cold'][0]:9.3f} {r['cold'][1]:6.3f} | "
                     f"{r['total'][0]:10.3f} {r['total'][1]:6.3f} | {ratio[0]:14.2f} {ratio[1]:5.2f} | "
                     f"{ratio[2]:16.2f} {ratio[3]:5.2f} | {ratio[4]:19.2f} {ratio[5]:5.2f}")
    if base:
        lines.append(f"target: sim/servo <= {data['target']:g} on the compiled path")
        for r in rows[1:]:
            cpu = r["sim"][1] / base["sim"][1]
            met = r["path"] == "compiled" and cpu <= data["target"]
            lines.append(f"  {r['label']:13s} sim cpu ratio {cpu:5.2f}, path {r['path']}: {'met' if met else 'NOT met'}"
                         f"; with design {r['total'][1] / base['total'][1]:.1f}x (cache warm), "
                         f"{r['first'][1] / base['first'][1]:.1f}x (first run, design computed)")
    lines += [f"  {r['label']}: {r['why']}" for r in rows if r["why"]]
    return "\n".join(lines) + "\n"


def record_text(data: dict) -> str:
    """benchmarks/records/bench_controllers.md: the dated report and its measurements."""
    return _timing.record_text("bench_controllers.py", data, render(data), "tests/test_benchmark_records.py",
                               "median [wall, CPU] s", also="; docs/controllers.md's speed table is rendered from "
                               "them (flexarm.reporting.doc_numbers, block controllers-speed)")


read_record = _timing.read_record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=None)
    ap.add_argument("--controllers", default=LABELS)
    ap.add_argument("--record", action="store_true", help=f"write the report to {RECORD.relative_to(HERE.parent)}")
    args = ap.parse_args(argv)
    if args.record and (args.quick or args.controllers != LABELS):
        ap.error("--record measures the docs' case: 10 s runs of every controller (no --quick, no --controllers)")
    repeat = args.repeat or (3 if args.quick else 5)
    data = measure(args.controllers, 2.0 if args.quick else 10.0, repeat)
    print(render(data), end="")
    if args.record:
        from flexarm.fileio import atomic_write_text

        atomic_write_text(RECORD, record_text(data))
        print(f"\nrecorded in {RECORD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
