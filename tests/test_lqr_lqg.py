"""LQR and LQG on flexarm's exact linearization at the goal: the gains are python-control's, the closed-loop
poles of the implemented controller are where the design put them (LQG: regulator ∪ estimator, the separation
principle), the Kalman estimate converges on the nonlinear arm, and encoders alone cannot see the in-plane
modes."""

import control
import numpy as np
import pytest

from flexarm.linear.linearize import closed_loop_jacobians, tip_output_matrix
from flexarm.design.lqg import kalman_design
from flexarm.design.lqr import lqr_design
from flexarm.design.model import design_plant, goal_linearization, goal_of
from flexarm.linear.operating_point import holding_controller_state
from flexarm.errors import ParameterError
from flexarm.runner import build_controller, run
from flexarm.scenarios import load_scenario


@pytest.fixture(scope="module")
def fast():
    config = load_scenario("fast")
    plant = design_plant(config)
    return config, plant, goal_linearization(plant, goal_of(config))


def _sorted(poles):
    poles = np.asarray(poles, dtype=complex)
    return poles[np.lexsort((poles.imag, poles.real))]


def test_lqr_gains_are_python_controls_on_the_goal_linearization(fast):
    config, plant, gl = fast
    design = lqr_design(config)
    dof = plant.dof
    # the augmented system and Bryson weights written out here: joints 0.05 m/rad, integrals 0.01, tip 2 mm,
    # efforts 20 N and 20 N·m (the documented defaults)
    S = np.hstack([np.eye(3), np.zeros((3, 2 * dof - 3))])
    A = np.block([[gl.A, np.zeros((2 * dof, 3))], [-S, np.zeros((3, 3))]])
    B = np.vstack([gl.B, np.zeros((3, 3))])
    Q = np.zeros((2 * dof + 3, 2 * dof + 3))
    Q[:3, :3] = np.eye(3) / 0.05**2
    Ct = tip_output_matrix(plant)[:, :dof]
    Q[:dof, :dof] += Ct.T @ Ct / 0.002**2
    Q[2 * dof :, 2 * dof :] = np.eye(3) / 0.01**2
    R = np.eye(3) / 20.0**2
    K, _, E = control.lqr(A, B, Q, R)
    assert np.allclose(design.K, K, rtol=1e-10, atol=1e-9 * np.abs(K).max())
    assert np.allclose(_sorted(design.poles), _sorted(E), rtol=1e-9)
    assert np.max(design.poles.real) < 0


def _implemented_closed_loop(kind, plant, gl):
    """(config, the closed loop of the built controller linearized exactly at the goal)."""
    cfg = load_scenario("fast", [f"controller.type={kind}"])
    controller = build_controller(cfg, plant)
    z = holding_controller_state(controller, plant, gl.q, gl.u_hold)
    return cfg, closed_loop_jacobians(plant, controller, gl.q, np.zeros(plant.dof), z, reference=goal_of(cfg))


def test_closed_loop_poles_of_the_implemented_lqr_are_the_designs(fast):
    config, plant, gl = fast
    cfg, lin = _implemented_closed_loop("lqr", plant, gl)
    assert lin.exact
    design = lqr_design(cfg)
    assert np.allclose(_sorted(np.linalg.eigvals(lin.A)), _sorted(design.poles), rtol=1e-8, atol=1e-8)


def test_lqg_closed_loop_is_regulator_and_estimator_poles(fast):
    config, plant, gl = fast
    cfg, lin = _implemented_closed_loop("lqg", plant, gl)
    expected = np.concatenate([lqr_design(cfg).poles, kalman_design(cfg).poles])
    got = _sorted(np.linalg.eigvals(lin.A))
    scale = np.abs(expected).max()
    assert np.max(np.abs(got - _sorted(expected))) < 1e-7 * scale
    assert np.max(got.real) < 0


def test_discrete_lqr_converges_to_the_continuous_one(fast):
    config = fast[0]
    K = lqr_design(config).K
    # the fastest design pole is ~600 rad/s, so T must be well below 1/600 s for the sampled design to approach it
    errors = [np.abs(lqr_design(config, sample_time=T).K - K).max() / np.abs(K).max() for T in (2e-4, 1e-4, 5e-5)]
    assert errors[0] > errors[1] > errors[2] and errors[2] < 0.02
    assert errors[1] / errors[2] == pytest.approx(2.0, rel=0.1)  # first order in T


def test_kalman_estimate_error_decays_on_the_nonlinear_arm():
    # held at the goal with the beam deflected (3 mm, 2 mm modal); the filter assumes it undeflected
    cfg = load_scenario("fast", ["controller.type=lqg", "initial.r=2.0", "initial.theta=0.5", "initial.phi=0.5",
                                 "initial.q1=[0.003, 0.0]", "initial.q2=[0.002, 0.0]", "solver.t_end=0.6",
                                 "solver.output_step=0.002", "solver.backend=reference"])
    res = run(cfg)
    assert res.ok
    err = np.hypot(res["xhat_q11"] - res["q11"], res["xhat_q21"] - res["q21"])
    assert err[0] == pytest.approx(np.hypot(0.003, 0.002), rel=1e-9)
    window = res.t >= 0.4
    assert np.max(err[window]) < 0.05 * err[0]
    # the rigid estimates too: within 1e-4 of the encoders' truth
    assert np.max(np.abs(res["xhat_theta"][window] + 0.5 - res["theta"][window])) < 1e-4


def test_encoders_alone_cannot_see_the_in_plane_modes():
    cfg = load_scenario("fast", ["controller.type=lqg", "lqg.sensors=encoders"])
    with pytest.raises(ParameterError, match=r"unobservable.*37\.72 rad/s \(6\.004 Hz, q11.*243\.3 rad/s \(38\.72 Hz, q12.*"
                                             r"encoders\+strain"):
        build_controller(cfg)
    # with the strain gauges every mode is observable
    assert all(m["verdict"] == "observable" for m in kalman_design(load_scenario("fast")).modes)


@pytest.mark.parametrize("setting, said", [
    ("lqr.tip_scale=1e-300", "lqr.tip_scale = 1e-300 is out of range: its weight 1/tip_scale² = inf must be finite"),
    ("lqr.effort_scale_F_c=1e300", "lqr.effort_scale_F_c = 1e+300 is out of range: its weight 1/effort_scale_F_c² = 0 "
                                   "must be finite and > 0"),
])
def test_a_bryson_scale_whose_weight_is_not_usable_is_refused_by_name(capsys, setting, said):
    # in range (> 0) but 1/scale² not usable: 1e-300 was a ZeroDivisionError traceback, 1e300 an OverflowError
    from cli_checks import one_line_error
    from flexarm.cli import main

    one_line_error(capsys, main(["config", "fast", "--set", "controller.type=lqr", "--set", setting]), said)


def test_a_huge_bryson_scale_weighs_nothing_as_inf_does():
    # lqr.tip_scale = 1e300: 1/scale² underflows to 0 in float64, the weight of "not penalized" (inf)
    import dataclasses

    from flexarm.design.lqr import lqr_weights
    from flexarm.runner import build_plant

    config = load_scenario("fast", ["controller.type=lqr"])
    plant = build_plant(config)
    huge = lqr_weights(plant, dataclasses.replace(config.lqr, tip_scale=1e300))
    none = lqr_weights(plant, dataclasses.replace(config.lqr, tip_scale=float("inf")))
    assert all(np.array_equal(a, b) for a, b in zip(huge, none))


@pytest.mark.parametrize("setting, said", [
    ("lqg.disturbance_F_c=1e300", "lqg.disturbance_F_c = 1e+300 is out of range: its spectral density "
                                  "lqg.disturbance_F_c² = inf must be finite"),
    ("lqg.encoder_intensity_r=1e-300", "lqg.encoder_intensity_r = 1e-300 is out of range: its spectral density "
                                       "lqg.encoder_intensity_r² = 0 must be finite and > 0"),
    ("lqg.strain_intensity=1e300", "lqg.strain_intensity = 1e+300 is out of range"),
])
def test_a_kalman_intensity_whose_density_is_not_usable_is_refused_by_name(capsys, setting, said):
    # in range (> 0) but its square not usable: 1e300 was an OverflowError traceback (Python's square), a
    # measurement's 1e-300 numpy's "SVD did not converge" (RN singular)
    from cli_checks import one_line_error
    from flexarm.cli import main

    one_line_error(capsys, main(["config", "fast", "--set", "controller.type=lqg", "--set", setting]), said)


@pytest.mark.parametrize("controller", ["lqr", "lqg"])
def test_a_sample_time_whose_held_model_overflows_is_refused_by_name(capsys, controller):
    # controller.sample_time = 1e50 s: e^(A T) beyond a double, scipy's "array must not contain infs or NaNs"
    # traceback from the Riccati solve
    from cli_checks import one_line_error
    from flexarm.cli import main

    one_line_error(capsys, main(["config", "fast", "--set", f"controller.type={controller}", "--set",
                                 "controller.sample_time=1e50"]),
                   "controller.sample_time = 1e+50 s is out of range: the arm's linear model held over one sample")


def test_the_strain_feedback_search_passes_over_gains_whose_loop_overflows_and_refuses_a_goal_at_r_0():
    # sensors.strain_half_depth = 1e300: a candidate's loop with infinities was numpy's "Array must not contain
    # infs or NaNs" traceback (the run now fails as stiff, exit 3, saying why); reference.r = 1e-300 from r = 1
    # puts a path point at r = 0.0 exactly: "0.0 cannot be raised to a negative power" (ZeroDivisionError)
    import math

    from flexarm.design.model import goal_linearization
    from flexarm.design.strain_feedback import _min_damping
    from flexarm.errors import ParameterError
    from flexarm.runner import build_plant

    assert _min_damping(np.array([[0.0, np.inf], [-1.0, 0.0]])) == -math.inf
    assert _min_damping(np.array([[0.0, 1.0], [-1.0, -1.0]])) == pytest.approx(0.5)  # ζ of s² + s + 1
    with pytest.raises(ParameterError, match="the arm held at its goal r = 0 m"):
        goal_linearization(build_plant(load_scenario("base")), (0.0, 0.5, 0.5))


def test_a_strain_gain_whose_loop_overflows_is_no_candidate_and_says_no_warning():
    # sensors.strain_half_depth = 1e300: the search's loops at large gains overflow; each was a RuntimeWarning
    # ("overflow encountered in matmul") printed before the run's own message
    import math
    import warnings

    from flexarm.design.strain_feedback import _min_damping, move_loops

    loops = move_loops(load_scenario("base", ["controller.type=servo+strain", "sensors.strain_half_depth=1e300"]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        A = loops[0].state_matrix((1e10, 1e10))
    assert not np.isfinite(A).all() and _min_damping(A) == -math.inf
