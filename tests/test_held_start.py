"""``controller.initial_state``: an arm started at rest at its goal with 'hold' stays there; with 'zero' (the
report's start: integrators at zero) its proportional terms move it."""

import numpy as np
import pytest

import flexarm
from flexarm.errors import ParameterError
from flexarm.linear.operating_point import steady_equilibrium
from flexarm.runner import build_controller, build_plant, initial_controller_state, initial_state, run

#: The base arm at rest at its goal r = 2 m, θ = φ = 0.5 rad (gravity on), for one second.
AT_GOAL = ["initial.r=2.0", "initial.theta=0.5", "initial.phi=0.5", "reference.theta=0.5", "reference.phi=0.5",
           "solver.t_end=1.0"]
#: θ back-drivable, so that holding the pose takes an effort against gravity (a leadscrew holds by itself).
FREE_THETA = ["axes.theta.drive=free"]


def _static_deflection(overrides) -> list[str]:
    """``initial.q1``/``q2`` at the beam's static deflection under gravity at the goal (the plant's equilibrium)."""
    plant = build_plant(flexarm.load_scenario("base", overrides))
    q = steady_equilibrium(plant, [2.0, 0.5, 0.5])
    n = (plant.dof - 3) // 2
    return [f"initial.q1=[{','.join(repr(float(v)) for v in q[3:3 + n])}]",
            f"initial.q2=[{','.join(repr(float(v)) for v in q[3 + n:])}]"]


@pytest.mark.parametrize("backend", ["compiled", "reference"])
def test_hold_is_an_equilibrium_at_the_goal(backend):
    """At its goal with the beam at its static deflection and the integrators holding, the arm is an equilibrium
    of the closed loop: every rate stays at the solver's tolerance for 1 s, and the effort is gravity's, constant."""
    overrides = AT_GOAL + FREE_THETA
    cfg = flexarm.load_scenario("base", overrides + _static_deflection(overrides)
                                + ["controller.initial_state=hold", f"solver.backend={backend}"])
    result = run(cfg)
    assert result.status == "completed"
    assert result.solver_stats["backend"] == backend
    # rtol 1e-8 on states of order 1 and a rate of order 1e-8 per step: far below the 1e-6 bound; the 'zero'
    # start reaches rates of order 1 (below)
    for column in result.columns:
        if column.endswith("_dot") and not column.startswith("z"):
            assert np.max(np.abs(result[column])) < 1e-6, column
    for axis in ("r", "theta", "phi"):
        assert np.max(np.abs(result[axis] - result[axis][0])) < 1e-8, axis
    # the held θ needs a torque against gravity (the beam and payload at θ = 0.5 rad), and it stays that torque
    T = np.asarray(result["T_c_theta"])
    assert abs(T[0]) > 1.0
    assert np.max(np.abs(T - T[0])) < 1e-6 * abs(T[0])


def test_zero_start_moves_from_the_goal():
    """The report's start (integrators at zero, proportional terms on x − linearization point): the same arm at
    rest at its goal is pushed away at t = 0 and moves by more than 0.1 rad within the second."""
    result = run(flexarm.load_scenario("base", AT_GOAL))
    assert result.status == "completed"
    assert abs(result["T_c_phi"][0]) > 1.0
    assert np.max(np.abs(result["phi"] - 0.5)) > 0.1
    assert np.max(np.abs(result["theta"] - 0.5)) > 0.1


def test_hold_gives_the_holding_effort_at_t0():
    """'hold' makes the controller's output at t = 0 the drives' holding effort; 'zero' is the controller's own."""
    cfg = flexarm.load_scenario("base", AT_GOAL + FREE_THETA + ["controller.initial_state=hold"])
    plant = build_plant(cfg)
    controller = build_controller(cfg, plant)
    q0, qd0 = initial_state(cfg, plant)
    z = initial_controller_state(cfg, plant, controller, q0, qd0)
    u0 = controller.output(0.0, q0, qd0, z)
    # free θ: the drive holds with the negated static generalized force; r is a leadscrew, φ has no gravity load
    assert u0[0] == pytest.approx(0.0, abs=1e-9)
    assert u0[2] == pytest.approx(0.0, abs=1e-9)
    assert abs(u0[1]) > 1.0
    zero = flexarm.load_scenario("base", AT_GOAL + FREE_THETA)
    np.testing.assert_array_equal(initial_controller_state(zero, plant, controller, q0, qd0),
                                  controller.initial_state())


@pytest.mark.parametrize("extra", [["servo.ki_theta=0"], ["controller.sample_time=0.001"]],
                         ids=["no-integrator", "sampled"])
def test_hold_refused_where_no_state_gives_the_effort(extra):
    """A loop without an integrator (ki = 0) or a sampled controller (its held inputs start at zero) cannot hold
    θ against gravity: one clear error naming the option, before any run."""
    cfg = flexarm.load_scenario("base", AT_GOAL + FREE_THETA + extra + ["controller.initial_state=hold"])
    with pytest.raises(ParameterError, match=r"controller\.initial_state = 'hold'"):
        run(cfg)


def test_initial_state_choice_is_checked():
    with pytest.raises(ParameterError, match=r"controller\.initial_state"):
        flexarm.load_scenario("base", ["controller.initial_state=held"])


def test_hold_refused_on_a_plant_without_drives():
    """The two-mass model (the report's Figure 19) has no drives that state a holding effort: refused by name."""
    with pytest.raises(ParameterError, match=r"controller\.initial_state = 'hold'.*two-mass"):
        run(flexarm.load_scenario("two-mass", ["controller.initial_state=hold"]))


def test_stepped_arm_starts_held_with_its_own_controller():
    """The stepping interface's own controller (inputs = 'none') starts as a run does; with held inputs (the
    caller's reference) 'hold' is refused by name rather than solved over the held inputs."""
    from flexarm.stepping.arm import SimulatedArm

    cfg = flexarm.load_scenario("base", AT_GOAL + FREE_THETA + ["controller.initial_state=hold"])
    arm = SimulatedArm(cfg, inputs="none")
    observation = arm.reset()
    plant = build_plant(cfg)
    q0, qd0 = initial_state(cfg, plant)
    controller = build_controller(cfg, plant)
    np.testing.assert_allclose(observation.inputs, controller.output(
        0.0, q0, qd0, initial_controller_state(cfg, plant, controller, q0, qd0)), rtol=1e-12, atol=1e-12)
    assert abs(observation.inputs[1]) > 1.0
    with pytest.raises(ParameterError, match=r"controller\.initial_state = 'hold' with inputs = 'reference'"):
        SimulatedArm(cfg, inputs="reference")


def test_lqg_hold_is_an_equilibrium_of_the_loop_and_the_filter():
    """The LQG (joint encoders and root strains, a Kalman filter) held at its goal as above: the controller's
    whole state (estimate and integrators) stands still at t = 0, the arm stays for 1 s, and the held state is
    the one a run started the LQG's own way ends in when it has settled (the filter's steady estimate under the
    holding torque, independent of how it is computed)."""
    overrides = AT_GOAL + FREE_THETA + ["controller.type=lqg"]
    held = flexarm.load_scenario("base", overrides + _static_deflection(overrides) + ["controller.initial_state=hold"])
    plant = build_plant(held)
    controller = build_controller(held, plant)
    q0, qd0 = initial_state(held, plant)
    z = initial_controller_state(held, plant, controller, q0, qd0)
    # ż is linear in z: zero to the rounding of terms of order max|z| ~ 0.3 times gains up to ~1e3
    assert np.max(np.abs(controller.state_derivative(0.0, q0, qd0, z))) < 1e-9
    result = run(held)
    assert result.status == "completed"
    for label in plant.coordinate_labels:
        assert np.max(np.abs(result[f"{label}_dot"])) < 1e-6, label
    assert abs(result["T_c_theta"][0]) > 1.0
    # the LQG's own start (estimate at the encoders, beam undeflected) settles to the held state within 10 s, to
    # the solver's tolerance (its slowest decay ~3 rad/s: observed 1e-5 off after 3 s, 1e-12 after 10 s)
    settled = run(flexarm.load_scenario("base", overrides + _static_deflection(overrides) + ["solver.t_end=10"]))
    assert settled.status == "completed"
    z_end = np.array([settled[name][-1] for name in controller.state_names])
    np.testing.assert_allclose(z_end, z, rtol=0, atol=1e-8 * max(1.0, float(np.max(np.abs(z)))))
    # the held state is not the zero start's: the held θ needs the integrators' torque and a biased estimate
    assert np.max(np.abs(z - controller.initial_state())) > 1e-3


def test_hold_refused_where_no_state_is_an_equilibrium():
    """Leaky integrators (ż = −z/τ + ref − y): at rest at the goal they stand still only at z = 0, which gives
    no torque against gravity, so no state both holds θ and is an equilibrium: refused by name, not started
    off-equilibrium."""
    from flexarm.design.implementation import rebuild

    cfg = flexarm.load_scenario("base", AT_GOAL + FREE_THETA + ["controller.type=lqr",
                                                                "controller.initial_state=hold"])
    plant = build_plant(cfg)
    lqr = build_controller(cfg, plant)
    nb = lqr.n_block_states
    assert not lqr.A.any()  # the LQR's block: integrators alone, which 'hold' leaves as the output gives them
    leaky = rebuild(lqr, A=-np.eye(nb) / 10.0)
    with pytest.raises(ParameterError, match=r"controller\.initial_state = 'hold': no state of the controller"):
        run(cfg, controller=leaky)
