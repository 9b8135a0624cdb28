"""Operating points count the plant's force elements once (linear/operating_point.py): the equilibrium and the
holding input of an arm resting against an elastic end stop balance the stop's k·δ, the modal damping is the
G of the flexible matrices (2ζωm per mode) but not in the undamped frequencies, and each controller says for
itself which state holds the arm (``Controller.holding_state``, zeros by default)."""

import numpy as np
import pytest
from scipy.optimize import brentq

from flexarm.analysis.frequencies import natural_frequencies
from flexarm.analysis.modal import modal_analysis
from flexarm.controllers import Controller
from flexarm.controllers.integral_state_feedback import IntegralStateFeedback
from flexarm.design.feedforward import with_feedforward
from flexarm.errors import ParameterError
from flexarm.linear.operating_point import (flexible_matrices, generalized_force, holding_controller_state,
                                            holding_input, holding_state, steady_equilibrium)
from flexarm.parameters import config_from_dict
from flexarm.plant import FlexibleArm

# no axial-force stiffening: at rest with the arm horizontal the flexible K is the bending stiffness alone
PLAIN = {"gravity_on_beam": "distributed", "axial_stiffening": False, "distributed_load": False}
K_STOP, C_STOP, R_MAX = 2e4, 50.0, 1.6


def _against_the_stop(r=1.7, theta=0.3):
    """Every axis free, elastic stops at [0.5, 1.6] m, the servo's reference at (r, θ, 0): r beyond r_max."""
    config = config_from_dict(dict(
        model=PLAIN, modes={"n": 1}, reference={"r": r, "theta": theta, "phi": 0.0},
        axes={"r": {"drive": "free", "end_stop": "elastic", "stroke": [0.5, R_MAX], "stop_stiffness": K_STOP,
                    "stop_damping": C_STOP}, "theta": "free", "phi": "free"}))
    return config, FlexibleArm.from_config(config)


def _damped(ratios, n):
    config = config_from_dict(dict(model=PLAIN, modes={"n": n}, arm={"damping_ratio": list(ratios)}))
    undamped = config_from_dict(dict(model=PLAIN, modes={"n": n}))
    return FlexibleArm.from_config(config), FlexibleArm.from_config(undamped)


def _clamped_free_root(i):
    """ε_i of cos ε cosh ε + 1 = 0 (the clamped–free beam), i = 1, 2, …"""
    return brentq(lambda e: np.cos(e) * np.cosh(e) + 1.0, (i - 0.5) * np.pi, i * np.pi)


def test_holding_input_and_equilibrium_balance_the_end_stop():
    """r = 1.7 m is 0.1 m into the upper stop: the free r axis is held by the arm's own static force plus
    k·δ = 2e4 N/m × 0.1 m = 2000 N, and at (q_eq, 0, u_hold) the simulator's equations give q̈ = 0."""
    config, plant = _against_the_stop()
    q = steady_equilibrium(plant, (1.7, 0.3, 0.0))
    qd = np.zeros(plant.dof)
    u = holding_input(plant, q, qd)
    depth = 1.7 - R_MAX
    assert u[0] + plant.forces(q, qd)[0] == pytest.approx(K_STOP * depth, rel=1e-12)
    assert u[1:] == pytest.approx(-plant.forces(q, qd)[1:3], rel=1e-12)  # the stop acts on r only
    assert generalized_force(plant, q, qd)[0] == pytest.approx(plant.forces(q, qd)[0] - K_STOP * depth, rel=1e-12)
    _, qdd = plant.state_derivative(0.0, q, qd, u)
    assert np.abs(qdd).max() < 1e-9 * max(1.0, np.abs(u).max() / plant.mass_matrix(q)[0, 0])
    # inside the stroke nothing changes: the arm's own static force alone
    q_in = steady_equilibrium(plant, (1.5, 0.3, 0.0))
    assert np.array_equal(holding_input(plant, q_in, qd), -plant.forces(q_in, qd)[:3] + 0.0)


def test_servo_holding_state_outputs_the_holding_input_against_the_stop():
    """The servo's integrators (its own ``holding_state``) give exactly u_hold, stop force included, in both
    of its forms (the controller and its LinearController ``to_linear()``)."""
    config, plant = _against_the_stop()
    servo = IntegralStateFeedback.from_config(config)
    q, qd, z = holding_state(plant, servo, (1.7, 0.3, 0.0))
    u = holding_input(plant, q, qd)
    assert u[0] > K_STOP * (1.7 - R_MAX)  # the stop's 2000 N is in it
    assert servo.output(np.inf, q, qd, z) == pytest.approx(u, rel=1e-12, abs=1e-9)
    block = servo.to_linear()
    zb = holding_controller_state(block, plant, q, u)
    assert block.output(1e9, q, qd, zb) == pytest.approx(u, rel=1e-12, abs=1e-9)
    assert zb == pytest.approx(z, rel=1e-12, abs=1e-15)
    # off the goal (a frozen point of a stability map) the block's states, like the servo's integrators, give
    # the holding input there, not zeros (whose u = D w, the position error times the gains, holds nothing)
    q_off, qd_off, z_off = holding_state(plant, block, (1.2, 0.1, 0.0))
    u_off = holding_input(plant, q_off, qd_off)
    assert block.output(1e9, q_off, qd_off, z_off) == pytest.approx(u_off, rel=1e-12, abs=1e-9)
    assert z_off == pytest.approx(holding_state(plant, servo, (1.2, 0.1, 0.0))[2], rel=1e-12)


def test_modal_damping_is_the_G_of_the_flexible_matrices():
    """n = 1 at r = 2 m at rest, arm horizontal: per direction ω² = k/m with k = EI ε₁⁴/r³ and
    m = ρA₂ r + m_p Φ₁(1)² (Φ₁(1) = 2), so G = c = 2ζ√(k m); without damping G = 0 at rest.  K is unchanged."""
    zeta, r = 0.05, 2.0
    damped, plain = _damped([zeta], 1)
    q = steady_equilibrium(damped, (r, 0.0, 0.0))
    qd = np.zeros(damped.dof)
    M, G, K = flexible_matrices(damped, q, qd)
    arm = damped.arm
    k = arm.EI * _clamped_free_root(1) ** 4 / r**3
    m = arm.m2 / arm.L2 * r + arm.mp * 2.0**2
    assert np.diag(M) == pytest.approx([m, m], rel=1e-12)
    assert np.diag(K) == pytest.approx([k, k], rel=1e-9)
    assert G == pytest.approx(np.diag([2 * zeta * np.sqrt(k * m)] * 2), rel=1e-9, abs=1e-12)
    element = damped.force_elements[0]
    flex = np.arange(3, damped.dof)
    assert G == pytest.approx(element.damping_matrix(q)[np.ix_(flex, flex)], rel=1e-12, abs=1e-15)
    M0, G0, K0 = flexible_matrices(plain, steady_equilibrium(plain, (r, 0.0, 0.0)), qd)
    assert np.abs(G0).max() == 0.0 and np.array_equal(K, K0)
    # on a steady spin, the damping adds to the gyroscopic G once: G = G_gyro + C
    spin = qd.copy()
    spin[2] = 1.5
    q_s = steady_equilibrium(damped, (r, 0.0, 0.0), spin[:3])
    _, G_s, _ = flexible_matrices(damped, q_s, spin)
    _, G_gyro, _ = flexible_matrices(damped, q_s, spin, element_damping=False)
    assert G_s - G_gyro == pytest.approx(element.damping_matrix(q_s)[np.ix_(flex, flex)], rel=1e-9, abs=1e-12)


def test_damping_leaves_the_frequencies_and_moves_the_poles():
    """ζ = (0.02, 0.05) on n = 2 at r = 1.5 m: modal_analysis and natural_frequencies report the same undamped
    ω_i as the undamped arm, and the poles of M s² + G s + K (the damped flexible matrices) are
    λ_i = −ζ_i ω_i ± i ω_i √(1 − ζ_i²)."""
    zetas = np.array([0.02, 0.05])
    damped, plain = _damped(zetas, 2)
    rigid = (1.5, 0.0, 0.0)
    omega = modal_analysis(damped, rigid).frequencies
    assert omega == pytest.approx(modal_analysis(plain, rigid).frequencies, rel=1e-12)
    assert natural_frequencies(damped, rigid) == pytest.approx(natural_frequencies(plain, rigid), rel=1e-12)
    q = steady_equilibrium(damped, rigid)
    M, G, K = flexible_matrices(damped, q, np.zeros(damped.dof))
    V = np.arange(2)  # the V direction's modal coordinates (the W block is the same at rest)
    Mv, Gv, Kv = (X[np.ix_(V, V)] for X in (M, G, K))
    S = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(Mv, Kv), -np.linalg.solve(Mv, Gv)]])
    lam = np.linalg.eigvals(S)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(lam.imag)]
    w = np.sort(omega)[::2]  # each ω_i twice (V and W)
    assert lam.real == pytest.approx(-zetas * w, rel=1e-9)
    assert lam.imag == pytest.approx(w * np.sqrt(1 - zetas**2), rel=1e-9)


class _TwoStates(Controller):
    """A controller with two states and no holding_state of its own."""

    state_names = ("a", "b")
    state_units = ("", "")

    def output(self, t, q, qd, z):
        return np.zeros(3)


def test_a_controller_without_an_override_gets_zero_holding_state():
    config, plant = _against_the_stop()
    q, qd, z = holding_state(plant, _TwoStates(), (1.7, 0.3, 0.0))
    assert z.shape == (2,) and not z.any()
    assert not holding_controller_state(_TwoStates(), plant, q, holding_input(plant, q, qd)).any()


def test_feedforward_needs_the_controllers_own_linear_form():
    """with_feedforward asks the controller (``linear_form``): a servo subclass that computes u otherwise is not
    silently replaced by the base servo's block; the servo itself gets the plant's input names."""
    config, plant = _against_the_stop()
    servo = IntegralStateFeedback.from_config(config)

    class Louder(IntegralStateFeedback):
        def output(self, t, q, qd, z):
            return 2.0 * super().output(t, q, qd, z)

    loud = Louder(servo.omega, servo.zeta, servo.ki, servo.nominal_inertia, servo.reference,
                  servo.linearization_point)

    class Efforts:
        n_axes = 3

        def describe(self):
            return {}

    with pytest.raises(ParameterError, match="linear-block form"):
        with_feedforward(loud, Efforts())
    block = with_feedforward(servo, Efforts(), input_names=("Fa", "Tb", "Tc"))
    assert block.input_names == ("Fa", "Tb", "Tc") and block.channels[9:12] == ["ff_Fa", "ff_Tb", "ff_Tc"]
