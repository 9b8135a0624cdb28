"""Controllers are plug-ins on one interface: build_controller picks them by name, the report's servo is
untouched, a user's pure-Python controller still runs, and strain-rate feedback damps the in-plane modes
the report's servo leaves undamped."""

import math
import numpy as np
import pytest

from flexarm.linear.linearize import closed_loop_jacobians
from flexarm.analysis.modal import eigen_summary
from flexarm.controllers import Controller, IntegralStateFeedback, LinearController
from flexarm.design.model import design_plant, goal_linearization, goal_of
from flexarm.design.registry import names, register
from flexarm.linear.operating_point import holding_controller_state
from flexarm.design.strain_feedback import auto_gains, strain_block
from flexarm.errors import ParameterError
from flexarm.references import StepReference
from flexarm.runner import build_controller, run
from flexarm.scenarios import load_scenario


def test_build_controller_picks_each_plugin_by_name():
    assert type(build_controller(load_scenario("fast"))) is IntegralStateFeedback  # the report's, exactly
    for name in ("servo+strain", "lqr", "lqg"):
        c = build_controller(load_scenario("fast", [f"controller.type={name}"]))
        assert isinstance(c, LinearController) and c.name == name
    # anything beyond the report (a shaped reference, limits, sampling) turns the servo into its block form
    shaped = build_controller(load_scenario("fast", ["shaper.type=zv"]))
    assert isinstance(shaped, LinearController) and shaped.reference.describe()["type"] == "shaped"
    with pytest.raises(ParameterError, match=r"controller\.type = 'pid' is out of range: must be one of 'servo'"):
        load_scenario("fast", ["controller.type=pid"])


class _Hold(Controller):
    """A user's pure-Python controller: pushes r out with a constant force, nothing else."""

    def output(self, t, q, qd, z):
        return np.array([0.5, 0.0, 0.0])


def test_a_registered_pure_python_controller_runs_on_the_reference_path(monkeypatch):
    # (the registry is the process's: the plug-in is removed after the test, or later tests on this worker see
    # it among the controller types their messages list)
    from flexarm.design import registry

    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    register("hold-test", lambda config, plant, reference: _Hold())
    assert "hold-test" in names()
    res = run(load_scenario("base", ["controller.type=hold-test", "solver.t_end=0.2", "modes.n=0"]))
    assert res.ok and res.solver_stats["backend"] == "reference"
    # (m2 + mp) r̈ = 0.5 N from rest: r = 1 + ½ (0.5/(m2 + mp)) t²
    m = 0.936622 + 0.07
    assert res["r"][-1] == pytest.approx(1.0 + 0.25 / m * 0.2**2, rel=1e-6)


def test_report_servo_run_is_unchanged_by_the_new_sections():
    config = load_scenario("base", ["solver.t_end=0.3"])
    a = run(config)
    b = run(config, controller=IntegralStateFeedback.from_config(config))
    assert a.solver_stats["backend"] == b.solver_stats["backend"] == "compiled"
    for name in ("r", "theta", "phi", "q11", "q22", "F_c", "T_c_phi"):
        assert np.array_equal(a[name], b[name])


@pytest.fixture(scope="module")
def strain_design():
    config = load_scenario("fast")
    g_theta, g_phi, report = auto_gains(config)
    return config, g_theta, g_phi, report


def _flexible_modes(config, gains):
    plant = design_plant(config)
    gl = goal_linearization(plant, goal_of(config))
    block, _ = strain_block(config, plant, StepReference(goal_of(config)), gains)
    z = holding_controller_state(block, plant, gl.q, gl.u_hold)
    lin = closed_loop_jacobians(plant, block, gl.q, np.zeros(plant.dof), z, reference=goal_of(config))
    return [e for e in eigen_summary(lin.A, lin.state_names) if e["imag"] > 0 and e["dominant_state"].startswith("q1")]


def test_strain_rate_feedback_damps_the_in_plane_modes(strain_design):
    config, g_theta, g_phi, report = strain_design
    undamped = _flexible_modes(config, (0.0, 0.0))
    assert undamped and max(abs(e["zeta"]) for e in undamped) < 1e-9  # behind the leadscrew: neutral
    damped = _flexible_modes(config, (g_theta, g_phi))
    assert g_theta > 0 and min(e["zeta"] for e in damped) > 0.05
    assert report["theta"]["min_zeta_along_move"] > report["theta"]["min_zeta_without"] + 0.05


def test_strain_rate_feedback_stops_the_tip_shaking_on_the_nonlinear_arm(strain_design):
    config, g_theta, g_phi, _ = strain_design
    # held at the goal (proportional on the error, so zero integrators hold it), the beam released from a 5 mm
    # in-plane deflection: the servo leaves it ringing, the strain-rate feedback takes it out
    common = ["initial.r=2.0", "initial.theta=0.5", "initial.phi=0.5", "initial.q1=[0.0025, 0.0]", "solver.t_end=1.0",
              "servo.proportional_on_theta=error", "servo.proportional_on_phi=error",
              "solver.output_step=0.002", "solver.backend=reference"]
    servo = run(load_scenario("fast", common))
    strain = run(load_scenario("fast", common + ["controller.type=servo+strain", f"strain_feedback.gain_theta={g_theta}",
                                                 f"strain_feedback.gain_phi={g_phi}"]))
    late = servo.t >= 0.7
    assert np.ptp(servo["tip_V"][late]) > 0.8 * 2 * 0.005  # undamped: still ±5 mm
    assert np.ptp(strain["tip_V"][late]) < 0.1 * np.ptp(servo["tip_V"][late])


def test_a_damping_peak_narrower_than_the_gain_grid_is_found():
    from flexarm.design.strain_feedback import DAMPING_SHORTFALL, GRID_PER_DECADE, smallest_best_gain

    # a kink-shaped peak at g = 10^3.13 whose width (0.05 decade) is a fifth of the grid's cell: no grid
    # point reaches 99 % of it, only the refined best does
    peak, cell = 3.13, 1.0 / GRID_PER_DECADE

    def damping(g):
        return 0.3 - 2.0 * abs(math.log10(g) - peak) / cell if g > 0 else (0.0 if g == 0 else -math.inf)

    gain, zeta, best, zeta0 = smallest_best_gain(damping)
    assert best == pytest.approx(0.3, abs=1e-6) and zeta0 == 0.0
    level = (1.0 - DAMPING_SHORTFALL) * best
    assert gain > 0 and zeta >= level
    # the smallest such gain: the left flank's crossing of the level, to the bisection's resolution
    expected = peak - (0.3 - level) * cell / 2.0
    assert math.log10(gain) == pytest.approx(expected, abs=1e-6)


def test_automatic_strain_gain_on_a_one_mode_arm_is_not_zero():
    # n = 1 on `fast`: ζ_min over the move peaks at 0.29 at a kink between two grid points (g_θ ≈ 1.6e3 N·m·s);
    # the search once saw no grid point at the level and returned gain 0, leaving the modes undamped
    g_theta, _, report = auto_gains(load_scenario("fast", ["modes.n=1"]))
    assert g_theta > 0
    assert report["theta"]["min_zeta_along_move"] >= 0.98 * report["theta"]["best_min_zeta"] > 0.2


def test_the_kernel_runs_a_controller_only_in_the_linear_form_the_controller_itself_declares():
    """``Controller.linear_form``: the servo and its block form are linear; a subclass that computes u
    otherwise is not (it runs as Python code on the reference path, with its own u), one that only adds
    attributes still is."""

    class Labelled(IntegralStateFeedback):
        label = "mine"

    class Doubled(IntegralStateFeedback):
        def output(self, t, q, qd, z):
            return 2.0 * super().output(t, q, qd, z)

    config = load_scenario("base", ["solver.t_end=0.2", "modes.n=0"])
    servo = IntegralStateFeedback.from_config(config)
    assert isinstance(servo.linear_form(), LinearController) and servo.to_linear().linear_form() is not None
    assert Doubled.from_config(config).linear_form() is None and _Hold().linear_form() is None
    plain, labelled, doubled = (run(config, controller=c.from_config(config))
                                for c in (IntegralStateFeedback, Labelled, Doubled))
    assert plain.solver_stats["backend"] == labelled.solver_stats["backend"] == "compiled"
    assert np.array_equal(plain["r"], labelled["r"])
    assert doubled.solver_stats["backend"] == "reference"
    # the doubled servo's own force at t = 0: twice the report servo's (the same state, the same error)
    assert doubled["F_c"][0] == pytest.approx(2.0 * plain["F_c"][0], rel=1e-12)


def test_references_say_when_they_are_a_set_point_and_when_they_stop_moving():
    step = StepReference([2.0, 0.6, 0.0])
    sp = step.set_point()
    assert sp is not None and np.array_equal(sp[0], [2.0, 0.6, 0.0]) and sp[1] == 0.0
    late = StepReference([2.0, 0.6, 0.0], initial=[1.0, 0.0, 0.0], start=0.5)
    assert late.set_point() is None and late.constant_from() == 0.5
    shaped = build_controller(load_scenario("fast", ["shaper.type=zv"])).reference
    # a ZV-shaped step: two impulses half a period of the targeted mode apart, constant from the second on
    rest = shaped.constant_from()
    assert shaped.set_point() is None and 0.0 < rest < math.inf
    assert np.array_equal(shaped(rest), shaped(rest + 10.0)) and not np.array_equal(shaped(0.999 * rest), shaped(rest))
