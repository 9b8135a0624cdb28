"""The Kane–Ryan–Banerjee spin-up: flexarm against Exudyn's ANCF cable, side by side in one invocation.

    PYTHONPATH=src python3 benchmarks/spinup_vs_exudyn.py            # ~3-6 min on the shared 2-core machine
    PYTHONPATH=src python3 benchmarks/spinup_vs_exudyn.py --quick    # n = 2..4, no amplitude check (~1.5 min)

The problem (``examples/spinup_krb.toml``): a beam clamped on the vertical axis, L = 10 m, ρA = 1.2 kg/m,
EI = 1.4e4 N·m² (EA = 2.8e7 N for the extensible cable), no gravity, no tip mass; φ prescribed as
(Ωs/Ts)(t²/2 + (Ts/2π)²(cos(2πt/Ts) − 1)) for t ≤ Ts, then Ωs(t − Ts/2), Ωs = 6 rad/s, Ts = 15 s, over 20 s.
The measure is the peak in-plane tip deflection (flexarm's ``tip_W``; Exudyn's tip position across the
rotating axis), refined by a parabola through the three samples about the largest |value| (0.01 s grid).

Exudyn is installed for this script only: into a virtual environment under the temporary folder
(``--venv``, default ``$TMPDIR/flexarm-bench-exudyn-<version>``, made with ``--system-site-packages`` so
that it uses this interpreter's NumPy; kept for the next invocation), never into the project's environment
or extras. Exudyn's model follows its own example ``ANCFrotatingCable2D.py``: ANCF Cable2D elements, the first
node clamped (GenericJoint) to a 2-D rigid hub on a revolute joint whose angle is prescribed by a coordinate
constraint with the φ(t) above; generalized-α (Exudyn's default, spectral radius 0.9), fixed step h. Its Newton
absolute tolerance is 1e-6 (the residual's norm per coordinate, N): with the default 1e-10, below the round-off
of this stiff cable's residual, Newton fails near the rest state and the adaptive step halves the step to
2e-5 s (27 000 steps instead of 2000; 3.5 s CPU instead of 0.25 s, measured).

The reference: Exudyn with 16 elements at h = 1e-3 and 5e-4, extrapolated to h -> 0 (generalized-α is second
order: the two differ by ~1e-5 relative), checked against 32 elements at h = 1e-3. It is the geometrically exact
solution of the extensible cable. flexarm's assumed-modes model is linear in the deflection (with the
first-order centrifugal stiffening), so at large deflection it converges in n to a slightly different value:
the benchmark prints that limit (n = 6) and, without --quick, the same comparison at half the deflection
(Ωs = 3 rad/s), which says how the difference scales with the amplitude.

flexarm runs the TOML as it is (the compiled Radau IIA at rtol 1e-4, docs/performance.md "The compiled Radau"),
and beside it the compiled DOP853 at rtol 1e-8 (the spin-up's setting before the Radau); the "integration"
column is each row's peak against flexarm's own converged solution (DOP853 at rtol 1e-10), which separates
the integration error from the model's difference to the exact cable.

CPU is process CPU time (user + system); the per-call figures are medians of ``--repeat`` calls after one
untimed call (flexarm: ``flexarm.runner.run`` of the loaded configuration; Exudyn: building the model and
``mbs.SolveDynamic`` inside its script), the whole-process figures medians of ``--repeat`` fresh processes,
the two programs interleaved. The machine is shared: read the ratios.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SRC = ROOT / "src"
TOML = ROOT / "examples" / "spinup_krb.toml"
EXUDYN_VERSION = "1.13.6"

#: The whole Exudyn script a user would write for the spin-up: argv = elements, step h, Ωs, repeat.
EXUDYN_SCRIPT = r'''
import json, math, sys, time
import numpy as np
import exudyn as exu
from exudyn.utilities import (ObjectGround, Cable2D, MarkerNodeRigid, MarkerBodyRigid, GenericJoint,
                              RevoluteJoint2D, NodePointGround, MarkerNodeCoordinate, CoordinateConstraint,
                              SensorNode, InertiaCuboid)
from exudyn.beams import GenerateStraightLineANCFCable2D

elements, h, Ws, repeat = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
L, rhoA, EI, EA = 10.0, 1.2, 1.4e4, 2.8e7
Ts, t_end = 15.0, 20.0


def phi(t):
    if t < Ts:
        c = Ts / (2 * math.pi)
        return Ws / Ts * (t * t / 2 + c * c * (math.cos(t / c) - 1))
    return Ws * (t - Ts / 2)


def solve():
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddObject(ObjectGround(referencePosition=[0, 0, 0]))
    cable = Cable2D(physicsMassPerLength=rhoA, physicsBendingStiffness=EI, physicsAxialStiffness=EA,
                    useReducedOrderIntegration=0)
    nodes = GenerateStraightLineANCFCable2D(mbs, [0, 0, 0], [L, 0, 0], elements, cable)[0]
    hub = mbs.CreateRigidBody(referencePosition=[0, 0, 0], inertia=InertiaCuboid(1000, [0.1, 0.1, 0.1]),
                              create2D=True, returnDict=True)
    m_root = mbs.AddMarker(MarkerNodeRigid(nodeNumber=nodes[0]))
    m_hub = mbs.AddMarker(MarkerBodyRigid(bodyNumber=hub["bodyNumber"], localPosition=[0, 0, 0]))
    mbs.AddObject(GenericJoint(markerNumbers=[m_root, m_hub], constrainedAxes=[1, 1, 0, 0, 0, 1]))
    m_ground = mbs.AddMarker(MarkerBodyRigid(bodyNumber=ground, localPosition=[0, 0, 0]))
    mbs.AddObject(RevoluteJoint2D(markerNumbers=[m_hub, m_ground]))
    n_ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    m_zero = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
    m_angle = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=hub["nodeNumber"], coordinate=2))
    mbs.AddObject(CoordinateConstraint(markerNumbers=[m_zero, m_angle], offset=0.0,
                                       offsetUserFunction=lambda mbs, t, item, offset: phi(t)))
    s_tip = mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Position))
    s_hub = mbs.AddSensor(SensorNode(nodeNumber=hub["nodeNumber"], storeInternal=True,
                                     outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = t_end
    ss.timeIntegration.numberOfSteps = int(round(t_end / h))
    ss.timeIntegration.verboseMode = 0
    ss.timeIntegration.newton.absoluteTolerance = 1e-6
    ss.solutionSettings.writeSolutionToFile = False
    ss.solutionSettings.sensorsWritePeriod = max(h, 0.01)
    ss.linearSolverType = exu.LinearSolverType.EigenDense
    mbs.SolveDynamic(ss)
    p, q = mbs.GetSensorStoredData(s_tip), mbs.GetSensorStoredData(s_hub)
    w = -np.sin(q[:, 3]) * p[:, 1] + np.cos(q[:, 3]) * p[:, 2]  # across the rotating axis
    k = int(np.argmax(np.abs(w)))
    a, b, c = w[k - 1], w[k], w[k + 1]
    x = 0.5 * (a - c) / (a - 2 * b + c)
    return abs(b - 0.25 * (a - c) * x), p[k, 0]


cpus = []
for _ in range(max(repeat, 1)):
    c0 = time.process_time()
    peak, t_peak = solve()
    cpus.append(time.process_time() - c0)
print(json.dumps({"peak": peak, "t_peak": t_peak, "cpu": cpus}))
'''


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def exudyn_python(venv: Path) -> Path:
    """The interpreter of a throw-away virtual environment with Exudyn (made and installed on first use)."""
    python = venv / "bin" / "python"
    probe = [str(python), "-c", "import exudyn; print(exudyn.__version__)"]
    if python.exists() and subprocess.run(probe, capture_output=True, text=True).stdout.strip() == EXUDYN_VERSION:
        return python
    print(f"installing exudyn {EXUDYN_VERSION} into {venv} (for this benchmark only)", flush=True)
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    subprocess.run([str(python), "-m", "pip", "install", "-q", f"exudyn=={EXUDYN_VERSION}"], check=True)
    return python


def run_exudyn(python: Path, script: Path, elements: int, h: float, omega: float = 6.0, repeat: int = 1) -> dict:
    out = subprocess.run([str(python), "-W", "ignore", str(script), str(elements), repr(h), repr(omega),
                          str(repeat)], capture_output=True, text=True)
    if out.returncode:
        raise SystemExit(f"exudyn ({elements} elements, h = {h}) failed: {out.stderr[-1500:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def tip_peak(result) -> tuple[float, float]:
    """Largest |tip_W| refined by a parabola through the samples about it, and its time."""
    import numpy as np

    w = np.asarray(result["tip_W"])
    k = int(np.argmax(np.abs(w)))
    a, b, c = w[k - 1], w[k], w[k + 1]
    x = 0.5 * (a - c) / (a - 2 * b + c)
    return abs(b - 0.25 * (a - c) * x), float(result.t[k])


def flexarm_calls(n: int, repeat: int, overrides=()) -> dict:
    """CPU per ``flexarm.runner.run`` call (median of ``repeat`` after one untimed call) and the peak."""
    from flexarm.runner import run
    from flexarm.scenarios import load_variant

    config = load_variant(str(TOML), [f"modes.n={n}", *overrides]).config
    result = run(config)  # the first call loads (or builds) the kernel
    cpus = []
    for _ in range(repeat):
        c0 = time.process_time()
        result = run(config)
        cpus.append(time.process_time() - c0)
    peak, t_peak = tip_peak(result)
    return {"cpu": statistics.median(cpus), "peak": peak, "t_peak": t_peak, "steps": result.solver_stats["steps"],
            "backend": result.solver_stats["backend"],
            "method": f"{result.solver_stats['backend']} {result.solver_stats['method']}"}


#: The compiled DOP853 at the tolerance the spin-up ran with before the compiled Radau (rtol 1e-8).
DOP853_1E8 = ("solver.method='DOP853'", "solver.rtol=1e-8", "solver.atol=3e-11")
#: flexarm's converged solution of its own model (DOP853 at rtol 1e-10: n = 4's peak moves by < 1e-11 m from
#: rtol 1e-8 to 1e-12), against which the integration error of a row is measured.
CONVERGED = ("solver.method='DOP853'", "solver.rtol=1e-10", "solver.atol=1e-13")


def processes(python: Path, script: Path, repeat: int, tmp: str) -> dict:
    """Whole processes, interleaved: ``flexarm run`` of the TOML (no figures) and Exudyn's script (4 elements)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = str(SRC)
    commands = {
        "flexarm run examples/spinup_krb.toml --no-figures": [sys.executable, "-m", "flexarm", "run", str(TOML),
                                                               "--out", f"{tmp}/cli", "--no-figures", "--quiet"],
        "Exudyn's script, 4 elements, h = 1e-2": [str(python), "-W", "ignore", str(script), "4", "0.01", "6.0", "1"],
        "Exudyn's script, 8 elements, h = 1e-2": [str(python), "-W", "ignore", str(script), "8", "0.01", "6.0", "1"],
    }
    cpu = {k: [] for k in commands}
    for k in range(repeat + 1):
        for name, cmd in commands.items():
            c0 = _children_cpu()
            proc = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if proc.returncode:
                raise SystemExit(f"{name} failed: {proc.stderr[-1500:]}")
            if k:  # the first round warms caches (byte code, the kernel, the file system)
                cpu[name].append(_children_cpu() - c0)
    return {name: statistics.median(v) for name, v in cpu.items()}


def reference(python: Path, script: Path, omega: float) -> dict:
    """Exudyn's converged peak: 16 elements at h = 1e-3 and 5e-4, extrapolated (second order) to h -> 0."""
    coarse = run_exudyn(python, script, 16, 1e-3, omega)["peak"]
    fine = run_exudyn(python, script, 16, 5e-4, omega)["peak"]
    check = run_exudyn(python, script, 32, 1e-3, omega)["peak"]
    return {"peak": fine + (fine - coarse) / 3.0, "h_change": abs(fine - coarse) / fine,
            "mesh_change": abs(check - coarse) / coarse}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="calls and processes per figure (median)")
    ap.add_argument("--quick", action="store_true", help="n = 2..4 only, no amplitude check")
    ap.add_argument("--venv", type=Path, default=Path(tempfile.gettempdir()) / f"flexarm-bench-exudyn-{EXUDYN_VERSION}",
                    help="the throw-away virtual environment for Exudyn (default %(default)s)")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(SRC))
    sys.path.insert(1, str(HERE))
    from speed_targets import machine_line

    print(f"flexarm spin-up against Exudyn {EXUDYN_VERSION}, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M}"
          f" UTC, Python {platform.python_version()}, load average " + " ".join(f"{x:.1f}" for x in os.getloadavg()))
    print(machine_line(), flush=True)
    python = exudyn_python(args.venv)
    tmp = tempfile.mkdtemp(prefix="flexarm-spinup-")
    script = Path(tmp) / "exudyn_spinup.py"
    script.write_text(EXUDYN_SCRIPT)

    ref = reference(python, script, 6.0)
    print(f"\nreference (Exudyn, 16 elements, h = 1e-3 and 5e-4 extrapolated to h -> 0): peak |tip deflection| "
          f"{ref['peak']:.7f} m (h 1e-3 -> 5e-4 changes it by {ref['h_change']:.1e}; 32 elements by "
          f"{ref['mesh_change']:.1e})", flush=True)

    rows = []
    converged = {}
    for n in (range(2, 5) if args.quick else range(2, 7)):
        # the TOML's (the compiled Radau, rtol 1e-4), then the compiled DOP853 at the former rtol 1e-8
        for label, overrides in (("", ()), (", DOP853 rtol 1e-8", DOP853_1E8)):
            f = flexarm_calls(n, args.repeat, overrides)
            rows.append((f"flexarm n = {n} ({f['method']}, {f['steps']} steps{label})", f["cpu"], f["peak"]))
            print(f"  {rows[-1][0]}: {f['cpu'] * 1e3:.1f} ms CPU per call, peak {f['peak']:.7f} m", flush=True)
        converged[n] = flexarm_calls(n, 1, CONVERGED)["peak"]
    exu = {}
    for elements in (4, 8):
        e = run_exudyn(python, script, elements, 1e-2, 6.0, args.repeat)
        exu[elements] = statistics.median(e["cpu"])
        rows.append((f"Exudyn ANCF, {elements} elements, h = 1e-2", exu[elements], e["peak"]))
        print(f"  {rows[-1][0]}: {exu[elements] * 1e3:.1f} ms CPU per call, peak {e['peak']:.7f} m", flush=True)

    print(f"\n{'in-process call':58s} {'CPU [ms]':>9s} {'vs Exudyn 4':>12s} {'peak [m]':>11s} {'error':>9s}"
          f" {'integration':>12s}")
    for name, cpu, peak in rows:
        n = int(name.split("n = ")[1].split()[0]) if name.startswith("flexarm") else None
        integ = f"{(peak / converged[n] - 1):+12.1e}" if n is not None else ""
        print(f"{name:58s} {cpu * 1e3:9.1f} {exu[4] / cpu:11.1f}x {peak:11.7f} {(peak / ref['peak'] - 1) * 100:+8.3f}%"
              f" {integ}")
    print("(error: against Exudyn's converged cable; integration: against flexarm's own converged solution, "
          "DOP853 at rtol 1e-10)")

    print("\nwhole processes (CPU, median of fresh processes, interleaved):")
    whole = processes(python, script, args.repeat, tmp)
    for name, cpu in whole.items():
        print(f"  {name:52s} {cpu:6.2f} s")
    cli = whole["flexarm run examples/spinup_krb.toml --no-figures"]
    print(f"  flexarm's whole run against Exudyn's whole 4-element script: {whole[list(whole)[1]] / cli:.2f}x")

    if not args.quick:
        print("\nhow the difference scales with the deflection (flexarm n = 6 against Exudyn's reference):")
        for omega in (6.0, 3.0):
            r = ref if omega == 6.0 else reference(python, script, omega)
            f = flexarm_calls(6, 1, [f'axes.phi.motion={{profile="spinup", final_rate={omega}, duration=15.0}}',
                                     *CONVERGED])
            rel = f["peak"] / r["peak"] - 1
            print(f"  Ωs = {omega:g} rad/s: peak {r['peak']:.6f} m = {r['peak'] / 10.0 * 100:.2f} % of L; flexarm "
                  f"{rel * 100:+.4f} %; (difference)/(peak/L)² = {rel / (r['peak'] / 10.0) ** 2:.3f}", flush=True)
    print(f"\nload average at the end " + " ".join(f"{x:.1f}" for x in os.getloadavg()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
