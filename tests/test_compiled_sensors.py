"""The compiled kernel's sensor kinds compute what the sensors' own ``measure`` computes, and the controllers that
read them (``servo+strain``, ``lqg``) run on the compiled path with the reference path's answers.

n = 2 arms (the kernels the rest of the suite builds too); short runs.
"""

import numpy as np
import pytest

pytest.importorskip("numba")

from flexarm import compiled  # noqa: E402
from flexarm.controllers import LinearController  # noqa: E402
from flexarm.plant import FlexibleArm  # noqa: E402
from flexarm.runner import build_controller, initial_state, run  # noqa: E402
from flexarm.scenarios import load_scenario  # noqa: E402
from flexarm.sensors import JointEncoders, RootStrainGauges, TipAccelerometer  # noqa: E402
from flexarm.simulator import ClosedLoop, simulate  # noqa: E402

AXES = ("r", "theta", "phi")


def _gauge_controller(config, plant):
    """Servo-like joint feedback plus strain and strain-rate feedback of both planes into every input, and an
    integrator of the strain: every strain channel changes the inputs and ż at rounding-visible size."""
    servo = build_controller(config, plant)
    lin = servo.to_linear()
    half_depth = config.sensors.strain_half_depth
    sensors = [JointEncoders(), JointEncoders(rates=True), RootStrainGauges(plant.modes, half_depth),
               RootStrainGauges(plant.modes, half_depth, rates=True)]
    inputs = ([(a, f"ref_{a}") for a in AXES] + [(f"{a}_dot", f"ref_{a}_dot") for a in AXES]
              + [("strain_V", 2e-4), ("strain_W", -1e-4), ("strain_V_dot", 0.0), ("strain_W_dot", 0.0)])
    D = np.zeros((3, 10))
    D[range(3), range(3)] = -servo.kp
    D[range(3), range(3, 6)] = -servo.kd
    D[:, 6:] = [[3e3, -2e3, 40.0, 25.0], [-5e3, 4e3, 900.0, -300.0], [2e3, 6e3, -150.0, 700.0]]
    B = np.zeros((1, 10))
    B[0, 6], B[0, 9] = 1.0, -0.5
    return LinearController(lin.reference, sensors, inputs, -0.3 * np.eye(1), B, np.array([[10.0], [-20.0], [5.0]]),
                            D, state_names=("z_strain",), state_units=("s",))


@pytest.mark.parametrize("scenario", ["base", "base-case1"])
def test_strain_sensor_kinds_give_the_reference_rhs_and_inputs(scenario, rng):
    """Case 1's gauges read beam 2's modal coordinates at the same places (RootStrainGauges.first)."""
    config = load_scenario(scenario, [])
    plant = FlexibleArm.from_config(config)
    controller = _gauge_controller(config, plant)
    assert compiled.unsupported_reason(plant, controller) is None
    reference = ClosedLoop(plant, controller)
    fast = compiled.CompiledLoop(plant, controller, purpose="rhs")
    dof, nflex = plant.dof, plant.dof - 3
    states, times = [], []
    for _ in range(20):
        x = np.concatenate([[rng.uniform(0.5, 2.0), rng.uniform(-0.5, 0.8), rng.uniform(-1, 1)],
                            rng.normal(0, 3e-3, nflex), rng.normal(0, 0.5, 3), rng.normal(0, 0.3, nflex),
                            rng.normal(0, 1e-3, 1)])
        t = rng.uniform(-0.2, 0.7)
        want = reference.derivative(t, x)
        np.testing.assert_allclose(fast.derivative(t, x), want, rtol=1e-10, atol=1e-10 * np.max(np.abs(want)))
        states.append(x)
        times.append(t)
    # the inputs (the kernel's result columns) are the Python controller's, channel by channel of the bus
    U, _, _ = fast.derived(np.array(times), np.array(states))
    want = np.array([controller.output(t, x[:dof], x[dof : 2 * dof], x[2 * dof :]) for t, x in zip(times, states)])
    np.testing.assert_allclose(U, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))
    w = np.array([controller.block_inputs(controller.signals(t, x[:dof], x[dof : 2 * dof]))
                  for t, x in zip(times, states)])
    strain_part = w[:, 6:] @ controller.D[:, 6:].T
    assert np.min(np.max(np.abs(strain_part), axis=0)) > 1.0, "the strain channels must matter (N, N·m)"


def test_sensors_without_a_kernel_kind_keep_the_reference_path_with_a_reason():
    config = load_scenario("base", [])
    plant = FlexibleArm.from_config(config)
    lin = build_controller(config, plant).to_linear()
    sampled = LinearController(lin.reference, [TipAccelerometer(plant)], [("accel_V", 0.0)], np.zeros((0, 0)),
                               np.zeros((0, 1)), np.zeros((3, 0)), np.ones((3, 1)), sample_time=0.01)
    packers = compiled.packing.sensor_packers()
    with pytest.raises(compiled.packing.UnsupportedByKernel, match="TipAccelerometer has no kernel kind"):
        packers[TipAccelerometer](sampled.sensors[0], compiled.packing._layout, plant.dof)
    noisy = RootStrainGauges(plant.modes, 0.01, noise_std=1e-6)
    with pytest.raises(compiled.packing.UnsupportedByKernel, match="quantization or noise"):
        packers[RootStrainGauges](noisy, compiled.packing._layout, plant.dof)


@pytest.mark.parametrize("overrides", [
    ["controller.type=servo+strain", "strain_feedback.gain_theta=1500", "strain_feedback.gain_phi=-400"],
    ["controller.type=lqg"]], ids=["servo+strain", "lqg"])
def test_strain_controllers_run_compiled_with_the_reference_paths_answers(overrides):
    """With SciPy's step rule the compiled DOP853 takes the reference path's steps: the runs agree to rounding
    propagation; the runner picks the compiled path for them."""
    t_end = 0.3
    config = load_scenario("fast", overrides + [f"solver.t_end={t_end}", "solver.method=DOP853"])
    plant = FlexibleArm.from_config(config)
    controller = build_controller(config, plant)
    q0, qd0 = initial_state(config, plant)
    kwargs = dict(t_end=t_end, output_step=0.01, rtol=1e-8, atol=1e-10)
    ref = simulate(plant, controller, q0, qd0, method="DOP853", **kwargs)
    res = compiled.simulate(plant, controller, q0, qd0, step_control="scipy", **kwargs)
    assert res.solver_stats["backend"] == "compiled" and res.ok and ref.ok
    assert abs(res.solver_stats["steps"] - ref.solver_stats["steps"]) <= 2
    columns = list(res.metadata["coordinates"]) + ["F_c", "T_c_theta", "T_c_phi"]
    for c in columns:
        scale = max(np.max(np.abs(ref[c])), 1e-300)
        assert np.max(np.abs(res[c] - ref[c])) / scale < 1e-7, c
    assert np.ptp(ref["q11"]) > 1e-4  # the beam bends, so the gauges read something
    auto = run(config, controller=controller)
    assert auto.solver_stats["backend"] == "compiled" and "fallback_reason" not in auto.solver_stats
