"""SimulatedArm.observe()'s fast path (one compiled evaluation for q̈ and the efforts, the tip once, the
accelerometer in scalar arithmetic) returns what the slow path returns, bit for bit: the same sensor channels
with the same seeded noise and quantization, the same state, tip, efforts and validity record.

The slow path is observe() as it was before the fast path (commit a91084f), kept here as the reference: q̈ from
``loop.derivative`` (SimulatedArm.acceleration), the efforts from the Python controller (SimulatedArm.efforts),
the accelerometer through TipAccelerometer.measure, the tip through TipKinematics.position/deflection.  Every
operation of the fast path is the slow path's on the same floats in the same order (the kernel's sat(u) sums
the controller's columns in the order LinearController does), so the comparison is exact (assert_array_equal):
a reordering would show as a last-bit difference here.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.scenarios import load_scenario
from flexarm.stepping import SimulatedArm

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

DT = 1e-3
#: Noise and resolution on every kind of channel (the observed sensors', not the controller's).
NOISY = {"encoder_noise_r": 1e-4, "encoder_noise_theta": 1e-5, "encoder_resolution_phi": 1e-5,
         "strain_noise": 1e-7, "strain_resolution": 1e-8, "accelerometer_noise": 0.01}


def slow_observation(arm):
    """observe() before the fast path (a91084f): a dict of its fields."""
    run, d, suite = arm.run, arm.dof, arm.sensors
    x = run.x
    q, qd, z = x[:d].copy(), x[d : 2 * d].copy(), x[2 * d :].copy()
    qdd = arm.acceleration() if suite.needs_acceleration else None
    with np.errstate(all="ignore"):
        y = suite.ideal(run.t, q, qd, None)
        if suite.accelerometer is not None:
            y[-2:] = suite.accelerometer.measure(run.t, q, qd, qdd)  # the sensor's own evaluation
        if suite.noisy:
            y = y + suite.noise_std * suite.noise(arm.seed, arm.steps)
        if suite.quantized:
            res = suite.resolution
            y = np.where(res > 0, np.round(y / np.where(res > 0, res, 1.0)) * res, y)
    V, W = arm.tip.deflection(q)
    validity = {"relative_deflection": arm._ratio(x), "max_relative_deflection": arm._largest[0],
                "at": arm._largest[1], "events": [e["kind"] for e in run.events],
                "warnings": [w.text for w in run.warns]}  # (the sentences: run.warns holds typed records)
    if arm.status != "running":
        last = run.events[-1] if run.events else {}
        validity["stop"] = {"kind": run.stop_reason, "time": float(last.get("time", run.t)), "message": arm.message}
    return {"t": float(run.t), "sensors": y, "q": q, "qd": qd, "z": z, "tip": np.asarray(arm.tip.position(q)),
            "tip_deflection": np.array([V, W]), "inputs": arm.efforts(), "status": arm.status, "validity": validity}


def assert_same(obs, slow):
    for name in ("sensors", "q", "qd", "z", "tip", "tip_deflection", "inputs"):
        np.testing.assert_array_equal(getattr(obs, name), slow[name], err_msg=name)
    assert obs.t == slow["t"] and obs.status == slow["status"]
    assert obs.validity == slow["validity"]


def rollout(arm, inputs, steps, seed=3):
    """Observe after reset and after every step (fast, then slow, then fast again: observing changes nothing)."""
    obs = arm.reset(seed=seed)
    assert_same(obs, slow_observation(arm))
    seen = []
    for k in range(steps):
        arm.step(None if inputs is None else inputs(k), DT)
        obs = arm.observe()
        assert_same(obs, slow_observation(arm))
        np.testing.assert_array_equal(arm.observe().sensors, obs.sensors)
        seen.append(obs.sensors)
    return np.array(seen)


@pytest.fixture(scope="module")
def base():
    return load_scenario("base", ["solver.t_end=0.2"])


def test_held_efforts_with_noise_observe_as_the_slow_path(base):
    arm = SimulatedArm(base, inputs="efforts", sensors=NOISY)
    assert arm.backend == "compiled" and arm.sensors.noisy and arm.sensors.quantized
    rng = np.random.default_rng(0)
    efforts = rng.uniform(-1, 1, (40, 3)) * [50.0, 5.0, 5.0]
    a = rollout(arm, lambda k: efforts[k], 40)
    b = rollout(arm, lambda k: efforts[k], 40)  # the same seed: the same noise
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, rollout(arm, lambda k: efforts[k], 40, seed=4))


def test_the_servo_inside_observes_as_the_slow_path(base):
    """The efforts of the servo (D w + C z, saturated) from the kernel are the Python controller's bits."""
    rollout(SimulatedArm(base, inputs="none", sensors=NOISY), None, 30)
    rollout(SimulatedArm(base, inputs="residual"), lambda k: np.array([5.0, -0.5, 0.5]) * np.sin(k), 30)


def test_the_python_path_and_a_stopped_arm_observe_as_the_slow_path(base):
    """Without a compiled right-hand side (the reference path) observe() takes the Python evaluations; after a stop
    (an evaluation that fails: NaN accelerations) the slow path's fallbacks."""
    ref = load_scenario("base", ["solver.t_end=0.02", "solver.output_step=0.01", "solver.backend=reference"])
    arm = SimulatedArm(ref, inputs="efforts", sensors=NOISY)
    assert arm.backend == "reference"
    rollout(arm, lambda k: np.array([2.0, 0.1, 0.1]), 5)
    arm = SimulatedArm(load_scenario("fast", ["solver.t_end=1.0"]), inputs="efforts")
    arm.reset()
    for _ in range(1000):
        arm.step(np.array([400.0, 15.0, 50.0]), DT)  # full effort, held: the arm runs out of its model
        if not arm.running:
            break
    assert not arm.running
    assert_same(arm.observe(), slow_observation(arm))
