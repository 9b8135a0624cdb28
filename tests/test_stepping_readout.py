"""SimulatedArm.observe()'s compiled readout (flexarm/stepping/_readout_template.py) returns what the Python
arithmetic returns, bit for bit: the encoders, rates and root strain gauges of SensorSuite's Python formulas, the
accelerometer of the sensor's own TipAccelerometer.measure, the seeded noise of observation k and the resolution,
the tip of TipKinematics.position and deflection, and q̈ and sat(u) of the compiled loop's own evaluation.

The reference is the same SensorSuite with its compiled path switched off (``compiled = False``: the Python and
NumPy evaluation it falls back to without numba or for a tip not linear in q), so every comparison is exact
(assert_array_equal): an operation reordered in the compiled code would show as a last-bit difference here.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path

import numpy as np
import pytest

import flexarm
from flexarm.scenarios import load_scenario
from flexarm.stepping import SimulatedArm
from flexarm.stepping.observation import NOISE_BLOCK

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

DT = 1e-3
#: Noise and resolution on every kind of channel.
NOISY = {"encoder_noise_r": 1e-4, "encoder_noise_theta": 1e-5, "encoder_resolution_phi": 1e-5,
         "strain_noise": 1e-7, "strain_resolution": 1e-8, "accelerometer_noise": 0.01}


@pytest.fixture(scope="module")
def base():
    return load_scenario("base", ["solver.t_end=0.2"])


@pytest.fixture(scope="module")
def arm(base):
    return SimulatedArm(base, inputs="efforts", sensors=NOISY)


def python_suite(suite):
    """The same sensors evaluated by the Python path (the compiled readout switched off)."""
    reference = copy.copy(suite)
    reference.compiled = False
    return reference


def states(dof, n, seed=0):
    """(state, q̈) pairs across the arm's range: r 0.3-1.3 m, angles within ±2 rad, modal coordinates of a few mm,
    rates and accelerations of all sizes, and the cases the accelerometer's steps branch on (q̇ = 0, q̈ = 0)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        q = np.concatenate([[rng.uniform(0.3, 1.3)], rng.uniform(-2, 2, 2), rng.normal(0, 3e-3, dof - 3)])
        qd = rng.normal(0, 10.0 ** rng.uniform(-3, 1), dof)
        qdd = rng.normal(0, 10.0 ** rng.uniform(-2, 3), dof)
        if i % 7 == 1:
            qd[:] = 0.0
        if i % 7 == 2:
            qdd[:] = 0.0
        out.append((np.concatenate([q, qd]), qdd))
    return out


def test_the_compiled_channels_and_tip_are_the_python_arithmetic(arm):
    suite = arm.sensors
    assert suite.compiled and suite.noisy and suite.quantized
    reference = python_suite(suite)
    d, m = arm.dof, len(arm.channels)
    for k, (state, qdd) in enumerate(states(d, 200)):
        q, qd = state[:d], state[d:]
        np.testing.assert_array_equal(suite.ideal(0.0, q, qd, qdd), reference.ideal(0.0, q, qd, qdd))
        np.testing.assert_array_equal(suite.ideal(0.0, q, qd), reference.ideal(0.0, q, qd))  # (no q̈: NaN)
        out = suite.readout(state, qdd, 5, 250 + k)  # (through the noise's first block boundary, 256)
        np.testing.assert_array_equal(out[:m], reference.measure(0.0, q, qd, qdd, 5, 250 + k))
        np.testing.assert_array_equal(out[m : m + 3], suite.kinematics.position(q))
        np.testing.assert_array_equal(out[m + 3 :], suite.kinematics.deflection(q))
    # the accelerometer is the sensor's own measure; the rest are the suite's formulas, to rounding the sensors'
    q, qd, qdd = state[:d], state[d:], qdd
    np.testing.assert_array_equal(suite.ideal(0.0, q, qd, qdd)[-2:], suite.accelerometer.measure(0.0, q, qd, qdd))
    np.testing.assert_allclose(suite.ideal(0.0, q, qd)[6:8], suite.gauges.measure(0.0, q, qd), rtol=1e-13)


def test_a_non_finite_state_reads_nan_without_an_error(arm):
    suite, d = arm.sensors, arm.dof
    state = np.full(2 * d, np.nan)
    out = suite.readout(state, np.zeros(d), 0, 0)
    assert np.isnan(out).all()
    state = np.concatenate([[0.5, np.inf, 0.1], np.zeros(2 * d - 3)])
    with np.errstate(all="raise"):  # (NumPy's cos of inf is evaluated without its warning)
        suite.readout(state, np.zeros(d), 0, 0)


def test_observations_are_those_of_the_python_path_and_seeded(base):
    """A rollout with the servo inside (efforts, q̈ and sat(u) from the kernel's evaluation through its address),
    observed by the compiled path and by the Python path (the suite's compiled path off, q̈ and u from
    SimulatedArm.acceleration and efforts): equal bit for bit; the same seed gives the same noise, another
    another."""
    arm = SimulatedArm(base, inputs="residual", sensors=NOISY, seed=3)
    assert arm.backend == "compiled" and arm.sensors.compiled
    compiled, python = arm.sensors, python_suite(arm.sensors)

    def rollout(seed):
        arm.reset(seed=seed)
        seen = []
        for k in range(30):
            arm.step(np.array([5.0, -0.5, 0.5]) * np.sin(k), DT)
            obs = arm.observe()
            arm.sensors = python
            slow = arm.observe()
            arm.sensors = compiled
            for name in ("sensors", "q", "qd", "z", "tip", "tip_deflection", "inputs"):
                np.testing.assert_array_equal(getattr(obs, name), getattr(slow, name), err_msg=name)
            np.testing.assert_array_equal(obs.inputs, arm.efforts())
            assert (obs.t, obs.status, obs.validity) == (slow.t, slow.status, slow.validity)
            seen.append(obs.sensors)
        return np.array(seen)

    a = rollout(3)
    np.testing.assert_array_equal(a, rollout(3))
    assert not np.array_equal(a, rollout(4))


def test_observe_after_reset_and_set_state(arm):
    """An observation after restoring a saved state is the one taken when it was saved (the noise row of its step
    included); a reset's is a new arm's."""
    first = arm.reset(seed=1)
    fresh = SimulatedArm(arm.config, inputs="efforts", sensors=NOISY, seed=1).reset()
    for _ in range(10):
        arm.step(np.array([3.0, 0.2, -0.2]), DT)
    saved, then = arm.get_state(), arm.observe()
    for _ in range(5):
        arm.step(np.array([-3.0, 0.1, 0.3]), DT)
    assert not np.array_equal(arm.observe().q, then.q)
    restored = [arm.reset(state=saved)]
    arm.step(np.array([1.0, 0.0, 0.0]), DT)
    arm.set_state(saved)
    restored.append(arm.observe())
    for obs in restored:
        for name in ("sensors", "q", "qd", "z", "tip", "tip_deflection", "inputs"):
            np.testing.assert_array_equal(getattr(obs, name), getattr(then, name), err_msg=name)
    again = arm.reset()
    for name in ("sensors", "q", "tip", "inputs"):
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name), err_msg=name)
        np.testing.assert_array_equal(getattr(first, name), getattr(fresh, name), err_msg=name)


def test_an_observations_arrays_are_its_own(arm):
    arm.reset()
    arm.step(np.array([2.0, 0.1, 0.1]), DT)
    obs = arm.observe()
    kept = {name: getattr(obs, name).copy() for name in ("sensors", "q", "qd", "z", "tip", "inputs")}
    x = arm.x
    obs.q[:] = 7.0
    obs.sensors[:] = 7.0
    for name in ("qd", "z", "tip", "inputs"):
        np.testing.assert_array_equal(getattr(obs, name), kept[name])
    np.testing.assert_array_equal(arm.x, x)  # the arm's state untouched
    np.testing.assert_array_equal(arm.observe().sensors, kept["sensors"])


def test_the_readout_calls_the_kernel_with_its_signature():
    """The readout's copy of the kernel's C signature is the kernel template's (it calls the kernel by address)."""
    root = Path(flexarm.__file__).parent
    line = re.compile(r"^KERNEL_SIGNATURE = .*$", re.M)
    ours = line.findall((root / "stepping" / "_readout_template.py").read_text(encoding="utf-8"))
    kernels = line.findall((root / "compiled" / "_kernel_template.py").read_text(encoding="utf-8"))
    assert len(ours) == 1 and ours == kernels


def test_the_noise_block_is_read_at_its_rows(arm):
    suite = arm.sensors
    k = NOISE_BLOCK + 3
    row = suite.noise(9, k)
    rng = np.random.default_rng([9, 1, 1])
    np.testing.assert_array_equal(row, rng.standard_normal((NOISE_BLOCK, len(arm.channels)))[3])
