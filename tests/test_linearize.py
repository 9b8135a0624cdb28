"""Exact linearization: against central finite differences of the nonlinear model for every axis drive,
against the clamped arm's natural frequencies, and against the servo design's characteristic polynomials."""

import numpy as np
import pytest

from flexarm.analysis.frequencies import natural_frequencies
from flexarm.linear.linearize import (closed_loop_jacobians, linearize_closed_loop, linearize_plant,
                                        plant_jacobians)
from flexarm.analysis.static import static_deflection
from flexarm.plant import FlexibleArm
from flexarm.runner import build_controller
from flexarm.simulator import ClosedLoop

from conftest import locked

DRIVES = {
    "report (leadscrew r, theta; free phi)": {},
    "all free": {"r": {"drive": "free"}, "theta": {"drive": "free"}},
    "prescribed r, leadscrew phi": {"r": {"drive": "prescribed", "motion": {"profile": "sine", "amplitude": 0.2,
                                                                          "frequency": 0.5, "offset": 1.4}},
                                    "theta": {"drive": "free"}, "phi": {"drive": "leadscrew"}},
}


def _random_point(plant, rng):
    q = np.concatenate([[rng.uniform(1.1, 1.9), rng.uniform(-0.6, 0.6), rng.uniform(-1, 1)],
                        rng.normal(0, 0.02, 2 * plant.n)])
    qd = rng.normal(0, 0.6, plant.dof)
    u = rng.normal(0, 4.0, 3)
    return q, qd, u


def _fd_plant(plant, t, q, qd, u, h=1e-6):
    d = plant.dof

    def F(x, uu):
        a, b = plant.state_derivative(t, x[:d], x[d:], uu)
        return np.concatenate([a, b])

    x = np.concatenate([q, qd])
    A = np.column_stack([(F(x + e, u) - F(x - e, u)) / (2 * h) for e in np.eye(2 * d) * h])
    hu = 1e-3  # the accelerations are affine in u (away from a lock): a larger step only cuts round-off
    B = np.column_stack([(F(x, u + e) - F(x, u - e)) / (2 * hu) for e in np.eye(3) * hu])
    return A, B, F(x, u)


@pytest.mark.parametrize("drives", list(DRIVES))
def test_plant_jacobians_match_central_differences(make_config, rng, drives):
    plant = FlexibleArm.from_config(make_config(axes=DRIVES[drives]))
    for _ in range(2):
        q, qd, u = _random_point(plant, rng)
        lin = plant_jacobians(plant, q, qd, u, t=0.7)
        A, B, drift = _fd_plant(plant, 0.7, q, qd, u)
        scale = np.abs(lin.A).max()
        assert np.abs(lin.A - A).max() <= 1e-7 * scale
        assert np.abs(lin.B - B).max() <= 1e-7 * max(1.0, np.abs(lin.B).max())
        assert np.allclose(lin.drift, drift, rtol=1e-12, atol=1e-12)


def test_locked_leadscrew_rows_are_zero_and_match_differences_in_the_state(make_config, rng):
    """With u_r = 0 the r leadscrew is locked: no rate, no acceleration, whatever the state."""
    plant = FlexibleArm.from_config(make_config())
    q, qd, u = _random_point(plant, rng)
    u[0] = 0.0
    lin = plant_jacobians(plant, q, qd, u)
    assert lin.locked.tolist() == [True, False, False]
    d = plant.dof
    assert not lin.A[0].any() and not lin.A[d].any() and not lin.B[d].any()
    A, _, _ = _fd_plant(plant, 0.0, q, qd, u)
    assert np.abs(lin.A - A).max() <= 1e-7 * np.abs(lin.A).max()
    # forcing the lock open gives the driven leadscrew r̈ = F_c/(m2 + mp)
    driven = plant_jacobians(plant, q, qd, u, leadscrew="driven")
    assert driven.B[d, 0] == pytest.approx(1.0 / (plant.arm.m2 + plant.arm.mp))


@pytest.mark.parametrize("n", [1, 2])
def test_closed_loop_jacobians_match_central_differences(make_config, rng, n):
    config = make_config(modes={"n": n})
    plant = FlexibleArm.from_config(config)
    controller = build_controller(config)
    loop = ClosedLoop(plant, controller)
    q, qd, _ = _random_point(plant, rng)
    z = rng.normal(0, 0.2, 3)
    lin = closed_loop_jacobians(plant, controller, q, qd, z, t=0.4, leadscrew="auto")
    x = np.concatenate([q, qd, z])
    h = 1e-6
    A = np.column_stack([(loop.derivative(0.4, x + e) - loop.derivative(0.4, x - e)) / (2 * h)
                         for e in np.eye(x.size) * h])
    assert np.abs(lin.A - A).max() <= 1e-7 * np.abs(lin.A).max()
    assert np.allclose(lin.drift, loop.derivative(0.4, x), rtol=1e-12, atol=1e-12)


def test_statespace_names(make_config):
    config = make_config()
    plant = FlexibleArm.from_config(config)
    q = static_deflection(plant, (1.5, 0.2, 0.0))
    sys_p = linearize_plant(plant, q, np.zeros(plant.dof), (1.0, 1.0, 1.0))
    assert sys_p.input_labels == ["F_c", "T_c_theta", "T_c_phi"]
    assert sys_p.state_labels[:7] == ["r", "theta", "phi", "q11", "q12", "q21", "q22"]
    assert sys_p.state_labels[7] == "r_dot" and sys_p.output_labels[-2:] == ["tip_V", "tip_W"]
    sys_c = linearize_closed_loop(plant, build_controller(config), q, np.zeros(plant.dof))
    assert sys_c.state_labels[-3:] == ["z_r", "z_theta", "z_phi"]
    assert sys_c.input_labels == ["ref_r", "ref_theta", "ref_phi", "d_F_c", "d_T_c_theta", "d_T_c_phi"]
    assert sys_c.output_labels[-3:] == ["F_c", "T_c_theta", "T_c_phi"]
    # tip deflection output = Σ Φ_i(1) q1_i
    C = sys_p.C[sys_p.output_labels.index("tip_V")]
    assert C[3:5] == pytest.approx(plant.modes.tip_values())


@pytest.mark.parametrize("g, theta", [(0.0, 0.0), (9.81, 0.4)])
def test_clamped_arm_eigenvalues_are_the_natural_frequencies(make_config, g, theta):
    config = make_config(arm={"g": g}, modes={"n": 3},
                         axes={"r": locked(1.6), "theta": locked(theta), "phi": locked(0.3)})
    plant = FlexibleArm.from_config(config)
    q = static_deflection(plant, (1.6, theta, 0.3))
    lam = np.linalg.eigvals(linearize_plant(plant, q, np.zeros(plant.dof)).A)
    omega = np.sort(lam.imag[lam.imag > 1e-6])
    assert np.abs(lam.real).max() < 1e-8 * np.abs(lam).max()  # conservative: on the imaginary axis
    assert omega == pytest.approx(natural_frequencies(plant, (1.6, theta, 0.3)), rel=1e-9)
    assert np.sum(np.abs(lam) < 1e-9) == 6  # the clamped rigid axes: a double zero each


def test_rigid_closed_loop_poles_are_the_servo_design_roots(make_config):
    """n = 0 at the design point (r, θ, φ) = (1, 0, 0): the loops are the three decoupled third-order
    polynomials m s³ + 2ζωm s² + ω²m s + K^I of the design."""
    config = make_config(modes={"n": 0})
    plant = FlexibleArm.from_config(config)
    controller = build_controller(config)
    q = np.array([1.0, 0.0, 0.0])
    poles = np.linalg.eigvals(closed_loop_jacobians(plant, controller, q, np.zeros(3)).A)
    design = np.concatenate([np.roots(p) for p in controller.closed_loop_polynomials()])
    assert np.sort_complex(poles) == pytest.approx(np.sort_complex(design), rel=1e-7, abs=1e-9)


def test_shipped_jacobians_equal_fresh_derivation_n0():
    from flexarm.derivation.linear_codegen import generate_linear_source, linear_module_path

    assert linear_module_path(0).read_text(encoding="utf-8") == generate_linear_source(0)


# lin_n2.py against a fresh derivation: tests/test_generated_code.py, which derives n = 2 once for the equations
# and their Jacobians (4 s CPU saved).


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4])
def test_shipped_jacobians_are_the_derivatives_of_the_shipped_equations(make_config, rng, n):
    """Every generated Jacobian against central differences of the generated equations it belongs to."""
    from flexarm.linear.linearize import load_jacobians

    plant = FlexibleArm.from_config(make_config(modes={"n": n}))
    eom, jac, p = plant.eom, load_jacobians(n), plant.param_values
    d = plant.dof
    q = np.concatenate([[1.3, 0.4, 0.2], rng.normal(0, 0.05, 2 * n)])
    qd, a = rng.normal(0, 0.7, d), rng.normal(0, 2.0, d)
    h = 1e-6

    def diff(fun, x):
        return np.stack([(fun(x + e) - fun(x - e)) / (2 * h) for e in np.eye(d) * h], axis=-1)

    dMa = diff(lambda x: eom.mass_matrix(x.tolist(), p) @ a, q)
    assert np.allclose(jac.mass_acceleration_jacobian(q.tolist(), a.tolist(), p), dMa, rtol=1e-6, atol=1e-6)
    dh = jac.inertial_jacobians(q.tolist(), qd.tolist(), p)
    assert np.allclose(dh[0], diff(lambda x: eom.inertial_forces(x.tolist(), qd.tolist(), p), q), rtol=1e-6, atol=1e-6)
    assert np.allclose(dh[1], diff(lambda x: eom.inertial_forces(q.tolist(), x.tolist(), p), qd), rtol=1e-6, atol=1e-6)
    dF = jac.force_jacobians(q.tolist(), qd.tolist(), p)
    scale = max(1.0, np.abs(dF).max())
    fq = diff(lambda x: eom.generalized_forces(x.tolist(), qd.tolist(), p), q)
    fqd = diff(lambda x: eom.generalized_forces(q.tolist(), x.tolist(), p), qd)
    assert np.abs(dF[:, 0] - fq).max() <= 1e-7 * scale
    assert np.abs(dF[:, 1] - fqd).max() <= 1e-7 * scale
    assert jac.FORCE_TERMS == eom.FORCE_TERMS and jac.PARAMETERS == eom.PARAMETERS


@pytest.mark.parametrize("sections", [{}, {"modes": {"n": 3}, "arm": {"g": 0.0}}])
def test_equilibrium_check_accepts_the_holding_state_and_refuses_a_point_off_it(make_config, sections):
    """Drake's equilibrium_check_tolerance: the holding state's drift is round-off (O(1e-15) m/s²), a modal
    coordinate 1 mm beyond its static deflection is pulled back (a negative modal acceleration, the largest rate)."""
    from flexarm.errors import ParameterError
    from flexarm.linear.operating_point import holding_input, holding_state

    config = make_config(**sections)
    plant = FlexibleArm.from_config(config)
    controller = build_controller(config)
    goal = controller.reference(np.inf)
    q, qd, z = holding_state(plant, controller, goal)
    sys_c = linearize_closed_loop(plant, controller, q, qd, z, t=10.0, equilibrium_check_tolerance=1e-9)
    assert sys_c.A.shape[0] == 2 * plant.dof + 3
    linearize_plant(plant, q, qd, holding_input(plant, q, qd), equilibrium_check_tolerance=1e-9)
    q_off = q.copy()
    q_off[3] += 1e-3
    with pytest.raises(ParameterError, match=r"not an equilibrium: d\(q11_dot\)/dt = -\d.*"
                                             r"equilibrium_check_tolerance = 1e-09"):
        linearize_closed_loop(plant, controller, q_off, qd, z, t=10.0, equilibrium_check_tolerance=1e-9)
    with pytest.raises(ParameterError, match="d\\(q11_dot\\)/dt"):
        linearize_plant(plant, q_off, qd, holding_input(plant, q, qd), equilibrium_check_tolerance=1e-9)
    # without the check a point of a trajectory is linearized as before (the drift left out, on purpose)
    off = linearize_closed_loop(plant, controller, q_off, qd, z, t=10.0)
    assert off.A.shape == sys_c.A.shape
    for bad in (-1.0, float("nan"), "1e-9"):
        with pytest.raises(ParameterError, match="equilibrium_check_tolerance"):
            linearize_plant(plant, q, qd, equilibrium_check_tolerance=bad)
