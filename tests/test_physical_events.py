"""The physical model's discontinuous physics as state events of the hybrid integration (flexarm.events): rigid end
stops with restitution (the velocity jump and its kinetic energy, the bouncing ball's closed form, coming to rest),
stick–slip of a friction screw (events at the closed-form instants, no chattering), and the validity monitor (a run that
diverges stops as `diverged`, exit 3, from the command line)."""

import json
import math

import numpy as np
import pytest
from cli_checks import run_in_process

from flexarm.controllers import Controller, ZeroInput
from flexarm.parameters import config_from_dict
from flexarm.plant import FlexibleArm
from flexarm.runner import initial_state
from flexarm.simulator import simulate

PLAIN = {"gravity_on_beam": "distributed", "axial_stiffening": False, "distributed_load": False}


class InputOf(Controller):
    """u(t) = [f(t), 0, 0] (N): an open-loop push on r."""

    def __init__(self, f):
        self.f = f

    def output(self, t, q, qd, z):
        return np.array([self.f(t), 0.0, 0.0])


def _build(sections):
    config = config_from_dict(sections)
    plant = FlexibleArm.from_config(config)
    return config, plant, *initial_state(config, plant)


def test_a_rigid_stop_with_restitution_scales_the_kinetic_energy_of_r_by_e_squared():
    """Free r (plain Lagrangian, the arm spinning and vibrating) hits the upper stop: ṙ⁺ = −e ṙ⁻, the impulse acts
    on the r row only (the other generalized momenta unchanged), and the kinetic energy drops by (1 − e²) times
    that of the motion along r, ½ ṙ⁻²/(M_FF⁻¹)_rr; energy is conserved before and after."""
    e = 0.5
    config, plant, q0, qd0 = _build(dict(
        model=PLAIN, axes={"r": {"drive": "free", "end_stop": "impact", "stroke": [0.5, 1.6], "restitution": e},
                           "theta": "prescribed", "phi": "free"},
        initial={"r": 1.5, "r_dot": 0.5, "phi_dot": 0.3, "q1": [0.002, 0.0]}))
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=0.4, output_step=1e-3, method="DOP853", rtol=1e-10, atol=1e-12)
    assert res.ok, res.message
    impacts = [ev for ev in res.events if ev["kind"] == "end_stop_impact"]
    assert len(impacts) == 1 and impacts[0]["stop"] == "upper" and impacts[0]["axis"] == "free"
    d = plant.dof
    before, after = np.array(impacts[0]["state"]), np.array(impacts[0]["state_after"])
    assert before[0] == pytest.approx(1.6, abs=1e-9)  # located on the stop
    v = before[d]
    assert (after[d] / v) ** 2 == pytest.approx(e**2, rel=1e-12)
    q, qd_before, qd_after = before[:d], before[d:2 * d], after[d:2 * d]
    M = plant.mass_matrix(q)
    free = [i for i in range(d) if i != 1]  # θ is prescribed
    dp = (M @ (qd_after - qd_before))[free]
    assert np.allclose(dp[1:], 0.0, atol=1e-12 * abs(dp[0]))  # the impulse acts along r only
    c = np.linalg.inv(M[np.ix_(free, free)])[0, 0]
    T = [plant.energies(q, qd)["kinetic"] for qd in (qd_before, qd_after)]
    assert T[0] - T[1] == pytest.approx((1 - e**2) * 0.5 * v**2 / c, rel=1e-9)
    E, t = res["energy_total"], res.t
    t_hit = impacts[0]["time"]
    assert np.ptp(E[t < t_hit]) < 1e-9 and np.ptp(E[t > t_hit]) < 1e-9
    assert E[t < t_hit][0] - E[t > t_hit][-1] == pytest.approx(T[0] - T[1], rel=1e-6)
    assert np.all(res["r"] <= 1.6 + 1e-12)


def test_a_bouncing_leadscrew_follows_the_bouncing_ball_and_comes_to_rest_on_the_stop():
    """The report's leadscrew r pushed by 20 N into a rigid stop (e = 0.5, no gravity): (m2 + mp) r̈ = F, so
    r hits at v1 = sqrt(2 a s), the bounces last 2 e v_k / a, and r rests on the stop from
    t1 + 2 e v1 / (a (1 − e)) on (a finite sum of impacts, not Zeno), held exactly at r_max."""
    e, F = 0.5, 20.0
    config, plant, q0, qd0 = _build(dict(
        arm={"g": 0.0}, axes={"r": {"drive": "leadscrew", "end_stop": "impact", "stroke": [0.5, 1.6], "restitution": e},
                              "theta": "prescribed", "phi": "prescribed"},
        initial={"r": 1.55, "q1": [0.002, 0.0]}))
    res = simulate(plant, InputOf(lambda t: F), q0, qd0, t_end=0.4, output_step=0.01, method="DOP853", rtol=1e-9,
                   atol=1e-12)
    assert res.ok, res.message
    a = F / (config.arm.m2 + config.arm.mp)
    impacts = [ev for ev in res.events if ev["kind"] == "end_stop_impact"]
    v1, t1 = math.sqrt(2 * a * 0.05), math.sqrt(2 * 0.05 / a)
    assert impacts[0]["impact_speed"] == pytest.approx(v1, rel=1e-9) and impacts[0]["time"] == pytest.approx(t1, rel=1e-9)
    for k in range(3):
        gap = impacts[k + 1]["time"] - impacts[k]["time"]
        assert gap == pytest.approx(2 * e * impacts[k]["impact_speed"] / a, rel=1e-7)
        assert impacts[k + 1]["impact_speed"] == pytest.approx(e * impacts[k]["impact_speed"], rel=1e-7)
    assert impacts[-1].get("rest") and len(impacts) < 40
    # a driven r: only ṙ jumps, the free (flexible) coordinates keep their generalized momentum
    d = plant.dof
    before, after = np.array(impacts[0]["state"]), np.array(impacts[0]["state_after"])
    M = plant.mass_matrix(before[:d])
    p_before, p_after = (M @ before[d:2 * d])[3:], (M @ after[d:2 * d])[3:]
    assert np.abs(after[d:2 * d] - before[d:2 * d])[3:].max() > 1e-4  # the beam's rates do jump
    assert np.allclose(p_after, p_before, rtol=0, atol=1e-12 * np.abs(M[0] @ before[d:2 * d]))
    assert impacts[-1]["time"] == pytest.approx(t1 + 2 * e * v1 / (a * (1 - e)), abs=1e-6)
    resting = res.t > impacts[-1]["time"]
    assert np.all(res["r"][resting] == 1.6) and np.all(res["r_dot"][resting] == 0.0)
    assert res.metadata["modes"][-1]["plant"]["r_stop"] == "upper"


def test_stick_slip_of_a_self_locking_screw_is_events_at_the_closed_form_instants():
    """Vertical r on a self-locking screw (μ = 0.1, λ = 0.05) under u = F_h (1 + 2.5 sin 2πt): stuck while u lies in
    the friction cone [η_b F_h, F_h/η_f] of the weight F_h = (m2 + mp) g, breaking away where u leaves it, stuck
    again where the rate reaches zero. Two cycles are eight events and a few hundred steps (no chattering), and
    r is constant to the bit while stuck."""
    config, plant, q0, qd0 = _build(dict(
        axes={"r": {"drive": "leadscrew_friction", "friction": 0.1, "lead_angle": 0.05, "screw_inertia": 2.0},
              "phi": "prescribed"},
        initial={"r": 1.0, "theta": math.pi / 2}))
    drive = plant.axis_drives[0]
    F_h = (config.arm.m2 + config.arm.mp) * config.arm.g
    assert drive.holding_force(0.0, q0, qd0, np.zeros(3)) == pytest.approx(F_h, rel=1e-12)
    w = 2 * math.pi
    res = simulate(plant, InputOf(lambda t: F_h * (1 + 2.5 * math.sin(w * t))), q0, qd0, t_end=2.0, output_step=0.01,
                   method="DOP853", rtol=1e-9, atol=1e-12)
    assert res.ok, res.message
    kinds = [ev["kind"] for ev in res.events]
    assert kinds == ["friction_slip", "friction_stick"] * 4
    slips = [ev for ev in res.events if ev["kind"] == "friction_slip"]
    # breakaway where u = g_+ F_h (up, forward branch) and u = g_- F_h (down, backward branch; the motor pushes)
    up = math.asin((drive.g_forward - 1) / 2.5) / w
    down = (math.pi + math.asin((1 - drive.g_backward) / 2.5)) / w
    expected = [up, down, up + 1, down + 1]
    assert [ev["time"] for ev in slips] == pytest.approx(expected, abs=1e-6)
    assert [ev["mode"] for ev in slips] == ["forward", "backward"] * 2
    assert res.solver_stats["steps"] < 1000 and res.solver_stats["suppressed_events"] == 0
    sticks = [ev["time"] for ev in res.events if ev["kind"] == "friction_stick"]
    for t_stick, t_slip in zip(sticks, [ev["time"] for ev in slips][1:]):
        held = (res.t > t_stick) & (res.t < t_slip)
        assert held.sum() > 5 and np.ptp(res["r"][held]) == 0.0 and np.all(res["r_dot"][held] == 0.0)


SPINNING = """name = "spin-soft"
description = "10 m beam spinning at 3 rad/s without axial stiffening"
[model]
preset = "report"
axial_stiffening = false
distributed_load = false
[arm]
L2 = 10.0
g = 0.0
[initial]
r = 10.0
q2 = [0.001, 0.0]
[axes.r]
drive = "prescribed"
motion = {profile = "constant", value = 10.0}
[axes.theta]
drive = "prescribed"
motion = {profile = "constant", value = 0.0}
[axes.phi]
drive = "prescribed"
motion = {profile = "ramp", rate = 3.0}
[solver]
t_end = 10.0
backend = "reference"
"""


def test_a_spinning_beam_without_axial_stiffening_stops_as_diverged_from_the_command_line(tmp_path, monkeypatch):
    """The spin-up example of the physical model: the spin softens the in-plane mode of a 10 m beam (ω² = ω0² − Ω² < 0);
    the run used to end "completed" with a 6.6e7 m tip. It warns where |tip|/r passes 0.1, stops where it reaches 1
    (status diverged, exit 3), keeps its outputs and says so first in the summary."""
    (tmp_path / "spin.toml").write_text(SPINNING, encoding="utf-8")
    monkeypatch.chdir(tmp_path)  # the command in this process (flexarm.cli.main, the console script's entry)
    done = run_in_process(["run", "spin.toml", "--out", "out", "--no-figures", "--quiet"])
    assert done.returncode == 3, done.stderr
    assert "Traceback" not in done.stderr
    record = json.loads((tmp_path / "out" / "run.json").read_text())
    assert record["status"] == "diverged" and record["solver"]["stop_reason"] == "diverged"
    last = record["events"][-1]
    assert last["kind"] == "diverged" and last["relative_deflection"] == pytest.approx(1.0, rel=1e-6)
    warned = [ev for ev in record["events"] if ev["kind"] == "small_deflection"]
    assert warned and 2.0 < warned[0]["time"] < last["time"] < 5.0
    assert any("max_relative_deflection = 0.1" in w for w in record["warnings"])
    assert record["samples"] >= 50  # the run up to the stop is kept
    lines = done.stdout.splitlines()
    assert lines[0].startswith("status: diverged")
    first_final = next(i for i, line in enumerate(lines) if line.startswith("final values"))
    assert any("diverged at t = " in line for line in lines[:first_final])
    assert any("small-deflection model" in line for line in lines[:first_final])


SPIN_UP = """name = "spin-up"
description = "issue 20: a user's spin-up without axial stiffening (no preset named: physical, strict validity)"
[model]
axial_stiffening = false
[arm]
L2 = 10.0
EI = 1.4e4
rho = {rho!r}
g = 0.0
[initial]
r = 10.0
q2 = [0.001, 0.0]
[axes.r]
drive = "prescribed"
[axes.theta]
drive = "prescribed"
[axes.phi]
drive = "prescribed"
motion = {{profile = "spinup", final_rate = 6.0, duration = 15.0}}
[solver]
t_end = 10.0
"""


@pytest.mark.parametrize("validity", ["strict", "warn"])
def test_a_diverging_spin_up_on_the_default_compiled_path_ends_with_its_outputs(validity, tmp_path, capsys):
    """A user's TOML gets the physical preset (strict validity) and the compiled kernel, which locates the
    deflection limits' crossings within a step (its tip witness). A spin-up of a 10 m beam (EI = 1.4e4 N·m², ρA =
    1.2 kg/m) without axial stiffening runs away once the spin passes the rate where the spin-softened
    stiffness of its first W mode vanishes; the sample check it had before used to truncate at the first sample
    beyond max_relative_deflection and then index the (later) divergence sample: IndexError, exit 1, nothing
    written. Strict: stopped at the crossing of max_relative_deflection (status failed); warn: on to the
    divergence (status diverged), the outputs kept up to the stop."""
    pytest.importorskip("numba")
    from flexarm.analysis.modal import modal_analysis
    from flexarm.cli import main
    from flexarm.scenarios import load_scenario
    from flexarm.validity import relative_deflection

    path = tmp_path / "spin-up.toml"
    path.write_text(SPIN_UP.format(rho=1.2 / 0.000173), encoding="utf-8")
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--no-figures", "--quiet",
                 "--set", f"solver.validity={validity}"])
    capsys.readouterr()
    assert code == 3
    record = json.loads((tmp_path / "out" / "run.json").read_text())
    assert record["solver"]["backend"] == "compiled" and record["config"]["model"]["preset"] == "physical"
    series = np.genfromtxt(tmp_path / "out" / "timeseries.csv", delimiter=",", names=True)
    ratio = relative_deflection(series["tip_V"], series["tip_W"], series["r"])
    step = record["config"]["solver"]["output_step"]
    warned = [ev for ev in record["events"] if ev["kind"] == "small_deflection"]
    # the crossing located between the output samples: |tip|/r there is the limit
    assert len(warned) == 1 and warned[0]["relative_deflection"] == pytest.approx(0.1, rel=1e-9)
    if validity == "strict":
        assert record["status"] == "failed" and "solver.validity = 'strict'" in record["message"]
        # stopped at the crossing: the samples end within one output step before it, all within the limit
        assert series["t"][-1] <= warned[0]["time"] < series["t"][-1] + step and np.all(ratio <= 0.1)
        assert all(ev["time"] <= warned[0]["time"] for ev in record["events"])
        assert not any(ev["kind"] == "diverged" for ev in record["events"])
    else:
        first = series["t"][np.argmax(ratio > 0.1)]
        assert first - step < warned[0]["time"] <= first
        stop = record["events"][-1]
        assert record["status"] == "diverged" and stop["kind"] == "diverged"
        assert stop["relative_deflection"] == pytest.approx(1.0, rel=1e-9) and np.all(ratio < 1.0)
        assert series["t"][-1] <= stop["time"] < series["t"][-1] + step
        # it runs away once the spin has passed the rate at which the W mode's stiffness vanishes (steady-spin
        # modal analysis; before that the softening only magnifies the spin-up's quasi-static deflection)
        config = load_scenario(str(path))
        plant = FlexibleArm.from_config(config)
        lo, hi = 0.0, 6.0
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            unstable = modal_analysis(plant, (10.0, 0.0, 0.0), (0.0, 0.0, mid)).growth_rates.max() > 1e-9
            lo, hi = (lo, mid) if unstable else (mid, hi)
        passed = next(t for t in np.linspace(0.0, 10.0, 10001) if config.motion_for("phi").velocity(t) > hi)
        assert warned[0]["time"] < passed < record["events"][-1]["time"]


@pytest.mark.parametrize("overrides", [["model.preset=physical", "axes.r.end_stop=impact"],
                                       ["axes.r.drive=leadscrew_friction"]])
def test_physical_elements_run_on_the_compiled_loop(overrides):
    """The rigid stops' impacts and a friction screw's stick and slip are the compiled loop's events (their
    agreement with the reference path: tests/test_compiled_events.py): such a run takes the compiled path."""
    pytest.importorskip("numba")
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    res = run(load_scenario("base", overrides + ["solver.t_end=0.02", "solver.output_step=0.01",
                                                 "solver.backend=compiled"]))
    assert res.ok, res.message
    assert res.solver_stats["backend"] == "compiled" and "fallback_reason" not in res.solver_stats
