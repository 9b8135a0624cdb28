"""A goal whose static equilibrium lies outside the small-deflection model is said so before the run's other
warnings (``goal_outside_model``, flexarm.runner.goal_warnings): the sag of the arm held at rest at its goal,
under its weight and the payload's, against ``solver.max_relative_deflection``.

The sag is checked against the Euler–Bernoulli cantilever of length r (clamped at the shoulder, the axes
held) under the uniform load w = ρ A2 g cosθ and the tip load P = mp g cosθ:

    δ = w r⁴ / (8 EI) + P r³ / (3 EI)
"""

import math

import numpy as np
import pytest

from flexarm.linear.operating_point import steady_equilibrium
from flexarm.linear.statics import static_equilibrium
from flexarm.runner import build_plant, goal_warnings, run
from flexarm.scenarios import load_scenario

#: The loads of the plain cantilever: gravity along the beam (not lumped at r/2), no axial-force stiffening
#: (the report's tension of the raised arm), no eq. 37 load.
PLAIN = ["model.gravity_on_beam=distributed", "model.axial_stiffening=false", "model.distributed_load=false"]


def _cantilever_ratio(config) -> float:
    """δ/r of the Euler–Bernoulli cantilever at the goal of ``config`` (the module docstring)."""
    arm, ref = config.arm, config.reference
    r, load = float(ref.r), arm.g * math.cos(ref.theta)
    return load * (arm.rho * arm.A2 * r**4 / (8 * arm.EI) + arm.mp * r**3 / (3 * arm.EI)) / r


def test_the_soft_arm_with_gravity_is_warned_of_with_the_cantilever_sag():
    config = load_scenario("soft", ["arm.g=9.81", *PLAIN])
    exact = _cantilever_ratio(config)
    assert exact > 2 * config.solver.max_relative_deflection  # (the case: the soft beam sags ~0.28 r at r = 2 m)
    [warning] = goal_warnings(config, build_plant(config))
    assert warning.kind == "goal_outside_model"
    ratio = warning.quantities["goal_relative_deflection"]
    # n = 2 assumed modes (the soft scenario's): the Ritz solution with two clamped–free shapes misses the
    # static shapes (a quartic and a cubic, not in their span) by a few 1e-4..1e-3 of the tip deflection; the
    # error depends on how the load is distributed only (both deflections scale as g/EI, so EI = 17.04 N·m²
    # has the base arm's error), and tests/test_static_deflection.py bounds it by 2.5e-3 at n = 2
    assert ratio == pytest.approx(exact, rel=2.5e-3)
    for said in (f"is {ratio:.3g} > solver.max_relative_deflection = 0.1", "arm.EI = 17.04 N·m²",
                 "arm.g = 9.81 m/s²", "reference.r = 2 m", "the arm cannot settle at its goal"):
        assert said in warning.text


def test_the_report_model_run_says_it_first_and_sags_less_than_the_cantilever():
    # `flexarm run soft --set arm.g=9.81`, 10 ms of it: the warning is the run's first,
    # and in run.json's kinds; the report's model lumps the protruding mass at r/2 (~14 % less sag, errata C2)
    # and stiffens the raised arm by its weight's tension, so its sag lies below the cantilever's, above the limit
    config = load_scenario("soft", ["arm.g=9.81", "solver.t_end=0.01", "solver.output_step=0.005"])
    result = run(config)
    first = result.warning_records()[0]
    assert first.kind == "goal_outside_model"
    ratio = first.quantities["goal_relative_deflection"]
    plain = _cantilever_ratio(config)
    assert config.solver.max_relative_deflection < ratio < 0.9 * plain
    assert ratio > 0.5 * plain  # (the same sag, less by those two terms, not another quantity)


@pytest.mark.parametrize("name, overrides", [("base", []), ("soft", []), ("two-mass", [])])
def test_the_report_arm_and_a_gravity_free_soft_arm_are_not_warned_of(name, overrides):
    # base: the stiff beam sags 0.4 % of r at its goal; soft without gravity: no load, no sag; the two-mass
    # model has no tip
    config = load_scenario(name, overrides)
    assert goal_warnings(config, build_plant(config)) == []


def test_a_goal_the_model_does_not_follow_is_warned_of_once_and_absurd_inputs_not_at_all():
    # r beyond L2: reference_outside_model says it (the equilibrium there describes no arm)
    beyond = load_scenario("soft", ["arm.g=9.81", "reference.r=3"])
    assert beyond.reference_r_note(3.0) and goal_warnings(beyond, build_plant(beyond)) == []
    # a force that overflows (g = 1e308) or a stiffness lost in rounding (EI = 1e-300 without the stiffening
    # tension): no equilibrium, no warning and no exception (the run's own checks report what happens)
    for absurd in (["arm.g=1e308"], ["arm.g=9.81", "arm.EI=1e-300", "model.axial_stiffening=false"]):
        config = load_scenario("soft", absurd)
        assert goal_warnings(config, build_plant(config)) == []


@pytest.mark.parametrize("name, overrides", [("soft", ["arm.g=9.81"]), ("base-physical", []),
                                             ("base-case1", []), ("base", ["modes.n=4", "arm.damping_ratio=0.05"])])
def test_the_static_equilibrium_is_the_one_the_design_linearizes_at(name, overrides):
    # the unit differences of the affine flexible force against the generated Jacobians' Newton steps
    # (flexarm.design.model.goal_linearization's point), to rounding
    config = load_scenario(name, overrides)
    plant = build_plant(config)
    goal = [config.reference.r, config.reference.theta, config.reference.phi]
    expected = steady_equilibrium(plant, goal)
    assert np.max(np.abs(expected[3:])) > 1e-4  # (a sag to compare)
    np.testing.assert_allclose(static_equilibrium(plant, goal), expected, rtol=1e-12, atol=1e-15)


def test_a_stepped_arm_with_its_controller_inside_is_warned_of_as_the_run_is():
    from flexarm import SimulatedArm

    config = load_scenario("soft", ["arm.g=9.81"])
    with pytest.warns(UserWarning, match="the arm cannot settle at its goal"):
        inside = SimulatedArm(config, inputs="none")
    assert [w.kind for w in inside.warnings] == ["goal_outside_model"]
    # driven by the caller's efforts no controller is designed at the goal, which the arm is not sent to
    assert SimulatedArm(config, inputs="efforts").warnings == ()
