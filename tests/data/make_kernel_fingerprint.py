"""Write tests/data/kernel_fingerprint.npz: the compiled path's results of a few runs, as a fixed target.

The fingerprint was computed by the compiled kernel as it was BEFORE its restructuring (commit 5e0d15c, the
per-call closed loop with SciPy's coefficient arrays); tests/test_kernel_fingerprint.py holds every later
kernel to it (1e-12 of each column's peak, the same step counts, the same events).  Regenerate it only when
the answers are meant to change (a new equation, a new default tolerance), and say so in the commit:

    PYTHONPATH=src python3 tests/data/make_kernel_fingerprint.py
"""

from __future__ import annotations

import json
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


def compute(name: str):
    """The result of run ``name`` on the compiled path (raises if the compiled path did not run)."""
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    scenario, overrides = RUNS[name]
    res = run(load_scenario(scenario, overrides + ["solver.backend=compiled", "solver.method=DOP853"]))
    if res.solver_stats["backend"] != "compiled":
        raise RuntimeError(f"{name}: ran on {res.solver_stats['backend']}")
    return res


def summary(res) -> dict:
    s = res.solver_stats
    return {"status": res.status, "message": res.message, "steps": s["steps"],
            "rhs_evaluations": s["rhs_evaluations"], "rejected_steps": s["rejected_steps"],
            "final_time": s["final_time"], "events": [(e["kind"], e["time"]) for e in res.events],
            "columns": list(res.data)}


def main() -> int:
    arrays, meta = {}, {}
    for name in RUNS:
        res = compute(name)
        for column, values in res.data.items():
            arrays[f"{name}/{column}"] = np.asarray(values, dtype=float)
        meta[name] = summary(res)
        print(f"{name}: {res.status}, {meta[name]['steps']} steps, {len(res.t)} samples", file=sys.stderr)
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez_compressed(PATH, **arrays)
    print(f"wrote {PATH} ({PATH.stat().st_size} bytes)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
