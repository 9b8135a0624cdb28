"""The two-mass model of Figure 19 (Figures 20-21): free vibration in closed form, energy, the servo on x1."""

import json
import math

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.controllers import ZeroInput
from flexarm.parameters import ParameterError
from flexarm.runner import build_controller, build_plant, run
from flexarm.scenarios import load_scenario
from flexarm.simulator import simulate
from flexarm.models.two_mass import TwoMassSystem
from flexarm.reporting.two_mass import two_mass_section


def test_free_vibration_is_the_closed_form():
    """Servo off, x2(0) = a, x1(0) = 0, at rest: the centre of mass stays put and x2 − x1 = a cos Ωt with
    Ω = √(k (1/m1 + 1/m2)); the energy is conserved (undamped)."""
    m1, m2, k, a = 1.3, 0.4, 55.0, 0.02
    plant = TwoMassSystem(m1, m2, k)
    res = simulate(plant, ZeroInput(2), [0.0, a], [0.0, 0.0], t_end=3.0, output_step=0.01, rtol=1e-10, atol=1e-13)
    assert res.ok
    t = res.t
    omega = math.sqrt(k * (m1 + m2) / (m1 * m2))
    assert plant.natural_frequency == pytest.approx(omega)
    assert plant.natural_frequency == pytest.approx(math.hypot(plant.omega_n1, plant.omega_n2))
    centre = m2 * a / (m1 + m2)
    x1 = centre - centre * np.cos(omega * t)
    x2 = centre + m1 * a / (m1 + m2) * np.cos(omega * t)
    assert np.allclose(res["x1"], x1, atol=1e-8 * a)
    assert np.allclose(res["x2"], x2, atol=1e-8 * a)
    energy = res["energy_total"]
    assert np.allclose(energy, 0.5 * k * a**2, rtol=1e-8)
    assert np.allclose(m1 * res["x1_dot"] + m2 * res["x2_dot"], 0.0, atol=1e-9)  # momentum


def test_undamped_flexible_coordinate_keeps_vibrating_without_the_servo():
    plant = TwoMassSystem(1.0, 0.25, 80.0)
    res = simulate(plant, ZeroInput(2), [0.0, 0.01], [0.0, 0.0], t_end=5.0, output_step=0.01)
    late = res.t > 4.0
    assert np.ptp(res["x2"][late]) > 0.015  # still the full 2 × 0.8 cm swing of x2 about the centre of mass


def test_a_damper_between_the_masses_dissipates_only_the_relative_motion():
    plant = TwoMassSystem(1.0, 0.25, 80.0, damping=0.5)
    res = simulate(plant, ZeroInput(2), [0.0, 0.01], [0.0, 0.0], t_end=10.0, output_step=0.05)
    assert np.all(np.diff(res["energy_total"]) <= 1e-15)
    centre = 0.25 * 0.01 / 1.25
    assert res["x1"][-1] == pytest.approx(centre, abs=1e-5) and res["x2"][-1] == pytest.approx(centre, abs=1e-5)


@pytest.fixture(scope="module")
def servo_run():
    return run(load_scenario("two-mass", ["solver.t_end=6"]))


def test_servo_brings_x1_back_and_the_vibration_of_x2_dies_out(servo_run):
    """The report's finding: x2 cannot keep its strain energy; the servo, acting on x1 only, drains it."""
    res = servo_run
    assert res.ok
    x1, x2 = res["x1"], res["x2"]
    a = x2[0]
    assert x1[0] == 0.0 and a == pytest.approx(0.01)
    assert np.max(np.abs(x1)) > 0.05 * a  # the spring excites the rigid-body coordinate
    late = res.t > 5.0
    assert np.max(np.abs(x1[late])) < 1e-3 * a and np.max(np.abs(x2[late])) < 1e-3 * a
    assert res["energy_total"][-1] < 1e-5 * res["energy_total"][0]
    assert np.all(res["F2"] == 0.0)  # F2 = 0: the flexible coordinate is not controlled
    # the decay is that of the slowest closed-loop eigenvalue
    config = load_scenario("two-mass")
    plant, servo = build_plant(config), build_controller(config)
    eig = np.linalg.eigvals(plant.state_matrix(servo))
    assert np.all(eig.real < 0)
    flexible = eig[np.argmax(np.abs(eig.imag))]
    assert abs(flexible.imag) == pytest.approx(plant.natural_frequency, rel=0.1)  # the vibration, slightly shifted


def test_servo_measures_only_x1():
    config = load_scenario("two-mass")
    servo = build_controller(config)
    u = servo.output(0.0, np.array([0.001, 0.0]), np.array([0.0, 0.0]), np.zeros(1))
    u_other = servo.output(0.0, np.array([0.001, 0.3]), np.array([0.0, 2.0]), np.zeros(1))
    assert np.array_equal(u, u_other) and u[1] == 0.0 and u[0] < 0.0
    m = config.two_mass.m_rigid + config.two_mass.m_flexible
    assert servo.ki[0] == pytest.approx(4 * m * config.two_mass.omega**3 / 27)  # breakaway gain, ζ = 1


def test_results_are_labelled_x1_x2_in_metres(servo_run):
    res = servo_run
    assert res.metadata["coordinates"] == ["x1", "x2"]
    assert (res.units["x1"], res.units["x2"], res.units["x1_dot"], res.units["F1"]) == ("m", "m", "m/s", "N")
    assert "r" not in res.data and "tip_V" not in res.data
    assert res.metadata["controller"]["axes"] == ["x1"]


def test_cli_run_writes_figures_20_and_21(tmp_path, capsys):
    out = tmp_path / "tm"
    assert main(["run", "two-mass", "--out", str(out)]) == 0  # unmodified: the report's figure numbers
    assert (out / "fig20_x1.png").exists() and (out / "fig21_x2.png").exists()
    record = json.loads((out / "run.json").read_text())
    assert record["config"]["plant"] == "two-mass" and record["columns"]["x2"] == "m"


def test_two_mass_parameters_are_validated():
    with pytest.raises(ParameterError, match="two_mass.stiffness"):
        load_scenario("two-mass", ["two_mass.stiffness=-1"])
    with pytest.raises(ParameterError, match="plant"):
        load_scenario("base", ["plant=three-mass"])


def test_two_mass_section(tmp_path):
    sec = two_mass_section(load_scenario("two-mass", ["solver.t_end=3"]), tmp_path)
    assert [f.number for f in sec.figures] == ["20", "21"]
    assert all(f.path.exists() for f in sec.figures)
    assert sec.tables[0].rows


def test_values_the_two_mass_model_does_not_read_are_said_in_one_warning(tmp_path, capsys):
    """``run two-mass --set shaper.type=zv --set controller.sample_time=0.05`` ran the continuous, unshaped servo
    without a word (the model reads [two_mass], [solver], [report], [feedforward] and controller.type): one
    warning names both values; the run is the plain one, bit for bit."""
    from flexarm.runner import config_warnings

    given = ["solver.t_end=1", "shaper.type=zv", "controller.sample_time=0.05"]
    config = load_scenario("two-mass", given)
    said = config_warnings(config, build_controller(config, build_plant(config)))
    assert [w.kind for w in said] == ["unread_settings"]
    assert "controller.sample_time = 0.05, shaper.type = 'zv'" in said[0].text and "[two_mass]" in said[0].text
    assert said[0].quantities == {"controller.sample_time": 0.05}
    plain = run(load_scenario("two-mass", ["solver.t_end=1"]))
    assert np.array_equal(run(config)["x2"], plain["x2"]) and plain.warnings == []
    assert main(["run", "two-mass", *(w for g in given for w in ("--set", g)), "--no-figures", "--out",
                 str(tmp_path / "r")]) == 0
    assert "warning: the two-mass model does not read controller.sample_time = 0.05" in capsys.readouterr().out


@pytest.mark.parametrize("setting, named", [("two_mass.zeta=1e300", "two_mass.zeta = 1e+300"),
                                            ("two_mass.omega=1e200", "two_mass.omega = 1e+200 rad/s")])
def test_a_two_mass_servo_whose_gains_overflow_is_refused_in_one_line(tmp_path, capsys, setting, named):
    # two_mass.zeta = 1e300 was Python's OverflowError in the breakaway gain: a traceback (the arm's servo
    # refuses its own overflowing gains by name)
    from cli_checks import one_line_error

    one_line_error(capsys, main(["run", "two-mass", "--set", setting, "--set", "solver.t_end=0.1", "--out",
                                 str(tmp_path / "r")]), "the two-mass servo's gains overflow", named)
    assert not (tmp_path / "r").exists()


def test_a_singular_two_mass_matrix_ends_the_run_with_its_reason_not_a_traceback(tmp_path, capsys):
    # two_mass.m_rigid = 1e-300 beside 0.25 kg: the compiled kernel found the mass matrix singular, and the
    # failure's message asked the plant for the arm's free_block_condition: AttributeError, a traceback (exit 1)
    result = run(load_scenario("two-mass", ["two_mass.m_rigid=1e-300", "solver.t_end=0.2"]))
    assert result.status == "failed"
    assert "mass matrix of the free coordinates is singular (condition number 2.5e+299) at t = 0 s, x1 = 0 m, " \
           "x2 = 0.01 m" in result.message
    assert main(["run", "two-mass", "--set", "two_mass.m_rigid=1e-300", "--set", "solver.t_end=0.2", "--no-figures",
                 "--out", str(tmp_path / "r")]) == 3
    assert "Traceback" not in capsys.readouterr().err
