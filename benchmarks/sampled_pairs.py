"""Would a lower-order pair pay for a sampled controller?  The error norm of one step over each sample interval.

    PYTHONPATH=src python3 benchmarks/sampled_pairs.py                      # base, sample_time = 0.001, 10 s
    PYTHONPATH=src python3 benchmarks/sampled_pairs.py --t-end 2 --set solver.rtol=1e-6
    PYTHONPATH=src python3 benchmarks/sampled_pairs.py --write-doc docs/performance.md

A sampled controller's run takes (at least) one step per sample interval T: its inputs jump at every t_k.  When
T caps the step below what DOP853's error control would take, a cheaper pair (fewer stages) could take the same
step, if its own error estimate at h = T passes the same rtol/atol.  This script integrates the run on the
compiled loop with a sample on every t_k (the state after the update), then from each sample takes one step of
h = T with Dormand-Prince 5(4) (SciPy's RK45 tableau, 6 stages + the FSAL one its estimate uses: 7 evaluations
after a restart), with DOP853 (SciPy's, 12 evaluations) and with Verner's "most efficient" 6(5) (9 stages, FSAL:
9 evaluations after a restart) and 7(6) (10 stages: 10 evaluations; flexarm.compiled._verner), over the compiled
right-hand side under the held inputs, and prints each pair's error norm (SciPy's: RK45 and Verner's the RMS of
h E K / scale; DOP853 its combined 5th/3rd order estimate) over the intervals: the fraction that passes (< 1) and
the evaluations per interval it implies (a rough model: a failing interval costs the failed attempt plus the
substeps at the pair's own step; the kernel's own counts are benchmarks/bench_paths.py's).  ``--write-doc PATH``
puts the output between ``<!-- begin generated sampled-pairs -->`` and ``<!-- end generated sampled-pairs -->``
in PATH (docs/performance.md, "Sampled controllers").
"""

from __future__ import annotations

import argparse
import math
import time
from functools import partial

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as dop
from scipy.integrate._ivp.rk import RK45

from flexarm import compiled
from flexarm.runner import build_controller, build_plant, initial_state
from flexarm.scenarios import load_scenario

from _pairs import PAIRS
from _timing import write_generated_block


def _stages(rhs, t, y, h, A, C, s):
    K = np.zeros((s + 1, y.size))
    K[0] = rhs(t, y)
    for i in range(1, s):
        K[i] = rhs(t + C[i] * h, y + h * (A[i, :i] @ K[:i]))
    return K


def rk45_norm(rhs, t, y, h, rtol, atol):
    K = _stages(rhs, t, y, h, RK45.A, RK45.C, RK45.n_stages)
    y_new = y + h * (RK45.B @ K[:-1])
    K[-1] = rhs(t + h, y_new)
    scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
    return float(np.linalg.norm(h * (K.T @ RK45.E) / scale) / math.sqrt(y.size))


def dop853_norm(rhs, t, y, h, rtol, atol):
    n = dop.N_STAGES
    K = _stages(rhs, t, y, h, dop.A[:n, :n], dop.C[:n], n)
    y_new = y + h * (dop.B @ K[:-1])
    K[-1] = rhs(t + h, y_new)
    scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
    e5, e3 = (K.T @ dop.E5) / scale, (K.T @ dop.E3) / scale
    n5, n3 = float(np.sum(e5 * e5)), float(np.sum(e3 * e3))
    if n5 == 0.0 and n3 == 0.0:
        return 0.0
    return abs(h) * n5 / math.sqrt((n5 + 0.01 * n3) * y.size)


def pair_norm(pair, rhs, t, y, h, rtol, atol):
    """One step of an explicit pair from (t, y): SciPy's RK error norm, the RMS of h (b - b_hat) K / scale."""
    A, b, bh, c = pair["A"], pair["b"], pair["b_hat"], pair["c"]
    s = len(c)
    K = np.zeros((s, y.size))
    K[0] = rhs(t, y)
    for i in range(1, s):
        K[i] = rhs(t + c[i] * h, y + h * (A[i, :i] @ K[:i]))
    y_new = y + h * (b @ K)
    scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
    return float(np.linalg.norm(h * ((b - bh) @ K) / scale) / math.sqrt(y.size))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="base")
    ap.add_argument("--sample-time", type=float, default=0.001)
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--write-doc", metavar="PATH")
    args = ap.parse_args(argv)
    lines = []

    def say(text):
        print(text)
        lines.append(text)

    config = load_scenario(args.scenario, [f"controller.sample_time={args.sample_time}",
                                           f"solver.t_end={args.t_end}", *args.set])
    s = config.solver
    plant = build_plant(config)
    controller = build_controller(config, plant)
    q0, qd0 = initial_state(config, plant)
    c0 = time.process_time()
    res = compiled.simulate(plant, controller, q0, qd0, t_end=args.t_end, output_step=args.sample_time,
                            rtol=s.rtol, atol=s.atol)
    cpu = time.process_time() - c0
    stats = res.solver_stats
    say(f"{args.scenario}, sample_time = {args.sample_time:g} s, rtol = {s.rtol:g}, atol = {s.atol:g}, "
        f"t_end = {args.t_end:g} s: the compiled run ({stats['method']}) takes {stats['steps']} steps, "
        f"{stats['rhs_evaluations']} evaluations, {cpu:.3f} s CPU")
    loop = compiled.CompiledLoop(plant, controller, purpose="rhs")
    cols = list(res.metadata["coordinates"])
    X = np.column_stack([res[c] for c in cols] + [res[c + "_dot"] for c in cols]
                        + [res[n] for n in controller.state_names])
    h = args.sample_time
    candidates = [("DOP853", dop853_norm, 12, 8), ("Dormand-Prince 5(4)", rk45_norm, 7, 5)]
    for name, pair in PAIRS.items():
        candidates.append((name, partial(pair_norm, pair), pair["evaluations"], pair["error_order"]))
    for name, norm, evals, order in candidates:
        e = np.array([norm(loop.rhs, res.t[k], X[k], h, s.rtol, s.atol) for k in range(len(res.t) - 1)])
        passing = e < 1.0
        # a failing interval: the attempt, then ceil(e^(1/order) / 0.9) substeps of the pair
        substeps = np.ceil(np.maximum(e, 1.0) ** (1.0 / order) / 0.9)
        per_interval = float(np.mean(np.where(passing, evals, evals + substeps * (evals - 1) + 1)))
        say(f"- {name}: error norm at h = T median {np.median(e):.3g}, 99 % {np.quantile(e, 0.99):.3g}, "
            f"max {e.max():.3g}; passes on {100 * passing.mean():.1f} % of {e.size} intervals; "
            f"~{per_interval:.1f} evaluations per interval")
    if args.write_doc:
        write_generated_block(args.write_doc, "sampled-pairs", "benchmarks/sampled_pairs.py", argv, lines)


if __name__ == "__main__":
    main()
