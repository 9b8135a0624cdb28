"""The paths table: which path each kind of run takes and what it costs against the base run, in one invocation.

    PYTHONPATH=src python3 benchmarks/bench_paths.py                 # every row, 3 repeats, t_end = 10 s
    PYTHONPATH=src python3 benchmarks/bench_paths.py --repeat 5 --rows base friction impact
    PYTHONPATH=src python3 benchmarks/bench_paths.py --quick         # t_end = 2 s
    PYTHONPATH=src python3 benchmarks/bench_paths.py --before 41f315e --write-doc docs/performance.md

Each row is ``flexarm.runner.run`` of a scenario with overrides (the API, warm caches: one untimed call first,
so the kernel is loaded and the controller designs are cached), timed as CPU time of the process that runs it
(``time.process_time``) with wall time beside it.  Every source tree (this one; with ``--before REV`` also
``git archive REV src`` unpacked in a temporary folder) runs in a worker process of its own, and the rows are
interleaved: every repeat runs each row once in each tree, so the machine's load (shared, noisy) hits all rows
alike; the table gives medians and the ratio of each row's median CPU to the base run's of the same tree, with
the path (``solver_stats["backend"]``), steps, right-hand-side evaluations and the fallback reason.  Targets:
base-physical <= 2x base; friction screw and impact stops <= 3x base; ``controller.sample_time =
0.001`` <= 2x base; no scenario of ``flexarm list`` on the reference path.

``--write-doc PATH`` replaces the block between ``<!-- begin generated bench-paths -->`` and
``<!-- end generated bench-paths -->`` in PATH with the table this invocation measured (dated, with the CPU
model and the load), so the numbers the docs quote are this script's output, not copies.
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
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: name -> (scenario, overrides, target ratio to base or None).
ROWS = {
    "base": ("base", [], None),
    "base-physical": ("base-physical", [], 2.0),
    "friction": ("base", ["axes.r.drive=leadscrew_friction"], 3.0),
    "impact": ("base", ["axes.r.end_stop=impact"], 3.0),
    "sampled": ("base", ["controller.sample_time=0.001"], 2.0),
    # without the condition limit, whose witness reads the last stage of a step into an update (docs/performance.md)
    "sampled-nocond": ("base", ["controller.sample_time=0.001", "solver.max_condition=inf"], 2.0),
    "base-case1": ("base-case1", [], None),
    "two-mass": ("two-mass", [], None),
    "soft-gear": ("soft-gear", [], None),
}

#: What a worker runs: reads {"rows": {name: [scenario, overrides]}} once, answers each row name on stdin with
#: one JSON line (CPU s, wall s, path, steps, evaluations, events, status, fallback reason).
WORKER = r"""
import json, sys, time
from flexarm.runner import run
from flexarm.scenarios import load_scenario
spec = json.loads(sys.stdin.readline())
configs = {name: load_scenario(s, o) for name, (s, o) in spec["rows"].items()}
for name in configs:
    run(configs[name])  # warm-up: kernels, designs, imports
print(json.dumps("ready"), flush=True)
for line in sys.stdin:
    name = json.loads(line)
    c0, w0 = time.process_time(), time.perf_counter()
    res = run(configs[name])
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    st = res.solver_stats
    print(json.dumps({"cpu": cpu, "wall": wall, "path": st.get("backend", "?"), "steps": int(st.get("steps", 0)),
                      "rhs": int(st.get("rhs_evaluations", 0)), "events": len(res.events), "status": res.status,
                      "reason": st.get("fallback_reason", "")}), flush=True)
"""


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _tree(rev: str, folder: Path) -> Path:
    """``src`` of git revision ``rev`` unpacked under ``folder``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev, "src"], check=True,
                             capture_output=True).stdout
    target = folder / rev
    target.mkdir(parents=True)
    with tarfile.open(fileobj=__import__("io").BytesIO(archive)) as tar:
        tar.extractall(target, filter="data")
    return target / "src"


class Worker:
    """A process running flexarm from ``src`` (its own kernel cache is the user's: warm after the first run)."""

    def __init__(self, label: str, src: Path, rows: dict):
        self.label = label
        env = dict(os.environ, PYTHONPATH=str(src), MPLBACKEND="Agg")
        self.proc = subprocess.Popen([sys.executable, "-c", WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, env=env, cwd=tempfile.gettempdir())
        self._send({"rows": rows})

    def _send(self, obj):
        self.proc.stdin.write(json.dumps(obj) + "\n")
        self.proc.stdin.flush()

    def _read(self):
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the {self.label} worker ended (see its stderr above)")
        return json.loads(line)

    def ready(self):
        assert self._read() == "ready"

    def run(self, name: str) -> dict:
        self._send(name)
        return self._read()

    def close(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


def table(labels, rows, samples, t_end, repeat) -> list[str]:
    """The markdown table of the medians (one line per row and tree)."""
    out = [f"| run | tree | path | CPU s | wall s | x base | target | steps | RHS | events | status |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name in rows:
        for label in labels:
            got = samples[label][name]
            base = statistics.median(s["cpu"] for s in samples[label]["base"])
            cpu = statistics.median(s["cpu"] for s in got)
            wall = statistics.median(s["wall"] for s in got)
            last = got[-1]
            target = ROWS[name][2]
            mark = "" if target is None else (f"<= {target:g}: " + ("met" if cpu / base <= target else "not met"))
            out.append(f"| {name} | {label} | {last['path']} | {cpu:.3f} | {wall:.3f} | {cpu / base:.1f} | {mark} | "
                       f"{last['steps']} | {last['rhs']} | {last['events']} | {last['status']} |")
    return out


def write_doc(path: Path, lines: list[str]) -> None:
    begin, end = "<!-- begin generated bench-paths -->", "<!-- end generated bench-paths -->"
    text = path.read_text(encoding="utf-8")
    i, j = text.index(begin) + len(begin), text.index(end)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text[:i] + "\n" + "\n".join(lines) + "\n" + text[j:], encoding="utf-8")
    os.replace(tmp, path)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rows", nargs="+", default=list(ROWS), choices=list(ROWS))
    ap.add_argument("--quick", action="store_true", help="t_end = 2 s")
    ap.add_argument("--t-end", type=float, default=None)
    ap.add_argument("--before", metavar="REV", help="also run the rows on git revision REV's src, interleaved")
    ap.add_argument("--write-doc", type=Path, metavar="PATH", help="write the table into PATH's generated block")
    args = ap.parse_args(argv)
    t_end = args.t_end or (2.0 if args.quick else 10.0)
    rows = ["base"] + [r for r in args.rows if r != "base"]
    spec = {}
    for name in rows:
        scenario, overrides, _ = ROWS[name]
        extra = [f"solver.t_end={t_end}"] if (args.t_end or args.quick) and name != "two-mass" else []
        spec[name] = [scenario, overrides + extra]
    head = (f"CPU {cpu_model()}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}; load average "
            + " ".join(f"{x:.2f}" for x in os.getloadavg()) + " at the start (machine shared: read CPU, medians)")
    print(head, flush=True)
    with tempfile.TemporaryDirectory(prefix="bench-paths-") as tmp:
        trees = {"this tree": ROOT / "src"}
        if args.before:
            trees = {f"before ({args.before})": _tree(args.before, Path(tmp)), **{"after": ROOT / "src"}}
        workers = {label: Worker(label, src, spec) for label, src in trees.items()}
        for w in workers.values():
            w.ready()
        samples = {label: {name: [] for name in rows} for label in workers}
        for k in range(args.repeat):
            for name in rows:
                for label, w in workers.items():
                    samples[label][name].append(w.run(name))
            print(f"repeat {k + 1}/{args.repeat} done", flush=True)
        for w in workers.values():
            w.close()
    tail = "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg()) + " at the end"
    lines = table(list(workers), rows, samples, t_end, args.repeat)
    print(f"\nmedians of {args.repeat} interleaved repeats, API (runner.run), simulated time {t_end:g} s "
          "(two-mass: its scenario's); x base: against the base run of the same tree")
    print("\n".join(lines))
    reasons = {(label, name): s[-1]["reason"] for label in samples for name, s in samples[label].items()
               if s[-1]["reason"]}
    for (label, name), reason in reasons.items():
        print(f"  {name} ({label}): {reason}")
    print(tail)
    if args.write_doc:
        stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        doc = [f"Measured {stamp} by `benchmarks/bench_paths.py {' '.join(argv if argv is not None else sys.argv[1:])}`"
               f" (generated: do not edit). {head}; {tail}. Medians of {args.repeat} interleaved repeats, "
               f"`runner.run`, warm caches, simulated time {t_end:g} s (two-mass: its scenario's); x base: against "
               "the same tree's base run.", ""] + lines
        write_doc(args.write_doc, doc)
        print(f"wrote the table into {args.write_doc}")


if __name__ == "__main__":
    main()
