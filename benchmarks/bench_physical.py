"""Speed of the physical arm's force elements on the compiled path against the reference path; no pass/fail.

    PYTHONPATH=src python3 benchmarks/bench_physical.py            # 3 repeats, t_end = 10 s
    PYTHONPATH=src python3 benchmarks/bench_physical.py --quick    # 3 repeats, t_end = 2 s

In one invocation, median CPU and wall times (s) of

- ``cli``: ``flexarm run base-physical --no-figures`` as a user runs it (a subprocess; CPU of the child), with
  the path it took and why (``solver_stats["fallback_reason"]``);
- ``loop/<path>``: the closed loop of base-physical (elastic end stops; ``+damping``: and ``arm.damping_ratio =
  0.02``) integrated by ``flexarm.simulator.simulate`` (reference) and ``flexarm.compiled.simulate``, both DOP853
  at the scenario's tolerances, without the end stops' contact records (events the kernel does not evaluate),

and the ratio reference / compiled.  Each timing is preceded by one untimed call (imports, the kernel load).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_controllers import timed  # (median wall, median CPU, last result) after one untimed call
from flexarm import compiled
from flexarm.plant import FlexibleArm
from flexarm.runner import build_controller, initial_state
from flexarm.scenarios import load_scenario
from flexarm.simulator import simulate

SRC = str(Path(__file__).resolve().parents[1] / "src")


def cli(repeat, t_end):
    """Median child CPU and wall of ``flexarm run base-physical --no-figures`` and its run.json solver stats."""
    env = dict(os.environ, PYTHONPATH=SRC)
    cpus, walls, stats = [], [], {}
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "run"
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            w0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "flexarm", "run", "base-physical", "--no-figures", "--out", str(out),
                            "--set", f"solver.t_end={t_end}"], env=env, check=True, capture_output=True)
            walls.append(time.perf_counter() - w0)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
            stats = json.loads((out / "run.json").read_text()).get("solver", {})
    return statistics.median(cpus), statistics.median(walls), stats


def loops(overrides, t_end, repeat):
    config = load_scenario("base-physical", overrides + [f"solver.t_end={t_end}", "solver.method=DOP853"])
    plant = FlexibleArm.from_config(config)
    plant.event_sources.clear()  # the contact records: events only the reference path evaluates
    controller = build_controller(config, plant)
    q0, qd0 = initial_state(config, plant)
    kw = dict(t_end=t_end, output_step=config.solver.output_step, rtol=config.solver.rtol, atol=config.solver.atol)
    ref = timed(lambda: simulate(plant, controller, q0, qd0, method="DOP853", **kw), repeat)
    fast = timed(lambda: compiled.simulate(plant, controller, q0, qd0, **kw), repeat)
    return ref, fast  # each (wall, CPU, result)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="t_end = 2 s")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    t_end = 2.0 if args.quick else 10.0
    print(f"t_end = {t_end} s, medians of {args.repeat} (CPU s, wall s)")
    cpu, wall, stats = cli(args.repeat, t_end)
    print(f"cli  flexarm run base-physical --no-figures: CPU {cpu:.2f}  wall {wall:.2f}  path "
          f"{stats.get('backend')}  ({stats.get('fallback_reason', '')})")
    for label, overrides in (("end stops", []), ("end stops+damping", ["arm.damping_ratio=0.02"])):
        (rw, rc, ref), (fw, fc, fast) = loops(overrides, t_end, args.repeat)
        print(f"loop {label:18s} reference CPU {rc:.2f} wall {rw:.2f} ({ref.solver_stats['steps']} steps) | "
              f"compiled CPU {fc:.3f} wall {fw:.3f} ({fast.solver_stats['steps']} steps, "
              f"{fast.solver_stats['backend']}) | ratio CPU {rc / fc:.0f}x wall {rw / fw:.0f}x")


if __name__ == "__main__":
    main()
