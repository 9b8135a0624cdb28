"""Every run ends, on the compiled path too: the engine's stop criteria, failure classes, events and
sampled controllers run in the kernel's driver (flexarm.compiled.hybrid) with the reference path's checks in the
reference path's order.

The reproducers of runs that never ended run as the user typed them (full model, default limits) on the default backend,
all in one subprocess with a timeout, so that a regression fails instead of hanging; each must end with the reason
tests/test_stop_criteria.py asserts for the reference path, at the time the reference path stops (measured there once:
the times below).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cli_checks import run_in_process

import flexarm
from flexarm.events import EventAction, LinearEvent, StateEvent
from flexarm.runner import build_controller, build_plant, initial_state, run
from flexarm.scenarios import load_scenario
from flexarm.simulator import simulate

pytest.importorskip("numba")
from flexarm import compiled

SRC = str(Path(flexarm.__file__).parents[1])

#: the reproducers of runs that never ended: (scenario, overrides, the reference path's reason, the time of its stop
#: event on the reference path (s; `flexarm run ... --set solver.backend=reference`, the same checks located alike), or
#: None).
REPRODUCERS = {
    "negative-r-reference": ("base", ["reference.r=-1", "solver.t_end=3"], "r_min", 0.347506),
    "vertical-free-azimuth": ("base-g0", ["servo.ki_theta=3365", "solver.t_end=0.5"], "singular_mass_matrix",
                              0.189365),
    "soft-vertical": ("soft", ["initial.theta=4.8119", "solver.t_end=0.5"], "singular_mass_matrix", 0.0541251),
    "rigid-vertical-free-azimuth": ("base-g0", ["servo.ki_theta=3365", "solver.t_end=0.5", "modes.n=0"],
                                    "step_collapse", None),
    # a loop whose fastest eigenvalue (~1e100 rad/s) no explicit step can follow: stopped before the first step
    "huge-integral-gain": ("fast", ["servo.ki_r=1e300", "solver.t_end=0.2"], "stiff", 0.0),
    "overflowing-rate": ("base", ["initial.theta_dot=1e300"], "non_finite_state", 0.0),
    # ("infinite-mass", a payload of 1e307 kg, overflowed the servo's gains: now refused as bad input before any
    # run, tests/test_cli_misuse.py)
    "huge-azimuth-gain": ("base", ["servo.omega_phi=1e100"], "stiff", 0.0),
}

_SCRIPT = """
import json, sys
from flexarm.runner import run
from flexarm.scenarios import load_scenario
out = {}
for name, (scenario, overrides) in json.loads(sys.argv[1]).items():
    res = run(load_scenario(scenario, overrides + ["solver.max_wall_time=20"]))
    s = res.solver_stats
    # the event that stopped the run (flexarm.validity.record may append the deflection findings of the samples after it)
    event = next(e for e in reversed(res.events) if e["kind"] == s["stop_reason"])
    out[name] = {"backend": s["backend"], "status": res.status, "reason": s["stop_reason"], "message": res.message,
                 "event": event, "samples": len(res.t), "t_last": float(res.t[-1]),
                 "finite": all(bool((abs(res[c]) < float("inf")).all()) for c in res.metadata["coordinates"])}
print(json.dumps(out))
"""


def _env(tmp_path):
    # HOME kept: the kernel's machine code is cached under it (a fresh cache would compile for ~15 s)
    return dict(os.environ, PYTHONPATH=SRC, MPLBACKEND="Agg")


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    """The reproducers run on the default (compiled) backend in one process, bounded in time."""
    tmp = tmp_path_factory.mktemp("stops")
    cases = {name: [scenario, overrides] for name, (scenario, overrides, _, _) in REPRODUCERS.items()}
    proc = subprocess.run([sys.executable, "-c", _SCRIPT, json.dumps(cases)], capture_output=True, text=True,
                          env=_env(tmp), cwd=tmp, timeout=150, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.splitlines()[-1])


#: Reproducers whose tip deflection is past solver.max_relative_deflection when the model breaks down.
DIVERGING_FIRST = {"soft-vertical"}


@pytest.mark.parametrize("name", sorted(REPRODUCERS))
def test_each_reproducer_stops_on_the_compiled_path_with_the_reference_reason(reproduced, name):
    got = reproduced[name]
    _, _, reason, t_stop = REPRODUCERS[name]
    assert got["backend"] == "compiled"
    # A breakdown with the tip already beyond the small-deflection limit is the divergence it ends (the
    # same rule on both paths); the breakdown's own reason is kept.
    status = "diverged" if name in DIVERGING_FIRST else "failed"
    assert got["status"] == status and got["reason"] == reason, got["message"]
    assert got["event"]["kind"] == reason and "t = " in got["message"]
    if t_stop is not None:  # the same instant as the reference path (its message prints 6 digits)
        assert got["event"]["time"] == pytest.approx(t_stop, abs=1e-6)
    assert got["samples"] >= 1 and got["t_last"] <= got["event"]["time"] + 1e-9 and got["finite"]


def test_the_singular_flag_on_the_compiled_path_says_the_condition_number(reproduced):
    event = reproduced["vertical-free-azimuth"]["event"]
    assert event["condition"] == pytest.approx(1e7, rel=1e-6) and event["max_condition"] == 1e7
    assert event["state"][1] == pytest.approx(np.pi / 2, abs=0.1)


def test_an_overflowing_run_is_a_failure_event_with_its_outputs_on_the_compiled_path(tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.chdir(tmp_path)  # in this process (flexarm.cli.main, the console script's entry): it ends at t = 0
    proc = run_in_process(["run", "base", "--set", "initial.theta_dot=1e300", "--out", str(out), "--no-figures"])
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr
    record = json.loads((out / "run.json").read_text())
    assert record["solver"]["backend"] == "compiled" and record["solver"]["stop_reason"] == "non_finite_state"
    assert record["events"][-1]["time"] == 0.0 and record["samples"] == 1
    assert len((out / "timeseries.csv").read_text().splitlines()) == 2


def test_the_wall_clock_limit_stops_a_compiled_run_and_keeps_its_samples():
    res = run(load_scenario("base", ["solver.t_end=2000", "solver.output_step=1", "solver.max_wall_time=0.3"]))
    assert res.solver_stats["backend"] == "compiled"
    assert res.status == "failed" and res.solver_stats["stop_reason"] == "wall_time"
    assert 0.3 <= res.events[-1]["wall_time_s"] < 5
    assert 1 <= len(res.t) < 2001 and np.all(np.isfinite(res["r"]))


# ---------------------------------------------------------------------------------------------- sampled
@pytest.fixture(scope="module")
def sampled():
    """A discrete LQR with a one-sample delay, quantized and noisy encoders, on the rigid arm (n = 0)."""
    config = load_scenario("rigid", ["controller.type=lqr", "controller.sample_time=0.004", "controller.delay=1",
                                     "sensors.encoder_resolution_theta=1e-4", "sensors.encoder_noise_phi=1e-4",
                                     "solver.t_end=0.4"])
    plant = build_plant(config)
    controller = build_controller(config, plant)
    q0, qd0 = initial_state(config, plant)
    return plant, controller, q0, qd0


def test_a_sampled_controller_runs_compiled_as_on_the_reference_path(sampled):
    plant, controller, q0, qd0 = sampled
    assert controller.sample_time == 0.004 and controller.delay == 1
    assert compiled.unsupported_reason(plant, controller) is None
    kw = {"t_end": 0.4, "output_step": 0.002, "rtol": 1e-10, "atol": 1e-12}
    ref = simulate(plant, controller, q0, qd0, method="DOP853", **kw)
    res = compiled.simulate(plant, controller, q0, qd0, step_control="scipy", **kw)
    assert ref.ok and res.ok and res.solver_stats["backend"] == "compiled"
    assert res.solver_stats["controller_updates"] == ref.solver_stats["controller_updates"] == 100
    for column in ref.data:  # the same ZOH, delay, quantization and noise: equal up to the integrators' rounding
        a, b = np.asarray(ref[column], float), np.asarray(res[column], float)
        assert np.max(np.abs(a - b)) <= 1e-9 * max(np.max(np.abs(a)), 1e-12), column
    k = np.floor(res.t / 0.004 + 1e-9).astype(int)  # held inputs: constant within each sample interval
    assert all(np.ptp(res["T_c_phi"][k == j]) == 0.0 for j in np.unique(k))


# ---------------------------------------------------------------------------------------------- events
class _Brake:
    """r_dot <- r_dot/2 when r rises through 1.6 m: a jump of the state, so the integration restarts there."""

    def __init__(self, dof):
        self.dof = dof

    def __call__(self, t, x, context):
        x = x.copy()
        x[self.dof] *= 0.5
        return EventAction(state=x, data={"speed": float(x[self.dof])})


def test_linear_events_run_in_the_kernel_with_the_reference_times():
    config = load_scenario("rigid", ["solver.t_end=1.5"])
    plant, controller = build_plant(config), build_controller(config)
    q0, qd0 = initial_state(config, plant)
    n = 2 * plant.dof + controller.n_states
    w = np.zeros(n)
    w[0] = 1.0
    events = [LinearEvent("r_brake", w, 1.6, direction=1, handler=_Brake(plant.dof), min_interval=0.05),
              LinearEvent("r_mid", w, 1.3, direction=0)]
    kw = {"t_end": 1.5, "output_step": 0.01, "rtol": 1e-10, "atol": 1e-12, "events": events}
    ref = simulate(plant, controller, q0, qd0, method="DOP853", **kw)
    res = compiled.simulate(plant, controller, q0, qd0, step_control="scipy", **kw)
    assert ref.ok and res.ok
    kinds = [e["kind"] for e in ref.events]
    assert kinds[:2] == ["r_mid", "r_brake"]  # r rises through 1.3 m, then through 1.6 m (braked there)
    assert [e["kind"] for e in res.events] == kinds and res.solver_stats["restarts"] == kinds.count("r_brake")
    # right after the jump the state sits on the surface (the brake fires again at once): suppressed alike
    assert res.solver_stats["suppressed_events"] == ref.solver_stats["suppressed_events"] >= 1
    for a, b in zip(ref.events, res.events):
        assert b["time"] == pytest.approx(a["time"], abs=1e-9)
    assert np.max(np.abs(res["r"] - ref["r"])) < 1e-8


class _Custom(StateEvent):
    kind = "r_squared"

    def witness(self, t, x):
        return x[0] ** 2 - 2.0


def test_events_the_kernel_cannot_evaluate_fall_back_to_the_reference_path_with_their_name():
    config = load_scenario("rigid", ["solver.t_end=0.05"])
    plant = build_plant(config)
    controller = build_controller(config).to_linear()
    controller.events = lambda: [_Custom()]  # a controller declaring a nonlinear witness
    reason = compiled.unsupported_reason(plant, controller)
    assert reason is not None and "r_squared (_Custom)" in reason
    res = run(config, controller=controller)
    assert res.solver_stats["backend"] == "reference" and "r_squared" in res.solver_stats["fallback_reason"]
    q0, qd0 = initial_state(config, plant)
    with pytest.raises(ValueError, match="r_squared"):
        compiled.simulate(plant, build_controller(config), q0, qd0, t_end=0.05, events=[_Custom()])


def test_a_sampled_controller_reads_sensors_the_kernel_has_no_kind_for():
    """A noisy tip accelerometer (no kernel kind: it needs q̈) in a sampled controller: read at
    the instants in Python, so the run is compiled and equals the reference path's."""
    from scipy.signal import cont2discrete

    from flexarm.controllers import LinearController
    from flexarm.sensors.accelerometer import TipAccelerometer

    config = load_scenario("base", ["solver.t_end=0.05"])
    plant = build_plant(config)
    lin = build_controller(config).to_linear()
    nb, T = lin.n_block_states, 0.002
    Ad, Bd, Cd, Dd, _ = cont2discrete((lin.A, lin.B, lin.C, lin.D), T, method="zoh")
    D = np.hstack([Dd, np.zeros((3, 1))])
    D[2, -1] = -0.5  # a little azimuth torque from the tip's lateral acceleration (N·m per m/s²)
    c = LinearController(lin.reference, [*lin.sensors, TipAccelerometer(plant, noise_std=0.01)],
                         [*lin.inputs, ("accel_V", 0.0)], Ad, np.hstack([Bd, np.zeros((nb, 1))]), Cd, D,
                         sample_time=T, state_names=lin.state_names[:nb], state_units=lin.state_units[:nb],
                         axes=lin.axes, input_names=lin.input_names)
    assert compiled.unsupported_reason(plant, c) is None
    q0, qd0 = initial_state(config, plant)
    kw = {"t_end": 0.05, "output_step": 0.005, "rtol": 1e-7, "atol": 1e-9}
    ref = simulate(plant, c, q0, qd0, method="DOP853", **kw)
    res = compiled.simulate(plant, c, q0, qd0, step_control="scipy", **kw)
    assert ref.ok and res.ok and res.solver_stats["backend"] == "compiled"
    assert np.ptp(res["T_c_phi"]) > 0  # the accelerometer's noise reaches the held torque
    for column in ("r", "theta", "phi", "T_c_phi"):
        a, b = np.asarray(ref[column], float), np.asarray(res[column], float)
        assert np.max(np.abs(a - b)) <= 1e-8 * np.max(np.abs(a)), column
