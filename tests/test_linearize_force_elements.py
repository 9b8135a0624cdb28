"""The linearization sees the plant's force elements (structural damping, elastic end stops) through their own
linear models (``element.jacobians``): A against central differences of the nonlinear state derivative, the
clamped damped arm's eigenvalues against the closed form of modal damping, and the LQR designed on a damped arm."""

import numpy as np
import pytest
from conftest import locked

from flexarm.analysis.frequencies import natural_frequencies
from flexarm.design.lqr import lqr_design
from flexarm.design.model import design_linearization
from flexarm.elements import ElasticEndStops
from flexarm.linear.linearize import (
    closed_loop_jacobians,
    linearize_plant,
    plant_jacobians,
)
from flexarm.linear.operating_point import steady_equilibrium
from flexarm.parameters import config_from_dict
from flexarm.plant import FlexibleArm
from flexarm.runner import build_controller
from flexarm.scenarios import load_scenario
from flexarm.simulator import ClosedLoop

ZETA = [0.03, 0.08]


def _fd(plant, t, q, qd, u, h=1e-6):
    """Central differences of the plant's state derivative (q̇-rate, q̈) in x = (q, q̇); truncation O(h²),
    rounding O(ε/h) of the largest entry."""
    d = plant.dof

    def F(x):
        a, b = plant.state_derivative(t, x[:d], x[d:], u)
        return np.concatenate([a, b])

    x = np.concatenate([q, qd])
    return np.column_stack([(F(x + e) - F(x - e)) / (2 * h) for e in np.eye(2 * d) * h]), F(x)


def _check(plant, q, qd, u, t=0.3):
    lin = plant_jacobians(plant, q, qd, u, t=t)
    A, drift = _fd(plant, t, q, qd, u)
    assert np.abs(lin.A - A).max() <= 1e-7 * np.abs(lin.A).max()
    assert np.allclose(lin.drift, drift, rtol=1e-12, atol=1e-12)
    return lin


@pytest.fixture(scope="module")
def damped_arm():
    """The report's drives (leadscrew r, θ; free φ), n = 2, per-mode ζ = (0.03, 0.08)."""
    return FlexibleArm.from_config(config_from_dict({"arm": {"damping_ratio": ZETA}}))


def test_damped_arm_at_rest_and_moving_matches_central_differences(damped_arm, rng):
    plant = damped_arm
    d = plant.dof
    q = steady_equilibrium(plant, np.array([1.5, 0.3, 0.2]))
    lin = _check(plant, q, np.zeros(d), np.array([1.0, 2.0, 0.5]))
    # the damping is there: ∂q̈_f/∂q̇_f is −M⁻¹C, not zero (it was left out before)
    assert np.abs(lin.A[d + 3 :, d + 3 :]).max() > 1.0
    # a moving point: the modes' rates make ∂C/∂r · q̇_f enter ∂q̈/∂r
    q = np.concatenate([[1.4, -0.2, 0.4], rng.normal(0, 0.02, d - 3)])
    qd = rng.normal(0, 0.6, d)
    _check(plant, q, qd, rng.normal(0, 4.0, 3))


def test_damped_closed_loop_matches_central_differences(rng):
    """The servo's closed loop on the damped arm, at a moving point: the damping is in the loop's A."""
    config = config_from_dict({"arm": {"damping_ratio": ZETA}})
    plant = FlexibleArm.from_config(config)
    controller = build_controller(config)
    loop = ClosedLoop(plant, controller)
    d = plant.dof
    x = np.concatenate([[1.4, -0.2, 0.4], rng.normal(0, 0.02, d - 3), rng.normal(0, 0.6, d), rng.normal(0, 0.2, 3)])
    lin = closed_loop_jacobians(plant, controller, x[:d], x[d : 2 * d], x[2 * d :], t=0.4, leadscrew="auto")
    h = 1e-6
    A = np.column_stack([(loop.derivative(0.4, x + e) - loop.derivative(0.4, x - e)) / (2 * h)
                         for e in np.eye(x.size) * h])
    assert np.abs(lin.A - A).max() <= 1e-7 * np.abs(lin.A).max()
    assert np.allclose(lin.drift, loop.derivative(0.4, x), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("r_drive, u_r", [("leadscrew", 3.0), ("free", 0.0)])
def test_engaged_elastic_end_stop_matches_central_differences(make_config, rng, r_drive, u_r):
    """r 2 cm into the upper stop and moving into it: the spring-damper acts on a free r through its Lagrange row,
    on a turning leadscrew r through the screw's mobility 1/(m2 + mp)."""
    plant = FlexibleArm.from_config(make_config(axes={"r": {"drive": r_drive}}))
    stops = ElasticEndStops(plant.dof, 0.5, 1.5, stiffness=2.0e4, damping=150.0)
    plant.force_elements.append(stops)
    d = plant.dof
    q = np.concatenate([[1.52, 0.2, 0.1], rng.normal(0, 0.01, d - 3)])
    qd = np.concatenate([[0.1], rng.normal(0, 0.3, d - 1)])
    u = np.array([u_r, 2.0, 0.5])
    assert stops.stop_force(q, qd) < 0.0  # engaged, pushing r back
    lin = _check(plant, q, qd, u)
    plant.force_elements.remove(stops)
    bare = plant_jacobians(plant, q, qd, u, t=0.3)
    if r_drive == "leadscrew":  # r̈ = (F_c + F)/(m2 + mp): the stop's −k and −c divided by the nut's mass
        m = plant.arm.m2 + plant.arm.mp
        assert lin.A[d, 0] - bare.A[d, 0] == pytest.approx(-2.0e4 / m, rel=1e-12)
        assert lin.A[d, d] - bare.A[d, d] == pytest.approx(-150.0 / m, rel=1e-12)
    assert lin.drift[d] - bare.drift[d] < -100.0  # the stop's ~ −420 N is in the drift too


def test_clamped_damped_modes_decay_with_the_configured_zeta(make_config):
    """Axes clamped: modal damping is classical, so each flexible mode's eigenvalues are
    λ = −ζ_i ω_i ± i ω_i √(1 − ζ_i²): |λ| the undamped natural frequency, −Re λ/|λ| its ζ_i."""
    r = 1.6
    config = make_config(arm={"g": 0.0, "damping_ratio": ZETA},
                         axes={"r": locked(r), "theta": locked(0.0), "phi": locked(0.3)})
    plant = FlexibleArm.from_config(config)
    q = np.zeros(plant.dof)
    q[:3] = (r, 0.0, 0.3)
    lam = np.linalg.eigvals(linearize_plant(plant, q, np.zeros(plant.dof)).A)
    lam = lam[lam.imag > 1e-6]
    lam = lam[np.argsort(np.abs(lam))]
    omega = np.sort(natural_frequencies(plant, (r, 0.0, 0.3)))  # V and W modes: each frequency twice
    assert np.abs(lam) == pytest.approx(omega, rel=1e-9)
    zeta = -lam.real / np.abs(lam)
    expected = [ZETA[i // 2] for i in range(4)]  # modes 1, 1, 2, 2 (V and W alike)
    assert zeta == pytest.approx(expected, rel=1e-9)


def test_lqr_on_a_damped_design_arm_sees_the_damping():
    """``arm.damping_ratio`` now reaches the design model: its A has −M⁻¹C, and the LQR gains differ from the
    undamped arm's."""
    undamped = load_scenario("fast", ["controller.type=lqr"])
    damped = load_scenario("fast", ["controller.type=lqr", "arm.damping_ratio=0.05"])
    l0, l1 = design_linearization(undamped), design_linearization(damped)
    d = l0.plant.dof
    assert np.array_equal(l0.A[:, :d], l1.A[:, :d]) and np.array_equal(l0.B, l1.B)
    C = next(iter(l1.plant.force_elements)).damping_matrix(l1.q)
    Minv = np.linalg.inv(l1.plant.mass_matrix(l1.q)[np.ix_(l1.plant.free_coordinates, l1.plant.free_coordinates)])
    F = l1.plant.free_coordinates
    dA = (l1.A - l0.A)[d:, d:]
    assert dA[np.ix_(F, F)] == pytest.approx(-Minv @ C[np.ix_(F, F)], rel=1e-9, abs=1e-9 * np.abs(dA).max())
    K0 = lqr_design(undamped, linearization=l0).K
    K1 = lqr_design(damped, linearization=l1).K
    assert np.abs(K1 - K0).max() > 1e-3 * np.abs(K0).max()
