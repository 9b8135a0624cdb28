"""``solver.method`` in a stepped arm (flexarm.SimulatedArm): the method asked for is the method that steps, and a
loop too stiff for an explicit method stops at t = 0 as a whole run does, instead of crawling."""

import numpy as np
import pytest

import flexarm

STIFF = ["servo.zeta_theta=1e6"]  # a pole at ~2ζω = 4e7 rad/s (the stiffness stop's reproducer)


def _stepped(scenario, overrides, steps, dt=1e-3):
    arm = flexarm.SimulatedArm(flexarm.load_scenario(scenario, overrides), inputs="none")
    arm.reset()
    for _ in range(steps):
        arm.step(None, dt)
    return arm


def test_radau_asked_for_steps_with_radau_and_agrees_with_the_whole_run():
    arm = _stepped("fast", [*STIFF, 'solver.method="Radau"'], 10)
    assert (arm.method, arm.backend, arm.status) == ("Radau", "compiled-rhs", "running")
    config = flexarm.load_scenario("fast", [*STIFF, 'solver.method="Radau"', "solver.t_end=0.01",
                                            "solver.output_step=0.01"])
    whole = flexarm.run(config)
    assert whole.status == "completed"
    # two Radau integrations (SciPy's stepped, the kernel's whole) at the configuration's tolerances
    s = config.solver
    names = [c for c in whole.data if c not in ("t",)][: 2 * arm.dof]  # q, then q̇ (r ... q22_dot)
    x_whole = np.array([whole.data[c][-1] for c in names])
    assert names[0] == "r" and names[-1].endswith("_dot")
    assert np.allclose(arm.x[: 2 * arm.dof], x_whole, rtol=100 * s.rtol, atol=100 * s.atol)
    assert abs(arm.t - 0.01) < 1e-12


def test_an_explicit_method_on_a_stiff_loop_stops_at_t0_as_the_whole_run_does():
    arm = _stepped("fast", STIFF, 3)
    assert arm.status == "failed" and arm.t == 0.0  # the steps did nothing after the stop
    assert arm.message.startswith("stiff at t = 0 s") and "'Radau'" in arm.message
    whole = flexarm.run(flexarm.load_scenario("fast", STIFF))
    assert whole.status == "failed"
    (event,) = [e for e in whole.events if e["kind"] == "stiff"]
    # the same eigenvalue (the same closed loop at the same initial state, the same finite differences)
    assert arm.message.split("ρ = ")[1].split(" ")[0] == f"{event['fastest_rad_s']:.3g}"
    # ~2ζω for the elevation servo's pole
    rho = float(arm.message.split("ρ = ")[1].split(" ")[0])
    assert 1e7 < rho < 1e8


def test_auto_takes_radau_on_a_stiff_loop_and_dop853_bit_for_bit_otherwise():
    stiff = _stepped("fast", [*STIFF, 'solver.method="auto"'], 2)
    assert (stiff.method, stiff.status, stiff.method_choice["rule"]) == ("Radau", "running", "stiff")
    assert stiff.method_choice["stability_steps"] > 1e6 and stiff.t == pytest.approx(2e-3)
    auto = _stepped("base", ['solver.method="auto"'], 50)
    dop = _stepped("base", [], 50)
    assert (auto.method, auto.backend, auto.method_choice["rule"]) == ("DOP853", "compiled", "stepping")
    assert np.array_equal(auto.x, dop.x)  # the same integration
    assert dop.method_choice is None and dop.method == "DOP853"


def test_auto_off_the_kernel_is_dop853_as_in_flexarm_run():
    arm = _stepped("base", ['solver.method="auto"', 'solver.backend="reference"'], 2)
    assert (arm.method, arm.backend, arm.method_choice["rule"]) == ("DOP853", "reference", "not_compiled")


@pytest.mark.parametrize("overrides", [['solver.backend="reference"'], ['solver.method="Radau"']])
def test_a_vector_env_of_arms_off_the_kernel_steps_them_one_by_one_as_the_single_env(overrides):
    """Arms that the compiled kernel does not step (the reference path, SciPy's Radau) are not batched: each steps
    on its own, with the single environment's observations and rewards (it raised AttributeError before)."""
    gym = pytest.importorskip("gymnasium")
    import flexarm.envs  # noqa: F401  (registers the environments)

    config = flexarm.load_scenario("base", overrides)
    vector = gym.make_vec("flexarm/Reach-v0", num_envs=2, config=config)
    single = gym.make("flexarm/Reach-v0", config=config)
    vector.reset(seed=0)
    single.reset(seed=0)
    actions = np.array([[0.3, -0.2, 0.1], [0.0, 0.0, 0.0]])
    for _ in range(3):
        obs, rewards, terminated, truncated, _ = vector.step(actions)
        one, reward, *_ = single.step(actions[0])
    assert np.array_equal(obs[0], one) and rewards[0] == reward and not terminated.any()
    assert vector.unwrapped.envs[0].arm.run.resumable is False
    vector.close()
    single.close()
