"""The tip as an output: every run has the payload's position, deflected and rigid, consistent with the
kinematics (tip = rigid tip + V j + W k), and the tip measures read it."""

import math

import numpy as np
import pytest

from flexarm.analysis.metrics import MetricSettings, metric_unit, tip_metrics
from flexarm.kinematics import body_frame
from flexarm.plant import FlexibleArm
from flexarm.results import SimulationResult
from flexarm.runner import run
from flexarm.scenarios import load_scenario
from flexarm.tip import RIGID_TIP_COLUMNS, TIP_COLUMNS, tip_positions


@pytest.fixture(scope="module")
def base_run():
    return run(load_scenario("base", ["solver.t_end=0.6", "solver.output_step=0.01"]))


def test_every_run_has_the_tip_with_units_and_its_goal(base_run):
    for name in TIP_COLUMNS + RIGID_TIP_COLUMNS:
        assert name in base_run.data and base_run.units[name] == "m"
    assert len(base_run["tip_x"]) == len(base_run.t)
    # the goal: the rigid tip at the references (r = 2, θ = φ = 0.5), (L1 + r)(cosθ cosφ, sinθ, −cosθ sinφ)
    x = 0.361 + 2.0
    assert base_run.metadata["tip_goal"] == pytest.approx(
        [x * math.cos(0.5) * math.cos(0.5), x * math.sin(0.5), -x * math.cos(0.5) * math.sin(0.5)], rel=1e-12)
    # at t = 0 the undeflected arm is at r = 1, θ = φ = 0: the tip on the I axis
    assert [base_run[c][0] for c in TIP_COLUMNS] == pytest.approx([0.361 + 1.0, 0.0, 0.0], abs=1e-15)


def test_deflected_tip_is_rigid_tip_plus_V_j_plus_W_k(base_run):
    th, ph = base_run["theta"], base_run["phi"]
    frame = body_frame(th, ph)
    tip = np.column_stack([base_run[c] for c in TIP_COLUMNS])
    rigid = np.column_stack([base_run[c] for c in RIGID_TIP_COLUMNS])
    expected = rigid + base_run["tip_V"][:, None] * frame[:, 1, :] + base_run["tip_W"][:, None] * frame[:, 2, :]
    assert np.max(np.abs(tip - expected)) < 1e-14
    # the rigid tip lies on the arm's axis i at distance L1 + r
    along = np.einsum("ij,ij->i", rigid, frame[:, 0, :])
    assert np.allclose(along, 0.361 + base_run["r"], atol=1e-14)
    assert np.max(np.hypot(base_run["tip_V"], base_run["tip_W"])) > 1e-4  # the beam did bend


def test_tip_positions_match_the_plants_kinematics_at_random_states(rng):
    plant = FlexibleArm.from_config(load_scenario("base"))
    Q = rng.normal(size=(20, plant.dof)) * np.r_[0.3, 1.0, 1.0, [0.05] * 4] + np.r_[1.5, 0, 0, [0] * 4]
    deflected, rigid = tip_positions(plant, Q)
    for q, d, r in zip(Q, deflected, rigid):
        assert np.allclose(d, plant.tip_position(q), atol=1e-15)
        q0 = q.copy()
        q0[3:] = 0
        assert np.allclose(r, plant.tip_position(q0), atol=1e-15)


def test_tip_measures_on_a_synthetic_decaying_vibration():
    t = np.linspace(0.0, 4.0, 4001)
    goal = np.array([1.0, 2.0, 0.0])
    # the tip moves 0.5 m towards the goal in 1 s, then vibrates 10 mm·e^{−t} about it
    approach = np.clip(t, 0, 1)
    e = 0.5 * (1 - approach) + 0.01 * np.exp(-(t - 1)) * np.abs(np.cos(20 * t)) * (t >= 1)
    data = {"t": t, "tip_x": goal[0] + e, "tip_y": np.full_like(t, goal[1]), "tip_z": np.zeros_like(t)}
    res = SimulationResult(data=data, units={k: "m" for k in data}, metadata={"tip_goal": goal.tolist()})
    m = tip_metrics(res, MetricSettings(late_fraction=0.5))
    # 2 % of the 0.5 m move = 10 mm: inside once the approach is within 10 mm and the vibration below it
    assert m["tip_settling_time"] == pytest.approx(0.98, abs=1e-3)  # the approach reaches 10 mm at 0.98 s
    # 1 mm: the envelope 10 mm·e^{−(t−1)} falls below 1 mm at t = 1 + ln 10 (the |cos| peaks touch it)
    assert m["tip_settling_time_band"] == pytest.approx(1 + math.log(10), abs=0.08)
    assert 0.9 * 0.01 * math.exp(-1) < m["tip_late_peak"] <= 0.01 * math.exp(-1)  # the envelope at t = 2 s
    assert m["tip_final_error"] == pytest.approx(e[-1])
    assert metric_unit("tip_settling_time_band") == "s" and metric_unit("tip_late_peak") == "m"
    assert metric_unit("peak_T_c_theta") == "N*m"
