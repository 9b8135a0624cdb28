"""CPU time of the co-simulation FMU's base run against flexarm's compiled run (target: at most 2x; prints a table).

The FMU (``flexarm export fmu base --with-controller``, FMI 2 CS) runs the report's base run (10 s) in FMPy in
one ``fmi2DoStep`` of 10 s, so that FMPy's per-step Python overhead is not measured (the FMU takes the same
DOP853 steps whatever the communication grid); the same FMU at FMPy's output interval (0.05 s, 200 doSteps)
is shown beside it.  flexarm's compiled run is ``flexarm.runner.run`` (the numba kernel; machine code loaded
from the cache, the first untimed call loads it) and, separately, the integration inside it.  All in one
invocation, interleaved, medians of --repeat; the machine may be shared with other work, so CPU time
(time.process_time) is the figure and wall time is shown beside it.

    python benchmarks/bench_fmu_cosimulation.py [--repeat 7]
"""

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

from flexarm.export.fmu import export_fmu  # noqa: E402
from flexarm.runner import run  # noqa: E402
from flexarm.scenarios import load_scenario  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    config = load_scenario("base")
    t_end, step = config.solver.t_end, config.solver.output_step
    with tempfile.TemporaryDirectory() as tmp:
        info = export_fmu(config, os.path.join(tmp, "arm.fmu"), fmi_version=2, kinds=("cs",), with_controller=True)
        md = read_model_description(str(info.path))
        folder = extract(str(info.path))
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName="bench")
        fmu.instantiate()
        vr_r = [v.valueReference for v in md.modelVariables if v.name == "r"]

        def fmu_run(steps: int) -> float:
            fmu.reset()
            fmu.setupExperiment(startTime=0.0, stopTime=t_end)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            h = t_end / steps
            for k in range(steps):
                fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            return fmu.getReal(vr_r)[0]

        timings = {"fmu_one_step": [], "fmu_200_steps": [], "flexarm_run": []}
        results = {}
        run(config)  # load the kernel's machine code (cached) before timing
        fmu_run(1)
        for _ in range(args.repeat):
            for name, fn in (("fmu_one_step", lambda: fmu_run(1)), ("fmu_200_steps", lambda: fmu_run(int(t_end / step))),
                             ("flexarm_run", lambda: run(config))):
                c0, w0 = time.process_time(), time.perf_counter()
                out = fn()
                timings[name].append((time.process_time() - c0, time.perf_counter() - w0))
                results[name] = out
        fmu.terminate()
        fmu.freeInstance()
        shutil.rmtree(folder, ignore_errors=True)
    ref_r = float(results["flexarm_run"]["r"][-1])
    print(f"base run, {t_end:g} s simulated; medians of {args.repeat}, interleaved, one invocation "
          "(CPU: time.process_time; the machine may be shared)")
    print(f"{'':28s} {'CPU s':>8s} {'wall s':>8s}")
    med = {k: (statistics.median(c for c, _ in v), statistics.median(w for _, w in v)) for k, v in timings.items()}
    for name, label in (("fmu_one_step", "FMU CS, one doStep"), ("fmu_200_steps", f"FMU CS, doStep every {step:g} s"),
                        ("flexarm_run", "flexarm run (compiled)")):
        cpu, wall = med[name]
        print(f"{label:28s} {cpu:8.4f} {wall:8.4f}")
    ratio = med["fmu_one_step"][0] / med["flexarm_run"][0]
    print(f"ratio FMU (one doStep) / flexarm run, CPU: {ratio:.2f}  (target <= 2)")
    print(f"final r: FMU {results['fmu_one_step']:.12f} m, flexarm {ref_r:.12f} m")


if __name__ == "__main__":
    main()
