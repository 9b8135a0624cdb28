"""flexarm.kinematics: the body frame turns with the report's Ω (eq. 2), the tip is the rigid tip plus V j + W k,
beam 2 is clamped where it leaves beam 1, the inside part can lie behind the pivot, and the plant's
tip_position and the result's tip columns are the same kinematics."""

import numpy as np
import pytest

from flexarm import kinematics as K
from flexarm.modes import ClampedFreeModes
from flexarm.parameters import default_config
from flexarm.plant import FlexibleArm
from flexarm.results import load_run


@pytest.fixture(scope="module")
def plant():
    return FlexibleArm.from_config(default_config())


def _random_q(rng, n, count=None):
    shape = (count, 3 + 2 * n) if count else (3 + 2 * n,)
    q = rng.uniform(-0.05, 0.05, shape)
    q[..., 0] = rng.uniform(0.2, 2.0, shape[:-1])
    q[..., 1] = rng.uniform(-1.2, 1.2, shape[:-1])
    q[..., 2] = rng.uniform(-3.0, 3.0, shape[:-1])
    return q


def test_body_frame_is_orthonormal_right_handed_and_starts_on_the_inertial_axes(rng):
    th, ph = rng.uniform(-1.5, 1.5, 50), rng.uniform(-3, 3, 50)
    F = K.body_frame(th, ph)
    assert F.shape == (50, 3, 3)
    np.testing.assert_allclose(F @ F.transpose(0, 2, 1), np.broadcast_to(np.eye(3), (50, 3, 3)), atol=1e-14)
    np.testing.assert_allclose(np.cross(F[:, 0], F[:, 1]), F[:, 2], atol=1e-14)  # i × j = k
    np.testing.assert_allclose(K.body_frame(0.0, 0.0), np.eye(3), atol=0)
    # k stays horizontal (θ turns about it) and i rises with θ: i·J = sin θ
    np.testing.assert_allclose(F[:, 2, 1], 0.0, atol=1e-15)
    np.testing.assert_allclose(F[:, 0, 1], np.sin(th), atol=1e-15)


def test_body_frame_turns_with_the_reports_angular_velocity(rng):
    """d e/dt = ω × e for each body axis e, with ω = φ̇ sinθ i + φ̇ cosθ j + θ̇ k (report eq. 2)."""
    for _ in range(5):
        th, ph, thd, phd = rng.uniform(-1.2, 1.2), rng.uniform(-3, 3), rng.uniform(-2, 2), rng.uniform(-2, 2)
        h = 1e-6
        dF = (K.body_frame(th + h * thd, ph + h * phd) - K.body_frame(th - h * thd, ph - h * phd)) / (2 * h)
        F = K.body_frame(th, ph)
        omega = phd * np.sin(th) * F[0] + phd * np.cos(th) * F[1] + thd * F[2]
        for a in range(3):
            np.testing.assert_allclose(dF[a], np.cross(omega, F[a]), atol=1e-8)


def test_plant_tip_is_the_rigid_tip_plus_the_deflection(plant, rng):
    tip_values = plant.modes.tip_values()
    for _ in range(20):
        q = _random_q(rng, plant.n)
        V, W = plant.tip_deflection(q)
        i, j, k = K.body_frame(q[1], q[2])
        expected = (plant.arm.L1 + q[0]) * i + V * j + W * k
        np.testing.assert_allclose(plant.tip_position(q), expected, atol=1e-14)
        np.testing.assert_allclose(K.tip_position(q, plant.arm.L1, tip_values), expected, atol=1e-14)
        np.testing.assert_allclose(K.body_point(q, plant.arm.L1 + q[0], V, W), expected, atol=1e-14)
        # and it is the point ξ = 1 of the drawn beam
        xi = np.linspace(0, 1, 11)
        beam = K.beam2_points(q, plant.arm.L1, xi, plant.modes.shape(xi))
        np.testing.assert_allclose(beam[-1], expected, atol=1e-14)


def test_undeflected_tip_lies_on_the_sphere_of_the_arm(plant, rng):
    q = _random_q(rng, plant.n, 30)
    q[:, 3:] = 0.0
    tip = np.array([plant.tip_position(qk) for qk in q])
    np.testing.assert_allclose(np.linalg.norm(tip, axis=1), plant.arm.L1 + q[:, 0], rtol=1e-14)
    np.testing.assert_allclose(tip[:, 1], (plant.arm.L1 + q[:, 0]) * np.sin(q[:, 1]), atol=1e-14)


def test_beam2_is_clamped_where_it_leaves_beam1_and_bends_along_its_length(rng):
    modes = ClampedFreeModes(3)
    L1 = 0.361
    xi = np.linspace(0, 1, 201)
    q = _random_q(rng, 3)
    pts = K.beam2_points(q, L1, xi, modes.shape(xi), scale=1.0)
    i = K.body_frame(q[1], q[2])[0]
    np.testing.assert_allclose(pts[0], L1 * i, atol=1e-14)  # Φ_i(0) = 0
    near = K.beam2_points(q, L1, np.array([0.0, 1e-6]), modes.shape(np.array([0.0, 1e-6])))
    slope = (near[1] - near[0]) / (1e-6 * q[0])
    np.testing.assert_allclose(slope, i, atol=1e-3)  # Φ_i'(0) = 0: it leaves beam 1 along it
    # not a straight line to the tip: the midpoint is off the chord by the deflection's mid-span shape
    chord_mid = 0.5 * (pts[0] + pts[-1])
    V, W = K.deflection(q, modes.shape(np.array([0.5, 1.0])))
    off = np.hypot(V[0] - 0.5 * V[1], W[0] - 0.5 * W[1])
    assert off > 1e-4
    np.testing.assert_allclose(np.linalg.norm(pts[100] - chord_mid - (pts[100] - chord_mid) @ i * i), off, rtol=1e-9)
    # the scale multiplies the deflection only
    scaled = K.beam2_points(q, L1, xi, modes.shape(xi), scale=7.0)
    rigid = K.beam2_points(q, L1, xi, modes.shape(xi), scale=0.0)
    np.testing.assert_allclose(scaled - rigid, 7.0 * (pts - rigid), atol=1e-13)


def test_inside_part_reaches_behind_the_pivot_and_vanishes_beyond_L2():
    L1, L2 = 0.361, 2.0
    q = np.zeros(3)
    q[0] = 0.5  # inside length 1.5 m > L1: the inner end is 1.139 m behind the pivot
    ends = K.inside_part_ends(q, L1, L2)
    np.testing.assert_allclose(ends, [[L1 - 1.5, 0, 0], [L1, 0, 0]], atol=1e-15)
    q[0] = 2.2  # r > L2: nothing inside
    np.testing.assert_allclose(K.inside_part_ends(q, L1, L2), [[L1, 0, 0], [L1, 0, 0]], atol=1e-15)
    np.testing.assert_allclose(K.beam1_ends(q, L1), [[0, 0, 0], [L1, 0, 0]], atol=1e-15)


def test_vectorised_over_time_equals_sample_by_sample(plant, rng):
    Q = _random_q(rng, plant.n, 40)
    xi = np.linspace(0, 1, 7)
    shapes = plant.modes.shape(xi)
    many = K.beam2_points(Q, plant.arm.L1, xi, shapes, 3.0)
    assert many.shape == (40, 7, 3)
    for k in (0, 17, 39):
        np.testing.assert_allclose(many[k], K.beam2_points(Q[k], plant.arm.L1, xi, shapes, 3.0), atol=1e-15)
        np.testing.assert_allclose(plant.tip_position(Q[k]), K.tip_position(Q, plant.arm.L1,
                                                                            plant.modes.tip_values())[k], atol=1e-15)


def test_rigid_model_has_no_deflection():
    q = np.array([1.0, 0.3, 0.2])
    np.testing.assert_allclose(K.tip_position(q, 0.361, np.zeros(0)),
                               1.361 * K.body_frame(0.3, 0.2)[0], atol=1e-15)


def test_the_results_tip_columns_are_the_same_kinematics(short_runs):
    result = load_run(short_runs["base"])
    n = 2
    Q = np.column_stack([result[c] for c in result.metadata["coordinates"]])
    V, W = K.deflection(Q, ClampedFreeModes(n).tip_values())
    np.testing.assert_allclose(V[:, 0], result["tip_V"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(W[:, 0], result["tip_W"], rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="3 \\+ 2n"):
        K.split_coordinates(Q, 3)
