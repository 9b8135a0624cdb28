"""CPU per point of resolving a sweep (``Sweep.resolve``: every point validated, its configuration made and its run id
computed), what ``flexarm sweep --dry-run`` costs and a user waits for before a real sweep's first run starts.

    PYTHONPATH=src python3 benchmarks/bench_sweep_resolve.py                  # this tree, ~1 min
    PYTHONPATH=src python3 benchmarks/bench_sweep_resolve.py --baseline HEAD~1  # and REV's, in one invocation
    PYTHONPATH=src python3 benchmarks/bench_sweep_resolve.py --baseline HEAD~1 --record

What it measures: each workload of :data:`WORKLOADS` resolved in a child process of its own (``python3 -c``, the
tree's ``src`` first on ``sys.path``), CPU time (user + system of the process, ``time.process_time``) and wall
time of ``Sweep.resolve()`` alone (the scenario's loading included, the interpreter's start-up and imports not),
per point, in µs; medians of ``--repeat`` children.  ``--baseline REV`` measures REV's ``src`` (``git archive``
into a temporary folder) the same way, each child of REV alternating with one of this tree, so that the shared
machine's load hits both alike; the ratio is REV's CPU per point over this tree's.  The workloads: a grid of
``arm.EI`` x ``arm.mp`` (the example of ``flexarm sweep fast --range arm.EI=100:400:100 --range
arm.mp=0:1:100``), a Latin hypercube sample of three parameters in two sections, and a grid with the derived
variable ``servo.frequency_scale`` (a second set of overrides per point), each of 10 000 points and 100 000.

``--record`` writes the printed report with its measurements (JSON) to
``benchmarks/records/bench_sweep_resolve.md`` (tests/test_benchmark_records.py checks that its report is what
:func:`render` makes of them).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import _timing

HERE = Path(__file__).resolve().parent
RECORD = HERE / "records" / "bench_sweep_resolve.md"

#: name -> (points, the Sweep's keyword arguments as Python source, evaluated in the child).
WORKLOADS: dict[str, tuple[int, str]] = {
    "grid EI x mp 1e4": (10_000, "dict(scenario='fast', grid={'arm.EI': [100.0 + 300.0 * i / 99 for i in range(100)], "
                                  "'arm.mp': [j / 99 for j in range(100)]})"),
    "grid EI x mp 1e5": (100_000, "dict(scenario='fast', grid={'arm.EI': [100.0 + 300.0 * i / 99 for i in range(100)], "
                                   "'arm.mp': [j / 999 for j in range(1000)]})"),
    "LHS mp EI omega_r 1e4": (10_000, "dict(scenario='fast', sample=lhs(10_000))"),
    "LHS mp EI omega_r 1e5": (100_000, "dict(scenario='fast', sample=lhs(100_000))"),
    "grid frequency_scale x EI 1e4": (10_000, "dict(scenario='fast', overrides=['servo.ki_rule=given'], grid={"
                                               "'servo.frequency_scale': [0.5 + i / 66 for i in range(100)], "
                                               "'arm.EI': [300.0 + 20.0 * j for j in range(100)]})"),
}

_CHILD = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
from flexarm.sweep import Sweep
from flexarm.sweep.sampling import SampleSpec

def lhs(n):
    return SampleSpec.from_dict({"method": "lhs", "n": n, "seed": 1, "parameters": {
        "arm.mp": {"distribution": "uniform", "low": 0.0, "high": 1.0},
        "arm.EI": {"distribution": "loguniform", "low": 300.0, "high": 3000.0},
        "servo.omega_r": {"distribution": "normal", "mean": 10.0, "std": 1.0, "low": 8.0, "high": 12.0}}})

sweep = Sweep(**eval(sys.argv[2]))
Sweep(scenario="fast", sample=lhs(2)).resolve()  # (first calls: lazy imports such as scipy.stats, caches)
c0, w0 = time.process_time(), time.perf_counter()
points = sweep.resolve()
cpu, wall = time.process_time() - c0, time.perf_counter() - w0
print(json.dumps({"cpu": cpu, "wall": wall, "n": len(points), "first": points[0].run_id, "last": points[-1].run_id}))
"""


def _child(src: Path, kwargs: str) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD, str(src), kwargs], capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONPATH": str(src)})
    return json.loads(out.stdout.strip().splitlines()[-1])


def _archive(rev: str, into: Path) -> Path:
    """REV's src/ (git archive) under ``into``."""
    tar = into / "src.tar"
    subprocess.run(["git", "-C", str(HERE.parent), "archive", "-o", str(tar), rev, "src"], check=True)
    with tarfile.open(tar) as fh:
        fh.extractall(into, filter="data")
    return into / "src"


def measure(repeat: int, baseline: str | None, workloads: list[str]) -> dict:
    """The measurements of the report: per workload the median CPU and wall µs per point of this tree (and of
    ``baseline``), and the run ids of the first and last points (the same in both trees)."""
    data = {"date": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC",
            "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs",
            "python": platform.python_version(), "load": round(os.getloadavg()[0], 2),
            "commit": _timing.commit(HERE), "baseline": baseline, "repeat": repeat, "rows": []}
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"this": HERE.parent / "src"}
        if baseline:
            trees["baseline"] = _archive(baseline, Path(tmp))
        for name in workloads:
            n, kwargs = WORKLOADS[name]
            samples: dict[str, list[dict]] = {k: [] for k in trees}
            for _ in range(repeat):  # alternating: the machine's load hits both trees alike
                for key, src in trees.items():
                    samples[key].append(_child(src, kwargs))
            row = {"workload": name, "points": n}
            for key, runs in samples.items():
                row[key] = {"cpu_us": statistics.median(r["cpu"] for r in runs) / n * 1e6,
                            "wall_us": statistics.median(r["wall"] for r in runs) / n * 1e6,
                            "ids": [runs[0]["first"], runs[0]["last"]]}
            data["rows"].append(row)
    data["load_after"] = round(os.getloadavg()[0], 2)
    return data


def render(data: dict) -> str:
    """The report of the measurements ``data`` (:func:`measure`), as printed and recorded."""
    base = data["baseline"]
    lines = [f"flexarm sweep resolution, {data['date']}, commit {data['commit']}, {data['machine']}, Python "
             f"{data['python']}, load average {data['load']:.2f} -> {data['load_after']:.2f} (shared machine: read "
             "the ratios)",
             f"Sweep.resolve() in a child process per measurement, medians of {data['repeat']}; µs per point"
             + (f"; baseline = {base}, its children alternating with this tree's" if base else ""), ""]
    head = f"{'workload':32s} {'points':>7s} | {'CPU':>7s} {'wall':>7s}"
    if base:
        head += f" | {'baseline CPU':>12s} {'wall':>7s} | {'CPU ratio':>9s}  same ids"
    lines.append(head)
    for r in data["rows"]:
        this = r["this"]
        line = f"{r['workload']:32s} {r['points']:7d} | {this['cpu_us']:7.1f} {this['wall_us']:7.1f}"
        if base:
            old = r["baseline"]
            line += (f" | {old['cpu_us']:12.1f} {old['wall_us']:7.1f} | {old['cpu_us'] / this['cpu_us']:9.1f}  "
                     f"{'yes' if old['ids'] == this['ids'] else 'NO'}")
        lines.append(line)
    return "\n".join(lines) + "\n"


def record_text(data: dict) -> str:
    """benchmarks/records/bench_sweep_resolve.md: the dated report and its measurements."""
    return _timing.record_text("bench_sweep_resolve.py", data, render(data), "tests/test_benchmark_records.py",
                               "median CPU and wall µs per point")


read_record = _timing.read_record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--baseline", metavar="REV", help="also measure REV's src (git archive), alternating")
    ap.add_argument("--workloads", default=",".join(WORKLOADS), help="comma-separated names of WORKLOADS")
    ap.add_argument("--record", action="store_true", help=f"write the report to {RECORD.relative_to(HERE.parent)}")
    args = ap.parse_args(argv)
    names = [w for w in args.workloads.split(",") if w]
    unknown = [w for w in names if w not in WORKLOADS]
    if unknown:
        ap.error(f"unknown workload(s) {unknown}; known: {', '.join(WORKLOADS)}")
    data = measure(args.repeat, args.baseline, names)
    print(render(data), end="")
    if args.record:
        from flexarm.fileio import atomic_write_text

        atomic_write_text(RECORD, record_text(data))
        print(f"\nrecorded in {RECORD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
