"""CPU time of the first ``flexarm run base`` after an install (empty kernel cache) of two source trees, interleaved.

    python3 benchmarks/cold_first_run.py --a /path/to/old/src --b src [--pairs 3] [--scenario base]

Each pair runs tree A then tree B (B first in the next pair), each in a fresh process with an empty
``FLEXARM_CACHE`` folder of its own (so the kernel is compiled), under ``/usr/bin/time``; the table gives each
run's user + system CPU and wall time, the kernel build's CPU split (the artefact record's
``build_split_cpu_s``), the medians and the ratio B/A, and whether the two trees compile the same machine code.
The object files are compared by the function each holds, their digests aside
(``closed_loop_eom_n2_<digest>.rhs.o`` is the n = 2 model's rhs, ``closed_loop_kernel_<digest>.kernel.o`` the kernel
every model shares, ``...+<part>.<part>.o`` a part; object_key): the artefact cache's promise is that a name (its
digest) fixes the machine code, so the same function under the same name must be byte for byte the same in both trees
(a change of the build alone must leave it so; different bytes under one name are a digest that misses what changed
them), and the same bytes under another name are a digest that changed needlessly (every user's cache rebuilds).
The machine is shared: only ratios measured in one
invocation, interleaved, mean anything; the load average is printed before and after (the target: the cold
base run at <= 8 s CPU).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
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


#: An artefact's object file: closed_loop_<model or "kernel">_<16-hex digest>[+<part>].<function>.o
_OBJECT = re.compile(r"^closed_loop_(?P<what>.+)_(?P<digest>[0-9a-f]{16})(?P<part>\+\w+)?\.(?P<function>\w+)\.o$")


def object_key(name: str) -> str:
    """The compiled function an object file holds, its digest aside: ``eom_n2 rhs``, ``kernel kernel``,
    ``kernel+radau_advance radau_advance`` (the file's name if it is not an artefact's)."""
    m = _OBJECT.match(name)
    return name if m is None else f"{m['what']}{m['part'] or ''} {m['function']}"


def compare_objects(a: dict, b: dict) -> str:
    """The comparison of two trees' object files ({file name: SHA-256}) by function (see the module's docstring)."""
    by_a, by_b = ({object_key(n): (n, h) for n, h in d.items()} for d in (a, b))
    common = sorted(set(by_a) & set(by_b))
    groups: dict = {"identical under the same name": [], "identical under another name (a digest changed "
                    "needlessly)": [], "different under another name (their source changed)": [],
                    "DIFFERENT UNDER THE SAME NAME (a cache would load the other tree's code)": []}
    labels = list(groups)
    for key in common:
        (name_a, hash_a), (name_b, hash_b) = by_a[key], by_b[key]
        if hash_a == hash_b:
            label = labels[0] if name_a == name_b else labels[1]
        else:
            label = labels[2] if name_a != name_b else labels[3]
        groups[label].append(key)
    parts = [f"{len(keys)} {label}" + (f" ({', '.join(keys)})" if keys and k else "")
             for k, (label, keys) in enumerate(groups.items()) if keys]
    only = sorted(set(by_a) ^ set(by_b))
    return (f"object code, by compiled function: {len(common)} in both trees: {'; '.join(parts) or 'none'}"
            + (f"; only in one tree: {', '.join(only)}" if only else ""))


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
    print(compare_objects(runs["A"][0]["objects"], runs["B"][0]["objects"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
