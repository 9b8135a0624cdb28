"""The calibration of ``solver.method = "auto"`` (flexarm.compiled.method_choice): both methods on the cases below.

    PYTHONPATH=src python3 benchmarks/method_choice.py                       # every case, medians of 3
    PYTHONPATH=src python3 benchmarks/method_choice.py --repeat 5 --only base spin-up
    PYTHONPATH=src python3 benchmarks/method_choice.py --write-doc docs/performance.md

For each case the compiled DOP853, the compiled Radau IIA and "auto" run the same configuration in one
invocation, interleaved (one untimed call each first: it loads or builds the kernel and its Radau part), and the
script prints per method the steps, right-hand-side evaluations (Radau's include its Jacobians' columns), LU
pairs and the median CPU time (time.process_time; the machine is shared, so CPU, not wall), then what "auto"
chose, by which step of the rule, its trials' numbers and its CPU (the trials included), and whether the choice
was the cheaper method: a case whose two methods are within 25 % of each other in CPU counts either as right.
It exits with status 1 if "auto" chose a method more than 2x dearer on any case, or its result is not the
chosen method's bit for bit (the calibration check), and with
``--write-doc PATH`` puts the table between ``<!-- begin generated method-choice -->`` and
``<!-- end generated method-choice -->`` in PATH (docs/performance.md, "solver.method = 'auto'").

The cases: the report's base run; base at n = 4 and case 1 (both beams flexible) over their
first second (Radau takes ~10x DOP853's steps there: the full horizon would cost minutes); soft-gear at its pinned
tolerance 1e-5 (its BDF replaced); the Kane-Ryan-Banerjee spin-up (examples/spinup_krb.toml) at n = 2..6 and
rtol 1e-4, and at n = 4 and rtol 1e-8; fast with servo.zeta_theta = 1e4 (2 s) and 1e6 (DOP853 is stopped as
stiff at t = 0 there).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from _timing import load_average, write_generated_block

SPINUP = os.path.join(os.path.dirname(HERE), "examples", "spinup_krb.toml")
#: (name, scenario, overrides)
CASES = [
    ("base", "base", []),
    ("base n = 4 (1 s)", "base", ["modes.n=4", "solver.t_end=1"]),
    ("case 1 (1 s)", "base-case1", ["solver.t_end=1"]),
    ("soft-gear (rtol 1e-5)", "soft-gear", []),
    *[(f"spin-up n = {n}", SPINUP, [f"modes.n={n}"]) for n in (2, 3, 4, 5, 6)],
    ("spin-up n = 4, rtol 1e-8", SPINUP, ["modes.n=4", "solver.rtol=1e-8", "solver.atol=3e-11"]),
    ("fast, zeta_theta = 1e4 (2 s)", "fast", ["servo.zeta_theta=1e4", "solver.t_end=2"]),
    ("fast, zeta_theta = 1e6", "fast", ["servo.zeta_theta=1e6"]),
]
METHODS = ("DOP853", "Radau", "auto")
#: Two methods within this CPU ratio of each other: either choice counts as right.
CLOSE = 1.25
#: A choice dearer than the other method by more than this CPU ratio fails the calibration (exit status 1); one
#: dearer by less is shown as a miss with its ratio (the rule judges by the start of the motion: docs).
MISCALIBRATED = 2.0


def measure(scenario, overrides, repeat):
    """{method: (median CPU s, result)} of the three methods, interleaved after one untimed call each."""
    from flexarm.runner import run
    from flexarm.scenarios import load_variant

    configs = {m: load_variant(scenario, [*overrides, f"solver.method='{m}'"]).config for m in METHODS}
    last = {m: run(configs[m]) for m in METHODS}
    cpu = {m: [] for m in METHODS}
    for _ in range(repeat):
        for m in METHODS:
            c0 = time.process_time()
            last[m] = run(configs[m])
            cpu[m].append(time.process_time() - c0)
    return {m: (statistics.median(cpu[m]), last[m]) for m in METHODS}


def counts(result):
    s = result.solver_stats
    if result.status != "completed":
        return f"stopped: {s['stop_reason']}"
    lu = f", {s['lu_decompositions']} LU" if s.get("lu_decompositions") else ""
    return f"{s['steps']:,} steps, {s['rhs_evaluations']:,} ev.{lu}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*", help="cases whose name starts with one of these")
    ap.add_argument("--write-doc", metavar="PATH")
    args = ap.parse_args(argv)
    import numpy as np

    lines = ["| case | DOP853 | Radau | auto's choice (rule) | auto's trials | CPU DOP853 / Radau / auto | right? |",
             "|---|---|---|---|---|---|---|"]
    wrong = []
    print(load_average(), flush=True)
    for name, scenario, overrides in CASES:
        if args.only and not any(name.startswith(o) for o in args.only):
            continue
        got = measure(scenario, overrides, args.repeat)
        (cd, rd), (cr, rr), (ca, ra) = got["DOP853"], got["Radau"], got["auto"]
        choice = ra.solver_stats["method_choice"]
        chosen = choice["method"]
        # the cheaper method by CPU; a run DOP853 cannot finish (stiff) is Radau's
        if rd.status != "completed" or cd > CLOSE * cr:
            best = {"Radau"}
        elif cr > CLOSE * cd:
            best = {"DOP853"}
        else:
            best = {"DOP853", "Radau"}
        right = chosen in best
        other = "Radau" if chosen == "DOP853" else "DOP853"
        dearer = got[chosen][0] / got[other][0] if not right else 1.0
        # auto's result is the chosen method's, bit for bit
        same = all(np.array_equal(np.asarray(ra[c]), np.asarray(got[chosen][1][c]), equal_nan=True)
                   for c in ra.columns)
        if dearer > MISCALIBRATED or not same:
            wrong.append(name)
        trials = []
        if "dop853_trial_steps" in choice:
            trials.append(f"[0, {choice['trial_window_s']:.3g}] s: DOP853 {choice['dop853_trial_steps']} steps "
                          f"({choice['trial_stability_steps']:.0f} stability-bound), {choice['dop853_trial_cost']} ev.")
        if "radau_trial_steps" in choice:
            trials.append(f"Radau {choice['radau_trial_steps']} steps, cost {choice['radau_trial_cost']:.0f} ev.; "
                          f"estimates over t_end: DOP853 {choice['dop853_cost']:.0f}, Radau {choice['radau_cost']:.0f} ev.")
        if "stability_steps" in choice and not trials:
            trials.append(f"t_end·ρ/6.1 = {choice['stability_steps']:.3g}")
        ratio = "" if rd.status != "completed" else f" ({cd / cr:.2g}x)"
        row = (f"| {name} | {counts(rd)} | {counts(rr)} | {chosen} ({choice['rule']}) | {'; '.join(trials) or '-'} | "
               f"{1e3 * cd:.1f} / {1e3 * cr:.1f} / {1e3 * ca:.1f} ms{ratio} | "
               f"{'yes' if right else f'no, {dearer:.2g}x dearer'}{'' if same else ', result differs'} |")
        print(row, flush=True)
        lines.append(row)
    if not args.only:
        # the report's scenarios (their method pinned or the default DOP853): what "auto" would choose for each
        from flexarm.runner import run
        from flexarm.scenarios import list_scenarios, load_variant

        picks = []
        for scenario in list_scenarios():
            choice = run(load_variant(scenario, ["solver.method=auto"]).config).solver_stats["method_choice"]
            picks.append(f"{scenario}: {choice['method']} ({choice['rule']})")
        line = "Every scenario of `flexarm list` with solver.method = 'auto': " + "; ".join(picks) + "."
        print(line)
        lines += ["", line]
    note = (f"Medians of {args.repeat} interleaved calls of flexarm.runner.run, CPU, {load_average()} (machine shared); "
            f"'right' = auto chose the method with the lower CPU, or either when they are within {CLOSE:g}x; "
            f"a choice more than {MISCALIBRATED:g}x dearer fails the calibration.")
    print(note)
    lines += ["", note]
    if args.write_doc:
        write_generated_block(args.write_doc, "method-choice", "benchmarks/method_choice.py", argv, lines)
    if wrong:
        print(f"auto chose a method more than {MISCALIBRATED:g}x dearer, or its result differs, on: {', '.join(wrong)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
