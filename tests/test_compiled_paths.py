"""The compiled path (flexarm.compiled) computes what the reference NumPy/SciPy path computes.

Compiled artefacts are cached (``$FLEXARM_CACHE``), so only the first run on a machine pays the numba
compilation (n = 2: about half a minute); every test here uses n = 2 (or n = 0 in the cold-cache test).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")

from flexarm import compiled  # noqa: E402
from flexarm.controllers import ZeroInput  # noqa: E402
from flexarm.runner import build_controller, run  # noqa: E402
from flexarm.plant import FlexibleArm  # noqa: E402
from flexarm.scenarios import load_scenario  # noqa: E402
from flexarm.simulator import ClosedLoop  # noqa: E402

from conftest import locked  # noqa: E402

SRC = Path(__file__).resolve().parent.parent / "src"

#: Compiled DOP853 settings of the agreement tests and the tight reference they are held to.
FAST = ["solver.method=DOP853", "solver.rtol=1e-8", "solver.atol=1e-11"]
TIGHT = ["solver.backend=reference", "solver.method=DOP853", "solver.rtol=1e-10", "solver.atol=1e-13"]

SCENARIOS = {
    # leadscrew axes and the servo; r overshoots L2 at ~0.85 s (a geometry event)
    "base": ("base", ["solver.t_end=1.0"]),
    # back-drivable r and θ under the servo (full Lagrange rows), φ on its leadscrew
    "free-axes": ("base", ["solver.t_end=0.6", "axes.r.drive=free", "axes.theta.drive=free"]),
    # prescribed φ spin-up and a prescribed smooth θ move; r on its leadscrew
    "prescribed": ("base-g0", ["solver.t_end=0.6", "axes.phi.drive=prescribed",
                               'axes.phi.motion={profile="spinup", final_rate=3.0, duration=0.5}',
                               "axes.theta.drive=prescribed",
                               'axes.theta.motion={profile="smooth_step", end=0.3, duration=0.4}']),
}


def _max_relative_difference(res, ref, columns):
    """max over columns of max|res − ref| / max|ref| (the issue's accuracy measure)."""
    return {c: float(np.max(np.abs(res[c] - ref[c])) / max(np.max(np.abs(ref[c])), 1e-300)) for c in columns}


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_compiled_loop_agrees_with_the_tight_reference(scenario):
    name, overrides = SCENARIOS[scenario]
    ref = run(load_scenario(name, overrides + TIGHT))
    res = run(load_scenario(name, overrides + FAST))
    assert res.solver_stats["backend"] == "compiled" and ref.solver_stats["backend"] == "reference"
    assert res.status == ref.status == "completed"
    assert res.t.shape == ref.t.shape
    coordinates = res.metadata["coordinates"]
    diff = _max_relative_difference(res, ref, coordinates)  # the measure, on every coordinate
    worst = max(diff, key=diff.get)
    assert diff[worst] < 1e-6, (worst, diff[worst])
    others = _max_relative_difference(res, ref, [c for c in res.data if c != "t" and c not in coordinates])
    worst = max(others, key=others.get)  # rates, integrator states, inputs, energies, tip deflections
    assert others[worst] < 1e-5, (worst, others[worst])
    assert [e["kind"] for e in res.events] == [e["kind"] for e in ref.events]
    for a, b in zip(res.events, ref.events):
        assert a["time"] == pytest.approx(b["time"], abs=1e-6)
    assert len(res.warnings) == len(ref.warnings)
    if scenario == "base":
        assert res.warnings and res.events[0]["kind"] == "geometry_exit"


def test_compiled_rhs_equals_the_reference_rhs_for_every_drive_and_motion(rng):
    """The compiled closed-loop derivative is the reference one (rounding level) for all axis drives and
    every built-in motion profile, at random states."""
    motions = {
        "r": 'axes.r.motion={profile="polynomial", coefficients=[1.2, 0.1, -0.3, 0.05, 0.01]}',
        "theta": 'axes.theta.motion={profile="sine", amplitude=0.2, frequency=3.0, phase=0.4}',
        "phi": 'axes.phi.motion={profile="spinup", final_rate=2.0, duration=1.5}',
    }
    cases = [
        ["axes.r.drive=free", "axes.theta.drive=leadscrew", "axes.phi.drive=free"],
        ["axes.r.drive=prescribed", motions["r"], "axes.theta.drive=prescribed", motions["theta"],
         "axes.phi.drive=prescribed", motions["phi"]],
        ["axes.r.drive=leadscrew", "axes.theta.drive=prescribed",
         'axes.theta.motion={profile="smooth_step", start=0.1, end=0.6, duration=2.0}',
         "axes.phi.drive=prescribed", 'axes.phi.motion={profile="ramp", rate=0.7}'],
        ["axes.theta.lock_threshold=1e9"],  # θ leadscrew locked: its rate is zeroed
    ]
    for overrides in cases:
        config = load_scenario("base", overrides)
        plant = FlexibleArm.from_config(config)
        controller = build_controller(config)
        reference = ClosedLoop(plant, controller)
        fast = compiled.CompiledLoop(plant, controller, purpose="rhs")
        for _ in range(5):
            x = np.concatenate([[rng.uniform(0.8, 2.0), rng.uniform(-0.5, 0.8), rng.uniform(-1, 1)],
                                rng.normal(0, 3e-3, 2 * plant.n), rng.normal(0, 0.5, plant.dof),
                                rng.normal(0, 0.1, 3)])
            t = rng.uniform(0.0, 3.0)
            want = reference.derivative(t, x)
            got = fast.derivative(t, x)
            np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * np.max(np.abs(want)))


def test_scipy_solvers_over_the_compiled_rhs_match_the_reference_path():
    """backend = compiled with a SciPy method (here LSODA) steps SciPy's solver over the compiled RHS."""
    overrides = ["solver.t_end=0.5", "solver.method=LSODA", "solver.rtol=1e-7"]
    ref = run(load_scenario("base", overrides + ["solver.backend=reference"]))
    res = run(load_scenario("base", overrides + ["solver.backend=compiled"]))
    assert res.solver_stats["backend"] == "compiled-rhs" and res.solver_stats["method"] == "LSODA"
    # same solver and tolerances (rtol 1e-7): the RHS differs at rounding level, LSODA's step choices then
    # differ, so the runs agree to the solver's tolerance, not to rounding
    diff = _max_relative_difference(res, ref, res.metadata["coordinates"])
    assert max(diff.values()) < 1e-5


def test_compiled_loop_with_scipys_step_rule_takes_scipys_steps():
    """With SciPy's step-size rule the compiled DOP853 is SciPy's DOP853: same steps, same samples."""
    config = load_scenario("base", ["solver.t_end=0.5", "solver.method=DOP853", "solver.rtol=1e-8"])
    plant = FlexibleArm.from_config(config)
    controller = build_controller(config)
    from flexarm.runner import initial_state
    from flexarm.simulator import simulate

    q0, qd0 = initial_state(config, plant)
    kwargs = dict(t_end=0.5, output_step=0.05, rtol=1e-8, atol=1e-9)
    ref = simulate(plant, controller, q0, qd0, method="DOP853", **kwargs)
    res = compiled.simulate(plant, controller, q0, qd0, step_control="scipy", **kwargs)
    assert abs(res.solver_stats["steps"] - ref.solver_stats["steps"]) <= 2
    diff = _max_relative_difference(res, ref, ["r", "theta", "phi", "q11", "q12", "q21", "q22"])
    assert max(diff.values()) < 1e-8


def test_strict_geometry_stops_at_the_same_crossing():
    overrides = ["solver.t_end=1.2", "solver.strict_geometry=true", "solver.rtol=1e-8", "solver.atol=1e-11"]
    ref = run(load_scenario("base", overrides + ["solver.backend=reference", "solver.method=DOP853"]))
    res = run(load_scenario("base", overrides + ["solver.method=DOP853"]))
    assert res.solver_stats["backend"] == "compiled"
    assert res.status == ref.status == "failed" and "strict_geometry" in res.message
    assert res.events[-1]["time"] == pytest.approx(ref.events[-1]["time"], abs=1e-7)
    assert res.t[-1] == ref.t[-1] and res.t[-1] <= res.events[-1]["time"]


def test_progress_is_reported_and_changes_nothing():
    config = load_scenario("base", ["solver.t_end=0.5", "solver.method=DOP853"])
    calls = []
    with_progress = run(config, progress=lambda t, t_end: calls.append((t, t_end)))
    without = run(config)
    assert len(calls) >= 10 and calls[-1] == (0.5, 0.5)
    assert all(b[0] >= a[0] for a, b in zip(calls, calls[1:]))
    np.testing.assert_array_equal(with_progress["q12"], without["q12"])
    s = without.solver_stats
    assert s["method"] == "DOP853" and s["steps"] > 0 and s["rhs_evaluations"] > 10 * s["steps"]
    assert s["wall_time_s"] > 0


def test_inputs_the_compiled_path_cannot_handle_fall_back_with_a_reason(make_config):
    config = make_config(modes={"n": 0}, solver={"t_end": 0.2, "method": "DOP853"},
                         axes={"r": locked(1.0), "theta": locked(0.0), "phi": locked(0.0)})
    res = run(config, controller=ZeroInput())
    assert res.solver_stats["backend"] == "reference"
    assert "ZeroInput" in res.solver_stats["fallback_reason"]
    forced = run(load_scenario("rigid", ["solver.t_end=0.2", "solver.backend=reference"]))
    assert forced.solver_stats["backend"] == "reference" and "fallback_reason" not in forced.solver_stats


def test_the_kernel_is_offered_the_arms_equations_not_a_subclass_that_may_change_them():
    """The plant answers whether the kernel may compile its equations (``kernel_equations``): the arm does, a
    subclass that changes the equations in Python (the report's r-coupling variant) does not, unless its own
    class body says its equations are the generated ones unchanged."""
    from flexarm.analysis.variants import ReportRCouplingArm

    class SameEquations(FlexibleArm):
        kernel_compiles_equations = True

    class Inherits(SameEquations):  # not inherited: it may change them again
        pass

    config = load_scenario("base")
    arm = FlexibleArm.from_config(config)
    assert arm.kernel_equations is arm.eom is not None
    assert ReportRCouplingArm.from_config(config).kernel_equations is None
    assert SameEquations.from_config(config).kernel_equations is not None
    assert Inherits.from_config(config).kernel_equations is None


_COLD_WARM = """
import json, sys
import numpy as np
from flexarm.runner import run
from flexarm.scenarios import load_scenario
res = run(load_scenario("rigid", ["solver.t_end=2.0", "solver.method=DOP853"]))
print(json.dumps({"backend": res.solver_stats["backend"], "load": res.solver_stats["compile_or_load_s"],
                  "numba_imported": "numba" in sys.modules,
                  "r": res["r"].tolist(), "theta": res["theta"].tolist(), "F_c": res["F_c"].tolist()}))
"""


def test_cold_and_warm_cache_give_identical_results(tmp_path):
    """A fresh process compiles into an empty cache; the next one loads it; both runs are bit-identical."""
    env = dict(os.environ, FLEXARM_CACHE=str(tmp_path), PYTHONPATH=str(SRC))
    outs = []
    for _ in range(2):
        proc = subprocess.run([sys.executable, "-c", _COLD_WARM], env=env, capture_output=True, text=True,
                              timeout=300, check=True)
        outs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    cold, warm = outs
    assert cold["backend"] == warm["backend"] == "compiled"
    assert cold["r"] == warm["r"] and cold["theta"] == warm["theta"] and cold["F_c"] == warm["F_c"]
    records = list(tmp_path.rglob("closed_loop_*.json"))
    assert records and all(r.with_suffix(f".{name}.o").is_file() for r in records
                           for name in json.loads(r.read_text())["symbols"]), "no kernel artefacts written"
    # the model's own (its equations) and the kernel every model shares
    assert {r.name.split("_")[2] for r in records} == {"eom", "kernel"}, records
    assert warm["load"] < cold["load"]
    assert not warm["numba_imported"], "a cached kernel is loaded without importing numba"


_PARTS = """
import json, pickle, sys
from flexarm.compiled import build
from flexarm.runner import run
from flexarm.scenarios import load_scenario
if sys.argv[1] == "parent":
    run(load_scenario("base", ["solver.t_end=0.05"]))
    undamped = sorted(build.kernel_module(2)._parts)
    res = run(load_scenario("base", ["solver.t_end=0.05", "arm.damping_ratio=0.02"]))
    pickle.dump(build.artefact_files(), open(sys.argv[2], "wb"))
    print(json.dumps({"undamped": undamped, "damped": sorted(build.kernel_module(2)._parts),
                      "backend": res.solver_stats["backend"], "files": [f[0] for f in build.artefact_files()]}))
else:  # a worker with an empty cache: the parent's artefacts installed, then the damped run
    build.install_artefacts(pickle.load(open(sys.argv[2], "rb")))
    res = run(load_scenario("base", ["solver.t_end=0.05", "arm.damping_ratio=0.02"]))
    print(json.dumps({"backend": res.solver_stats["backend"], **build.kernel_stats()}))
"""


def test_structural_damping_is_a_kernel_part_loaded_only_by_the_runs_that_use_it(tmp_path):
    """The modal-damping element is compiled as a part of its own (so that its ~2 s of compilation is not in
    everybody's first run): an undamped run neither builds nor loads it, a damped one does, compiled; its
    artefacts travel with the kernel's to a sweep worker, which then compiles nothing."""
    files = tmp_path / "artefacts.pickle"
    parent = subprocess.run([sys.executable, "-c", _PARTS, "parent", str(files)], capture_output=True, text=True,
                            timeout=300, check=True, env=dict(os.environ, PYTHONPATH=str(SRC)))
    seen = json.loads(parent.stdout.strip().splitlines()[-1])
    assert seen["undamped"] == [] and seen["damped"] == ["modal_damping"]
    assert seen["backend"] == "compiled"
    assert any("+modal_damping" in name and name.endswith(".o") for name in seen["files"]), seen["files"]
    worker = subprocess.run([sys.executable, "-c", _PARTS, "worker", str(files)], capture_output=True, text=True,
                            timeout=300, check=True,
                            env=dict(os.environ, PYTHONPATH=str(SRC), FLEXARM_CACHE=str(tmp_path / "cache")))
    stats = json.loads(worker.stdout.strip().splitlines()[-1])
    # the model's artefact, the kernel every model shares and the modal-damping part: loaded, none compiled
    assert stats == {"backend": "compiled", "loaded": 3, "built": 0}, worker.stderr
