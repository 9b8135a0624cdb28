"""Cost and accuracy of ``flexarm identify`` (flexarm.identification); prints one report, no pass/fail.

    PYTHONPATH=src python3 benchmarks/bench_identification.py               # (1) and (2), ~3-5 min shared
    PYTHONPATH=src python3 benchmarks/bench_identification.py --coverage    # and (3): 20 full fits, ~15 min
    ... --coverage --record    # and write this report, dated, into docs/identification.md's recorded block

(1) The target: a 3-parameter fit (arm.EI, arm.mp, arm.damping_ratio) to 10 s of base-run data must take at most
    30 s of CPU on two cores.  The data are those of tests/test_identification_base_arm.py: the report's base
    run of an arm the fit is not told (EI 1050 N·m², payload 0.085 kg, ζ 0.02) with n = 4 modes, recorded at
    1 kHz with quantized encoders (1 µm, 10 µrad), one root strain gauge (1 µε) and the tip accelerometer
    (0.01 m/s², recorded, not fitted); the fit has the default n = 2 and replays the efforts open loop
    (flexarm.identification.synthetic.base_arm_experiment, the README's example).  The
    fit runs with its Jacobian in this process, on 2 local worker processes, and on a Dask LocalCluster of 2
    workers: runs used, CPU time (this process and its reaped children), wall time, the estimates' errors.
(2) Where the Jacobian's runs should go: one Jacobian (3 perturbed runs of 10 s) in this process, on 2 local
    workers and on Dask, median of --repeat, beside one run alone; forward sensitivities are not offered (they
    need the generated equations' derivatives with respect to each parameter, which flexarm does not derive).
(3) --coverage: the full-size coverage: 20 noise seeds of the data of (1), each fitted; how often the stated
    95 % intervals contain the truth, and the errors against the stated standard errors.  The data's model has
    4 modes, the fit's 2: the noise's intervals do not cover the truncation's bias; the stated ones add the model
    error (the largest shift of an order-convergence study, modes.n = 3 and 4: flexarm.identification.
    model_error), and this measures whether they hold, beside the intervals with the shift with one mode more
    alone (the method before) and the median interval widths.  The suite's coverage test
    (tests/test_identification_coverage.py) checks a short ring-down's intervals, with and without a
    truncated model.

The machine is shared: CPU time is reported beside wall time, with the load average; medians where repeated.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _timing import cpu_with_children as _cpu  # noqa: E402  (a sibling module: the script runs from benchmarks/)
from _timing import load_average as _load  # noqa: E402
from flexarm.identification.synthetic import BASE_ARM_TRUTH as TRUTH  # noqa: E402


def make_data(folder: Path, seeds) -> dict:
    """seed -> spec path of the base-arm experiment (flexarm.identification.synthetic.base_arm_experiment)."""
    from flexarm.identification.synthetic import base_arm_experiment

    return {seed: base_arm_experiment(folder / f"seed{seed}", seed=seed) for seed in seeds}


def errors(fit) -> str:
    return ", ".join(f"{k.split('.')[-1]} {100 * (fit.values[k] / v - 1):+.3f} %" for k, v in TRUTH.items())


FIT_MODES = {"this process": dict(jacobian="serial"), "2 local worker processes": dict(jacobian="parallel", jobs=2),
             "Dask LocalCluster, 2 workers": dict(jacobian="parallel", scheduler="local:2")}
JACOBIAN_MODES = {"this process": dict(mode="serial"), "2 local worker processes": dict(mode="parallel", jobs=2),
                  "Dask LocalCluster, 2 workers": dict(mode="parallel", scheduler="local:2")}


def section_fit(spec, labels) -> None:
    from flexarm.identification import identify

    for label in labels:
        c0, w0 = _cpu(), time.perf_counter()
        fit = identify(spec, **FIT_MODES[label])
        cpu, wall = _cpu() - c0, time.perf_counter() - w0
        r = fit.record
        counted = " (this process only: the Dask workers are not its children)" if "Dask" in label else ""
        print(f"  Jacobian in {label:30s}: {r['runs']['total']:3d} runs ({r['runs']['on_workers']} on workers), "
              f"{r['iterations']} iterations, {cpu:6.2f} s CPU, {wall:6.2f} s wall{counted}; {errors(fit)}; "
              f"strategy {r['strategy']['kind']}; {_load()}", flush=True)


def section_jacobian(spec, repeat: int, labels, alone: bool = True) -> None:
    from flexarm import runner
    from flexarm.identification.experiment import Experiment
    from flexarm.identification.runs import RunBatches
    from flexarm.identification.solver import Problem
    from flexarm.identification.spec import load_spec

    s = load_spec(spec)
    with tempfile.TemporaryDirectory() as tmp:
        experiment = Experiment(s.experiments[0], s.parameters, tmp)
        x = np.array([1121.9, 0.07, 0.01])
        if alone:
            config = experiment.config(x)
            runner.run(config)
            times = []
            for _ in range(repeat):
                c0, w0 = _cpu(), time.perf_counter()
                runner.run(config)
                times.append((_cpu() - c0, time.perf_counter() - w0))
            print(f"  one run alone (runner.run):       {statistics.median(t[0] for t in times):6.3f} s CPU "
                  f"{statistics.median(t[1] for t in times):6.3f} s wall")
        for label in labels:
            options = JACOBIAN_MODES[label]
            cpus, walls = [], []
            c_start, w_start = _cpu(), time.perf_counter()
            with RunBatches(**options) as runs:
                problem = Problem([experiment], s.parameters, runs, s.options,
                                  parallel_jacobian=options["mode"] == "parallel")
                problem.scale = np.array([p.typical(v) for p, v in zip(s.parameters, x)])
                for k in range(repeat + 1):
                    xk = x * (1 + 1e-6 * (k + 1))  # a fresh point each time (nothing cached)
                    problem.point(xk)
                    c0, w0 = _cpu(), time.perf_counter()
                    problem.jacobian(xk)
                    if k:  # the first one starts the workers
                        cpus.append(_cpu() - c0)
                        walls.append(time.perf_counter() - w0)
            total_cpu, total_wall = _cpu() - c_start, time.perf_counter() - w_start
            print(f"  Jacobian in {label:30s}: {statistics.median(walls):6.3f} s wall, "
                  f"{statistics.median(cpus):6.3f} s "
                  f"CPU of this process; all {repeat + 1} with their base runs and starting the workers "
                  f"{total_wall:6.2f} s wall, {total_cpu:6.2f} s CPU (reaped children included); {_load()}", flush=True)


def coverage_table(fits, truth=TRUTH) -> list[str]:
    """The coverage of ``fits`` (one per noise seed) as Markdown rows: for each parameter, how often the noise's
    intervals, those with the model error of one mode more alone (the shift with modes.n + 1: the method before
    the order study) and the stated ones (the largest shift over the orders studied) hold the truth, and their
    median half-widths relative to the value."""
    rows = [("| parameter | truth | mean estimate | mean error | spread of the estimates | noise's standard error "
             "| shift with n + 1 | largest shift over the orders (model error) | stated standard error "
             "| 95 % intervals holding the truth: noise only / n + 1's shift / stated "
             "| median half-width / value: noise only / n + 1's shift / stated |"),
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, v in truth.items():
        i = list(truth).index(k)
        values = np.array([f.values[k] for f in fits])
        p = [f.record["parameters"][k] for f in fits]
        checks = [f.record["model_error"] for f in fits]
        t = np.array([f.record["cost"]["t_factor_95"] for f in fits])
        se_noise = np.array([q["standard_error_noise"] for q in p])
        one = np.array([abs(c["orders"][0]["shift"][i]) if c.get("done") and c["included"][i] else 0.0
                        for c in checks])
        se_one = np.hypot(se_noise, one)
        se = np.array([f.standard_errors[k] for f in fits])
        half = {"noise": t * se_noise, "one": t * se_one, "stated": t * se}
        inside = {key: int(np.sum(np.abs(values - v) <= h)) for key, h in half.items()}
        width = " / ".join(f"{np.median(h / np.abs(values)):.2g}" for h in half.values())
        n = len(fits)
        rows.append(f"| `{k}` | {v:g} | {values.mean():.6g} | {100 * (values.mean() / v - 1):+.3f} % | "
                    f"{values.std(ddof=1):.3g} | {np.median(se_noise):.3g} | {np.median(one):.3g} | "
                    f"{np.median([q['model_error'] for q in p]):.3g} | {np.median(se):.3g} | "
                    f"{inside['noise']} / {inside['one']} / {inside['stated']} of {n} | {width} |")
    return rows


def section_coverage(specs) -> None:
    from flexarm.identification import identify

    print(f"\n(3) full-size coverage: {len(specs)} seeds of (1), n = 4 in the data, n = 2 in the fit")
    fits = []
    c0, w0 = _cpu(), time.perf_counter()
    for seed, spec in specs.items():
        fits.append(identify(spec, jacobian="parallel", jobs=2))
        check = fits[-1].record["model_error"]
        orders = ", ".join(f"n = {o['modes'][0]}: EI {o['values'][0]:.6g}" for o in check.get("orders", []))
        print(f"  seed {seed:2d}: {errors(fits[-1])}; {orders}; {fits[-1].record['runs']['total']} runs", flush=True)
    cpu, wall = _cpu() - c0, time.perf_counter() - w0
    print(f"  {len(fits)} fits, {cpu:.1f} s CPU, {wall:.1f} s wall")
    print()
    print("\n".join(coverage_table(fits)))
    print("(medians over the seeds; the model error: the largest shift of the estimate over the orders of the "
          "convergence study, modes.n = 3 and 4, counted where the data show a model error; 'n + 1's shift': the "
          "intervals with the shift with modes.n = 3 alone, the method before; docs/identification.md)")


#: The block of docs/identification.md that ``--record`` rewrites (tests/test_identification_docs.py checks it).
DOC = Path(__file__).resolve().parent.parent / "docs" / "identification.md"
BLOCK = "bench-identification"


class _Tee:
    """stdout, kept as well."""

    def __init__(self, stream):
        self.stream, self.parts = stream, []

    def write(self, text):
        self.parts.append(text)
        return self.stream.write(text)

    def flush(self):
        self.stream.flush()


def record(text: str, path: Path = DOC) -> None:
    """Replace the recorded block of ``path`` by ``text`` (in a code fence), atomically."""
    from flexarm.fileio import atomic_write_text

    doc = path.read_text(encoding="utf-8")
    begin = f"<!-- begin recorded {BLOCK} (PYTHONPATH=src python3 benchmarks/bench_identification.py --coverage --record) -->\n"
    end = f"<!-- end recorded {BLOCK} -->"
    i, j = doc.index(begin) + len(begin), doc.index(end)
    atomic_write_text(path, doc[:i] + "```\n" + text.strip("\n") + "\n```\n" + doc[j:])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="Jacobians per figure of (2) (median)")
    ap.add_argument("--coverage", action="store_true", help="also (3): 20 full fits")
    ap.add_argument("--no-dask", action="store_true", help="skip the Dask LocalCluster figures")
    ap.add_argument("--sections", default="12", help="which of (1), (2) to run (default both)")
    ap.add_argument("--record", action="store_true", help=f"write the report into {DOC.name}'s recorded block")
    args = ap.parse_args()
    if args.record and not (args.coverage and args.sections == "12"):
        ap.error("--record needs --coverage and all sections: the block is the whole report")
    tee = None
    if args.record:
        tee = sys.stdout = _Tee(sys.stdout)
    dask = not args.no_dask
    if dask:
        try:
            import distributed  # noqa: F401
        except ImportError as exc:
            print(f"(no Dask figures: {exc})")
            dask = False
    from flexarm.sweep import default_jobs

    print(f"flexarm identification benchmark, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
          f"{platform.machine()}, {os.cpu_count()} cores ({default_jobs()} usable), Python "
          f"{platform.python_version()}, numba {__import__('numba').__version__}")
    print(f"{_load()} at start (timings are inflated when other work shares the cores)")
    local = ["this process", "2 local worker processes"]
    with tempfile.TemporaryDirectory() as tmp:
        seeds = range(20) if args.coverage else [7]
        specs = make_data(Path(tmp), seeds)
        spec = specs[7]
        if "1" in args.sections:
            print("\n(1) 3-parameter fit to 10 s of base-run data (target <= 30 s CPU on two cores)")
            section_fit(spec, local)
        if "2" in args.sections:
            print(f"\n(2) one Jacobian (3 perturbed runs of the 10 s experiment), median of {args.repeat}")
            section_jacobian(spec, args.repeat, local)
        if args.coverage:
            section_coverage(specs)
        # Dask last: its client leaves threads in this process, after which local pools fork from a fork server
        # whose children's CPU time this process cannot count
        if dask:
            print("\n(1, 2 on Dask)")
            if "1" in args.sections:
                section_fit(spec, ["Dask LocalCluster, 2 workers"])
            if "2" in args.sections:
                section_jacobian(spec, args.repeat, ["Dask LocalCluster, 2 workers"], alone=False)
    if tee is not None:
        sys.stdout = tee.stream
        record("".join(tee.parts))
        print(f"recorded in {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
