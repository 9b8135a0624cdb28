"""Sampled (digital) controllers: the simulator stops exactly at t_k = k·T, updates z with q̈ from the plant under
the held inputs, and restarts; a zero-order-hold servo converges to the continuous one at order 1 in T."""

import numpy as np
import pytest
from scipy.signal import cont2discrete

from flexarm.controllers import LinearController
from flexarm.runner import build_controller, build_plant, initial_state
from flexarm.scenarios import load_scenario
from flexarm.simulator import output_grid, simulate

KW = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-12}


@pytest.fixture(scope="module")
def rigid():
    """The report's servo on the rigid arm (n = 0), as a continuous LinearController."""
    config = load_scenario("rigid", ["solver.t_end=0.5"])
    plant = build_plant(config)
    servo = build_controller(config).to_linear()
    q0, qd0 = initial_state(config, plant)
    return plant, servo, q0, qd0


def zoh(servo: LinearController, T: float, cls=LinearController) -> LinearController:
    """The servo discretized with a zero-order hold on its inputs (scipy.signal.cont2discrete)."""
    nz = servo.n_block_states
    Ad, Bd, Cd, Dd, _ = cont2discrete((servo.A, servo.B, servo.C, servo.D), T, method="zoh")
    return cls(servo.reference, servo.sensors, servo.inputs, Ad, Bd, Cd, Dd, sample_time=T,
               state_names=servo.state_names[:nz], state_units=servo.state_units[:nz], axes=servo.axes,
               input_names=servo.input_names)


class RecordingController(LinearController):
    """Records the arguments of every update (time, state, acceleration) and the inputs it then holds."""

    def update(self, t, q, qd, z, qdd=None):
        new = super().update(t, q, qd, z, qdd)
        self.calls.append((t, np.array(q), np.array(qd), np.array(z), np.array(qdd)))
        return new

    calls: list


def test_sampled_servo_converges_to_the_continuous_run_at_order_one(rigid):
    plant, servo, q0, qd0 = rigid
    continuous = simulate(plant, servo, q0, qd0, t_end=0.5, output_step=0.01, **KW)
    errors = []
    for T in (8e-3, 4e-3, 2e-3):
        res = simulate(plant, zoh(servo, T), q0, qd0, t_end=0.5, output_step=0.01, **KW)
        assert res.ok and res.solver_stats["controller_updates"] == np.ceil(0.5 / T - 1e-9)  # t_k < t_end
        errors.append(max(np.max(np.abs(res[c] - continuous[c])) for c in ("r", "theta", "phi")))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 1.8) & (ratios < 2.2)), ratios  # error ∝ T
    # at T = 2 ms the joints are within 0.5 % of the move (r moves 1 -> 2 m, theta 0 -> 0.6 rad)
    assert errors[-1] < 5e-3


def test_held_inputs_are_piecewise_constant_with_jumps_only_at_the_sample_instants(rigid):
    plant, servo, q0, qd0 = rigid
    T = 0.01
    controller = zoh(servo, T, cls=RecordingController)
    controller.calls = []
    res = simulate(plant, controller, q0, qd0, t_end=0.2, output_step=T / 4, **KW)
    assert res.ok
    np.testing.assert_array_equal(res.t, output_grid(0.2, T / 4))
    # updates exactly at t_k = k T, k = 0 … 19 (t_k < t_end), as the digital controller runs
    assert [c[0] for c in controller.calls] == [k * T for k in range(20)]
    for name in ("F_c", "T_c_theta"):
        u = res[name].reshape(-1)[:80].reshape(20, 4)  # four samples per interval [t_k, t_{k+1})
        assert np.all(u == u[:, :1]), name  # constant inside an interval; the sample at t_k shows the new value
        assert np.all(u[1:, 0] != u[:-1, 0]), name  # and it jumps at every t_k
        held = np.array([controller.saturate(controller._block_output(c[3][:controller.n_block_states], controller.block_inputs(
            controller.measured(c[0], c[1], c[2], c[4], sample=k))))[list(controller.input_names).index(name)]
            for k, c in enumerate(controller.calls)])
        np.testing.assert_array_equal(u[:, 0], held)


def test_update_sees_the_acceleration_under_the_held_inputs(rigid):
    plant, servo, q0, qd0 = rigid
    T = 0.02
    controller = zoh(servo, T, cls=RecordingController)
    controller.calls = []
    simulate(plant, controller, q0, qd0, t_end=0.1, output_step=0.02, **KW)
    nz = controller.n_block_states
    for t, q, qd, z, qdd in controller.calls[1:]:
        u_held = z[nz : nz + 3]
        _, want = plant.state_derivative(t, q, qd, u_held)
        np.testing.assert_allclose(qdd, want, rtol=1e-12, atol=1e-12)
        assert np.any(qdd != 0)


def test_geometry_events_and_output_sampling_are_unaffected_by_sampling():
    """The base run with its servo sampled at 1 ms: r still passes L2 (a warning) near the continuous time."""
    config = load_scenario("base", ["solver.t_end=1.0", "modes.n=0"])
    plant = build_plant(config)
    servo = build_controller(config).to_linear()
    q0, qd0 = initial_state(config, plant)
    continuous = simulate(plant, servo, q0, qd0, t_end=1.0, output_step=0.05, **KW)
    sampled = simulate(plant, zoh(servo, 1e-3), q0, qd0, t_end=1.0, output_step=0.05, **KW)
    assert continuous.ok and sampled.ok
    np.testing.assert_array_equal(sampled.t, continuous.t)
    exits = [[e["time"] for e in r.events if e["kind"] == "geometry_exit"] for r in (continuous, sampled)]
    assert len(exits[0]) == len(exits[1]) == 1
    assert exits[1][0] == pytest.approx(exits[0][0], abs=5e-3)
    assert sampled.warnings and "exceeded L2" in sampled.warnings[0]


def test_the_configured_servo_and_servo_strain_take_quantized_noisy_sensors_when_sampled():
    """[sensors] resolution and noise reach the implemented controller of the built-in plug-ins (the design
    block is continuous and ideal); without a sample time they are refused with the parameter named."""
    from flexarm.errors import ParameterError

    sampled = ["controller.sample_time=0.002", "sensors.encoder_resolution_theta=1e-3", "solver.t_end=0.1"]
    servo = build_controller(load_scenario("base", sampled))
    assert servo.sample_time == 0.002
    encoders = servo.sensors[0]
    assert np.allclose(encoders.resolution, [0.0, 1e-3, 0.0])
    strain = build_controller(load_scenario("fast", ["controller.type=servo+strain", "controller.sample_time=0.002",
                                                     "sensors.strain_noise=1e-7", "solver.t_end=0.1"]))
    assert [float(np.max(s.noise_std)) for s in strain.sensors][-1] == 1e-7
    with pytest.raises(ParameterError, match="sample_time"):
        build_controller(load_scenario("base", sampled[1:]))
