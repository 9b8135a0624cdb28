"""Start-up and re-run cost of the commands a user waits for (the start-up and re-run rows of
benchmarks/speed_targets.py), CPU beside wall.

    python3 benchmarks/bench_startup.py                 # 5 repetitions, a fresh study for reproduce (~4 min)
    python3 benchmarks/bench_startup.py --repeat 3 --study results/bench_study   # keep the study between calls
    python3 benchmarks/bench_startup.py --between /path/to/old/src --repeat 9    # the run rows: old tree vs this

Each command is a fresh process (``python -m flexarm`` on this tree, as the installed ``flexarm`` runs it,
with byte-code caching on as in an installed package): CPU time (user + system, of the child, from
``resource.getrusage``) and wall time, medians of ``--repeat`` runs after one warm-up, and the ratio of
the CPU median to its target.  Then where the time of ``flexarm run base`` goes, in one process, as the command
spends it (one BLAS thread, :func:`flexarm.commands.one_blas_thread`): the imports, the compiled kernel's load
(its cached machine code, through llvmlite: the run imports no numba), the integration, the CSV, importing
Matplotlib, the coordinate figures and the overview.  The machine is shared: read ratios and medians, not
single numbers.

``--between OLD_SRC``: the rows with a target only, each command alternating between the source tree OLD_SRC
(A, before) and this one (B) in fresh processes of this invocation (A B, then B A, ...), so that both run under
the same load: the CPU and wall medians of each and B/A.  With figures, the PNGs' pixels are checked by
``benchmarks/figure_identity.py``.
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
import os, time, resource, sys
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as `flexarm run` sets it before NumPy loads (one_blas_thread)
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
marks = [("start", cpu())]
def mark(name): marks.append((name, cpu()))
import numpy; mark("numpy")
from flexarm.cli import main; import flexarm.commands; mark("flexarm command line")
from flexarm.scenarios import load_variant; variant = load_variant("base"); mark("scenario loaded")
from flexarm.runner import build_controller, build_plant, run; mark("runner import")
plant = build_plant(variant.config); build_controller(variant.config); mark("plant and servo built")
from flexarm.compiled import kernel_module; kernel_module(variant.config.modes.n); mark("kernel module loaded (engine)")
result = run(variant.config); mark("first run: machine code loaded + integration (engine)")
t0 = cpu(); run(variant.config); integration = cpu() - t0; mark("second run: integration alone")
from flexarm.reporting.summary import write_run_outputs
import tempfile; d = tempfile.mkdtemp()
write_run_outputs(result, variant.config, d + "/a", figures=False); mark("CSV + run.json (staged folder)")
from flexarm.presentation import figures; mark("matplotlib import")
import matplotlib.figure, matplotlib.backends.backend_agg; mark("matplotlib Figure and Agg import")
from flexarm.reporting.summary import figure_text
import gc; gc.disable()  # as the command draws (commands.collector_off_until_exit)
c = variant.config
figures.coordinate_figures(result, d, c.report.figures, figure_text(c.report.caption or c.name))
mark("7 coordinate figures (PNGs written)")
figures.overview_figure(result, d + "/overview.png", figure_text(f"{c.name}: {c.description}"))
mark("overview (PNG written)")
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


def measure_between(args, repeat: int, tmp: str, trees: dict) -> dict:
    """{tree label: (CPU times, wall times)} of ``flexarm ARGS`` in fresh processes, alternating between the
    trees (label -> src/ folder) round by round, after one warm-up round."""
    out = {label: ([], []) for label in trees}
    for k in range(repeat + 1):
        order = list(trees) if k % 2 == 0 else list(trees)[::-1]
        for label in order:
            env = {**ENV, "PYTHONPATH": str(trees[label])}
            cmd = [sys.executable, "-m", "flexarm", *[a.format(tmp=f"{tmp}/{label}") for a in args]]
            c0, w0 = child_cpu(), time.perf_counter()
            proc = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if proc.returncode != 0:
                raise SystemExit(f"{' '.join(cmd)} ({label}) failed ({proc.returncode}): {proc.stderr[-800:]}")
            if k:
                out[label][0].append(child_cpu() - c0)
                out[label][1].append(time.perf_counter() - w0)
    return out


def between(old_src: Path, repeat: int) -> int:
    trees = {"A": old_src.resolve(), "B": SRC}
    tmp = tempfile.mkdtemp(prefix="flexarm-bench-")
    print(f"A = {trees['A']}, B = {trees['B']}; {repeat} rounds after a warm-up, A and B alternating")
    rows = []
    try:
        for label, cmd, target in COMMANDS:
            if target is not None:
                rows.append((label, target, measure_between(cmd, repeat, tmp, trees)))
                print(f"  {label}: done, load average {os.getloadavg()[0]:.1f}", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"\n{'command':40s} {'A CPU':>7s} {'B CPU':>7s} {'B/A':>6s} {'A wall':>7s} {'B wall':>7s} {'target':>7s}  B met")
    for label, target, by in rows:
        (ca, wa), (cb, wb) = by["A"], by["B"]
        a, b = statistics.median(ca), statistics.median(cb)
        print(f"{label:40s} {a:7.3f} {b:7.3f} {b / a:6.3f} {statistics.median(wa):7.3f} {statistics.median(wb):7.3f} "
              f"{target:7.2f}  {'yes' if b <= target else 'NO'}")
        print(f"{'':40s} CPU ranges: A {min(ca):.3f}-{max(ca):.3f}, B {min(cb):.3f}-{max(cb):.3f} s")
    print("\nload average " + " ".join(f"{x:.1f}" for x in os.getloadavg()) + " at the end (2 cores, shared machine)")
    return 0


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
    ap.add_argument("--between", type=Path, metavar="OLD_SRC",
                    help="only the rows with a target, alternating between OLD_SRC (a src/ folder) and this tree")
    args = ap.parse_args(argv)
    print(f"flexarm start-up benchmark, {datetime.date.today()}, {platform.node()}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, Python {platform.python_version()}, load average "
          + " ".join(f"{x:.1f}" for x in os.getloadavg()))
    if args.between:
        return between(args.between, args.repeat)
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
