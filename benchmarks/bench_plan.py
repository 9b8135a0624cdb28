"""Planning time of the fast case (its target: <= 60 s CPU).

    PYTHONPATH=src python3 benchmarks/bench_plan.py [--repeat 1] [--n 2] [--intervals default,60] [--verify]

Plans the time-optimal move of the fast case (to r = 2 m, θ = φ = 0.5 rad) with |F_c| <= 20 N, |T_c| <= 15 N·m
and a 0.1 mm residual bound, and prints the CPU and wall time of the plan (the CasADi equations built once per
process: the first plan includes the derivation's conversion, reported apart), IPOPT's iterations and the
duration found; with ``--verify``, the plan replayed by flexarm open loop and with the servo (the residual the
bound is about).  ``--intervals`` compares grids in one invocation (``default``: the planner's own,
``flexarm.trajectory.plan.DEFAULT_INTERVALS``), interleaved over the repeats: ratios measured on one machine at
one time.  CPU time beside wall time (the machine may be shared); medians over --repeat plans.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from flexarm.scenarios import load_scenario
from flexarm.trajectory import PlanRequest, plan_motion

TARGET_CPU_S = 60.0


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--n", type=int, default=2, help="modes per direction (default 2, the fast case's)")
    parser.add_argument("--intervals", default="default",
                        help="comma-separated grids to compare ('default': the planner's; e.g. default,60)")
    parser.add_argument("--verify", action="store_true", help="replay each plan open loop and with the servo")
    args = parser.parse_args()
    grids = [None if g.strip() == "default" else int(g) for g in args.intervals.split(",")]
    config = load_scenario("fast", [f"modes.n={args.n}", "limits.F_c=20", "limits.T_c_theta=15", "limits.T_c_phi=15"])
    from flexarm.trajectory.model import planning_model
    from flexarm.trajectory.plan import DEFAULT_INTERVALS

    c0, w0 = time.process_time(), time.perf_counter()
    planning_model(config)  # the derivation as CasADi functions (cached per process)
    print(f"equations as CasADi functions: {time.process_time() - c0:.2f} s CPU, {time.perf_counter() - w0:.2f} s wall")
    cpu = {g: [] for g in grids}
    wall = {g: [] for g in grids}
    for _ in range(args.repeat):
        for g in grids:
            label = f"{g or DEFAULT_INTERVALS['arm']} intervals" + (" (default)" if g is None else "")
            c0, w0 = time.process_time(), time.perf_counter()
            plan = plan_motion(config, PlanRequest(residual=1e-4, intervals=g))
            cpu[g].append(time.process_time() - c0)
            wall[g].append(time.perf_counter() - w0)
            print(f"  {label}: T = {plan.T:.4f} s, {plan.status}, {plan.solution.iterations} iterations, "
                  f"{cpu[g][-1]:.1f} s CPU, {wall[g][-1]:.1f} s wall", flush=True)
            if args.verify:
                from flexarm.optimize import verify_plan

                folder = tempfile.mkdtemp(prefix="bench_plan_")
                plan.write(folder)
                for controller in ("open-loop", "servo"):
                    print("    " + verify_plan(plan, folder, controller).line(), flush=True)
    for g in grids:
        median = statistics.median(cpu[g])
        label = f"{g or DEFAULT_INTERVALS['arm']} intervals" + (" (default)" if g is None else "")
        print(f"planning time, {label} (median of {args.repeat}): {median:.1f} s CPU, "
              f"{statistics.median(wall[g]):.1f} s wall; target <= {TARGET_CPU_S:g} s CPU: "
              f"{'met' if median <= TARGET_CPU_S else 'NOT met'}")


if __name__ == "__main__":
    main()
