"""Whether two source trees give the same results, bit for bit: a record of each, and the difference.

    # record the results of a source tree (default: this checkout's src/) into a folder
    python3 benchmarks/result_identity.py record /tmp/before --src /path/to/old/src
    python3 benchmarks/result_identity.py record /tmp/after
    # compare two records: exit status 0 when every file and array is byte-identical, 1 otherwise
    python3 benchmarks/result_identity.py compare /tmp/before /tmp/after

A record holds, for each scenario of RUNS, the folder that ``flexarm run <s> --no-figures`` writes (in a fresh
process with ``PYTHONPATH=<src>``), and ``fingerprint.json``: the SHA-256 of every column of the compiled
kernel's fingerprint runs (tests/data/make_kernel_fingerprint.py) with their step, evaluation and event
counts.  ``compare`` says, for each scenario, whether timeseries.csv is byte-identical and which entries of
run.json differ once the ones that change from one invocation to the next (wall time, compile time, output
paths) are left out; for each fingerprint run, whether every array is byte-identical.  A run.json entry that
one record has and the other lacks, listed in KNOWN_ADDITIONS (added to run.json on purpose, e.g.
``warning_kinds``), is reported as added ("identical except the added key warning_kinds") and is no difference.

A restructuring that means to change nothing (a refactoring) shows "identical" on every line; the kernel cache
(FLEXARM_CACHE) is shared, so a tree whose kernel source is unchanged loads the other's compiled kernel.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: scenario -> overrides; base-case1 runs a short horizon (its full 10 s takes minutes on the reference path)
RUNS = {
    "base": [],
    "fast": [],
    "two-mass": [],
    "base-case1": ["solver.t_end=1.0"],
    "base-physical": [],
    "rigid": [],
    "soft-gear": [],
}

#: run.json entries that differ between two invocations of the same code (times, where the files went)
VOLATILE = {("solver", "wall_time_s"), ("solver", "compile_or_load_s"), ("solver", "wall_time_limit_s")}

#: run.json entries added on purpose since the records that may be compared were made: one present on one side and
#: absent on the other is reported as added, and is no difference (present on both, its values are compared)
KNOWN_ADDITIONS = {
    ("warning_kinds",): "each warning's kind beside its sentence (flexarm.run_warnings)",
    ("config", "controller", "initial_state"): "the controller's start, 'zero' (the report's) unless given",
}

FINGERPRINT_SCRIPT = """
import hashlib, json, sys
sys.path.insert(0, sys.argv[1])
import numpy as np
from make_kernel_fingerprint import RUNS, compute, summary
out = {}
for name in sorted(RUNS):
    res = compute(name)
    arrays = {c: hashlib.sha256(np.ascontiguousarray(np.asarray(v, dtype=float)).tobytes()).hexdigest()
              for c, v in res.data.items()}
    out[name] = {"summary": summary(res), "arrays": arrays}
print(json.dumps(out))
"""


def _env(src: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(src)
    env.setdefault("FLEXARM_NO_PROGRESS", "1")
    return env


def record(folder: Path, src: Path, tests_data: Path) -> int:
    folder.mkdir(parents=True, exist_ok=True)
    for scenario, overrides in RUNS.items():
        cmd = [sys.executable, "-m", "flexarm", "run", scenario, "--no-figures", "--quiet",
               "--out", str(folder / scenario)]
        for item in overrides:
            cmd += ["--set", item]
        proc = subprocess.run(cmd, env=_env(src), capture_output=True, text=True)
        print(f"{scenario}: exit {proc.returncode}", flush=True)
        if proc.returncode not in (0, 1):
            print(proc.stderr[-2000:], file=sys.stderr)
    proc = subprocess.run([sys.executable, "-c", FINGERPRINT_SCRIPT, str(tests_data)], env=_env(src),
                          capture_output=True, text=True)
    if proc.returncode:
        print(proc.stderr[-4000:], file=sys.stderr)
        return 1
    (folder / "fingerprint.json").write_text(proc.stdout)
    print(f"fingerprint: {len(json.loads(proc.stdout))} runs", flush=True)
    return 0


def _flatten(value, prefix=()):
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _flatten(item, prefix + (key,))
    else:
        yield prefix, value


def _run_json(path: Path) -> dict:
    data = json.loads(path.read_text())
    return {k: v for k, v in _flatten(data) if k not in VOLATILE}


def run_json_differences(ja: dict, jb: dict) -> tuple[list[str], list[str]]:
    """(the entries that differ, the known additions present on one side only) of two flattened run.json files
    (:func:`_run_json`), each entry named by its dotted key."""
    differ, added = set(), set()
    for key in set(ja) | set(jb):
        if ja.get(key, "<absent>") == jb.get(key, "<absent>"):
            continue
        addition = next((k for k in KNOWN_ADDITIONS if key[:len(k)] == k), None)
        if addition is not None and (key in ja) != (key in jb):
            added.add(".".join(map(str, addition)))
        else:
            differ.add(".".join(map(str, key)))
    return sorted(differ), sorted(added)


def run_json_verdict(differ: list[str], added: list[str]) -> str:
    """What compare says of a run.json: identical, identical but for known additions, or where it differs."""
    if differ:
        return "differs in " + ", ".join(differ) + (f" (and the added key {', '.join(added)})" if added else "")
    if added:
        keys = "key" if len(added) == 1 else "keys"
        return f"identical except the added {keys} {', '.join(added)} (times left out)"
    return "identical (times left out)"


def compare(a: Path, b: Path) -> int:
    same = True
    for scenario in RUNS:
        fa, fb = a / scenario, b / scenario
        if not (fa / "timeseries.csv").exists() or not (fb / "timeseries.csv").exists():
            print(f"{scenario:14s} timeseries.csv missing")
            same = False
            continue
        csv_same = (fa / "timeseries.csv").read_bytes() == (fb / "timeseries.csv").read_bytes()
        differ, added = run_json_differences(_run_json(fa / "run.json"), _run_json(fb / "run.json"))
        size = (fa / "timeseries.csv").stat().st_size
        print(f"{scenario:14s} timeseries.csv {'identical' if csv_same else 'DIFFERENT'} ({size} bytes); run.json "
              + run_json_verdict(differ, added))
        same &= csv_same and not differ
    pa, pb = json.loads((a / "fingerprint.json").read_text()), json.loads((b / "fingerprint.json").read_text())
    for name in sorted(set(pa) | set(pb)):
        ra, rb = pa.get(name), pb.get(name)
        if ra is None or rb is None:
            print(f"fingerprint {name:11s} missing on one side")
            same = False
            continue
        arrays = [c for c in set(ra["arrays"]) | set(rb["arrays"]) if ra["arrays"].get(c) != rb["arrays"].get(c)]
        summ = ra["summary"] == rb["summary"]
        print(f"fingerprint {name:11s} {len(ra['arrays'])} arrays "
              + ("identical" if not arrays else f"DIFFERENT: {sorted(arrays)}")
              + ("" if summ else "; summary (steps, events) DIFFERENT"))
        same &= summ and not arrays
    print("all identical" if same else "DIFFERENCES FOUND")
    return 0 if same else 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="run the scenarios and the fingerprint runs of a source tree")
    rec.add_argument("folder", type=Path)
    rec.add_argument("--src", type=Path, default=ROOT / "src", help="the source tree's src/ folder")
    rec.add_argument("--tests-data", type=Path, default=ROOT / "tests" / "data",
                     help="folder of make_kernel_fingerprint.py (default: this checkout's)")
    cmp_ = sub.add_parser("compare", help="compare two records")
    cmp_.add_argument("a", type=Path)
    cmp_.add_argument("b", type=Path)
    args = ap.parse_args(argv)
    if args.command == "record":
        return record(args.folder, args.src.resolve(), args.tests_data.resolve())
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
