"""CPU time of the first ``flexarm run base`` after an install (empty kernel cache) of two source trees, interleaved.

    python3 benchmarks/cold_first_run.py --a /path/to/old/src --b src [--pairs 3] [--scenario base]

Each pair runs tree A then tree B (B first in the next pair), each in a fresh process with an empty
``FLEXARM_CACHE`` folder of its own (so the kernel is compiled), under ``/usr/bin/time``; the table gives each
run's user + system CPU and wall time, the kernel build's CPU split (the artefact record's
``build_split_cpu_s``), the medians and the ratio B/A, and whether the two trees' kernels are the same machine code
(the object files' SHA-256, compared where both trees give a file the same name: a change of the build alone, not of
the template, must leave them byte for byte the same).  The machine is shared: only ratios measured in one
invocation, interleaved, mean anything; the load average is printed before and after (issue 23's target: the cold
base run at <= 8 s CPU).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path


def cold_run(src: Path, scenario: str) -> dict:
    with tempfile.TemporaryDirectory(prefix="flexarm-cold-") as tmp:
        env = {**os.environ, "PYTHONPATH": str(src.resolve()), "FLEXARM_CACHE": str(Path(tmp) / "cache")}
        timing = Path(tmp) / "time.txt"
        subprocess.run(["/usr/bin/time", "-f", "%U %S %e", "-o", str(timing), sys.executable, "-m", "flexarm", "run",
                        scenario, "--no-figures", "--out", str(Path(tmp) / "out")],
                       env=env, cwd=tmp, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        user, system, wall = (float(v) for v in timing.read_text().split()[-3:])
        split: dict = {}
        for record in (Path(tmp) / "cache").glob("v*/compiled/closed_loop_*.json"):
            for name, seconds in json.loads(record.read_text()).get("build_split_cpu_s", {}).items():
                split[name] = split.get(name, 0.0) + seconds
        objects = {f.name: hashlib.sha256(f.read_bytes()).hexdigest()
                   for f in (Path(tmp) / "cache").glob("v*/compiled/closed_loop_*.o")}
        return {"cpu": user + system, "wall": wall, "split": split, "objects": objects}


def _cpu_and_load() -> str:
    model = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                  if line.startswith("model name")), "?") if Path("/proc/cpuinfo").exists() else "?"
    return f"{model}, {os.cpu_count()} CPUs, load average {' '.join(f'{v:.1f}' for v in os.getloadavg())}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", type=Path, required=True, help="the old tree's src/")
    ap.add_argument("--b", type=Path, required=True, help="the new tree's src/")
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--scenario", default="base")
    args = ap.parse_args(argv)
    runs: dict = {"A": [], "B": []}
    print(f"start: {_cpu_and_load()}", flush=True)
    for k in range(args.pairs):
        for tree in ("AB" if k % 2 == 0 else "BA"):
            r = cold_run(args.a if tree == "A" else args.b, args.scenario)
            runs[tree].append(r)
            split = ", ".join(f"{n} {v:.2f}" for n, v in r["split"].items())
            print(f"pair {k + 1} {tree}: {r['cpu']:.2f} s CPU (user+sys), {r['wall']:.2f} s wall; build: {split}",
                  flush=True)
    med = {t: statistics.median(r["cpu"] for r in rs) for t, rs in runs.items()}
    print(f"median CPU: A {med['A']:.2f} s, B {med['B']:.2f} s, B/A {med['B'] / med['A']:.3f} "
          f"({args.pairs} interleaved pairs, cold cache each; shared machine)")
    print(f"end: {_cpu_and_load()}")
    a, b = runs["A"][0]["objects"], runs["B"][0]["objects"]
    common = sorted(set(a) & set(b))
    same = [name for name in common if a[name] == b[name]]
    print(f"object code: {len(same)} of {len(common)} files of the same name identical in A and B"
          + (f" (different: {', '.join(n for n in common if n not in same)})" if len(same) < len(common) else "")
          + (f"; names only in one tree: {len(set(a) ^ set(b))}" if set(a) ^ set(b) else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
