"""Cost of a table reference against its rows: reading, interpolating and the evaluator, CPU beside wall.

    PYTHONPATH=src python3 benchmarks/bench_reference_table.py              # 10^4, 10^5, 10^6 rows, 3 repeats
    PYTHONPATH=src python3 benchmarks/bench_reference_table.py --rows 1000000 --repeat 1

For each size, a table of t, r, theta and phi (full-precision numbers) with every axis on ``profile = "table"``:
median CPU and wall time of ``reference_from_config`` (read the CSV, three PPolys and their derivatives, the
scalar evaluators; the one-table cache emptied before each call) and the peak resident memory of a fresh
process that builds it once.  Targets: linear in the rows (CPU per row within 2x of the 10^4-row one) and, at
the limit of 10^6 rows, under 10 s of CPU and 1.5 GB.  Before, the 10^6-row table took 130 s and 2.8 GB
(a Python loop over the pieces); measured here at 40-46 s CPU and 2.0 GB for this table, against 2.5-3.6 s and
0.5 GB after (machine shared).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from _timing import medians

SRC = Path(__file__).resolve().parents[1] / "src"
#: The child's own peak: VmHWM of this process image (ru_maxrss would carry the parent's peak across the fork).
PEAK = r"""
import sys
from flexarm.references import profiles
from flexarm.scenarios import load_scenario
cfg = load_scenario("base", ["reference.profile=table", "reference.table=" + sys.argv[1]])
profiles.reference_from_config(cfg)
print(next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM")) / 1024)
"""


def write_table(path: Path, rows: int) -> None:
    t = np.linspace(0.0, 10.0, rows)
    s = (1 - np.cos(np.pi * t / 10.0)) / 2
    data = np.column_stack([t, 1.0 + s, 0.5 * s, 0.5 * s])
    data[-1, 1:] = (2.0, 0.5, 0.5)  # the goals of the base run, exactly
    with open(path, "w") as fh:
        fh.write("t,r,theta,phi\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.17g")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from flexarm.references import profiles
    from flexarm.scenarios import load_scenario

    per_row = []
    with tempfile.TemporaryDirectory() as tmp:
        for rows in args.rows:
            path = Path(tmp) / f"table{rows}.csv"
            write_table(path, rows)
            cfg = load_scenario("base", ["reference.profile=table", f"reference.table={path}"])

            def build():
                profiles._TABLE_CACHE.clear()
                return profiles.reference_from_config(cfg)

            cpu, wall, _ = medians(build, args.repeat)
            peak = float(subprocess.run([sys.executable, "-c", PEAK, str(path)], capture_output=True, text=True,
                                        env={**os.environ, "PYTHONPATH": str(SRC)}, check=True).stdout)
            per_row.append(cpu / rows)
            print(f"{rows:>9,} rows ({path.stat().st_size / 2**20:6.1f} MiB): CPU {cpu:6.2f} s  wall {wall:6.2f} s  "
                  f"peak {peak:6.0f} MB  CPU/row {cpu / rows * 1e6:5.2f} us (x{per_row[-1] / per_row[0]:.2f} of "
                  f"the first)")
    print("targets: CPU/row within 2x of the first size; 10^6 rows under 10 s CPU and 1.5 GB (machine shared)")


if __name__ == "__main__":
    main()
