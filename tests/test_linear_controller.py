"""The linear-block controller form: the report's servo in that form gives the same numbers, and its sampled
mechanics (hold, delay, saturation, anti-windup, quantization, seeded noise) do what they say."""

import numpy as np
import pytest

from flexarm.controllers import LinearController
from flexarm.errors import ParameterError
from flexarm.references import StepReference
from flexarm.runner import build_controller, run
from flexarm.scenarios import load_scenario
from flexarm.sensors import CoordinateSensor


@pytest.mark.parametrize("scenario", ["base", "fast", "two-mass"])
def test_servo_as_a_linear_block_gives_identical_numbers(scenario, rng):
    config = load_scenario(scenario, ["servo.proportional_on_theta=error"] if scenario == "fast" else [])
    servo = build_controller(config)
    if scenario == "two-mass":
        lin = servo.to_linear(input_names=("F1", "F2"), coordinate_labels=("x1",), coordinate_units=("m",))
        dof = 2
    else:
        lin = servo.to_linear()
        dof = 7
    for _ in range(20):
        q, qd, z = rng.normal(size=dof), rng.normal(size=dof), rng.normal(size=servo.n_states)
        t = rng.uniform(-1.0, 2.0)
        assert np.array_equal(lin.output(t, q, qd, z), servo.output(t, q, qd, z))
        assert np.array_equal(lin.state_derivative(t, q, qd, z), servo.state_derivative(t, q, qd, z))
    assert lin.state_names == servo.state_names


def test_a_run_with_the_block_form_equals_the_servo_run():
    config = load_scenario("base", ["solver.t_end=0.3", "solver.backend=reference"])
    servo = build_controller(config)
    a = run(config, controller=servo)
    b = run(config, controller=servo.to_linear())
    assert a.ok and b.ok
    for name in ("r", "theta", "phi", "q11", "q21", "z_phi", "F_c", "T_c_phi"):
        assert np.array_equal(a[name], b[name]), name


def test_step_reference_ppoly_is_exact_on_both_sides_of_the_step():
    ref = StepReference([2.0, 0.5, -0.25], initial=[1.0, 0.0, 0.0], start=0.3)
    pp = ref.to_ppoly()
    for t in (-5.0, 0.0, 0.2999999, 0.3, 0.31, 7.0, 1e3):
        assert [p(t) for p in pp] == list(ref.position(t))
        assert [p.derivative()(t) for p in pp] == [0.0, 0.0, 0.0]


def _integrator(**kw):
    """A discrete integrator of (r − ref_r) driving F_c = −k x_c, on one measured coordinate."""
    sensors = [CoordinateSensor([0], ["r"], ["m"], **kw.pop("sensor", {}))]
    T = kw.pop("sample_time", 0.1)
    return LinearController(StepReference([1.0, 0.0, 0.0]), sensors, [("r", "ref_r")], [[1.0]], [[T]],
                            [[-2.0], [0.0], [0.0]], [[0.0], [0.0], [0.0]], sample_time=T,
                            state_names=["x_int"], state_units=["m*s"], **kw)


def test_sampled_controller_holds_and_delays_its_output():
    c = _integrator()
    q = np.array([0.5, 0.0, 0.0])
    z = c.initial_state()
    assert c.state_names == ("x_int", "u_held_F_c", "u_held_T_c_theta", "u_held_T_c_phi")
    z1 = c.update(0.0, q, q * 0, z)
    # x_c <- x_c + T (r − ref) = −0.05; u = −2 x_c(before) = 0 at the first sample
    assert z1[0] == pytest.approx(-0.05) and z1[1] == 0.0
    z2 = c.update(0.1, q, q * 0, z1)
    assert z2[1] == pytest.approx(0.1) and np.array_equal(c.output(0.15, q, q, z2), z2[1:4])
    assert np.all(c.state_derivative(0.15, q, q, z2) == 0.0)
    d = _integrator(delay=1)
    zd = d.update(0.1, q, q * 0, d.update(0.0, q, q * 0, d.initial_state()))
    assert zd[1] == 0.0 and zd[4] == pytest.approx(0.1)  # computed at the second sample, applied at the third


def test_saturation_and_back_calculation_anti_windup():
    c = _integrator(u_max=[0.05, 1.0, 1.0], K_aw=[[-0.25, 0.0, 0.0]])  # C K_aw = 0.5 > 0: pulls u back
    q = np.array([0.0, 0.0, 0.0])  # error −1 m: the integrator winds towards −inf
    z = c.initial_state()
    free = _integrator()
    zf = free.initial_state()
    for k in range(50):
        z, zf = c.update(0.1 * k, q, q, z), free.update(0.1 * k, q, q, zf)
        assert abs(z[1]) <= 0.05 + 1e-15
    # with anti-windup the state stops winding up: x_c settles where the back-calculation balances the error
    assert abs(z[0]) < 0.5 * abs(zf[0])


def test_quantization_and_noise_are_applied_at_samples_and_reproducible():
    c = _integrator(sensor={"resolution": 0.01, "noise_std": 0.0}, seed=3)
    s = c.measured(0.0, np.array([0.123456, 0, 0]), np.zeros(3), sample=0)
    assert s[c.channels.index("r")] == pytest.approx(0.12)
    n = _integrator(sensor={"noise_std": 1e-3}, seed=7)
    a = n.measured(0.0, np.zeros(3), np.zeros(3), sample=5)
    b = n.measured(0.0, np.zeros(3), np.zeros(3), sample=5)
    assert np.array_equal(a, b) and a[n.channels.index("r")] != 0.0
    assert a[n.channels.index("ref_r")] == 1.0  # references are not measured: no noise


def test_continuous_controller_refuses_noise_and_quantization():
    with pytest.raises(ParameterError, match="sample_time"):
        LinearController(StepReference([1.0, 0, 0]), [CoordinateSensor([0], ["r"], ["m"], noise_std=1e-3)],
                         [("r", "ref_r")], [[0.0]], [[1.0]], [[1.0], [0], [0]], [[0.0], [0], [0]])
