"""The stability map's points checked with the full nonlinear model: docs/analysis.md's "What the map can say".

    PYTHONPATH=src python3 benchmarks/stability_checks.py            # print the measurements (~2 s of CPU)
    PYTHONPATH=src python3 benchmarks/stability_checks.py --record   # and write benchmarks/records/stability_checks.md
    PYTHONPATH=src python3 benchmarks/stability_checks.py --check    # measure again, compare with the record (exit 1)

Two kinds of check of the soft scenario with its servo scaled by s (:func:`flexarm.analysis.modal.configured`,
``servo_scale``):

- ``perturbation_check`` (:func:`flexarm.analysis.stability.perturbation_check`) at the final configuration of
  the run (r = 2 m, θ = φ = 0.5 rad), for s in :data:`CHECK_SCALES`: the arm held there, displaced along the
  least-stable closed-loop eigenvector by :data:`AMPLITUDE` (m), simulated for :data:`CHECK_T_END` s; the linear
  growth rate σ (1/s), the simulation's (the slope of log peak over six windows) and the amplification;
- the whole soft run (step references, nonlinear model) for :data:`RUN_T_END` s, for s in :data:`RUN_SCALES`,
  with the divergence stop off (``solver.diverged_relative_deflection = inf``: at s = 3 the tip deflection reaches
  r before the end, where a run with the default stops as diverged; that run's stop time is measured too):
  q21's peak over each :data:`WINDOW` s, and its growth rate from the first window's peak to the last's,
  ln(p_last/p_first)/(t_last − t_first), the windows' centres 16 s apart; beside it the linear σ of the final
  configuration, where the run spends its time.

``--record`` writes the printed report with its measurements (JSON; date, commit, machine) to
``benchmarks/records/stability_checks.md``: docs/analysis.md's paragraph (block ``analysis-map-checks``) is
rendered from it (``python3 -m flexarm.reporting.doc_numbers --write --only analysis-map-checks``;
flexarm.reporting.doc_numbers.analysis_map_checks), which also recomputes the linear growth rates (eigenvalues,
cheap) and checks the record's against them.  tests/test_benchmark_records.py checks that the record's report is
what this script renders of its measurements, tests/test_doc_numbers.py that the doc's paragraph is what the
record renders.  ``--check`` measures again and compares every value with the record's within :data:`RTOL`
relative (plus :data:`ATOL` absolute, for the values that are zero up to rounding: the neutral soft run's σ):
the runs are deterministic up to the last bits of the arithmetic (numba compiles for the host), which the
growth of the unstable runs (e^{0.08·20} ≈ 5) leaves far below 1e-4; a difference above it is a change of
the model, the controller or the integration, and the record and the paragraph are to be written again
(``--record``, then the doc_numbers command above).
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import _timing

HERE = Path(__file__).resolve().parent
RECORD = HERE / "records" / "stability_checks.md"
SCENARIO = "soft"
#: The servo scales of the perturbation checks, their length (s) and their displacement (m).
CHECK_SCALES = (3.0, 2.0, 1.0)
CHECK_T_END = 6.0
AMPLITUDE = 1e-4
#: The servo scales of the whole runs, their length (s), the overrides they run with, and q21's peak window (s).
RUN_SCALES = (1.5, 2.0, 3.0)
RUN_T_END = 20.0
RUN_OVERRIDES = (f"solver.t_end={RUN_T_END!r}", "solver.diverged_relative_deflection=inf")
WINDOW = 4.0
#: The scale whose run with the default divergence stop is timed (where it stops).
STOPPED_SCALE = 3.0
#: ``--check``'s tolerance: relative, and absolute (in each value's unit: 1/s, m, s or none).
RTOL = 1e-4
ATOL = 1e-9


def _scaled(scale: float, overrides=()):
    from flexarm.analysis.modal import configured
    from flexarm.scenarios import load_scenario

    return configured(load_scenario(SCENARIO, list(overrides)), "servo_scale", scale)


def _final_configuration(config) -> list:
    """The run's final rigid configuration (r m, θ rad, φ rad): its references."""
    return [config.reference.r, config.reference.theta, config.reference.phi]


def perturbation(scale: float) -> dict:
    """The perturbation check of the soft run with the servo scaled by ``scale`` at its final configuration."""
    from flexarm.analysis.stability import perturbation_check

    config = _scaled(scale)
    check = perturbation_check(config, _final_configuration(config), t_end=CHECK_T_END, amplitude=AMPLITUDE)
    return {"scale": scale, **{k: check[k] for k in ("rigid", "t_end", "amplitude", "linear_growth_rate",
                                                       "nonlinear_growth_rate", "amplification", "status")}}


def whole_run(scale: float) -> dict:
    """q21's peak per :data:`WINDOW` s of the whole soft run with the servo scaled by ``scale`` (m), its growth
    rate from the first window to the last (1/s), and the linear σ of the final configuration (1/s)."""
    from flexarm.analysis.stability import trajectory_stability
    from flexarm.runner import run

    config = _scaled(scale, RUN_OVERRIDES)
    result = run(config)
    t, q21 = np.asarray(result.t), np.abs(np.asarray(result["q21"]))
    windows = int(round(RUN_T_END / WINDOW))
    k = np.minimum((t / WINDOW).astype(int), windows - 1)  # the last sample (t = t_end) in the last window
    peaks = [float(q21[k == i].max()) for i in range(windows)]
    final = trajectory_stability(config, points=1, details=False)  # points=1: the final configuration alone
    return {"scale": scale, "status": result.status, "t_end": float(t[-1]), "window": WINDOW, "peaks": peaks,
            "growth_rate": math.log(peaks[-1] / peaks[0]) / ((windows - 1) * WINDOW),
            "final_growth_rate": final["growth_rate"]}


def stopped_run(scale: float) -> dict:
    """Where the soft run with the servo scaled by ``scale`` stops with the default divergence stop (s)."""
    from flexarm.runner import run

    config = _scaled(scale, [f"solver.t_end={RUN_T_END!r}"])
    result = run(config)
    stops = [e["time"] for e in result.events or [] if e["kind"] == "diverged"]
    return {"scale": scale, "status": result.status, "stop_time": float(stops[0]) if stops else None,
            "diverged_relative_deflection": config.solver.diverged_relative_deflection}


def measure() -> dict:
    """Every measurement of the record, with its provenance (date, commit, machine) and its settings."""
    c0, w0 = time.process_time(), time.perf_counter()
    checks = [perturbation(s) for s in CHECK_SCALES]
    runs = [whole_run(s) for s in RUN_SCALES]
    stopped = stopped_run(STOPPED_SCALE)
    return {"date": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC", "commit": _timing.commit(HERE),
            "machine": f"{platform.machine()}, {os.cpu_count()} CPUs", "load": round(os.getloadavg()[0], 2),
            "scenario": SCENARIO, "checks": checks, "runs": runs, "run_overrides": list(RUN_OVERRIDES),
            "stopped": stopped, "cpu_s": round(time.process_time() - c0, 2),
            "wall_s": round(time.perf_counter() - w0, 2)}


def render(data: dict) -> str:
    """The report of the measurements ``data`` (:func:`measure`), as printed and recorded."""
    lines = [f"# the stability map's nonlinear checks, {data['scenario']} scenario, servo scaled, {data['date']}, "
             f"{data['machine']}, commit {data['commit']} ({data['cpu_s']:.1f} s CPU, {data['wall_s']:.1f} s wall)",
             f"perturbation_check at the final configuration: {'scale':>5s} {'sigma 1/s':>10s} {'simulated 1/s':>13s} "
             f"{'amplification':>13s}  status"]
    for c in data["checks"]:
        lines.append(f"{'':46s}{c['scale']:5g} {c['linear_growth_rate']:10.4g} {c['nonlinear_growth_rate']:13.4g} "
                     f"{c['amplification']:13.6f}  {c['status']} ({c['t_end']:g} s, {1e3 * c['amplitude']:g} mm, "
                     f"r = {c['rigid'][0]:g} m)")
    lines.append(f"whole runs ({' '.join(data['run_overrides'])}): q21's peak per {data['runs'][0]['window']:g} s, m; "
                 "growth first -> last window, 1/s; sigma of the final configuration, 1/s")
    for r in data["runs"]:
        lines.append(f"  scale {r['scale']:g}: peaks {' '.join(f'{p:.4g}' for p in r['peaks'])}; growth "
                     f"{r['growth_rate']:.4g}; sigma {r['final_growth_rate']:.4g}; {r['status']} to t = {r['t_end']:g} s")
    s = data["stopped"]
    lines.append(f"with the default divergence stop (|tip deflection|/r = {s['diverged_relative_deflection']:g}), scale "
                 f"{s['scale']:g}: {s['status']} at t = {s['stop_time']:g} s")
    return "\n".join(lines) + "\n"


def record_text(data: dict) -> str:
    """benchmarks/records/stability_checks.md: the dated report and its measurements."""
    import json

    return ("# benchmarks/stability_checks.py: a dated record\n\n"
            f"Written by `PYTHONPATH=src python3 benchmarks/stability_checks.py --record` on {data['date']} (commit "
            f"{data['commit']}, {data['machine']}). tests/test_benchmark_records.py checks that the report below is "
            "what the script renders of the measurements under it; docs/analysis.md's paragraph \"What the map can "
            "say\" is rendered from them (flexarm.reporting.doc_numbers, block analysis-map-checks), which checks "
            "the linear growth rates against the code's; `--check` measures again and compares every value "
            f"within {RTOL:.0e} relative (and {ATOL:.0e} absolute).\n\n"
            "```text\n" + render(data) + "```\n\n"
            "Measurements (growth rates 1/s, peaks and amplitudes m, times s; the script's `measure()`):\n\n"
            "```json\n" + json.dumps(data, indent=1, sort_keys=True) + "\n```\n")


read_record = _timing.read_record

#: The values ``--check`` does not compare: the provenance and the cost of the measurement.
PROVENANCE = ("date", "commit", "machine", "load", "cpu_s", "wall_s")


def differences(recorded, measured, path: str = "") -> list[str]:
    """Where ``measured`` differs from ``recorded`` (numbers beyond :data:`RTOL`/:data:`ATOL`, anything else
    not equal), one line each; the provenance aside."""
    if isinstance(recorded, dict) and isinstance(measured, dict):
        out = [f"{path}{k}: in the record only" for k in recorded.keys() - measured.keys()]
        out += [f"{path}{k}: not in the record" for k in measured.keys() - recorded.keys()]
        for k in sorted(recorded.keys() & measured.keys()):
            if not (path == "" and k in PROVENANCE):
                out += differences(recorded[k], measured[k], f"{path}{k}.")
        return out
    if isinstance(recorded, list) and isinstance(measured, list) and len(recorded) == len(measured):
        return [d for i, (a, b) in enumerate(zip(recorded, measured)) for d in differences(a, b, f"{path}{i}.")]
    numbers = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (recorded, measured))
    if numbers and abs(measured - recorded) <= RTOL * max(abs(recorded), abs(measured)) + ATOL:
        return []
    if not numbers and recorded == measured:
        return []
    return [f"{path.rstrip('.')}: recorded {recorded!r}, measured now {measured!r}"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--record", action="store_true", help=f"write the report to {RECORD.relative_to(HERE.parent)}")
    mode.add_argument("--check", action="store_true", help="measure again and compare with the record (exit 1)")
    args = ap.parse_args(argv)
    data = measure()
    print(render(data), end="")
    if args.record:
        from flexarm.fileio import atomic_write_text

        atomic_write_text(RECORD, record_text(data))
        print(f"\nrecorded in {RECORD}; now `PYTHONPATH=src python3 -m flexarm.reporting.doc_numbers --write --only "
              "analysis-map-checks`")
    if args.check:
        _, recorded = read_record(RECORD.read_text(encoding="utf-8"))
        found = differences(recorded, data)
        for line in found:
            print(line)
        print(f"\n{RECORD.relative_to(HERE.parent)} ({recorded['date']}, commit {recorded['commit']}): "
              + (f"{len(found)} values differ beyond rtol {RTOL:.0e}, atol {ATOL:.0e}" if found
                 else f"every value within rtol {RTOL:.0e}, atol {ATOL:.0e} of this measurement"))
        return 1 if found else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
