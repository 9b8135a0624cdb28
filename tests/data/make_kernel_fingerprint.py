"""The kernel fingerprint: the compiled path's results of a few runs, as a fixed target
(tests/test_kernel_fingerprint.py).

Two files, both written by this script:

* ``kernel_fingerprint.npz``: every column of each run of :data:`RUNS` and its summary (steps, evaluations,
  events), as computed by the compiled kernel BEFORE its restructuring (commit 5e0d15c, the per-call closed loop
  with SciPy's coefficient arrays), on the machine that first recorded it.  Every later kernel is held to it on
  any machine, within the integration's own global error (the test's docstring says why that is the tolerance).
* ``kernel_fingerprint.json``:

  - ``global_error``: for each run and column, max_t |y(rtol, atol) − y(rtol/1000, atol/1000)|, the run's
    global error estimated by a run 1000 times tighter (DOP853's global error is proportional to the
    tolerance, so the tighter run's own error is ~0.1 % of it); stored, so that the tolerance of the
    cross-machine comparison does not come from the code under test.
  - ``platforms``: per platform (CPU features, the CPU numba compiles for, C library, Python and library
    versions: what decides the last bits), the exact results on it — counts, times as ``float.hex`` and a
    SHA-256 of each column's bytes — for a bit-for-bit comparison on the same platform.

Regenerate the values only when the answers are meant to change (a new equation, a new default tolerance), and
say so in the commit.  Before restructuring the kernel on a machine that has no record, record one from the
unchanged code (``--exact``): the test then holds the restructured kernel to it bit for bit.

    PYTHONPATH=src python3 tests/data/make_kernel_fingerprint.py                  # this platform's exact record
    PYTHONPATH=src NUMBA_CPU_NAME=generic python3 tests/data/make_kernel_fingerprint.py   # (CI's generic run)
    PYTHONPATH=src python3 tests/data/make_kernel_fingerprint.py --global-error   # also the error estimates
    PYTHONPATH=src python3 tests/data/make_kernel_fingerprint.py --values         # also new values (and errors)
"""

from __future__ import annotations

import hashlib
import json
import os
import platform as _platform
import sys
from pathlib import Path

import numpy as np

#: name -> (scenario, overrides): the report's base and fast runs, back-drivable axes, prescribed motions
#: (every profile kind of flexarm.motion that the kernel knows), a locked leadscrew, a strict-geometry stop.
RUNS = {
    "base": ("base", []),
    "fast": ("fast", []),
    "free-axes": ("base", ["solver.t_end=0.6", "axes.r.drive=free", "axes.theta.drive=free"]),
    "prescribed": ("base-g0", ["solver.t_end=0.6", "axes.phi.drive=prescribed",
                               'axes.phi.motion={profile="spinup", final_rate=3.0, duration=0.5}',
                               "axes.theta.drive=prescribed",
                               'axes.theta.motion={profile="smooth_step", end=0.3, duration=0.4}']),
    "motions": ("base", ["solver.t_end=0.3", "axes.r.drive=prescribed",
                         'axes.r.motion={profile="polynomial", coefficients=[1.2, 0.1, -0.3, 0.05, 0.01]}',
                         "axes.theta.drive=prescribed",
                         'axes.theta.motion={profile="sine", amplitude=0.2, frequency=3.0, phase=0.4}',
                         "axes.phi.drive=prescribed", 'axes.phi.motion={profile="ramp", rate=0.7}']),
    "locked": ("base", ["solver.t_end=0.5", "axes.theta.lock_threshold=1e9"]),
    "strict": ("base", ["solver.t_end=1.2", "solver.strict_geometry=true"]),
}

PATH = Path(__file__).with_name("kernel_fingerprint.npz")
RECORD = Path(__file__).with_name("kernel_fingerprint.json")
#: How much tighter (rtol and atol) the run is that estimates a run's global error.
TIGHTER = 1000.0


def compute(name: str, tighter: float = 1.0):
    """The result of run ``name`` on the compiled path, its tolerances divided by ``tighter`` (raises if the
    compiled path did not run)."""
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    scenario, overrides = RUNS[name]
    config = load_scenario(scenario, overrides + ["solver.backend=compiled", "solver.method=DOP853"])
    if tighter != 1.0:
        config = load_scenario(scenario, overrides + ["solver.backend=compiled", "solver.method=DOP853",
                                                      f"solver.rtol={config.solver.rtol / tighter!r}",
                                                      f"solver.atol={config.solver.atol / tighter!r}"])
    res = run(config)
    if res.solver_stats["backend"] != "compiled":
        raise RuntimeError(f"{name}: ran on {res.solver_stats['backend']}")
    return res


def summary(res) -> dict:
    s = res.solver_stats
    return {"status": res.status, "message": res.message, "steps": s["steps"],
            "rhs_evaluations": s["rhs_evaluations"], "rejected_steps": s["rejected_steps"],
            "final_time": s["final_time"], "events": [(e["kind"], e["time"]) for e in res.events],
            "columns": list(res.data)}


def global_error(name: str, res) -> dict:
    """``{column: max_t |y − y_tight|}`` of run ``name`` (result ``res``), y_tight from :data:`TIGHTER`."""
    tight = compute(name, TIGHTER)
    return {c: float(np.max(np.abs(np.asarray(res[c], float) - np.asarray(tight[c], float)))) if len(res.t) else 0.0
            for c in res.data}


# ---------------------------------------------------------------------------------------------- platforms
def platform() -> dict:
    """What decides the last bits of a compiled run here.  The kernel's own operations are IEEE-exact on every
    machine (no fastmath, so LLVM neither contracts a*b+c into an FMA nor reorders a sum: the same bits for
    NUMBA_CPU_NAME=generic as for the host's znver3 code, checked); what differs between machines is the C
    library's sin, cos, exp, log (glibc picks an FMA/AVX2 variant by CPU feature: disabling it with
    GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA changes base, fast, free-axes, motions and prescribed), and, in
    the set-up, NumPy's and LAPACK's CPU dispatch.  So a record is for one CPU feature set, one C library, one
    set of library versions, and the CPU numba compiles for (kept apart although it gave the same bits here)."""
    from importlib.metadata import version

    import llvmlite.binding as llvm

    from flexarm.compiled import build

    llvm.initialize_native_target()
    features = sorted(llvm.get_host_cpu_features().flatten().split(","))
    libs = {name: version(name) for name in ("numpy", "scipy", "numba", "llvmlite", "control")}
    return {"machine": f"{sys.platform} {_platform.machine()}", "cpu": llvm.get_host_cpu_name(),
            "cpu_features": ",".join(f for f in features if f.startswith("+")),
            "numba_target": build.target_cpu(), "libc": " ".join(_platform.libc_ver()),
            "python": sys.version.split()[0], **libs,
            # a GLIBC_TUNABLES setting can change which variant of sin, cos, ... the C library runs, and
            # NPY_DISABLE_CPU_FEATURES which of NumPy's (its AVX-512 exp, log, sin, ... differ in the last bits)
            **({"glibc_tunables": os.environ["GLIBC_TUNABLES"]} if "GLIBC_TUNABLES" in os.environ else {}),
            **({"numpy_disabled": os.environ["NPY_DISABLE_CPU_FEATURES"]}
               if "NPY_DISABLE_CPU_FEATURES" in os.environ else {})}


def platform_key(info: dict | None = None) -> str:
    """A short digest of :func:`platform`."""
    info = platform() if info is None else info
    return hashlib.sha256(json.dumps(info, sort_keys=True).encode()).hexdigest()[:16]


def column_digest(values) -> str:
    """SHA-256 (16 hex digits) of a column's float64 bytes: equal digests, equal bits."""
    return hashlib.sha256(np.ascontiguousarray(np.asarray(values, dtype="<f8")).tobytes()).hexdigest()[:16]


def exact_record(res) -> dict:
    """The bit-exact record of one run: counts, times as ``float.hex``, a digest of every column."""
    s = res.solver_stats
    return {"status": res.status, "steps": s["steps"], "rhs_evaluations": s["rhs_evaluations"],
            "rejected_steps": s["rejected_steps"], "final_time": float(s["final_time"]).hex(),
            "events": [[e["kind"], float(e["time"]).hex()] for e in res.events],
            "columns": {c: column_digest(v) for c, v in res.data.items()}}


def load_record() -> dict:
    try:
        return json.loads(RECORD.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {"global_error": {}, "platforms": {}}


def save_record(record: dict) -> None:
    RECORD.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    unknown = [a for a in argv if a not in ("--global-error", "--values")]
    if unknown:
        print(f"unknown arguments {unknown}; usage: make_kernel_fingerprint.py [--global-error] [--values]",
              file=sys.stderr)
        return 2
    values = "--values" in argv
    errors = values or "--global-error" in argv
    record = load_record()
    info = platform()
    runs, arrays, meta = {}, {}, {}
    for name in RUNS:
        res = runs[name] = compute(name)
        if values:
            for column, v in res.data.items():
                arrays[f"{name}/{column}"] = np.asarray(v, dtype=float)
            meta[name] = summary(res)
        if errors:
            record["global_error"][name] = global_error(name, res)
        print(f"{name}: {res.status}, {res.solver_stats['steps']} steps, {len(res.t)} samples", file=sys.stderr)
    record["platforms"][platform_key(info)] = {"platform": info,
                                               "runs": {name: exact_record(res) for name, res in runs.items()}}
    if values:
        arrays["meta"] = np.array(json.dumps(meta))
        np.savez_compressed(PATH, **arrays)
        print(f"wrote {PATH} ({PATH.stat().st_size} bytes)", file=sys.stderr)
    save_record(record)
    print(f"wrote {RECORD} (platform {platform_key(info)}: {info['cpu']}, numba target {info['numba_target'][:40]})",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
