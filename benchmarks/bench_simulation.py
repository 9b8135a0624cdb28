"""Speed figures of the reference path: right-hand-side cost and whole runs (prints a table; no pass/fail).

The compiled path and its targets: benchmarks/bench_speed.py (docs/performance.md, "Mode count and the compiled
path's targets").

    python benchmarks/bench_simulation.py [--repeat N]
"""

import argparse
import timeit

import numpy as np

from flexarm.plant import FlexibleArm
from flexarm.runner import build_controller, run
from flexarm.scenarios import load_scenario


def rhs_cost(n: int, number: int = 2000) -> float:
    config = load_scenario("base", [f"modes.n={n}"])
    plant = FlexibleArm.from_config(config)
    ctrl = build_controller(config)
    rng = np.random.default_rng(0)
    q = np.concatenate([[1.3, 0.3, 0.2], rng.normal(0, 0.01, 2 * n)])
    qd = rng.normal(0, 0.1, plant.dof)
    z = np.zeros(3)

    def rhs():
        u = ctrl.output(0.1, q, qd, z)
        plant.state_derivative(0.1, q, qd, u)

    return timeit.timeit(rhs, number=number) / number


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    print("right-hand side (plant + servo), one evaluation:")
    for n in (0, 1, 2, 3, 4):
        print(f"  n = {n}: {rhs_cost(n) * 1e6:8.1f} us")
    print("whole runs (10 s simulated):")
    print(f"  {'scenario':12s} {'method':7s} {'steps':>7s} {'RHS':>7s} {'Jac':>5s} {'wall s':>7s} {'us/RHS':>7s}")
    for name, method in [("rigid", "LSODA"), ("base", "LSODA"), ("base", "BDF"), ("base", "DOP853"),
                         ("base-g0", "LSODA"), ("fast", "LSODA")]:
        for _ in range(args.repeat):
            res = run(load_scenario(name, [f"solver.method={method}", "solver.backend=reference"]))
            s = res.solver_stats
            per = s["wall_time_s"] / max(s["rhs_evaluations_total"], 1) * 1e6
            print(f"  {name:12s} {method:7s} {s['steps']:7d} {s['rhs_evaluations']:7d} "
                  f"{s['jacobian_evaluations']:5d} {s['wall_time_s']:7.2f} {per:7.1f}")


if __name__ == "__main__":
    main()
