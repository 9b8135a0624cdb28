"""The vectorised environment's SIMD lanes (flexarm.compiled.lanes): CPU per arm step of the lanes alone and of the
whole vector step, against the single environment, in one invocation; optionally against another tree.

    PYTHONPATH=src python3 benchmarks/bench_lanes.py [--repeat 5] [--steps 1000] [--arms 64]
    PYTHONPATH=src python3 benchmarks/bench_lanes.py --against /path/to/other/src [--rounds 3]

One measurement (a process): ``flexarm/Reach-v0`` under uniform random actions (bench_stepping.py's "uniform
random" row: dt = 1 ms, its defaults), the single environment and ``make_vec(num_envs=arms)`` (lanes, one thread;
lanes, two threads), interleaved, medians of ``--repeat`` after one warm-up; the lanes' share timed around each
``LaneAdvance`` call (CPU = process time, user + system, of all threads).  ``--against SRC`` runs that measurement
alternately for this tree and for SRC (each in its own process, ``--rounds`` times) and prints the medians of
both and their ratios: old and new side by side on the same (shared, noisy) machine.  The pool's statistics are
printed too: attempts, lane attempts, arm steps, arms declined to the kernel, and the attempts by the number of
lanes running (where the tree records it).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def measure(steps: int, arms: int, repeat: int) -> dict:
    """The medians (us per env step, us per arm step) of one process: see the module docstring."""
    import gymnasium as gym
    import numpy as np

    import flexarm.envs  # noqa: F401 - registers the environments

    rng = np.random.default_rng(0)
    single = gym.make("flexarm/Reach-v0")
    acts = rng.uniform(-1, 1, (steps, 3)).astype(np.float32)
    vec_acts = rng.uniform(-1, 1, (steps, arms, 3)).astype(np.float32)
    venvs = {th: gym.make_vec("flexarm/Reach-v0", num_envs=arms, vectorization_mode="vector_entry_point", threads=th)
             for th in (1, 2)}
    spent = {th: [0.0, 0.0] for th in venvs}
    for th, v in venvs.items():  # the lanes' share: CPU and wall around each call
        lanes = v._lanes
        call = lanes.__call__

        def timed_call(*args, call=call, acc=spent[th]):
            c0, w0 = time.process_time(), time.perf_counter()
            out = call(*args)
            acc[0] += time.process_time() - c0
            acc[1] += time.perf_counter() - w0
            return out

        v._lanes = type("TimedLanes", (), {"__call__": lambda self, *a, f=timed_call: f(*a),
                                           "__getattr__": lambda self, k, lanes=lanes: getattr(lanes, k)})()

    def run_single():
        single.reset(seed=0)
        for a in acts:
            _, _, terminated, truncated, _ = single.step(a)
            if terminated or truncated:
                single.reset()

    def run_vector(v):
        v.reset(seed=0)
        for a in vec_acts:
            v.step(a)

    fns = {"single": run_single, **{f"vector threads={th}": (lambda v=v: run_vector(v)) for th, v in venvs.items()}}
    for fn in fns.values():
        fn()
    samples: dict = {k: [] for k in fns}
    lane_samples: dict = {th: [] for th in venvs}
    for _ in range(repeat):
        for k, fn in fns.items():
            for acc in spent.values():
                acc[:] = [0.0, 0.0]
            c0, w0 = time.process_time(), time.perf_counter()
            fn()
            samples[k].append((time.process_time() - c0, time.perf_counter() - w0))
            if k.startswith("vector"):
                th = int(k.rsplit("=", 1)[1])
                lane_samples[th].append(tuple(spent[th]))
    out: dict = {"load": os.getloadavg()[0]}
    for k, v in samples.items():
        n = steps if k == "single" else steps * arms
        out[k] = [statistics.median(c for c, _ in v) / n * 1e6, statistics.median(w for _, w in v) / n * 1e6]
    for th, v in lane_samples.items():
        out[f"lanes threads={th}"] = [statistics.median(c for c, _ in v) / (steps * arms) * 1e6,
                                      statistics.median(w for _, w in v) / (steps * arms) * 1e6]
    lanes = venvs[1]._lanes
    out["stats"] = [int(x) for x in lanes.stats]
    if hasattr(lanes, "occupancy"):
        out["occupancy"] = [int(x) for x in lanes.occupancy]
    for v in venvs.values():
        v.close()
    return out


def render(name: str, m: dict) -> str:
    s = m["single"][0]
    lines = [f"{name} (load {m['load']:.2f}): single env {s:.1f} us CPU/step ({m['single'][1]:.1f} wall)"]
    for th in (1, 2):
        c, w = m[f"vector threads={th}"]
        lc, lw = m[f"lanes threads={th}"]
        lines.append(f"  vector x arms, threads={th}: {c:.2f} us CPU per arm step ({w:.2f} wall), lanes {lc:.2f} "
                     f"({lw:.2f} wall); vector / single arm steps/s {s / c:.2f} CPU, {m['single'][1] / w:.2f} wall")
    lines.append(f"  pool: attempts, lane attempts, arm steps, declined {m['stats']}"
                 + (f"; attempts by running lanes {m['occupancy']}" if "occupancy" in m else ""))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--arms", type=int, default=64)
    ap.add_argument("--against", type=Path, help="another tree's src folder, measured alternately with this one")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # (one measurement, for --against)
    args = ap.parse_args(argv)
    if args.json:
        print(json.dumps(measure(args.steps, args.arms, args.repeat)))
        return 0
    if args.against is None:
        print(render("this tree", measure(args.steps, args.arms, args.repeat)))
        return 0
    trees = {"this tree": str(HERE.parent / "src"), "against": str(args.against)}
    results: dict = {k: [] for k in trees}
    for _ in range(args.rounds):
        for name, src in trees.items():
            out = subprocess.run([sys.executable, __file__, "--json", "--repeat", str(args.repeat), "--steps",
                                  str(args.steps), "--arms", str(args.arms)], capture_output=True, text=True,
                                 check=True, env={**os.environ, "PYTHONPATH": src})
            results[name].append(json.loads(out.stdout.strip().splitlines()[-1]))
            print(render(f"{name} ({src})", results[name][-1]), flush=True)
    print("\nmedians over the rounds (us per arm step, CPU):")
    keys = ["single", "vector threads=1", "lanes threads=1", "vector threads=2", "lanes threads=2"]
    med = {name: {k: statistics.median(r[k][0] for r in rs) for k in keys} for name, rs in results.items()}
    for name, m in med.items():
        print(f"  {name}: " + ", ".join(f"{k} {m[k]:.2f}" for k in keys)
              + f"; vector / single {m['single'] / m['vector threads=1']:.2f}")
    print("  this tree / against: " + ", ".join(f"{k} {med['this tree'][k] / med['against'][k]:.2f}" for k in keys))
    return 0


if __name__ == "__main__":
    sys.exit(main())
