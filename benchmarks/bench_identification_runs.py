"""Where the CPU time of one run of ``flexarm identify`` goes, and what of it depends on the experiment only.

    PYTHONPATH=src python3 benchmarks/bench_identification_runs.py            # ~1-2 min on a shared machine
    ... --record      # and write the dated record benchmarks/records/bench_identification_runs.md

The run is one of the fit of the README's example (examples/identify/make_data.py: the base arm's 10 s move at
1 kHz, efforts replayed open loop, EI, payload and damping ratio fitted, modes.n = 2): the configuration at a
trial point (:meth:`flexarm.identification.experiment.Experiment.config`), the run as the fit's engine makes it
(:func:`flexarm.sweep.worker.run_task`: runner.run and the run's metrics) and its residuals.  Each stage's CPU
time is measured inclusive (a stage inside another is indented), median over the runs.  The stages marked
``experiment only`` give the same result at every trial point of the fit (they read the experiment's table,
limits and controller, none of the fitted arm.EI, arm.mp, arm.damping_ratio; parameter_overrides flattens the
base configuration, then writes the values); the others read the fitted parameters or the run's samples.

Before/after, interleaved in this one invocation at the same trial points: "before" computes the structural
damping's energy column (zeros: it stores none) per sample through ``ModalDamping.energy`` (the loop a force
element without ``energy_series`` still takes), the run's metrics, which the fit does not read (a
:class:`~flexarm.sweep.worker.RunContext` with metric settings), and flattens the base configuration in
``parameter_overrides`` whether or not a parameter is indexed (as it did); "after" takes
``ModalDamping.energy_series`` at once, no metrics (``settings=None``, as
:class:`flexarm.identification.runs.RunBatches` now runs them) and flattens only for an indexed parameter (none
here).  The residuals of both are checked to be bit-identical.  The machine is shared: CPU time beside wall time, medians,
the load average.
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

from _timing import commit, load_average, read_record, record_text  # noqa: E402  (sibling module)

RECORD = Path(__file__).resolve().parent / "records" / "bench_identification_runs.md"

#: What a stage's result depends on (:data:`STAGES`).
RUN, ONLY, MOSTLY = "the fitted parameters / the run's samples", "experiment only", \
    "experiment only (the flatten) but the values"
#: (label, depth, what it depends on) of the stages, in the order shown; the label names what is timed.
STAGES = (
    ("Experiment.config (the trial point's configuration)", 0, RUN),
    ("parameter_overrides (before: flattens the base configuration)", 1, MOSTLY),
    ("run_task (the fit's run)", 0, RUN),
    ("runner.run", 1, RUN),
    ("build_plant", 2, RUN),
    ("build_controller (open loop + the efforts' table)", 2, ONLY),
    ("compiled.simulate", 2, RUN),
    ("kernel calls (integration, derived columns)", 3, RUN),
    ("CompiledLoop._build_tables", 3, RUN),
    ("reference_pieces (the table's PPoly pieces, 2 per run)", 4, ONLY),
    ("CompiledLoop.energy_columns (the damping's column: zeros)", 3, RUN),
    ("plant.finish (validity record, tip columns)", 2, RUN),
    ("run_metrics", 1, RUN),
    ("Experiment.residuals", 0, RUN),
)


def _instrument(acc: dict):
    """Wrap the stages' functions so that each adds its CPU time to ``acc[label]``; returns the undo."""
    from flexarm import runner
    from flexarm.analysis import metrics
    from flexarm import compiled
    from flexarm.compiled import loop, support
    from flexarm.identification import experiment
    from flexarm.sweep import worker

    targets = [
        (experiment.Experiment, "config", STAGES[0][0]), (experiment, "parameter_overrides", STAGES[1][0]),
        (worker, "run_task", STAGES[2][0]), (runner, "run", STAGES[3][0]), (runner, "build_plant", STAGES[4][0]),
        (runner, "build_controller", STAGES[5][0]), (compiled, "simulate", STAGES[6][0]),
        (loop.CompiledLoop, "_call", STAGES[7][0]), (loop.CompiledLoop, "_build_tables", STAGES[8][0]),
        (loop, "reference_pieces", STAGES[9][0]), (support, "reference_pieces", STAGES[9][0]),
        (loop.CompiledLoop, "energy_columns", STAGES[10][0]), (runner, "_finish", STAGES[11][0]),
        (metrics, "run_metrics", STAGES[12][0]),
        (experiment.Experiment, "residuals", STAGES[13][0]),
    ]
    saved = []
    for owner, name, label in targets:
        original = owner.__dict__[name] if isinstance(owner, type) else getattr(owner, name)

        def timed(*args, _f=original, _label=label, **kwargs):
            c0 = time.process_time()
            try:
                return _f(*args, **kwargs)
            finally:
                acc[_label] = acc.get(_label, 0.0) + time.process_time() - c0

        saved.append((owner, name, original))
        setattr(owner, name, timed)

    def undo():
        for owner, name, original in reversed(saved):
            setattr(owner, name, original)

    return undo


def measure(repeat: int) -> dict:
    from flexarm.analysis.metrics import MetricSettings
    from flexarm.elements.damping import ModalDamping
    from flexarm.identification.experiment import Experiment
    from flexarm.identification.spec import load_spec
    from flexarm.identification.synthetic import base_arm_experiment
    from flexarm.identification import experiment
    from flexarm.json_values import flatten
    from flexarm.sweep import worker

    series = ModalDamping.energy_series
    lazy = experiment.parameter_overrides

    def eager(config, parameters, values):  # parameter_overrides as it was: the configuration flattened first
        flatten(config.to_dict())
        return lazy(config, parameters, values)

    variants = {"before": False, "after": True}
    with tempfile.TemporaryDirectory() as tmp:
        spec = load_spec(base_arm_experiment(Path(tmp) / "data"))
        e = Experiment(spec.experiments[0], spec.parameters, Path(tmp) / "work")
        contexts = {v: worker.RunContext(settings=None if after else MetricSettings().to_dict(), timeout=None,
                                         save_timeseries=True, engine="identify") for v, after in variants.items()}
        x = np.array([1121.9, 0.07, 0.01])
        worker.run_task("warm", e.config(x), contexts["before"])  # the kernel loaded, the table read
        samples: dict = {v: {"cpu": [], "wall": [], "stages": []} for v in variants}
        for k in range(repeat):
            xk = x * (1 + 1e-6 * (k + 1))  # a fresh trial point per round, the same for both variants
            residuals = {}
            for variant in (list(variants) if k % 2 == 0 else list(variants)[::-1]):
                if variants[variant]:
                    ModalDamping.energy_series = series
                else:
                    del ModalDamping.energy_series
                    experiment.parameter_overrides = eager
                acc: dict = {}
                undo = _instrument(acc)
                try:
                    c0, w0 = time.process_time(), time.perf_counter()
                    config = e.config(xk)
                    record, result = worker.run_task(f"{variant}-{k}", config, contexts[variant])
                    residuals[variant] = e.residuals(result, config)
                    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
                finally:
                    undo()
                    ModalDamping.energy_series = series
                    experiment.parameter_overrides = lazy
                assert record["status"] == "completed", record
                samples[variant]["cpu"].append(cpu)
                samples[variant]["wall"].append(wall)
                samples[variant]["stages"].append(acc)
            a, b = residuals["before"], residuals["after"]
            if not all(np.array_equal(a[n], b[n]) and a[n].tobytes() == b[n].tobytes() for n in a):
                raise SystemExit(f"round {k}: the residuals differ between before and after")
        rows = {}
        for v, s in samples.items():
            rows[v] = {"cpu_ms": 1e3 * statistics.median(s["cpu"]), "wall_ms": 1e3 * statistics.median(s["wall"]),
                       "stages_ms": {label: 1e3 * statistics.median(st.get(label, 0.0) for st in s["stages"])
                                     for label, _, _ in STAGES}}
    return {"date": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC",
            "commit": commit(Path(__file__).parent), "load": os.getloadavg()[0],
            "machine": f"{platform.machine()}, {os.cpu_count()} CPUs", "repeat": repeat,
            "samples": int(e.data.t.size), "rows": rows}


def render(data: dict) -> str:
    before, after = data["rows"]["before"], data["rows"]["after"]
    lines = [f"# one run of the identify example's fit (10 s at 1 kHz, {data['samples']} samples, modes.n = 2), "
             f"medians of {data['repeat']}, {data['date']}, {data['machine']}, commit {data['commit']}, load "
             f"average {data['load']:.2f} (shared machine)",
             f"{'stage (CPU, inclusive)':62s} {'before ms':>10s} {'after ms':>9s}  depends on"]
    only = 0.0
    for label, depth, depends in STAGES:
        b, a = before["stages_ms"][label], after["stages_ms"][label]
        if depends != RUN:
            only += a
        lines.append(f"{'  ' * depth + label:62s} {b:10.2f} {a:9.2f}  {depends}")
    lines.append(f"{'whole run (config + run_task + residuals), CPU':62s} {before['cpu_ms']:10.2f} "
                 f"{after['cpu_ms']:9.2f}  after/before {after['cpu_ms'] / before['cpu_ms']:.3f}")
    lines.append(f"{'whole run, wall':62s} {before['wall_ms']:10.2f} {after['wall_ms']:9.2f}  after/before "
                 f"{after['wall_ms'] / before['wall_ms']:.3f}")
    lines.append(f"experiment-only work, at most: {only:.2f} ms of {after['cpu_ms']:.2f} ms CPU per run "
                 f"({100 * only / after['cpu_ms']:.1f} %); the residuals of before and after are bit-identical")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9, help="runs per variant (median)")
    ap.add_argument("--record", action="store_true", help=f"write {RECORD.relative_to(RECORD.parent.parent)}")
    args = ap.parse_args()
    print(f"{load_average()} at start", flush=True)
    data = measure(args.repeat)
    report = render(data)
    print(report, end="")
    if args.record:
        from flexarm.fileio import atomic_write_text

        text = record_text(Path(__file__).name, data, report, "tests/test_benchmark_records.py",
                           "median CPU and wall ms per run")
        assert read_record(text)[0] == report
        atomic_write_text(RECORD, text)
        print(f"recorded in {RECORD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
