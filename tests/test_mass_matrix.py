"""The generalized mass matrix is symmetric positive definite and has the report's rigid entries."""

import numpy as np
import pytest

from flexarm.plant import FlexibleArm


@pytest.mark.parametrize("n", [0, 1, 2, 3])
def test_mass_matrix_symmetric_positive_definite_over_configurations(make_config, rng, n):
    plant = FlexibleArm.from_config(make_config(modes={"n": n}))
    L2 = plant.arm.L2
    for r in np.linspace(0.05 * L2, L2, 7):
        for theta in (-1.2, -0.3, 0.0, 0.5, 1.4):
            for _ in range(4):
                q = np.concatenate([[r, theta, rng.uniform(-np.pi, np.pi)], rng.normal(0, 0.02, 2 * n)])
                M = plant.mass_matrix(q)
                assert np.allclose(M, M.T, rtol=0, atol=1e-14 * np.abs(M).max())
                eig = np.linalg.eigvalsh(M)
                assert eig.min() > 0, (r, theta, eig)


def test_mass_matrix_semidefinite_when_arm_is_vertical(make_config):
    # At θ = ±π/2 a rotation about the vertical axis moves no point of the undeflected arm line, only the
    # payload and beam offsets: with q = 0 the φ row vanishes (the spherical coordinates' pole).
    plant = FlexibleArm.from_config(make_config(modes={"n": 2}))
    q = np.array([1.0, np.pi / 2, 0.3, 0, 0, 0, 0])
    eig = np.linalg.eigvalsh(plant.mass_matrix(q))
    assert abs(eig.min()) < 1e-12


@pytest.mark.parametrize("n", [0, 2])
def test_undeflected_rigid_entries_match_the_report(make_config, n):
    """At q = 0: M_rr = m2 + mp (eq. 40), M_θθ = D(r) (eq. 42), M_φφ = D(r) cos²θ (eq. 3-26)."""
    plant = FlexibleArm.from_config(make_config(modes={"n": n}))
    a = plant.arm
    for r, theta in [(0.3, 0.0), (1.0, 0.5), (2.0, -0.8)]:
        q = np.zeros(plant.dof)
        q[:2] = r, theta
        M = plant.mass_matrix(q)
        D = a.m1 * a.L1**2 / 3 + a.m2 * a.L2**2 / 12 + a.m2 * (a.L1 + r - a.L2 / 2) ** 2 + a.mp * (a.L1 + r) ** 2
        assert M[0, 0] == pytest.approx(a.m2 + a.mp, rel=1e-12)
        assert M[1, 1] == pytest.approx(D, rel=1e-12)
        assert M[1, 1] == pytest.approx(plant.rigid_inertia_theta(r), rel=1e-12)
        assert M[2, 2] == pytest.approx(D * np.cos(theta) ** 2, rel=1e-12)


def test_flexible_block_is_the_modal_mass(make_config):
    """With orthonormal modes the V-V block at rest is ρA r I + mp Φ(1)Φ(1)ᵀ (report: ρA2 r + 4 mp, −4 mp)."""
    plant = FlexibleArm.from_config(make_config(modes={"n": 2}))
    a = plant.arm
    r = 1.3
    q = np.array([r, 0.4, 0.0, 0, 0, 0, 0])
    M = plant.mass_matrix(q)
    tip = plant.modes.tip_values()
    expected = a.mass_per_length * r * np.eye(2) + a.mp * np.outer(tip, tip)
    assert np.allclose(M[3:5, 3:5], expected, rtol=1e-10)
    assert np.allclose(M[5:7, 5:7], expected, rtol=1e-10)
    assert M[3, 3] == pytest.approx(a.mass_per_length * r + 4 * a.mp, rel=1e-10)
    assert M[3, 4] == pytest.approx(-4 * a.mp, rel=1e-10)


def test_tip_position_is_consistent_with_the_kinematics(make_config, rng):
    """The payload's inertial position: height (L1 + r) sinθ + V cosθ (the gravity potential's), length preserved."""
    plant = FlexibleArm.from_config(make_config(modes={"n": 2}))
    a = plant.arm
    for _ in range(10):
        q = np.concatenate([[rng.uniform(0.2, 2), rng.uniform(-1, 1), rng.uniform(-3, 3)], rng.normal(0, 0.05, 4)])
        V, W = plant.tip_deflection(q)
        p = plant.tip_position(q)
        x = a.L1 + q[0]
        assert p[1] == pytest.approx(x * np.sin(q[1]) + V * np.cos(q[1]), rel=1e-12)
        assert np.dot(p, p) == pytest.approx(x**2 + V**2 + W**2, rel=1e-12)
        # azimuth turns the arm about the vertical: the horizontal distance does not depend on φ
        q2 = q.copy()
        q2[2] += 0.7
        p2 = plant.tip_position(q2)
        assert np.hypot(p[0], p[2]) == pytest.approx(np.hypot(p2[0], p2[2]), rel=1e-12)


def test_sliding_coupling_of_r_and_the_modes(make_config):
    """M[q1i, r] = ρA Σ_j ∫(1−ξ)Φ_j'Φ_i q1j: independent of r (errata C14; the report prints a factor r)."""
    plant = FlexibleArm.from_config(make_config(modes={"n": 2}))
    mu = plant.arm.mass_per_length
    c = lambda i, j: plant.modes.integral(0, ((1, j), (0, i))) - plant.modes.integral(1, ((1, j), (0, i)))
    for r in (0.5, 1.0, 2.0):
        q = np.array([r, 0.3, 0.1, 0.01, 0.002, -0.003, 0.004])
        M = plant.mass_matrix(q)
        for i in (1, 2):
            expected_v = mu * (c(i, 1) * q[3] + c(i, 2) * q[4])
            expected_w = mu * (c(i, 1) * q[5] + c(i, 2) * q[6])
            assert M[2 + i, 0] == pytest.approx(expected_v, rel=1e-10)
            assert M[4 + i, 0] == pytest.approx(expected_w, rel=1e-10)
