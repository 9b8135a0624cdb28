"""The friction leadscrew (axes.<axis>.drive = "leadscrew_friction"): textbook power-screw efficiencies, self-locking as
a consequence of μ >= tan λ, a self-locking screw holding a loaded arm with zero input, and back-driving under gravity
with the closed-form acceleration."""

import math

import numpy as np
import pytest

from flexarm.controllers import ZeroInput
from flexarm.drives.leadscrew_friction import (
    FrictionLeadscrewDrive,
    backward_efficiency,
    forward_efficiency,
    is_self_locking,
)
from flexarm.errors import ParameterError
from flexarm.plant import FlexibleArm
from flexarm.runner import initial_state
from flexarm.simulator import simulate


def _screw(make_config, theta=math.pi / 2, r0=1.5, **screw):
    """An arm whose r axis is a friction screw; θ on the report's leadscrew (locked without input), φ clamped."""
    config = make_config(axes={"r": {"drive": "leadscrew_friction", **screw}, "phi": "prescribed"},
                         initial={"r": r0, "theta": theta})
    plant = FlexibleArm.from_config(config)
    return config, plant, *initial_state(config, plant)


@pytest.mark.parametrize("lead, diameter, mu, alpha", [(0.005, 0.02, 0.15, 0.0), (0.004, 0.016, 0.08, 0.2531),
                                                       (0.03, 0.02, 0.1, 0.0)])
def test_efficiencies_are_the_textbook_power_screw_formulas(make_config, lead, diameter, mu, alpha):
    """Shigley's raising and lowering torques of a square (α = 0) or Acme (α = 14.5°) thread:
    T_R = F d/2 (l + π μ d sec α)/(π d − μ l sec α), T_L = F d/2 (π μ d sec α − l)/(π d + μ l sec α);
    η_f = F l/(2π T_R) and, the load driving, η_b = 2π (−T_L)/(F l)."""
    config, plant, _, _ = _screw(make_config, lead=lead, pitch_diameter=diameter, friction=mu,
                                 thread_half_angle=alpha)
    drive = plant.axis_drives[0]
    sec, F = 1.0 / math.cos(alpha), 1.0
    T_R = F * diameter / 2 * (lead + math.pi * mu * diameter * sec) / (math.pi * diameter - mu * lead * sec)
    T_L = F * diameter / 2 * (math.pi * mu * diameter * sec - lead) / (math.pi * diameter + mu * lead * sec)
    assert 1.0 / drive.g_forward == pytest.approx(F * lead / (2 * math.pi * T_R), rel=1e-12)
    assert drive.g_backward == pytest.approx(2 * math.pi * -T_L / (F * lead), rel=1e-12)
    # self-locking is a consequence: it holds (T_L >= 0, η_b <= 0) iff μ sec α >= tan λ = l/(π d)
    assert drive.self_locking == (T_L >= 0) == (mu * sec >= lead / (math.pi * diameter))
    assert drive.self_locking == (drive.g_backward <= 0)


def test_efficiency_functions_and_the_self_locking_limit():
    lam = 0.08
    assert forward_efficiency(lam, 0.0) == pytest.approx(1.0) and backward_efficiency(lam, 0.0) == pytest.approx(1.0)
    at_limit = math.tan(lam)
    assert backward_efficiency(lam, at_limit) == pytest.approx(0.0, abs=1e-15)
    assert is_self_locking(lam, at_limit * (1 + 1e-9)) and not is_self_locking(lam, at_limit * (1 - 1e-9))
    # the classic rule: a self-locking screw's forward efficiency is below 1/2; at the limit ρ = λ it is
    # tan λ / tan 2λ = (1 − tan²λ)/2
    assert forward_efficiency(lam, at_limit) == pytest.approx((1 - math.tan(lam) ** 2) / 2, rel=1e-12)
    assert forward_efficiency(lam, 1.01 * at_limit) < forward_efficiency(lam, at_limit) < 0.5


def test_a_self_locking_screw_holds_the_loaded_raised_arm_with_zero_input(make_config):
    """μ = 0.1 >= tan 0.05: held at rest under the arm's weight along r and its vibration, no input at all."""
    config, plant, q0, qd0 = _screw(make_config, theta=0.5, friction=0.1, lead_angle=0.05, screw_inertia=2.0)
    q0[3] = 0.004  # the beam vibrates meanwhile
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=0.3, output_step=0.01, method="DOP853", rtol=1e-9, atol=1e-12)
    assert res.ok, res.message
    drive = plant.axis_drives[0]
    assert drive.self_locking and drive.mode == "stuck"
    assert np.all(res["r"] == 1.5) and np.all(res["r_dot"] == 0.0)
    assert np.ptp(res["q11"]) > 1e-3
    # the screw carries the weight component along the arm (plus the vibration's reaction)
    F_h = drive.holding_force(0.0, q0, qd0, np.zeros(3))
    assert F_h == pytest.approx((config.arm.m2 + config.arm.mp) * config.arm.g * math.sin(0.5), rel=0.05)
    low, high = drive.friction_cone(F_h)
    assert low < 0.0 < high


def test_a_screw_that_does_not_self_lock_back_drives_as_the_closed_form_says(make_config):
    """Vertical r, zero input, μ = 0.02 < tan 0.1: r̈ = −M g η_b/(M η_b + m_s), M = m2 + mp."""
    m_s = 0.5
    config, plant, q0, qd0 = _screw(make_config, friction=0.02, lead_angle=0.1, screw_inertia=m_s)
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=0.3, output_step=0.01, method="DOP853", rtol=1e-11, atol=1e-13)
    assert res.ok, res.message
    drive = plant.axis_drives[0]
    assert not drive.self_locking and drive.mode == "backward"
    M, g, eta = config.arm.m2 + config.arm.mp, config.arm.g, drive.g_backward
    a = -M * g * eta / (M * eta + m_s)
    assert eta == pytest.approx(math.tan(0.1 - math.atan(0.02)) / math.tan(0.1))
    assert np.allclose(res["r"], 1.5 + 0.5 * a * res.t**2, rtol=0, atol=1e-9)
    # the same screw self-locks with more friction: no motion at all
    _, locked, q1, qd1 = _screw(make_config, friction=0.2, lead_angle=0.1, screw_inertia=m_s)
    held = simulate(locked, ZeroInput(), q1, qd1, t_end=0.1, output_step=0.01, method="DOP853")
    assert np.all(held["r"] == 1.5)


def test_sliding_screw_is_the_free_axis_with_added_inertia_and_force(make_config, rng):
    """Forward branch: the axis row gets u/g_+ and m_s/g_+ — the same acceleration as the screw's own equation
    m_s ẍ = u − g_+ F_c solved with the reduced axis q̈ = a0 + c F_c."""
    config, plant, q0, qd0 = _screw(make_config, theta=0.3, friction=0.1, lead_angle=0.05, screw_inertia=3.0)
    drive = plant.axis_drives[0]
    for _ in range(5):
        q = q0.copy()
        q[3:] = rng.normal(0, 0.003, plant.dof - 3)
        qd = rng.normal(0, 0.2, plant.dof)
        qd[0] = abs(qd[0]) + 0.1
        u = np.array([rng.uniform(20, 40), 0.0, 0.0])
        drive.mode = None
        plant.axis_equations(0.0, q, qd, u)  # selects the mode from the state
        assert drive.mode == "forward"
        _, qdd = plant.state_derivative(0.0, q, qd, u)
        a0, c = plant.axis_response(0.0, q, qd, u, 0)
        g = drive.g_forward
        assert qdd[0] == pytest.approx((g * a0 + c * u[0]) / (g + c * drive.screw_inertia), rel=1e-10)
        assert drive.nut_force(0.0, q, qd, u) > 0  # power flows from the motor to the load: consistent


def test_max_force_clips_the_motor(make_config):
    _, plant, q0, qd0 = _screw(make_config, theta=0.0, friction=0.05, lead_angle=0.1, max_force=3.0)
    drive = plant.axis_drives[0]
    assert drive.input_force(10.0) == 3.0 and drive.input_force(-10.0) == -3.0 and drive.input_force(1.0) == 1.0


def test_bad_screw_values_are_clear_errors(make_config):
    with pytest.raises(ParameterError, match=r"axes\.r\.friction = -0\.1 is out of range: must be >= 0"):
        make_config(axes={"r": {"drive": "leadscrew_friction", "friction": -0.1}})
    with pytest.raises(ParameterError, match=r"axes\.theta\.friction = 30(\.0)? is out of range.*could not be driven"):
        make_config(axes={"theta": {"drive": "leadscrew_friction", "friction": 30.0}})
    with pytest.raises(ParameterError, match=r"axes\.r\.lead = 0\.005 is given alone"):
        make_config(axes={"r": {"drive": "leadscrew_friction", "lead": 0.005}})
    with pytest.raises(ParameterError, match=r"axes\.r\.lead_angle = 0\.3 is inconsistent"):
        make_config(axes={"r": {"drive": "leadscrew_friction", "lead": 0.005, "pitch_diameter": 0.02,
                                "lead_angle": 0.3}})
    assert isinstance(FrictionLeadscrewDrive, type)


def _rising_arm(make_config, friction, lead_angle, m_s):
    """Rigid arm (n = 0) on a friction screw r, θ prescribed 0 -> 1 rad (smooth step over 1 s), φ held, no input:
    the screw's axial load starts at exactly zero (horizontal arm at rest) and grows with θ."""
    config = make_config(modes={"n": 0}, axes={
        "r": {"drive": "leadscrew_friction", "friction": friction, "lead_angle": lead_angle, "screw_inertia": m_s},
        "theta": {"drive": "prescribed", "motion": {"profile": "smooth_step", "start": 0.0, "end": 1.0,
                                                    "duration": 1.0}},
        "phi": "prescribed"}, initial={"r": 1.0, "theta": 0.0})
    plant = FlexibleArm.from_config(config)
    return config, plant, *initial_state(config, plant)


def test_a_back_drivable_screw_whose_load_starts_at_zero_slides_as_the_closed_form_says(make_config):
    """A user's case: with the load starting at exactly zero both breakaway witnesses start at 0, and their fall below
    zero was not seen: r stayed at 1 m under an 8.3 N load on a screw of back-driving efficiency 0.60. It slides
    from the start, backward (the load drives the screw): m_s r̈ = −η_b F_c and M r̈ = F_load + F_c give
    r̈ = η_b F_load / (η_b M + m_s), F_load = −M g sin θ + [m2 (L1 + r − L2/2) + mp (L1 + r)] θ̇² (rigid arm),
    integrated here independently of the plant."""
    from scipy.integrate import solve_ivp

    m_s = 0.5
    config, plant, q0, qd0 = _rising_arm(make_config, 0.02, 0.05, m_s)
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=1.0, output_step=0.01, method="DOP853", rtol=1e-11,
                   atol=1e-13)
    assert res.ok, res.message
    drive = plant.axis_drives[0]
    assert not drive.self_locking and drive.g_backward == pytest.approx(0.6, abs=0.005)
    assert [ev["kind"] for ev in res.events] == ["friction_slip"] and res.events[0]["time"] < 1e-9
    assert res.events[0]["mode"] == "backward" and drive.mode == "backward"
    a, eta = config.arm, drive.g_backward
    M, theta = a.m2 + a.mp, config.motion_for("theta")

    def closed_form(t, y):
        r, rd = y
        load = -M * a.g * math.sin(theta.position(t)) + (a.m2 * (a.L1 + r - a.L2 / 2) + a.mp * (a.L1 + r)) \
            * theta.velocity(t) ** 2
        return [rd, eta * load / (eta * M + m_s)]

    ref = solve_ivp(closed_form, (0.0, 1.0), [1.0, 0.0], t_eval=res.t, method="DOP853", rtol=1e-12, atol=1e-14)
    assert np.allclose(res["r"], ref.y[0], rtol=0, atol=1e-9)
    assert np.allclose(res["r_dot"], ref.y[1], rtol=0, atol=1e-8)
    assert res["r"][-1] < 1.0 - 0.1  # it really slides (about 0.2 m in the second)


def test_a_self_locking_screw_whose_load_starts_at_zero_still_holds(make_config):
    # the same rising arm on a screw with μ = 0.1 >= tan 0.05: 0 stays inside the cone, no slip, r held exactly
    _, plant, q0, qd0 = _rising_arm(make_config, 0.1, 0.05, 0.5)
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=1.0, output_step=0.01, method="DOP853", rtol=1e-10,
                   atol=1e-12)
    assert res.ok and plant.axis_drives[0].self_locking and not res.events
    assert np.all(res["r"] == 1.0) and np.all(res["r_dot"] == 0.0)
