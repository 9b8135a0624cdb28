"""Start-up and re-run cost of the commands a user waits for (issue 12, rows 1 and 5), CPU beside wall.

    python3 benchmarks/bench_startup.py                 # 5 repetitions, a fresh study for reproduce (~4 min)
    python3 benchmarks/bench_startup.py --repeat 3 --study results/bench_study   # keep the study between calls

Each command is a fresh process (``python -m flexarm`` on this tree, as the installed ``flexarm`` runs it,
with byte-code caching on as in an installed package): CPU time (user + system, of the child, from
``resource.getrusage``) and wall time, medians of ``--repeat`` runs after one warm-up, and the ratio of
the CPU median to its target.  Then where the time of ``flexarm run base`` goes, in one process: the
imports, the compiled kernel's own load (numba importing and loading its cached machine code; the engine's
part, reported separately), the integration, the CSV, the figures.  The machine is shared: read ratios and
medians, not single numbers.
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

SRC = Path(__file__).resolve().parents[1] / "src"
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
ENV["PYTHONPATH"] = str(SRC)

#: (label, arguments, CPU target in s or None)
COMMANDS = [
    ("flexarm --help", ["--help"], None),
    ("flexarm config base", ["config", "base"], None),
    ("flexarm run base --out D --no-figures", ["run", "base", "--out", "{tmp}/nofig", "--no-figures"], 0.8),
    ("flexarm run base --out D", ["run", "base", "--out", "{tmp}/fig"], 1.5),
]
REPRODUCE_TARGET = 5.0

BREAKDOWN = r"""
import time, resource, sys
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
marks = [("start", cpu())]
def mark(name): marks.append((name, cpu()))
import numpy; mark("numpy")
from flexarm.cli import main; import flexarm.commands; mark("flexarm command line")
from flexarm.scenarios import load_variant; variant = load_variant("base"); mark("scenario loaded")
import numba; mark("numba import (kernel load, engine)")
from flexarm.runner import build_controller, build_plant, run; mark("runner import")
plant = build_plant(variant.config); build_controller(variant.config); mark("plant and servo built")
from flexarm.compiled import kernel_module; kernel_module(variant.config.modes.n); mark("kernel module (engine)")
result = run(variant.config); mark("first run: machine code loaded + integration (engine)")
t0 = cpu(); run(variant.config); integration = cpu() - t0; mark("second run: integration alone")
from flexarm.reporting.summary import write_run_outputs
import tempfile; d = tempfile.mkdtemp()
write_run_outputs(result, variant.config, d + "/a", figures=False); mark("CSV + run.json (staged folder)")
from flexarm.presentation import figures; mark("matplotlib import")
import matplotlib.figure, matplotlib.backends.backend_agg; mark("matplotlib Figure and Agg import")
write_run_outputs(result, variant.config, d + "/b", figures=True); mark("CSV + run.json + 8 figures")
"""


def child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def measure(args, repeat: int, tmp: str) -> tuple[list[float], list[float]]:
    """CPU and wall times (s) of ``repeat`` fresh processes of ``flexarm ARGS``, after one warm-up."""
    cmd = [sys.executable, "-m", "flexarm", *[a.format(tmp=tmp) for a in args]]
    cpus, walls = [], []
    for k in range(repeat + 1):
        c0, w0 = child_cpu(), time.perf_counter()
        proc = subprocess.run(cmd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if proc.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr[-800:]}")
        if k:  # the first is the warm-up (byte-code and kernel caches written)
            cpus.append(child_cpu() - c0)
            walls.append(time.perf_counter() - w0)
    return cpus, walls


def breakdown() -> list[tuple[str, float]]:
    code = BREAKDOWN + (
        "prev = marks[0][1]\nfor name, t in marks[1:]:\n    print(f'{name}\\t{t - prev:.3f}')\n    prev = t\n")
    runs = []
    for _ in range(3):
        out = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True, check=True).stdout
        runs.append([line.split("\t") for line in out.strip().splitlines()])
    return [(runs[0][i][0], statistics.median(float(r[i][1]) for r in runs)) for i in range(len(runs[0]))]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5, help="measured runs per command (median), after a warm-up")
    ap.add_argument("--study", type=Path, help="reproduce study folder to reuse (default: a fresh temporary one)")
    ap.add_argument("--no-reproduce", action="store_true", help="skip the reproduce row (its first call takes minutes)")
    args = ap.parse_args(argv)
    print(f"flexarm start-up benchmark, {datetime.date.today()}, {platform.node()}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, Python {platform.python_version()}, load average "
          + " ".join(f"{x:.1f}" for x in os.getloadavg()))
    tmp = tempfile.mkdtemp(prefix="flexarm-bench-")
    rows = []
    try:
        for label, cmd, target in COMMANDS:
            cpus, walls = measure(cmd, args.repeat, tmp)
            rows.append((label, statistics.median(cpus), statistics.median(walls), target))
        if not args.no_reproduce:
            study = args.study or Path(tmp) / "study"
            first = [sys.executable, "-m", "flexarm", "reproduce", "--out", str(study), "--quiet"]
            c0, w0 = child_cpu(), time.perf_counter()
            subprocess.run(first, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            print(f"(reproduce, first call: {child_cpu() - c0:.1f} s CPU, {time.perf_counter() - w0:.1f} s wall)")
            cpus, walls = measure(["reproduce", "--out", str(study), "--quiet"], args.repeat, tmp)
            rows.append(("flexarm reproduce again, nothing changed", statistics.median(cpus), statistics.median(walls),
                         REPRODUCE_TARGET))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"\n{'command':44s} {'CPU [s]':>8s} {'wall [s]':>9s} {'target CPU':>11s} {'ratio':>6s}")
    for label, cpu, wall, target in rows:
        t = f"{target:.1f}" if target else "—"
        ratio = f"{cpu / target:.2f}" if target else "—"
        print(f"{label:44s} {cpu:8.2f} {wall:9.2f} {t:>11s} {ratio:>6s}")
    print("\nwhere the CPU time of `flexarm run base` goes (one process, medians of 3):")
    total = 0.0
    for name, t in breakdown():
        total += t
        print(f"  {name:52s} {t:6.3f} s")
    print(f"  {'total (without interpreter start-up)':52s} {total:6.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
